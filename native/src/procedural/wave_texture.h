// Blender's Wave Texture: bands or rings along an axis (or diagonal / spherical), a sine,
// saw or triangle profile, a phase, and distortion by fBM noise.
#pragma once
#include "../math.h"

namespace tempera::procedural {

// Blender's identifiers, in its enum order.
enum class WaveType : int { Bands, Rings };
enum class WaveBandsDirection : int { X, Y, Z, Diagonal };
enum class WaveRingsDirection : int { X, Y, Z, Spherical };
enum class WaveProfile : int { Sin, Saw, Tri };

struct WaveParams {
    WaveType type = WaveType::Bands;
    WaveBandsDirection bands_direction = WaveBandsDirection::X;
    WaveRingsDirection rings_direction = WaveRingsDirection::X;
    WaveProfile profile = WaveProfile::Sin;
    float scale = 5.f, distortion = 0.f, detail = 2.f, detail_scale = 1.f;
    float detail_roughness = 0.5f, phase = 0.f;
};

float wave_texture(const Vec3& vector, const WaveParams& params);

}  // namespace tempera::procedural
