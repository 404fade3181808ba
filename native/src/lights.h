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
    int light = -1;   // index into the light distribution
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

// A lamp that a ray (o, d) passes through in front of t_max (lamp_hits below).
struct LampHit {
    int lamp;         // index into scene.lamps (and into the light distribution)
    float t;          // distance along d (infinity for the sun)
    Vec3 radiance;    // what the lamp sends back along -d
    float light_pdf;  // solid-angle pdf with which sample_light picks this direction from o
};
// Every lamp the ray passes through before t_max that its visibility lets it see: what
// lamp_emission_along_ray sums, one lamp at a time, for integrators that weight each lamp
// with their own pdfs (bidirectional paths). out holds scene.lamps.size() entries; returns
// how many were written.
int lamp_hits(const Scene& scene, const Vec3& o, const Vec3& d, float t_max, bool camera_ray,
              bool escaped, LampHit* out);

// --- Emission: rays leaving the lights, for light subpaths (bidirectional path tracing) ---
//
// A light point, in the measure the path integral uses for it: a point with an area density
// on a surface (an emissive triangle, an area lamp, a sphere lamp's surface, a soft-falloff
// lamp's disk), a fixed point (a point lamp: delta position), or a direction (the sun and
// the world, "infinite": its vertex is a direction, its density per solid angle).
struct LightPoint {
    int light = -1;     // index into the light distribution (lamps, emitters, world)
    Vec3 p;             // the emitting point (infinite: unused)
    Vec3 n;             // the emitting face's normal (zero for a point lamp);
                        // infinite: the direction the light travels
    bool delta_position = false, infinite = false, delta_direction = false;
    // A soft-falloff lamp: a disk of the lamp's radius that faces the lit point. Its point
    // is placed on the disk only once the lit point is known (place_soft_light_point).
    bool soft = false;
};

// A ray leaving a light, with what a light subpath's first vertex carries.
struct EmissionSample {
    LightPoint point;
    Vec3 origin;        // where the ray starts (infinite: on a disk beyond the scene)
    Vec3 dir;           // the direction the light travels
    Vec3 le;            // radiance along dir (intensity for a point lamp; a delta sun:
                        // irradiance)
    float pdf_pos = 0;  // selection x area density of the point (delta position: selection;
                        // infinite: selection x the direction's solid-angle pdf)
    float pdf_dir = 0;  // solid-angle pdf of dir (infinite: 1 / (pi R^2), the disk's density)
};

// Picks a light by power (the same distribution as sample_light) and a ray leaving it.
// centre/radius: a sphere bounding the scene, for the sun and the world.
bool sample_emission(const Scene& scene, const Vec3& centre, float radius, float u_select,
                     float u1, float u2, float u3, float u4, EmissionSample& out);

// A soft-falloff lamp's light point once the lit point x is known: the disk faces x (its
// normal points from the lamp's centre to x); (u1, u2) a uniform point on it.
void place_soft_light_point(const Scene& scene, LightPoint& lp, const Vec3& x, float u1, float u2);

// The densities of a light point lp seen from a lit point x (geometric normal ng_x; zero
// when x is the camera, i.e. no cosine there), in the measures the MIS weights of
// bidirectional paths compare:
struct EmissionPdfs {
    float origin = 0;   // light subpath: selection x the point's density (sample_emission)
    float x_area = 0;   // light subpath: density of x, from the emitted direction
    float nee = 0;      // next-event estimation from x: selection x the point's density
                        // (area; infinite: solid angle)
    float to_area = 0;  // converts a solid-angle density at x towards lp into lp's measure:
                        // |cos at lp| / distance^2 (1 for an infinite light, 0 for a point)
};
EmissionPdfs emission_pdfs(const Scene& scene, const LightPoint& lp, const Vec3& x,
                           const Vec3& ng_x, float radius);

// Radiance a light point sends towards x (intensity for a point lamp; infinite: along its
// direction, x unused).
Vec3 emitted_radiance(const Scene& scene, const LightPoint& lp, const Vec3& x);

// The light point a camera-side ray found: lamp hit h at distance t along (o, d).
LightPoint lamp_light_point(const Scene& scene, const LampHit& h, const Vec3& o, const Vec3& d);
// The light point of an emissive triangle hit at p with geometric normal ng (-1: none).
LightPoint triangle_light_point(const Scene& scene, int triangle, const Vec3& p, const Vec3& ng);
// The light point that sample_light chose from p.
LightPoint sampled_light_point(const Scene& scene, const LightSample& ls, const Vec3& p);
// Whether a ray leaving a scene surface can hit this light point (so that a camera subpath
// can end on it): not a point lamp or an ideal sun, and visible to bounce rays; the world
// (world_light_point) whenever bounce rays see it, whether or not it is a light.
bool light_hittable(const Scene& scene, const LightPoint& lp);
// The world seen along d (from the scene towards the world), as a light point.
LightPoint world_light_point(const Scene& scene, const Vec3& d);

inline float power_heuristic(float a, float b) {
    float a2 = a * a, b2 = b * b;
    if (std::isinf(a2)) return 1.f;
    return a2 > 0.f ? a2 / (a2 + b2) : 0.f;
}

}  // namespace tempera
