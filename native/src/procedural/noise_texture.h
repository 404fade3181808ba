// Blender's Noise Texture as Cycles evaluates it: Perlin noise summed over octaves as
// fBM, multifractal, hybrid or ridged multifractal, or hetero terrain, in 1-4 dimensions,
// with optional domain distortion and a colour from three decorrelated evaluations.
#pragma once
#include "../math.h"
#include "point.h"

namespace tempera::procedural {

// Blender's noise_type identifiers, in its enum order.
enum class NoiseType : int { Multifractal, RidgedMultifractal, HybridMultifractal, FBM, HeteroTerrain };

struct NoiseParams {
    int dimensions = 3;                 // 1: W only, 2: (x, y), 3: (x, y, z), 4: (x, y, z, W)
    NoiseType type = NoiseType::FBM;
    bool normalize = true;              // fBM only: remap to [0, 1]
    float scale = 5.f, detail = 2.f, roughness = 0.5f, lacunarity = 2.f;
    float offset = 0.f, gain = 1.f;     // the multifractal and terrain types
    float distortion = 0.f;
};

struct NoiseResult {
    float fac;
    Vec3 color;
};

NoiseResult noise_texture(const Vec3& vector, float w, const NoiseParams& params,
                          bool color_needed = true);

// Fractal Brownian motion of signed Perlin noise (also the Wave texture's distortion).
template <int N>
float noise_fbm(Point<N> p, float detail, float roughness, float lacunarity, bool normalize);

}  // namespace tempera::procedural
