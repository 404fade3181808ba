// The world: the radiance that rays see when they leave the scene. Either a constant
// (Background colour x strength), which costs nothing beyond the escape, or an
// environment map (Cycles' Environment Texture: equirectangular or mirror ball, its
// vector an affine function of the ray direction, as a Mapping node makes it), which is
// importance-sampled for next-event estimation from a piecewise-constant distribution
// over directions, weighted by sin(theta), and combined with BSDF sampling by MIS.
//
// World is the one definition of the record Python fills by name (world_bindings.cpp);
// the map is an ImageTexture (image_texture.h), looked up with periodic extension as
// Cycles' Environment Texture does.
#pragma once
#include <array>
#include <cstdint>

#include "distribution_2d.h"
#include "image_texture.h"
#include "math.h"
#include "sun_disc.h"

namespace tempera {

enum class EnvironmentProjection : int { Equirectangular = 0, MirrorBall = 1 };

// Cycles' world ray visibility: which rays see the world, and which bounces sample it.
constexpr int kWorldVisibleCamera = 1, kWorldVisibleDiffuse = 2, kWorldVisibleGlossy = 4,
              kWorldVisibleTransmission = 8, kWorldVisibleAll = 15;
constexpr int kWorldVisibleBounce = kWorldVisibleDiffuse | kWorldVisibleGlossy | kWorldVisibleTransmission;

struct World {
    Vec3 color{0.f, 0.f, 0.f};           // constant radiance, when there is no map
    Vec3 map_scale{1.f, 1.f, 1.f};       // radiance = texel rgb x map_scale (the strength)
    EnvironmentProjection projection = EnvironmentProjection::Equirectangular;
    Interpolation interpolation = Interpolation::Linear;
    // The texture vector: to_texture (3 rows of 4) applied to the direction as a point.
    std::array<float, 12> to_texture{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
    int visibility = kWorldVisibleAll;
    SunDisc sun;                         // a Sky Texture's sun disc (half_angle 0: none)
};

class Environment {
  public:
    Environment() = default;
    // texture: the map, or null for a constant world. Borrowed: the caller keeps it alive.
    Environment(const World& world, const ImageTexture* texture);

    const World& world() const { return world_; }
    bool has_map() const { return texture_ != nullptr; }
    // Whether next-event estimation samples the world (a map with some radiance).
    bool sampled() const { return (has_map() && !distribution_.empty()) || sun_.present(); }
    // Whether any of these ray types sees the world.
    bool visible(int ray_flags) const { return (world_.visibility & ray_flags) != 0; }
    // Whether a ray of these types sees it: every type must (a translucent bounce is a
    // diffuse and a transmission ray, and Cycles hides the world from it when either is off).
    bool seen_by(int ray_flags) const { return (world_.visibility & ray_flags) == ray_flags; }

    Vec3 radiance(const Vec3& dir) const { return map_radiance(dir) + sun_.radiance(dir); }
    // A direction by the map's distribution, or the sun disc's cone (chosen by their
    // power); pdf per solid angle, of the mixture.
    bool sample(float u1, float u2, Vec3& wi, Vec3& radiance_out, float& pdf) const;
    float pdf(const Vec3& dir) const;
    // The integral of luminance over the sphere of directions (W / m^2 / sr * sr).
    double luminance_integral() const { return luminance_integral_; }

  private:
    Vec3 map_radiance(const Vec3& dir) const;
    float map_pdf(const Vec3& dir) const;

    World world_;
    const ImageTexture* texture_ = nullptr;
    Distribution2D distribution_;  // over (s, t) in [0, 1)^2: phi = 2 pi (0.5 - s), theta = pi (1 - t)
    double luminance_integral_ = 0.0;
    SunDiscLight sun_;
    float sun_probability_ = 0.f;  // of sampling the disc rather than the map
};

}  // namespace tempera
