// The native scene: views of the exporter's arrays plus the derived data the
// integrators need (materials, lamps, emissive triangles, light selection).
// It never copies the big geometry arrays: the Python wrapper keeps them alive.
#pragma once
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>
#include "camera.h"
#include "environment.h"
#include "light_paths.h"
#include "lobe.h"
#include "material.h"
#include "math.h"

namespace tempera {

// Layout of the packed lamp records that tempera/lights.py builds.
constexpr int kLightRecord = 24;     // see tempera/lights.py

enum class LampType : int { Sphere = 0, Sun = 1, AreaRect = 2, AreaEllipse = 3 };
constexpr int kLampVisibleCamera = 1, kLampVisibleBounces = 2, kLampSoftFalloff = 4;
constexpr int kLampNoShadow = 8;  // Cast Shadow off: its light is never occluded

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

// What a hit needs of its triangle, in one cache line: the corners as exported (so the
// reconstruction's arithmetic is exactly that on the shared vertex array), the unit
// geometric normal, and the triangle's material and emitter. The exporter's arrays stay the
// source; these are derived in Scene::build (64 bytes per triangle). Measured on the Cornell
// box: the index and three vertex gathers, the cross product and its normalisation were
// 6% of a worker's time, and the material and emitter lookups two more dependent loads.
struct alignas(64) TriangleRecord {
    Vec3 v0, v1, v2;
    Vec3 ng;              // unit (v1 - v0) x (v2 - v0), or +z for a degenerate triangle
    int32_t material;
    int32_t emitter;      // index into Scene::emitter_triangles, or -1
    int32_t flat;         // the three corner normals are equal: ns is the first, as given
};

struct Scene {
    // Geometry, borrowed from numpy arrays.
    const float* positions = nullptr;
    const int32_t* triangles = nullptr;
    const float* normals = nullptr;     // 9 floats per triangle
    const int32_t* material_ids = nullptr;
    const float* uvs = nullptr;         // 6 floats per triangle (u, v per corner), or none
    // 6 floats per vertex (object xyz, generated xyz), or none: exported only when some
    // material reads the Object or Generated texture coordinates.
    const float* texture_coords = nullptr;
    // Per triangle its instance, and per instance its Object Info row (instance_info.h),
    // or none: exported only when some material reads Object Info.
    const int32_t* triangle_instance = nullptr;
    const float* instance_info = nullptr;
    // 12 floats per triangle (RGBA per corner) of the render colour attribute, or none:
    // exported only when some material has a Color Attribute node.
    const float* corner_colors = nullptr;
    // One TriangleFlag byte per triangle (light_paths.h), or none: every triangle is seen
    // by every ray. Exported only when some object hides from a ray type or is a holdout.
    const uint8_t* triangle_flags = nullptr;
    // (T, 3, 4): Blender's MikkTSpace tangent (world space) and bitangent sign per corner,
    // for tangent-space normal maps; null: a per-triangle tangent from the UVs.
    const float* corner_tangents = nullptr;
    int num_triangles = 0;

    std::vector<Lobe> lobes;
    std::vector<Material> materials;
    std::vector<Lamp> lamps;
    Camera camera;
    Environment environment;             // what rays see when they leave the scene
    int max_bounces = 8;                 // Cycles' meaning: up to max_bounces + 1 scatterings
    LightPaths light_paths;              // per-type limits, clamping, transparent film
    float filter_width = 1.5f;           // Cycles' Blackman-Harris filter_width, in pixels
    bool splat_filter = true;            // splat samples over the footprint (film.h), or not
    float scene_radius = 1;              // bounding sphere: the environment's selection power

    // Light selection over lamps first, then emissive triangles, then the environment map
    // (when next-event estimation samples it), proportional to power.
    std::vector<int32_t> emitter_triangles;
    std::vector<float> emitter_area;
    std::vector<double> light_cdf;       // size lamps + emitters, last entry 1
    std::vector<float> light_pmf;

    int num_lights() const { return int(light_pmf.size()); }
    bool has_lamps() const { return !lamps.empty(); }
    // Whether the environment is the last entry of the light distribution.
    bool environment_is_light = false;
    float environment_pmf() const { return environment_is_light ? light_pmf.back() : 0.f; }

    std::vector<TriangleRecord> triangle_records;  // per triangle, built by build()

    Vec3 vertex(int tri, int corner) const {
        const TriangleRecord& r = triangle_records[size_t(tri)];
        return corner == 0 ? r.v0 : (corner == 1 ? r.v1 : r.v2);
    }
    // Builds the lobe/material/lamp tables and the light distribution; throws on bad input.
    void build(std::vector<MaterialDesc> material_descs, const float* light_records,
               int num_lamps, const float* light_powers);

  private:
    void build_triangle_records();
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
// The surface of triangle tri at barycentrics (b1, b2), t along the ray that found it.
inline SurfaceHit surface_at(const Scene& scene, int tri, float b1, float b2, float t) {
    const TriangleRecord& r = scene.triangle_records[size_t(tri)];
    float b0 = 1.f - b1 - b2;
    SurfaceHit h;
    h.triangle = tri;
    h.t = t;
    h.b1 = b1;
    h.b2 = b2;
    h.p = r.v0 * b0 + r.v1 * b1 + r.v2 * b2;
    h.ng = r.ng;
    const float* n = scene.normals + 9 * size_t(tri);
    if (r.flat) {
        h.ns = load3(n);
        return h;
    }
    Vec3 ns = load3(n) * b0 + load3(n + 3) * b1 + load3(n + 6) * b2;
    float ns_len = length(ns);
    h.ns = ns_len > 0.f ? ns / ns_len : h.ng;
    return h;
}

// Inline: the wavefront calls it once per ray, and returning the record through memory
// from a call cost more than the arithmetic (perf).
inline SurfaceHit reconstruct_hit(const Scene& scene, int tri, const Vec3& o, const Vec3& d) {
    // Möller–Trumbore on the triangle embree chose: we only need t and the barycentrics.
    // They are clamped, not rejected, because the hit is known to exist; the position is
    // then rebuilt from barycentrics, which keeps it on the triangle's plane to within a few
    // ULPs of its coordinates (what the ray-origin offset assumes).
    const TriangleRecord& r = scene.triangle_records[size_t(tri)];
    Vec3 e1 = r.v1 - r.v0, e2 = r.v2 - r.v0;
    Vec3 pv = cross(d, e2);
    float det = dot(e1, pv);
    float inv = det != 0.f ? 1.f / det : 0.f;
    Vec3 tv = o - r.v0;
    float b1 = dot(tv, pv) * inv;
    Vec3 qv = cross(tv, e1);
    float b2 = dot(d, qv) * inv;
    float t = dot(e2, qv) * inv;
    b1 = std::min(std::max(b1, 0.f), 1.f);
    b2 = std::min(std::max(b2, 0.f), 1.f - b1);
    return surface_at(scene, tri, b1, b2, std::max(t, 0.f));
}


}  // namespace tempera
