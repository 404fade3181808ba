// The native scene: views of the exporter's arrays plus the derived data the
// integrators need (materials, lamps, emissive triangles, light selection).
// It never copies the big geometry arrays: the Python wrapper keeps them alive.
#pragma once
#include <cstdint>
#include <string>
#include <vector>
#include "camera.h"
#include "environment.h"
#include "math.h"

namespace tempera {

// Layouts of the packed records that tempera/native_scene.py builds.
constexpr int kLobeRecord = 16;      // see unpack_lobe in scene.cpp
constexpr int kMaterialRecord = 8;   // emission rgb, first lobe, lobe count, ...
constexpr int kLightRecord = 24;     // see tempera/lights.py

// The lobe kinds of Blender's BSDF nodes. Sheen and Coat are layers: they scale every lobe
// listed after them in the same material by the light they leave (Cycles' closure layering).
enum class LobeKind : int {
    Diffuse = 0, Glossy = 1, Glass = 2, Metal = 3, Plastic = 4, Sheen = 5, Coat = 6,
    Translucent = 7, Transparent = 8,
};
constexpr int kNumLobeKinds = 9;

struct Lobe {
    LobeKind kind;
    Vec3 color;          // albedo, specular colour or tint (glass: of transmission), times
                         // the mix weight
    float alpha;         // GGX alpha = roughness^2; below kDeltaAlpha the lobe is a mirror
    float ior;
    Vec3 tint;           // metal: F82 tint; plastic: specular tint; glass: reflection tint
    float specular;      // plastic: Fresnel scale (2 x Specular IOR Level)
    float weight = 1;    // the mix weight in color, for the terms that are not linear in it
    // Glossy BSDF convention: alpha_x = alpha (1 - a), alpha_y = alpha / (1 - a) for a > 0,
    // alpha_x = alpha / (1 + a), alpha_y = alpha (1 + a) for a < 0; |a| <= 0.99.
    float anisotropy = 0;
    float rotation = 0;  // of the tangent around the normal, in turns
    bool multiscatter = false;  // multiple-scattering GGX energy compensation
    float roughness = 0; // diffuse, translucent: Oren-Nayar sigma; sheen: its roughness
    float diffuse_roughness = 0;  // plastic: Oren-Nayar sigma of its diffuse base
    float select_weight; // how often sampling picks this lobe, before the per-hit albedo
};
constexpr float kDeltaAlpha = 1e-4f;
// A material's lobes, expanded per hit into at most this many BSDF components.
constexpr int kMaxComponents = 24;

struct Material {
    Vec3 emission;       // two-sided radiance
    int first_lobe = 0;
    int num_lobes = 0;
    bool has_smooth_lobe = false;  // at least one lobe that next-event estimation can use
};

enum class LampType : int { Sphere = 0, Sun = 1, AreaRect = 2, AreaEllipse = 3 };
constexpr int kLampVisibleCamera = 1, kLampVisibleBounces = 2, kLampSoftFalloff = 4;

struct Lamp {
    LampType type;
    Vec3 position, axis, u, v;  // axis: emission direction; u, v: half extents (area) or
                                // the spot's unit frame axes
    Vec3 emitted;               // L (sphere r > 0, area, sun cone) or I (point) or E (sun)
    float radius = 0;           // sphere radius or sun half-angle
    float spot_cos_half = -2;   // spot cone; below -1 means not a spot
    float spot_smooth = 0;      // smoothstep scale k: (cos - cos_half) * k runs over [0, 1]
    float spot_scale_u = 1, spot_scale_v = 1;  // non-uniform object scale squashes the cone
    float tan_half_spread = -1; // area spread; below 0 means 180 degrees (no attenuation)
    float spread_norm = 0;      // keeps the area lamp's power under spread
    int flags = 0;
    // With soft falloff, Cycles renders a point/spot lamp as a disk of radius r that
    // always faces the shading point (so it has no inside), instead of a sphere.
    bool soft() const { return (flags & kLampSoftFalloff) && radius > 0.f; }
    float area = 0;             // area lamps
    float sun_cos_max = 1;      // sun: cos of the half-angle
};

struct Scene {
    // Geometry, borrowed from numpy arrays.
    const float* positions = nullptr;
    const int32_t* triangles = nullptr;
    const float* normals = nullptr;     // 9 floats per triangle
    const int32_t* material_ids = nullptr;
    int num_triangles = 0;

    std::vector<Lobe> lobes;
    std::vector<Material> materials;
    std::vector<Lamp> lamps;
    Camera camera;
    Environment environment;             // what rays see when they leave the scene
    int max_bounces = 8;                 // Cycles' meaning: up to max_bounces + 1 scatterings
    float filter_width = 1.5f;           // Cycles' Blackman-Harris filter_width, in pixels
    bool splat_filter = true;            // splat samples over the footprint (film.h), or not
    float scene_radius = 1;              // bounding sphere: the environment's selection power

    // Light selection over lamps first, then emissive triangles, then the environment map
    // (when next-event estimation samples it), proportional to power.
    std::vector<int32_t> emitter_triangles;
    std::vector<float> emitter_area;
    std::vector<double> light_cdf;       // size lamps + emitters, last entry 1
    std::vector<float> light_pmf;
    std::vector<int32_t> triangle_emitter;  // triangle -> emitter index, or -1 (only if any)

    int num_lights() const { return int(light_pmf.size()); }
    bool has_lamps() const { return !lamps.empty(); }
    // Whether the environment is the last entry of the light distribution.
    bool environment_is_light = false;
    float environment_pmf() const { return environment_is_light ? light_pmf.back() : 0.f; }

    Vec3 vertex(int tri, int corner) const {
        return load3(positions + 3 * size_t(triangles[3 * size_t(tri) + corner]));
    }
    // Builds the lobe/material/lamp tables and the light distribution; throws on bad input.
    void build(const float* lobe_records, int num_lobes, const float* material_records,
               int num_materials, const float* light_records, int num_lamps,
               const float* light_powers);
};

// A ray's hit, reconstructed from the triangle embree reported.
struct SurfaceHit {
    Vec3 p;           // position from barycentrics
    Vec3 ng;          // unit geometric normal, as the triangle's winding gives it
    Vec3 ns;          // unit shading normal, interpolated
    float t;          // distance along the unit ray direction
    float b1, b2;     // barycentrics of vertices 1 and 2
    int triangle;
};
SurfaceHit reconstruct_hit(const Scene& scene, int tri, const Vec3& o, const Vec3& d);

}  // namespace tempera
