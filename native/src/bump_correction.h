// Corrections Cycles applies to a perturbed (bumped or normal-mapped) shading normal.
#pragma once
#include <cmath>
#include "math.h"

namespace tempera {

// Cycles' bump map correction for specular closures: turns a perturbed normal n towards ng
// just enough that the mirror direction of wo stays above the surface by
// t = min(0.9 (ng . wo), 0.01) (otherwise the reflection would leave through the surface and
// the lobe would render black where Cycles' does not). All vectors face wo.
// n' = x X + z ng in the plane of ng and n; its mirror of wo has height
// 2 (x Ix + z Iz) z - Iz = t, which squared is a quadratic in w = z^2:
//   4a w^2 - 4(a + Iz t) w + (t + Iz)^2 = 0, a = Ix^2 + Iz^2, discriminant Ix^2 (a - t^2).
// Of its two roots the one that solves the unsquared equation is taken.
inline Vec3 valid_specular_reflection(const Vec3& ng, const Vec3& wo, const Vec3& n) {
    float t = std::min(0.9f * dot(ng, wo), 0.01f);
    Vec3 r = n * (2.f * dot(n, wo)) - wo;
    if (dot(ng, r) >= t) return n;
    Vec3 x = n - ng * dot(n, ng);
    float x_len = length(x);
    if (!(x_len > 0.f)) return ng;
    x = x / x_len;
    float ix = dot(wo, x), iz = dot(wo, ng), a = ix * ix + iz * iz;
    if (!(a > 0.f)) return ng;
    float root = std::fabs(ix) * safe_sqrt(a - t * t), mid = a + iz * t;
    Vec3 best = ng;
    float best_err = INFINITY;
    for (float w : {(mid + root) / (2.f * a), (mid - root) / (2.f * a)}) {
        float z = safe_sqrt(std::min(w, 1.f)), xs = safe_sqrt(1.f - z * z);
        float err = std::fabs(2.f * (xs * ix + z * iz) * z - iz - t);
        if (err < best_err) { best_err = err; best = x * xs + ng * z; }
    }
    return best;
}

// Cycles' bump shadowing term for a closure whose normal n differs from the smooth normal
// ns (both facing wo), towards direction wi: 0 where wi and n are on different sides of the
// smooth surface in a way the closure cannot scatter (reflection through it, or refraction
// not through it); for the diffuse closures (Lambert, Oren-Nayar, translucent, sheen) also
// the softening of Conty Estevez et al. 2021, the GGX masking of a microsurface whose
// slopes are the bump's: alpha^2 = tan^2(n, ns) / 8, at the angle of wi to ns. Measured
// on a strong noise bump over a diffuse floor: without it Tempera was 4% bright of Cycles.
inline float bump_shadowing(const Vec3& ns, const Vec3& n, const Vec3& wi, bool diffuse) {
    float cos_si = dot(ns, wi), cos_sn = dot(ns, n), cos_ni = dot(n, wi);
    if (cos_si * cos_sn * cos_ni < 0.f) return 0.f;
    if (!diffuse) return 1.f;
    float cos_i = std::fabs(cos_si), cos_d = std::fabs(cos_sn);
    if (cos_d >= 1.f || cos_i >= 1.f) return 1.f;
    if (cos_i < 1e-6f) return 0.f;
    float alpha2 = clamp01(0.125f * (1.f / (cos_d * cos_d) - 1.f));
    float tan2_i = (1.f - cos_i * cos_i) / (cos_i * cos_i);
    return 2.f / (1.f + std::sqrt(1.f + alpha2 * tan2_i));
}

}  // namespace tempera
