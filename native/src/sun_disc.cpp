#include "sun_disc.h"

#include <algorithm>
#include <cmath>

namespace tempera {

namespace {
inline Vec3 positive(const Vec3& v) {
    return {std::max(v.x, 0.f), std::max(v.y, 0.f), std::max(v.z, 0.f)};
}
}  // namespace

SunDiscLight::SunDiscLight(const SunDisc& disc) : disc_(disc) {
    if (!(disc_.half_angle > 0.f)) return;
    disc_.half_angle = std::min(disc_.half_angle, 0.5f * kPi);
    disc_.direction = normalize(disc_.direction);
    disc_.world_direction = normalize(disc_.world_direction);
    frame_ = Frame(disc_.world_direction);
    float s = std::sin(0.5f * disc_.half_angle);
    one_minus_cos_ = 2.f * s * s;  // 1 - cos h without cancellation
    float solid_angle = 2.f * kPi * one_minus_cos_;
    inv_solid_angle_ = 1.f / solid_angle;
    Vec3 mean = (positive(disc_.bottom) + positive(disc_.top)) * 0.5f;
    power_ = 0.8f * luminance(mean) * solid_angle;
}

Vec3 SunDiscLight::radiance(const Vec3& dir) const {
    if (!(disc_.half_angle > 0.f)) return Vec3(0.f);
    Vec3 co;
    if (!texture_direction(disc_.to_texture, dir, co)) return Vec3(0.f);
    if (disc_.above_horizon_only && co.z < 0.f) return Vec3(0.f);
    float a = precise_angle(co, disc_.direction);
    if (!(a < disc_.half_angle)) return Vec3(0.f);
    float elevation = std::asin(std::min(std::max(co.z, -1.f), 1.f));
    float y = (elevation - disc_.elevation) / (2.f * disc_.half_angle) + 0.5f;
    float r = a / disc_.half_angle;
    float limb = 1.f - 0.6f * (1.f - std::sqrt(std::max(0.f, 1.f - r * r)));
    return positive(disc_.bottom + (disc_.top - disc_.bottom) * y) * limb;
}

Vec3 SunDiscLight::sample(float u1, float u2) const {
    // sin^2 theta from 1 - cos theta = u (1 - cos h), kept accurate for a tiny cone.
    float one_minus_cos = u1 * one_minus_cos_;
    float sin2 = one_minus_cos * (2.f - one_minus_cos);
    float sin_theta = std::sqrt(std::max(sin2, 0.f)), cos_theta = 1.f - one_minus_cos;
    float phi = 2.f * kPi * u2;
    return normalize(frame_.to_world(
        Vec3(sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta)));
}

float SunDiscLight::pdf(const Vec3& dir) const {
    if (!present()) return 0.f;
    return precise_angle(dir, disc_.world_direction) < disc_.half_angle ? inv_solid_angle_ : 0.f;
}

}  // namespace tempera
