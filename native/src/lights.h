// Light sampling for next-event estimation, and the emission that rays pick up when they
// pass through a lamp. Lamps (point, spot, sun, area) are analytic shapes outside embree
// and transparent, as in Cycles; emissive triangles live in the embree scene.
#pragma once
#include "math.h"
#include "scene.h"

namespace tempera {

struct LightSample {
    Vec3 wi;          // unit direction from the shading point to the light
    float dist;       // distance to the sampled point (infinity for the sun)
    Vec3 radiance;    // emitted radiance towards the point (intensity / d^2 for a point lamp)
    float pdf;        // solid-angle pdf including the light selection probability
    bool delta;       // a point lamp or an angle-0 sun: no MIS with BSDF sampling
    bool on_triangle; // the light point lies on an emissive triangle (in embree)
    Vec3 light_normal;// emissive triangle only: its geometric normal
    bool unshadowed = false;   // a lamp with Cast Shadow off: no shadow ray
    bool environment = false;  // the world (its ray visibility selects the lobes it lights)
};

// Picks a light by power and samples a point on it as seen from p.
bool sample_light(const Scene& scene, const Vec3& p, float u_select, float u1, float u2,
                  LightSample& out);

// Solid-angle pdf with which sample_light would have produced direction wi towards an
// emissive triangle hit at distance dist, given the triangle's unit normal.
float emitter_pdf(const Scene& scene, int triangle, const Vec3& wi, float dist, const Vec3& ng);

// Solid-angle pdf with which sample_light would have produced direction wi towards the
// environment map (0 when next-event estimation does not sample it).
float environment_light_pdf(const Scene& scene, const Vec3& wi);

// Emission picked up by a ray (o, d) from every lamp in front of t_max (it passes through
// lamps). camera_ray selects the camera visibility flag. Each lamp's radiance is weighted
// by the power heuristic against light sampling unless bsdf_pdf is 0 (a delta bounce or a
// camera ray). escaped: the ray left the scene, so a sun can be seen.
// mis_offset: how far before o the ray last scattered (it came straight through transparent
// surfaces, or past surfaces hidden from it, since), where the light pdf for MIS is taken.
Vec3 lamp_emission_along_ray(const Scene& scene, const Vec3& o, const Vec3& d, float t_max,
                             bool camera_ray, bool escaped, float bsdf_pdf, float mis_offset = 0.f);

inline float power_heuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    if (std::isinf(a2)) return 1.f;
    return a2 > 0.f ? a2 / (a2 + b2) : 0.f;
}

}  // namespace tempera
