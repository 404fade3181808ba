// Robust ray origins. embreex has no per-ray tnear (it is fixed at 0), so a ray that
// starts exactly on a surface would hit that surface again. We push the origin off the
// surface along the geometric normal by a few ULPs of the coordinate (which scales with
// its magnitude, so large coordinates stay safe) and by a tiny absolute step near the
// origin, where ULPs vanish. The idea follows Wächter and Binder, "A Fast and Robust
// Method for Avoiding Self-Intersection" (Ray Tracing Gems, ch. 6).
#pragma once
#include "math.h"

namespace tempera {

inline float nudge_ulps(float p, int ulps) {
    // Moving the bit pattern by k moves the float by k ULPs, away from zero if k > 0.
    int32_t bits = int32_t(float_bits(p));
    int32_t step = p < 0.f ? -ulps : ulps;
    return bits_float(uint32_t(bits + step));
}

// p: a point on the surface, computed from barycentrics (not o + t d, which is less exact).
// n: the geometric normal, pointing to the side the new ray leaves on.
inline Vec3 offset_ray_origin(const Vec3& p, const Vec3& n) {
    constexpr float kNearOrigin = 1.f / 32.f;
    constexpr float kFloatScale = 1.f / 65536.f;
    constexpr float kIntScale = 256.f;
    Vec3 out;
    for (int a = 0; a < 3; ++a) {
        int ulps = int(kIntScale * n[a]);
        float moved = nudge_ulps(p[a], ulps);
        out[a] = std::fabs(p[a]) < kNearOrigin ? p[a] + kFloatScale * n[a] : moved;
    }
    return out;
}

}  // namespace tempera
