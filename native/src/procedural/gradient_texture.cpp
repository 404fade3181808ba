#include "gradient_texture.h"

#include <algorithm>
#include <cmath>

namespace tempera::procedural {

namespace {

float unclamped(const Vec3& p, GradientType type) {
    switch (type) {
        case GradientType::Linear: return p.x;
        case GradientType::Quadratic: {
            float r = std::max(p.x, 0.f);
            return r * r;
        }
        case GradientType::Easing: {
            float r = clamp01(p.x);
            float t = r * r;
            return 3.f * t - 2.f * t * r;
        }
        case GradientType::Diagonal: return (p.x + p.y) * 0.5f;
        case GradientType::Radial: return std::atan2(p.y, p.x) / (2.f * kPi) + 0.5f;
        case GradientType::Spherical:
        case GradientType::QuadraticSphere: {
            // Biased so that a unit vector gives exactly 0, not float noise (as Cycles).
            float r = std::max(0.999999f - std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z), 0.f);
            return type == GradientType::Spherical ? r : r * r;
        }
    }
    return 0.f;
}

}  // namespace

float gradient_texture(const Vec3& vector, GradientType type) {
    return clamp01(unclamped(vector, type));
}

}  // namespace tempera::procedural
