#include "noise_texture.h"

#include <algorithm>
#include <cmath>

#include "hash.h"
#include "perlin.h"

namespace tempera::procedural {

namespace {

// The octaves: detail + 1 whole ones, then the fractional remainder blended in.
int whole_octaves(float detail) { return int(detail); }
float remainder(float detail) { return detail - std::floor(detail); }

template <int N>
float multifractal(Point<N> p, float detail, float roughness, float lacunarity) {
    float value = 1.f, power = 1.f;
    for (int i = 0; i <= whole_octaves(detail); ++i) {
        value *= power * snoise(p) + 1.f;
        power *= roughness;
        p = p * lacunarity;
    }
    float rmd = remainder(detail);
    if (rmd != 0.f) value *= rmd * power * snoise(p) + 1.f;
    return value;
}

template <int N>
float hetero_terrain(Point<N> p, float detail, float roughness, float lacunarity, float offset) {
    float power = roughness;
    // The first octave unscaled, later ones scaled by the value so far.
    float value = offset + snoise(p);
    p = p * lacunarity;
    for (int i = 1; i <= whole_octaves(detail); ++i) {
        value += (snoise(p) + offset) * power * value;
        power *= roughness;
        p = p * lacunarity;
    }
    float rmd = remainder(detail);
    if (rmd != 0.f) value += rmd * ((snoise(p) + offset) * power * value);
    return value;
}

template <int N>
float hybrid_multifractal(Point<N> p, float detail, float roughness, float lacunarity,
                          float offset, float gain) {
    float power = 1.f, value = 0.f, weight = 1.f;
    for (int i = 0; weight > 0.001f && i <= whole_octaves(detail); ++i) {
        weight = std::min(weight, 1.f);
        float signal = (snoise(p) + offset) * power;
        power *= roughness;
        value += weight * signal;
        weight *= gain * signal;
        p = p * lacunarity;
    }
    float rmd = remainder(detail);
    if (rmd != 0.f && weight > 0.001f) {
        weight = std::min(weight, 1.f);
        value += rmd * weight * ((snoise(p) + offset) * power);
    }
    return value;
}

template <int N>
float ridged_multifractal(Point<N> p, float detail, float roughness, float lacunarity,
                          float offset, float gain) {
    float power = roughness;
    float signal = offset - std::fabs(snoise(p));
    signal *= signal;
    float value = signal;
    for (int i = 1; i <= whole_octaves(detail); ++i) {
        p = p * lacunarity;
        float weight = clamp01(signal * gain);
        signal = offset - std::fabs(snoise(p));
        signal *= signal;
        signal *= weight;
        value += signal * power;
        power *= roughness;
    }
    return value;
}

template <int N>
float fractal(const Point<N>& p, const NoiseParams& q, float detail, float roughness) {
    switch (q.type) {
        case NoiseType::Multifractal: return multifractal(p, detail, roughness, q.lacunarity);
        case NoiseType::FBM: return noise_fbm(p, detail, roughness, q.lacunarity, q.normalize);
        case NoiseType::HybridMultifractal:
            return hybrid_multifractal(p, detail, roughness, q.lacunarity, q.offset, q.gain);
        case NoiseType::RidgedMultifractal:
            return ridged_multifractal(p, detail, roughness, q.lacunarity, q.offset, q.gain);
        case NoiseType::HeteroTerrain:
            return hetero_terrain(p, detail, roughness, q.lacunarity, q.offset);
    }
    return 0.f;
}

// A pseudo-random offset in [100, 200] per component: the seeds that decorrelate the
// distortion and the colour channels (Cycles' random_floatN_offset).
template <int N>
Point<N> random_offset(float seed) {
    Point<N> r;
    if constexpr (N == 1) {
        r[0] = 100.f + hash_to_float(seed) * 100.f;
    } else {
        for (int i = 0; i < N; ++i) r[i] = 100.f + hash_to_float(seed, float(i)) * 100.f;
    }
    return r;
}

template <int N>
NoiseResult evaluate(Point<N> p, const NoiseParams& q, float detail, float roughness, bool color_needed) {
    if (q.distortion != 0.f) {
        Point<N> d;
        for (int i = 0; i < N; ++i) d[i] = snoise(p + random_offset<N>(float(i))) * q.distortion;
        p = p + d;
    }
    NoiseResult r;
    r.fac = fractal(p, q, detail, roughness);
    if (color_needed) {
        // The colour's green and blue channels are the same noise at two seeded offsets.
        r.color = {r.fac, fractal(p + random_offset<N>(float(N)), q, detail, roughness),
                   fractal(p + random_offset<N>(float(N + 1)), q, detail, roughness)};
    }
    return r;
}

}  // namespace

template <int N>
float noise_fbm(Point<N> p, float detail, float roughness, float lacunarity, bool normalize) {
    float scale = 1.f, amplitude = 1.f, max_amplitude = 0.f, sum = 0.f;
    for (int i = 0; i <= whole_octaves(detail); ++i) {
        sum += snoise(p * scale) * amplitude;
        max_amplitude += amplitude;
        amplitude *= roughness;
        scale *= lacunarity;
    }
    float rmd = remainder(detail);
    if (rmd != 0.f) {
        float sum2 = sum + snoise(p * scale) * amplitude;
        return normalize ? mix(0.5f * sum / max_amplitude + 0.5f,
                               0.5f * sum2 / (max_amplitude + amplitude) + 0.5f, rmd)
                         : mix(sum, sum2, rmd);
    }
    return normalize ? 0.5f * sum / max_amplitude + 0.5f : sum;
}

template float noise_fbm<1>(Point<1>, float, float, float, bool);
template float noise_fbm<2>(Point<2>, float, float, float, bool);
template float noise_fbm<3>(Point<3>, float, float, float, bool);
template float noise_fbm<4>(Point<4>, float, float, float, bool);

NoiseResult noise_texture(const Vec3& vector, float w, const NoiseParams& q, bool color_needed) {
    // Cycles clamps these before use; roughness has no upper bound.
    float detail = std::clamp(q.detail, 0.f, 15.f);
    float roughness = std::max(q.roughness, 0.f);
    Vec3 v = vector * q.scale;
    w *= q.scale;
    switch (q.dimensions) {
        case 1: return evaluate(Point<1>{{w}}, q, detail, roughness, color_needed);
        case 2: return evaluate(Point<2>{{v.x, v.y}}, q, detail, roughness, color_needed);
        case 4: return evaluate(Point<4>{{v.x, v.y, v.z, w}}, q, detail, roughness, color_needed);
        default: return evaluate(Point<3>{{v.x, v.y, v.z}}, q, detail, roughness, color_needed);
    }
}

}  // namespace tempera::procedural
