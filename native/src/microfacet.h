// GGX microfacet distribution (anisotropic, height-correlated Smith shadowing) and the
// Fresnel terms of Blender's BSDFs. All directions are in the local shading frame, z along
// the normal, x along the anisotropy tangent.
#pragma once
#include "math.h"

namespace tempera {

inline float sqr(float v) { return v * v; }

struct GGX {
    float ax, ay;  // alpha along the tangent and the bitangent

    explicit GGX(float alpha) : ax(alpha), ay(alpha) {}
    GGX(float alpha_x, float alpha_y) : ax(alpha_x), ay(alpha_y) {}

    float D(const Vec3& h) const {
        if (h.z <= 0.f) return 0.f;
        Vec3 s(h.x / ax, h.y / ay, h.z);
        float l2 = dot(s, s);
        return 1.f / (kPi * ax * ay * l2 * l2);
    }
    float lambda(const Vec3& w) const {
        float c2 = w.z * w.z;
        if (c2 <= 0.f) return 0.f;
        float t = (sqr(ax * w.x) + sqr(ay * w.y)) / c2;
        return 0.5f * (-1.f + std::sqrt(1.f + t));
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
        Vec3 wh = normalize(Vec3(ax * wo.x, ay * wo.y, wo.z));
        float len2 = wh.x * wh.x + wh.y * wh.y;
        Vec3 t1 = len2 > 0.f ? Vec3(-wh.y, wh.x, 0.f) / std::sqrt(len2) : Vec3(1.f, 0.f, 0.f);
        Vec3 t2 = cross(wh, t1);
        float r = std::sqrt(u1), phi = 2.f * kPi * u2;
        float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
        float s = 0.5f * (1.f + wh.z);
        p2 = (1.f - s) * safe_sqrt(1.f - p1 * p1) + s * p2;
        Vec3 nh = t1 * p1 + t2 * p2 + wh * safe_sqrt(1.f - p1 * p1 - p2 * p2);
        return normalize(Vec3(ax * nh.x, ay * nh.y, std::max(nh.z, 1e-7f)));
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

inline float f0_from_ior(float ior) { return sqr((ior - 1.f) / (ior + 1.f)); }
inline float ior_from_f0(float f0) {
    float s = std::sqrt(std::min(std::max(f0, 0.f), 0.99f));
    return (1.f + s) / (1.f - s);
}

// The cosine-weighted hemispherical average of fresnel_dielectric, 2 * int F(mu) mu dmu:
// the rational fits Cycles uses for multiple-scattering Fresnel (max error about 1e-3).
inline float fresnel_dielectric_average(float eta) {
    if (eta < 1.f) return 0.997118f + eta * (0.1014f - eta * (0.965241f + eta * 0.130607f));
    return (eta - 1.f) / (4.08567f + 1.00071f * eta);
}

// The Principled BSDF's dielectric Fresnel: the real Fresnel curve of eta, remapped so that
// it starts at the (tinted) f0 instead of the real F0 and still reaches 1 at grazing angles.
inline float dielectric_remap(float fresnel_real, float eta) {
    float f0 = f0_from_ior(eta);
    return clamp01((fresnel_real - f0) / (1.f - f0));
}
inline Vec3 mix(const Vec3& a, const Vec3& b, float t) { return a + (b - a) * t; }

// Schlick's Fresnel with the F82 tint of the Principled BSDF's metals: b lowers the
// reflectance near 82 degrees, where real metals dip (Hoffman 2019, "Fresnel equations
// considered harmful"), so that it is the tint times Schlick's value there.
inline Vec3 f82_tint_b(const Vec3& f0, const Vec3& tint) {
    constexpr float kCosBar = 1.f / 7.f, m = 1.f - kCosBar;
    float m5 = m * m * m * m * m;
    Vec3 schlick = mix(f0, Vec3(1.f), m5);
    return schlick * (1.f / (kCosBar * m5 * m)) * (Vec3(1.f) - tint);
}
inline Vec3 fresnel_f82(float cos_i, const Vec3& f0, const Vec3& b) {
    cos_i = clamp01(cos_i);
    float m = 1.f - cos_i, m5 = m * m * m * m * m;
    Vec3 f = mix(f0, Vec3(1.f), m5) - b * (cos_i * m5 * m);
    return {clamp01(f.x), clamp01(f.y), clamp01(f.z)};
}
// Its cosine-weighted average: Schlick's averages to f0 + (1 - f0) / 21, the b term to b / 126.
inline Vec3 fresnel_f82_average(const Vec3& f0, const Vec3& b) {
    return mix(f0, Vec3(1.f), 1.f / 21.f) - b * (1.f / 126.f);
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
