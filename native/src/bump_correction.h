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

}  // namespace tempera
