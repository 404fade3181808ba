#include "environment.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace tempera {

namespace {

constexpr int kMaxGridWidth = 2048;  // distribution cells around the equator, at most

// The distribution's grid point (s, t) in [0, 1)^2 as a world direction, and back. It is
// the equirectangular texture's own (u, v), so an unrotated map's pixels are its cells.
inline Vec3 grid_direction(float s, float t, float& sin_theta) {
    float phi = 2.f * kPi * (0.5f - s), theta = kPi * (1.f - t);
    sin_theta = std::sin(theta);
    return {sin_theta * std::cos(phi), sin_theta * std::sin(phi), std::cos(theta)};
}
inline void direction_grid(const Vec3& d, float& s, float& t) {
    s = 0.5f - std::atan2(d.y, d.x) / (2.f * kPi);
    t = 1.f - std::acos(std::min(std::max(d.z, -1.f), 1.f)) / kPi;
    s = std::min(std::max(s, 0.f), kOneMinusEpsilon);
    t = std::min(std::max(t, 0.f), kOneMinusEpsilon);
}

}  // namespace

Environment::Environment(const World& world, const ImageTexture* texture)
    : world_(world), texture_(texture), sun_(world.sun) {
    double sun_power = sun_.present() ? double(sun_.power()) : 0.0;
    luminance_integral_ = sun_power;
    sun_probability_ = sun_power > 0.0 ? 1.f : 0.f;
    if (!has_map()) return;
    int width = texture_->width(), height = texture_->height();
    // Cells: the map's pixels for an equirectangular map, twice as wide as high otherwise.
    int nu = world_.projection == EnvironmentProjection::Equirectangular ? width
                                                                          : 2 * std::max(width, height);
    nu = std::min(std::max(nu, 4), kMaxGridWidth);
    int nv = world_.projection == EnvironmentProjection::Equirectangular
                 ? std::min(std::max(height, 2), kMaxGridWidth / 2)
                 : nu / 2;
    // A cell's weight: its luminance (the mean of its centre and corners, so that a bright
    // texel's bilinear footprint in the neighbouring cells is sampled too) x sin(theta).
    // Measured on a 4000x texel in a 32x16 map, a lit floor at 1024 spp: the centre alone
    // left a 1.5% standard error of the image mean, this 0.4%.
    auto lum_at = [this](float s, float t) {
        float sin_theta;
        return std::max(luminance(map_radiance(grid_direction(s, t, sin_theta))), 0.f);
    };
    std::vector<float> lower(nu + 1), upper(nu + 1);
    for (int c = 0; c <= nu; ++c) lower[c] = lum_at(float(c) / nu, 0.f);
    std::vector<float> cells(size_t(nu) * nv);
    for (int r = 0; r < nv; ++r) {
        for (int c = 0; c <= nu; ++c) upper[c] = lum_at(float(c) / nu, float(r + 1) / nv);
        for (int c = 0; c < nu; ++c) {
            float sin_theta;
            Vec3 d = grid_direction((float(c) + 0.5f) / nu, (float(r) + 0.5f) / nv, sin_theta);
            float centre = std::max(luminance(map_radiance(d)), 0.f);
            float mean = (centre + lower[c] + lower[c + 1] + upper[c] + upper[c + 1]) / 5.f;
            cells[size_t(r) * nu + c] = mean * sin_theta;
        }
        lower.swap(upper);
    }
    // The sun disc stays out of the map's distribution (its cone samples it), as Cycles'
    // sun guiding keeps it out of the background's importance map.
    distribution_ = Distribution2D(cells, nu, nv);
    double map_power = distribution_.empty() ? 0.0 : distribution_.integral() * 2.0 * double(kPi) * double(kPi);
    luminance_integral_ = map_power + sun_power;
    sun_probability_ = luminance_integral_ > 0.0 ? float(sun_power / luminance_integral_) : 0.f;
}

Vec3 Environment::map_radiance(const Vec3& dir) const {
    if (!has_map()) return world_.color;
    Vec3 co;
    if (!texture_direction(world_.to_texture, dir, co)) return Vec3(0.f);
    float u, v;
    if (world_.projection == EnvironmentProjection::Equirectangular) {
        u = 0.5f - std::atan2(co.y, co.x) / (2.f * kPi);
        v = 1.f - std::acos(std::min(std::max(co.z, -1.f), 1.f)) / kPi;
    } else {  // the mirror ball, seen along -y (Cycles' direction_to_mirrorball)
        Vec3 h(co.x, co.y - 1.f, co.z);
        float div = 2.f * std::sqrt(std::max(-0.5f * h.y, 0.f));
        if (div > 0.f) h = h / div;
        u = 0.5f * (h.x + 1.f);
        v = 0.5f * (h.z + 1.f);
    }
    Rgba c = texture_->lookup(u, v, world_.interpolation, Extension::Repeat);
    return Vec3(c.r, c.g, c.b) * world_.map_scale;
}

bool Environment::sample(float u1, float u2, Vec3& wi, Vec3& radiance_out, float& pdf) const {
    if (u1 < sun_probability_) {
        wi = sun_.sample(std::min(u1 / sun_probability_, kOneMinusEpsilon), u2);
    } else {
        float s, t, pdf_st;
        u1 = std::min((u1 - sun_probability_) / (1.f - sun_probability_), kOneMinusEpsilon);
        if (!distribution_.sample(u1, u2, s, t, pdf_st)) return false;
        float sin_theta;
        wi = grid_direction(s, t, sin_theta);
        if (!(sin_theta > 0.f)) return false;
    }
    pdf = this->pdf(wi);
    radiance_out = radiance(wi);
    return pdf > 0.f && std::isfinite(pdf);
}

float Environment::pdf(const Vec3& dir) const {
    if (!sampled()) return 0.f;
    float p = sun_probability_ > 0.f ? sun_probability_ * sun_.pdf(dir) : 0.f;
    if (sun_probability_ < 1.f) p += (1.f - sun_probability_) * map_pdf(dir);
    return p;
}

float Environment::map_pdf(const Vec3& dir) const {
    if (distribution_.empty()) return 0.f;
    float s, t;
    direction_grid(dir, s, t);
    float sin_theta = std::sqrt(std::max(0.f, 1.f - dir.z * dir.z));
    if (!(sin_theta > 0.f)) return 0.f;
    return distribution_.pdf(s, t) / (2.f * kPi * kPi * sin_theta);
}

}  // namespace tempera
