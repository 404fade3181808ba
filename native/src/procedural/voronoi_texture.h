// Blender's Voronoi Texture as Cycles evaluates it: a jittered feature point per unit
// cell, and the distance to the nearest (F1), second nearest (F2) or a smooth blend of the
// nearest (Smooth F1), the distance to the nearest cell edge, or the radius of the largest
// n-sphere in the cell; four metrics, 1-4 dimensions, and octaves (detail, roughness,
// lacunarity) as in Blender 4.x.
#pragma once
#include "../math.h"

namespace tempera::procedural {

// Blender's identifiers, in its enum order.
enum class VoronoiFeature : int { F1, F2, SmoothF1, DistanceToEdge, NSphereRadius };
enum class VoronoiMetric : int { Euclidean, Manhattan, Chebychev, Minkowski };

struct VoronoiParams {
    int dimensions = 3;                 // 1: W only, 2: (x, y), 3: (x, y, z), 4: (x, y, z, W)
    VoronoiFeature feature = VoronoiFeature::F1;
    VoronoiMetric metric = VoronoiMetric::Euclidean;
    bool normalize = false;
    float scale = 5.f, detail = 0.f, roughness = 0.5f, lacunarity = 2.f;
    float smoothness = 1.f, exponent = 0.5f, randomness = 1.f;
};

struct VoronoiResult {
    float distance = 0.f;
    Vec3 color;
    Vec3 position;                      // the feature point, in the input's units
    float w = 0.f;                      // its fourth coordinate (1D and 4D)
    float radius = 0.f;                 // N-Sphere Radius only
};

VoronoiResult voronoi_texture(const Vec3& vector, float w, const VoronoiParams& params);

}  // namespace tempera::procedural
