#include "wave_texture.h"

#include <cmath>

#include "noise_texture.h"
#include "point.h"

namespace tempera::procedural {

float wave_texture(const Vec3& vector, const WaveParams& q) {
    Vec3 p = vector * q.scale;
    // Cycles nudges the point off unit coordinates, where the bands would flicker.
    p = (p + Vec3(0.000001f)) * 0.999999f;
    float n;
    if (q.type == WaveType::Bands) {
        switch (q.bands_direction) {
            case WaveBandsDirection::X: n = p.x * 20.f; break;
            case WaveBandsDirection::Y: n = p.y * 20.f; break;
            case WaveBandsDirection::Z: n = p.z * 20.f; break;
            default: n = (p.x + p.y + p.z) * 10.f; break;
        }
    } else {
        Vec3 r = p;
        switch (q.rings_direction) {
            case WaveRingsDirection::X: r = r * Vec3(0.f, 1.f, 1.f); break;
            case WaveRingsDirection::Y: r = r * Vec3(1.f, 0.f, 1.f); break;
            case WaveRingsDirection::Z: r = r * Vec3(1.f, 1.f, 0.f); break;
            default: break;
        }
        n = length(r) * 20.f;
    }
    n += q.phase;
    if (q.distortion != 0.f) {
        Point<3> d{{p.x * q.detail_scale, p.y * q.detail_scale, p.z * q.detail_scale}};
        n += q.distortion * (noise_fbm(d, q.detail, q.detail_roughness, 2.f, true) * 2.f - 1.f);
    }
    switch (q.profile) {
        case WaveProfile::Sin: return 0.5f + 0.5f * std::sin(n - 0.5f * kPi);
        case WaveProfile::Saw: n /= 2.f * kPi; return n - std::floor(n);
        default: n /= 2.f * kPi; return std::fabs(n - std::floor(n + 0.5f)) * 2.f;
    }
}

}  // namespace tempera::procedural
