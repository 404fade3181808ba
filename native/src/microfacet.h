// GGX microfacet distribution with height-correlated Smith shadowing, and Fresnel terms.
// All directions are in the local shading frame, z along the normal.
#pragma once
#include "math.h"

namespace tempera {

struct GGX {
    float alpha;

    float D(const Vec3& h) const {
        float c2 = h.z * h.z;
        if (c2 <= 0.f) return 0.f;
        float a2 = alpha * alpha;
        float k = c2 * (a2 - 1.f) + 1.f;
        return a2 / (kPi * k * k);
    }
    float lambda(const Vec3& w) const {
        float c2 = w.z * w.z;
        if (c2 <= 0.f) return 0.f;
        float tan2 = std::max(1.f - c2, 0.f) / c2;
        return 0.5f * (-1.f + std::sqrt(1.f + alpha * alpha * tan2));
    }
    float G1(const Vec3& w) const { return 1.f / (1.f + lambda(w)); }
    float G2(const Vec3& wo, const Vec3& wi) const { return 1.f / (1.f + lambda(wo) + lambda(wi)); }

    // Density of visible normals seen from wo (wo.z > 0).
    float pdf_visible(const Vec3& wo, const Vec3& h) const {
        float cos_oh = dot(wo, h);
        if (cos_oh <= 0.f || wo.z <= 0.f) return 0.f;
        return G1(wo) * cos_oh * D(h) / wo.z;
    }
    // Samples a visible normal (Heitz 2018): stretch, sample the projected hemisphere, unstretch.
    Vec3 sample_visible(const Vec3& wo, float u1, float u2) const {
        Vec3 wh = normalize(Vec3(alpha * wo.x, alpha * wo.y, wo.z));
        float len2 = wh.x * wh.x + wh.y * wh.y;
        Vec3 t1 = len2 > 0.f ? Vec3(-wh.y, wh.x, 0.f) / std::sqrt(len2) : Vec3(1.f, 0.f, 0.f);
        Vec3 t2 = cross(wh, t1);
        float r = std::sqrt(u1), phi = 2.f * kPi * u2;
        float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
        float s = 0.5f * (1.f + wh.z);
        p2 = (1.f - s) * safe_sqrt(1.f - p1 * p1) + s * p2;
        Vec3 nh = t1 * p1 + t2 * p2 + wh * safe_sqrt(1.f - p1 * p1 - p2 * p2);
        return normalize(Vec3(alpha * nh.x, alpha * nh.y, std::max(nh.z, 1e-7f)));
    }
};

// Unpolarised Fresnel reflectance of a dielectric interface. cos_i > 0 is measured on the
// incident side; eta = n_transmitted / n_incident.
inline float fresnel_dielectric(float cos_i, float eta) {
    cos_i = clamp01(cos_i);
    float sin2_t = (1.f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.f) return 1.f;  // total internal reflection
    float cos_t = safe_sqrt(1.f - sin2_t);
    float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5f * (rs * rs + rp * rp);
}

// Schlick's Fresnel with the F82 tint of the Principled BSDF's metals: the tint scales the
// reflectance near 82 degrees, where real metals dip (Hoffman 2019, "Fresnel equations
// considered harmful"). cos(82°) is taken as 1/7.
inline Vec3 fresnel_f82(float cos_i, const Vec3& f0, const Vec3& tint) {
    cos_i = clamp01(cos_i);
    constexpr float kCosBar = 1.f / 7.f;
    auto schlick = [&](float c, float f) { float m = 1.f - c; return f + (1.f - f) * m * m * m * m * m; };
    Vec3 out;
    float mb = 1.f - kCosBar, mb6 = mb * mb * mb * mb * mb * mb;
    float m = 1.f - cos_i, m6 = m * m * m * m * m * m;
    for (int k = 0; k < 3; ++k) {
        float a = schlick(kCosBar, f0[k]) * (1.f - tint[k]) / (kCosBar * mb6);
        out[k] = clamp01(schlick(cos_i, f0[k]) - a * cos_i * m6);
    }
    return out;
}

inline Vec3 reflect(const Vec3& w, const Vec3& n) { return n * (2.f * dot(w, n)) - w; }

// Refracts w (pointing away from the surface, on the side n faces) through an interface of
// relative index eta = n_t / n_i. Returns false on total internal reflection.
inline bool refract(const Vec3& w, const Vec3& n, float eta, Vec3& out) {
    float cos_i = dot(w, n);
    float sin2_t = std::max(0.f, 1.f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.f) return false;
    float cos_t = safe_sqrt(1.f - sin2_t);
    out = -w / eta + n * (cos_i / eta - cos_t);
    return true;
}

}  // namespace tempera
