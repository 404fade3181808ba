// The settings of a procedural texture node, packed into one instruction's `mode` (the
// shading program's opcodes carry no other immediate). One definition, bound for the
// exporter as _core.noise_mode() etc., so the bit layout is written only here.
#pragma once
#include <cstdint>

#include "procedural/gradient_texture.h"
#include "procedural/noise_texture.h"
#include "procedural/voronoi_texture.h"
#include "procedural/wave_texture.h"

namespace tempera {

struct NoiseMode {
    int dimensions = 3;
    procedural::NoiseType type = procedural::NoiseType::FBM;
    bool normalize = true;
    bool color = true;   // the Color output is used: two more fractal evaluations
    static constexpr int32_t kCount = 128;
    int32_t encode() const {
        return (dimensions - 1) | int32_t(type) << 2 | int32_t(normalize) << 5 | int32_t(color) << 6;
    }
    static NoiseMode decode(int32_t m) {
        return {(m & 3) + 1, procedural::NoiseType((m >> 2) & 7), ((m >> 5) & 1) != 0,
                ((m >> 6) & 1) != 0};
    }
    bool valid() const { return int(type) <= int(procedural::NoiseType::HeteroTerrain); }
};

struct VoronoiMode {
    int dimensions = 3;
    procedural::VoronoiFeature feature = procedural::VoronoiFeature::F1;
    procedural::VoronoiMetric metric = procedural::VoronoiMetric::Euclidean;
    bool normalize = false;
    static constexpr int32_t kCount = 256;
    int32_t encode() const {
        return (dimensions - 1) | int32_t(feature) << 2 | int32_t(metric) << 5 |
               int32_t(normalize) << 7;
    }
    static VoronoiMode decode(int32_t m) {
        return {(m & 3) + 1, procedural::VoronoiFeature((m >> 2) & 7),
                procedural::VoronoiMetric((m >> 5) & 3), ((m >> 7) & 1) != 0};
    }
    bool valid() const { return int(feature) <= int(procedural::VoronoiFeature::NSphereRadius); }
};

struct WaveMode {
    procedural::WaveType type = procedural::WaveType::Bands;
    procedural::WaveBandsDirection bands = procedural::WaveBandsDirection::X;
    procedural::WaveRingsDirection rings = procedural::WaveRingsDirection::X;
    procedural::WaveProfile profile = procedural::WaveProfile::Sin;
    static constexpr int32_t kCount = 128;
    int32_t encode() const {
        return int32_t(type) | int32_t(bands) << 1 | int32_t(rings) << 3 | int32_t(profile) << 5;
    }
    static WaveMode decode(int32_t m) {
        return {procedural::WaveType(m & 1), procedural::WaveBandsDirection((m >> 1) & 3),
                procedural::WaveRingsDirection((m >> 3) & 3), procedural::WaveProfile((m >> 5) & 3)};
    }
    bool valid() const { return int(profile) <= int(procedural::WaveProfile::Tri); }
};

constexpr int32_t kGradientModes = int32_t(procedural::GradientType::Radial) + 1;

}  // namespace tempera
