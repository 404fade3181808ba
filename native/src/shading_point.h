// What a material's program may read at a hit: Cycles' ShaderData, reduced to what the
// supported nodes use. Built by the wavefront only for materials that have a program.
#pragma once
#include "math.h"

namespace tempera {

struct ShadingPoint {
    Vec3 p;            // world position
    Vec3 ns;           // interpolated shading normal, turned to the side of wo (as Cycles' N)
    Vec3 ng;           // geometric normal, turned to the side of wo (Cycles' Ng)
    Vec3 wo;           // unit direction back along the incoming ray (Cycles' I)
    Vec3 dpdu;         // Cycles' triangle dPdu (v0 - v2): the default anisotropy tangent
    float u = 0, v = 0;  // the render UV map; 0 where the mesh has none
    bool backfacing = false;
    int depth = 0;       // scatterings before this hit: 0 for a camera ray
    float ray_length = 0;
    // Bump evaluation: the height is evaluated again at p + dp_dx and p + dp_dy (two small
    // steps in the tangent plane), where the UVs move by duv_dx and duv_dy.
    Vec3 dp_dx, dp_dy;
    float du_dx = 0, dv_dx = 0, du_dy = 0, dv_dy = 0;
    Vec3 uv_tangent;     // unit tangent along +u of the UV map, for tangent-space normal maps
    float uv_sign = 1;   // handedness of the UV map on this triangle (bitangent sign)
    // Object and Generated coordinates: the triangle's three corners (6 floats each: object
    // xyz, generated xyz), only when the scene exported them (some program reads them);
    // interpolated at the barycentrics (b1, b2), moved by db*_dx / db*_dy for bump.
    const float* texture_coords[3] = {nullptr, nullptr, nullptr};
    float b1 = 0, b2 = 0, db1_dx = 0, db2_dx = 0, db1_dy = 0, db2_dy = 0;
    // The hit instance's Object Info row (instance_info.h), when the scene exported them.
    const float* instance_info = nullptr;
    float color[4] = {0, 0, 0, 0};  // the render colour attribute (RGBA), where exported
};

}  // namespace tempera
