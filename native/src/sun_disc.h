// The sun disc of Blender's Sky Texture (single and multiple scattering models), as Cycles
// draws it: inside the disc's angular radius h around the sun, radiance interpolates
// linearly in elevation between the disc's bottom and top colours, times limb darkening
// 1 - 0.6 (1 - sqrt(1 - (a / h)^2)) at angle a from the centre. The single-scattering model
// draws no disc below the horizon. The disc is a tiny, very bright feature (about 90% of a
// default sky's power in 7e-5 sr), so the environment samples it on its own: uniformly
// over its cone, mixed with the sky map's distribution by power (environment.cpp).
//
// The colours come from Cycles itself (addon/export/world_bake.py fits them to a render of
// the disc); everything here is evaluated in the Sky Texture's vector space, which
// to_texture maps world directions into.
#pragma once
#include <array>

#include "math.h"

namespace tempera {

struct SunDisc {
    float half_angle = 0.f;              // h, radians; 0: no disc
    Vec3 direction{0.f, 0.f, 1.f};       // the disc's centre, in the texture vector space
    float elevation = 0.f;               // its elevation there (the interpolation's origin)
    Vec3 bottom{0.f, 0.f, 0.f}, top{0.f, 0.f, 0.f};  // radiance at the disc's bottom and top
    bool above_horizon_only = false;     // the single-scattering model hides it below
    std::array<float, 12> to_texture{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};  // 3x4 affine
    Vec3 world_direction{0.f, 0.f, 1.f}; // the disc's centre seen in world space (sampling)
};

class SunDiscLight {
  public:
    SunDiscLight() = default;
    explicit SunDiscLight(const SunDisc& disc);

    bool present() const { return disc_.half_angle > 0.f && power_ > 0.f; }
    Vec3 radiance(const Vec3& dir) const;
    // Uniform over the cone of half-angle h around world_direction; pdf per solid angle.
    Vec3 sample(float u1, float u2) const;
    float pdf(const Vec3& dir) const;
    // Luminance integrated over the disc (the mean limb darkening is 0.8).
    float power() const { return power_; }

  private:
    SunDisc disc_;
    Frame frame_;
    float one_minus_cos_ = 0.f, inv_solid_angle_ = 0.f, power_ = 0.f;
};

// A world direction through a texture vector's 3x4 affine (a Mapping node's), normalised as
// the Environment and Sky textures read it; false where it has no direction.
inline bool texture_direction(const std::array<float, 12>& m, const Vec3& dir, Vec3& co) {
    co = Vec3(m[0] * dir.x + m[1] * dir.y + m[2] * dir.z + m[3],
              m[4] * dir.x + m[5] * dir.y + m[6] * dir.z + m[7],
              m[8] * dir.x + m[9] * dir.y + m[10] * dir.z + m[11]);
    float len = length(co);
    if (!(len > 0.f)) return false;
    co = co / len;
    return true;
}

// The angle between two unit vectors, accurate when it is tiny (acos of the dot is not).
inline float precise_angle(const Vec3& a, const Vec3& b) {
    return 2.f * std::atan2(length(a - b), length(a + b));
}

}  // namespace tempera
