// One pass over the triangles before a render: the checks that name an object at fault
// (non-finite vertices), the triangles to drop (zero area: they cannot be hit, and as
// emitters they would divide by zero), and shading normals to repair. numpy needs several
// (T, 3, 3) temporaries for the same work; at a million triangles this is 20x faster.
#pragma once
#include <cstdint>

namespace tempera {

struct GeometryCheck {
    int64_t first_nonfinite = -1;  // the first triangle with a NaN or infinite corner
    int64_t degenerate = 0;        // how many triangles have zero (or non-finite) area
    int64_t normals_repaired = 0;  // corner normals replaced by the face normal
};

// degenerate_out[t] = 1 for triangles to drop. Unusable corner normals (non-finite or
// zero) are replaced in place by the unit face normal. Stops at the first non-finite vertex.
GeometryCheck check_geometry(const float* positions, const int32_t* triangles, float* normals,
                             int64_t num_triangles, uint8_t* degenerate_out);

}  // namespace tempera
