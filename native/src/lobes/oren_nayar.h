// Oren-Nayar diffuse as Cycles 4.3+ defines it for the Diffuse BSDF's roughness and the
// Principled BSDF's Diffuse Roughness: Fujii's improved single-scattering model plus the
// OpenPBR energy-preserving multiple-scattering term, which makes a white rough surface
// reflect all the light it receives.
#pragma once
#include "../math.h"

namespace tempera {

struct OrenNayar {
    float a, b;
    Vec3 multiscatter;  // the multiple-scattering lobe's value, times (1 - E(wo))

    OrenNayar() = default;

    // The directional albedo of the single-scattering term is a pi + b G(cos).
    static float G(float cos_theta) {
        constexpr float kTwoThirds = 2.f / 3.f;
        if (cos_theta < 1e-6f) return (0.5f * kPi - kTwoThirds) - cos_theta;  // Taylor at 90°
        float sin_theta = safe_sqrt(1.f - cos_theta * cos_theta);
        float theta = std::acos(std::min(cos_theta, 1.f));
        return sin_theta * (theta - kTwoThirds - sin_theta * cos_theta) +
               kTwoThirds * (sin_theta / cos_theta) * (1.f - sin_theta * sin_theta * sin_theta);
    }

    // albedo: the unweighted base colour; sigma: roughness in [0, 1]; cos_o = wo.z.
    OrenNayar(const Vec3& albedo, float sigma, float cos_o) {
        sigma = clamp01(sigma);
        a = 1.f / (kPi + sigma * (0.5f * kPi - 2.f / 3.f));
        b = sigma * a;
        // The cosine-weighted average of the single-scattering albedo (a fit, as in OpenPBR).
        float e_avg = a * kPi + ((2.f * kPi - 5.6f) / 3.f) * b;
        Vec3 rho(clamp01(albedo.x), clamp01(albedo.y), clamp01(albedo.z));
        Vec3 e_ms = rho * rho * (kInvPi * e_avg / (1.f - e_avg)) / (Vec3(1.f) - rho * (1.f - e_avg));
        multiscatter = e_ms * (1.f - single_albedo(std::max(cos_o, 0.f)));
    }
    float single_albedo(float cos_theta) const { return a * kPi + b * G(cos_theta); }

    // f without the cosine, for wo.z, wi.z > 0.
    Vec3 f(const Vec3& wo, const Vec3& wi) const {
        float t = dot(wo, wi) - wo.z * wi.z;
        if (t > 0.f) t /= std::max(wo.z, wi.z) + 1e-30f;
        return Vec3(a + b * t) + multiscatter * (1.f - single_albedo(wi.z));
    }
};

}  // namespace tempera
