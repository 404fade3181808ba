#include "geometry_check.h"

#include <cmath>

#include "math.h"

namespace tempera {

GeometryCheck check_geometry(const float* positions, const int32_t* triangles, float* normals,
                             int64_t num_triangles, uint8_t* degenerate_out) {
    GeometryCheck result;
    for (int64_t t = 0; t < num_triangles; ++t) {
        const int32_t* tri = triangles + 3 * t;
        Vec3 v0 = load3(positions + 3 * int64_t(tri[0]));
        Vec3 v1 = load3(positions + 3 * int64_t(tri[1]));
        Vec3 v2 = load3(positions + 3 * int64_t(tri[2]));
        if (!is_finite(v0) || !is_finite(v1) || !is_finite(v2)) {
            result.first_nonfinite = t;
            return result;
        }
        Vec3 ng = cross(v1 - v0, v2 - v0);
        float len = length(ng);
        bool degenerate = !(len > 0.f) || !std::isfinite(len);
        degenerate_out[t] = degenerate ? 1 : 0;
        if (degenerate) {
            ++result.degenerate;
            continue;
        }
        for (int c = 0; c < 3; ++c) {
            float* n = normals + 9 * t + 3 * c;
            Vec3 nc = load3(n);
            float nl = length(nc);
            if (is_finite(nc) && nl > 1e-12f && std::isfinite(nl)) continue;
            Vec3 unit = ng / len;
            n[0] = unit.x; n[1] = unit.y; n[2] = unit.z;
            ++result.normals_repaired;
        }
    }
    return result;
}

}  // namespace tempera
