#include "lights.h"

#include <algorithm>
#include <limits>

namespace tempera {

namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

inline float smoothstep01(float x) {
    x = clamp01(x);
    return x * x * (3.f - 2.f * x);
}

// Cycles' spot cone: a smoothstep across the blend region, in the spot's own frame so that
// non-uniform object scale squashes the cone. w: unit direction from the emitting point
// towards the lit point. Power is the point lamp's: the cone only removes light.
inline float spot_attenuation(const Lamp& lamp, const Vec3& w) {
    if (lamp.spot_cos_half < -1.f) return 1.f;
    Vec3 local(lamp.spot_scale_u * dot(w, lamp.u), lamp.spot_scale_v * dot(w, lamp.v), dot(w, lamp.axis));
    float len = length(local);
    if (!(len > 0.f)) return 0.f;
    float c = local.z / len;
    return smoothstep01((c - lamp.spot_cos_half) * lamp.spot_smooth);
}

// An area lamp's spread: radiance falls off with the emission angle and is renormalised so
// the power stays pi A L. cos_emit: cosine between the axis and the emitted direction.
inline float spread_attenuation(const Lamp& lamp, float cos_emit) {
    if (lamp.tan_half_spread < 0.f) return 1.f;
    float tan_a = safe_sqrt(1.f - cos_emit * cos_emit) / std::max(cos_emit, 1e-12f);
    return std::max((lamp.tan_half_spread - tan_a) * lamp.spread_norm, 0.f);
}

// Uniform direction in the cone of directions within acos(cos_max) of axis.
inline Vec3 sample_cone(const Vec3& axis, float cos_max, float u1, float u2) {
    float cos_t = 1.f - u1 * (1.f - cos_max);
    float sin_t = safe_sqrt(1.f - cos_t * cos_t), phi = 2.f * kPi * u2;
    return Frame(axis).to_world(Vec3(sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t));
}
// 1 - cos(theta_max) for a sphere of radius r seen from distance d > r, without cancellation.
inline float one_minus_cos_cap(float r, float d) {
    float s2 = (r / d) * (r / d);
    return s2 / (1.f + safe_sqrt(1.f - s2));
}
inline float cone_pdf(float one_minus_cos) { return 1.f / (2.f * kPi * one_minus_cos); }

// 1 - cos(alpha) for a facing disk of radius r at distance d: tan(alpha) = r / d.
inline float one_minus_cos_disk(float r, float d) {
    float h = std::sqrt(d * d + r * r);
    return r * r / (h * (h + d));
}

// A soft-falloff lamp's disk faces the point o: plane through the centre, normal towards o.
inline float intersect_facing_disk(const Vec3& c, float r, const Vec3& o, const Vec3& d) {
    Vec3 n = o - c;
    float dist = length(n);
    if (!(dist > 0.f)) return kInfinity;
    n = n / dist;
    float denom = -dot(d, n);
    if (denom <= 0.f) return kInfinity;
    float t = dist / denom;
    Vec3 q = o + d * t - c;
    return dot(q, q) <= r * r ? t : kInfinity;
}

// Nearest intersection of a ray with a sphere, beyond 0; kInfinity if none.
inline float intersect_sphere(const Vec3& c, float r, const Vec3& o, const Vec3& d) {
    Vec3 oc = o - c;
    float b = dot(oc, d);
    Vec3 perp = oc - d * b;  // robust discriminant (Haines et al., Ray Tracing Gems ch. 7)
    float disc = r * r - dot(perp, perp);
    if (disc < 0.f) return kInfinity;
    float q = std::sqrt(disc);
    float t0 = -b - q, t1 = -b + q;
    if (t0 > 0.f) return t0;
    return t1 > 0.f ? t1 : kInfinity;
}

// Ray against an area lamp's plane; returns t and the local coordinates in [-1, 1]^2.
inline bool intersect_area(const Lamp& lamp, const Vec3& o, const Vec3& d, float& t) {
    float denom = dot(d, lamp.axis);
    if (denom >= 0.f) return false;  // one-sided: only the face that emits
    t = dot(lamp.position - o, lamp.axis) / denom;
    if (!(t > 0.f)) return false;
    Vec3 q = o + d * t - lamp.position;
    float a = dot(q, lamp.u) / dot(lamp.u, lamp.u), b = dot(q, lamp.v) / dot(lamp.v, lamp.v);
    if (lamp.type == LampType::AreaRect) return std::fabs(a) <= 1.f && std::fabs(b) <= 1.f;
    return a * a + b * b <= 1.f;
}

// Solid-angle pdf (without selection) of sampling direction d from o towards a lamp it hits.
float lamp_direction_pdf(const Lamp& lamp, const Vec3& o, const Vec3& d, float t) {
    switch (lamp.type) {
        case LampType::Sphere: {
            float dist = length(lamp.position - o);
            if (lamp.soft()) return cone_pdf(one_minus_cos_disk(lamp.radius, dist));
            if (dist <= lamp.radius) {  // inside: the lamp was sampled by area
                Vec3 n = normalize(o + d * t - lamp.position);
                return t * t / (std::fabs(dot(n, d)) * 4.f * kPi * lamp.radius * lamp.radius);
            }
            return cone_pdf(one_minus_cos_cap(lamp.radius, dist));
        }
        case LampType::Sun:
            return cone_pdf(1.f - lamp.sun_cos_max);
        default:
            return t * t / (std::fabs(dot(d, lamp.axis)) * lamp.area);
    }
}

// Radiance a lamp sends to point p_lit along the ray p_lit + t d that reaches it.
Vec3 lamp_radiance(const Lamp& lamp, const Vec3& p_lit, const Vec3& d) {
    switch (lamp.type) {
        case LampType::Sphere: {
            if (lamp.spot_cos_half < -1.f) return lamp.emitted;
            // Inside a sphere-mode spot Cycles skips the cone; otherwise evaluate it along the
            // direction from the emitting point to the lit point.
            if (!lamp.soft() && length(p_lit - lamp.position) <= lamp.radius) return lamp.emitted;
            return lamp.emitted * spot_attenuation(lamp, -d);
        }
        case LampType::Sun: {
            // Uniform radiance over the cone that gives irradiance E: E / (pi sin^2 h).
            float sin2 = (1.f - lamp.sun_cos_max) * (1.f + lamp.sun_cos_max);
            return lamp.emitted / (kPi * sin2);
        }
        default:
            return lamp.emitted * spread_attenuation(lamp, -dot(d, lamp.axis));
    }
}

bool sample_lamp(const Lamp& lamp, const Vec3& p, float u1, float u2, LightSample& out) {
    out.on_triangle = false;
    out.delta = false;
    switch (lamp.type) {
        case LampType::Sphere: {
            Vec3 to_c = lamp.position - p;
            float dist = length(to_c);
            if (!(dist > 0.f)) return false;
            Vec3 axis = to_c / dist;
            if (lamp.radius <= 0.f) {  // a point lamp: radiant intensity over distance squared
                out.wi = axis;
                out.dist = dist;
                out.radiance = lamp.emitted * (spot_attenuation(lamp, -axis) / (dist * dist));
                out.pdf = 1.f;
                out.delta = true;
                return true;
            }
            if (lamp.soft()) {  // the facing disk: a cone with tan(alpha) = r / d
                float omc = one_minus_cos_disk(lamp.radius, dist);
                out.wi = sample_cone(axis, 1.f - omc, u1, u2);
                out.dist = dist / std::max(dot(out.wi, axis), 1e-6f);
                out.pdf = cone_pdf(omc);
            } else if (dist <= lamp.radius) {  // inside the sphere: sample its surface by area
                float z = 1.f - 2.f * u1, r = safe_sqrt(1.f - z * z), phi = 2.f * kPi * u2;
                Vec3 n(r * std::cos(phi), r * std::sin(phi), z);
                Vec3 w = lamp.position + n * lamp.radius - p;
                float d2 = dot(w, w), dl = std::sqrt(d2);
                if (!(dl > 0.f)) return false;
                out.wi = w / dl;
                out.dist = dl;
                out.pdf = d2 / (std::fabs(dot(n, out.wi)) * 4.f * kPi * lamp.radius * lamp.radius);
            } else {
                float omc = one_minus_cos_cap(lamp.radius, dist);
                out.wi = sample_cone(axis, 1.f - omc, u1, u2);
                float t = intersect_sphere(lamp.position, lamp.radius, p, out.wi);
                out.dist = std::isinf(t) ? safe_sqrt(dist * dist - lamp.radius * lamp.radius) : t;
                out.pdf = cone_pdf(omc);
            }
            out.radiance = lamp_radiance(lamp, p, out.wi);
            return true;
        }
        case LampType::Sun: {
            out.dist = kInfinity;
            if (lamp.sun_cos_max >= 1.f) {  // an ideal directional light: irradiance E
                out.wi = -lamp.axis;
                out.radiance = lamp.emitted;
                out.pdf = 1.f;
                out.delta = true;
                return true;
            }
            out.wi = sample_cone(-lamp.axis, lamp.sun_cos_max, u1, u2);
            out.radiance = lamp_radiance(lamp, p, out.wi);
            out.pdf = cone_pdf(1.f - lamp.sun_cos_max);
            return true;
        }
        default: {
            float a, b;
            if (lamp.type == LampType::AreaRect) {
                a = 2.f * u1 - 1.f;
                b = 2.f * u2 - 1.f;
            } else {  // uniform point in the unit disk, then stretched to the ellipse
                float r = std::sqrt(u1), phi = 2.f * kPi * u2;
                a = r * std::cos(phi);
                b = r * std::sin(phi);
            }
            Vec3 w = lamp.position + lamp.u * a + lamp.v * b - p;
            float d2 = dot(w, w), dl = std::sqrt(d2);
            if (!(dl > 0.f)) return false;
            out.wi = w / dl;
            float cos_l = -dot(out.wi, lamp.axis);
            if (cos_l <= 0.f) return false;  // behind the emitting face
            out.dist = dl;
            out.radiance = lamp_radiance(lamp, p, out.wi);
            out.pdf = d2 / (cos_l * lamp.area);
            return true;
        }
    }
    return false;
}

}  // namespace

namespace {

// A light of the distribution by power; -1 when there is none to pick.
int select_light(const Scene& scene, float u_select, float& p_select) {
    int n = scene.num_lights();
    if (n == 0) return -1;
    int index = 0;  // one light (the common case) needs no search
    if (n > 1) {
        auto it = std::upper_bound(scene.light_cdf.begin(), scene.light_cdf.end(), double(u_select));
        index = std::min(int(it - scene.light_cdf.begin()), n - 1);
    }
    p_select = scene.light_pmf[index];
    return p_select > 0.f ? index : -1;
}

}  // namespace

bool sample_light(const Scene& scene, const Vec3& p, float u_select, float u1, float u2,
                  LightSample& out) {
    float p_select;
    int index = select_light(scene, u_select, p_select);
    if (index < 0) return false;
    int n = scene.num_lights();
    int num_lamps = int(scene.lamps.size());
    if (scene.environment_is_light && index == n - 1) {
        if (!scene.environment.sample(u1, u2, out.wi, out.radiance, out.pdf)) return false;
        out.dist = kInfinity;
        out.delta = false;
        out.on_triangle = false;
        out.environment = true;
    } else if (index < num_lamps) {
        if (!sample_lamp(scene.lamps[index], p, u1, u2, out)) return false;
        out.unshadowed = (scene.lamps[index].flags & kLampNoShadow) != 0;
    } else {
        int e = index - num_lamps;
        int tri = scene.emitter_triangles[e];
        const TriangleRecord& r = scene.triangle_records[size_t(tri)];
        // Uniform point on the triangle (the square-root warp).
        float su = std::sqrt(u1), b1 = 1.f - su, b2 = u2 * su;
        Vec3 q = r.v0 * (1.f - b1 - b2) + r.v1 * b1 + r.v2 * b2;
        const Vec3& ng = r.ng;
        Vec3 w = q - p;
        float d2 = dot(w, w), dl = std::sqrt(d2);
        if (!(dl > 0.f)) return false;
        out.wi = w / dl;
        float cos_l = std::fabs(dot(out.wi, ng));  // emission is two-sided
        if (!(cos_l > 0.f)) return false;
        out.dist = dl;
        out.radiance = surface_emission(scene, scene.materials[r.material], tri, b1, b2,
                                        out.wi, 1);
        out.pdf = d2 / (cos_l * scene.emitter_area[e]);
        out.delta = false;
        out.on_triangle = true;
        out.light_normal = ng;
    }
    out.pdf *= p_select;
    out.light = index;
    return out.pdf > 0.f && std::isfinite(out.pdf) && is_finite(out.radiance);
}

float environment_light_pdf(const Scene& scene, const Vec3& wi) {
    if (!scene.environment_is_light) return 0.f;
    return scene.environment_pmf() * scene.environment.pdf(wi);
}

float emitter_pdf(const Scene& scene, int triangle, const Vec3& wi, float dist, const Vec3& ng) {
    int e = scene.triangle_records[size_t(triangle)].emitter;
    if (e < 0) return 0.f;
    float cos_l = std::fabs(dot(wi, ng));
    if (!(cos_l > 0.f)) return 0.f;
    float p_select = scene.light_pmf[scene.lamps.size() + size_t(e)];
    return p_select * dist * dist / (cos_l * scene.emitter_area[e]);
}

namespace {

// lamp_hits over the lamps [begin, end): writes at most end - begin hits. mis_offset: how far
// before o the ray last scattered, where the light pdf is taken; with_pdf false leaves
// light_pdf 0 (a camera ray or a delta bounce weights nothing by it: no work per ray).
int lamp_hits_range(const Scene& scene, size_t begin, size_t end, const Vec3& o, const Vec3& d,
                    float t_max, bool camera_ray, bool escaped, LampHit* out,
                    float mis_offset = 0.f, bool with_pdf = true) {
    int count = 0;
    int visibility = camera_ray ? kLampVisibleCamera : kLampVisibleBounces;
    for (size_t i = begin; i < end; ++i) {
        const Lamp& lamp = scene.lamps[i];
        if (!(lamp.flags & visibility)) continue;
        float t;
        if (lamp.type == LampType::Sphere) {
            if (lamp.radius <= 0.f) continue;
            t = lamp.soft() ? intersect_facing_disk(lamp.position, lamp.radius, o, d)
                            : intersect_sphere(lamp.position, lamp.radius, o, d);
            if (!(t < t_max)) continue;
        } else if (lamp.type == LampType::Sun) {
            if (!escaped || lamp.sun_cos_max >= 1.f || dot(d, -lamp.axis) < lamp.sun_cos_max) continue;
            t = kInfinity;
        } else {
            if (!intersect_area(lamp, o, d, t) || !(t < t_max)) continue;
        }
        Vec3 le = lamp_radiance(lamp, o, d);
        if (is_black(le)) continue;
        float light_pdf = with_pdf ? scene.light_pmf[i] * lamp_direction_pdf(lamp, o - d * mis_offset,
                                                                             d, t + mis_offset)
                                   : 0.f;
        out[count++] = {int(i), t, le, light_pdf};
    }
    return count;
}

}  // namespace

int lamp_hits(const Scene& scene, const Vec3& o, const Vec3& d, float t_max, bool camera_ray,
              bool escaped, LampHit* out) {
    return lamp_hits_range(scene, 0, scene.lamps.size(), o, d, t_max, camera_ray, escaped, out);
}

Vec3 lamp_emission_along_ray(const Scene& scene, const Vec3& o, const Vec3& d, float t_max,
                             bool camera_ray, bool escaped, float bsdf_pdf, float mis_offset) {
    constexpr size_t kBatch = 64;
    LampHit hits[kBatch];
    Vec3 total(0.f);
    // In batches, so that any number of lamps is summed without an allocation.
    for (size_t first = 0; first < scene.lamps.size(); first += kBatch) {
        size_t last = std::min(first + kBatch, scene.lamps.size());
        int n = lamp_hits_range(scene, first, last, o, d, t_max, camera_ray, escaped, hits,
                                mis_offset, bsdf_pdf > 0.f);
        for (int k = 0; k < n; ++k) {
            float weight = bsdf_pdf > 0.f ? power_heuristic(bsdf_pdf, hits[k].light_pdf) : 1.f;
            total += hits[k].radiance * weight;
        }
    }
    return total;
}

// --- Emission ----------------------------------------------------------------------------

namespace {

inline Vec3 cosine_around(const Vec3& n, float u1, float u2) {
    float r = std::sqrt(u1), phi = 2.f * kPi * u2;
    return Frame(n).to_world(Vec3(r * std::cos(phi), r * std::sin(phi), safe_sqrt(1.f - u1)));
}
inline Vec3 uniform_sphere(float u1, float u2) {
    float z = 1.f - 2.f * u1, r = safe_sqrt(1.f - z * z), phi = 2.f * kPi * u2;
    return {r * std::cos(phi), r * std::sin(phi), z};
}
// A uniform point of the disk of radius r around c, perpendicular to n.
inline Vec3 disk_point(const Vec3& c, const Vec3& n, float r, float u1, float u2) {
    float rr = r * std::sqrt(u1), phi = 2.f * kPi * u2;
    Frame f(n);
    return c + f.s * (rr * std::cos(phi)) + f.t * (rr * std::sin(phi));
}

// The directions a point or spot lamp emits into, sampled uniformly: the whole sphere, or
// for a spot the cone that contains its (possibly squashed) cone. Returns the cosine of
// that cone's half-angle, -1 for the sphere.
float emission_cone_cos(const Lamp& lamp) {
    if (lamp.spot_cos_half < -1.f || lamp.spot_cos_half <= 0.f) return -1.f;
    // Non-uniform scale stretches the cone by at most 1 / min(scale) in tan(angle).
    float s = std::min(lamp.spot_scale_u, lamp.spot_scale_v);
    if (!(s > 0.f)) return -1.f;
    float ch = lamp.spot_cos_half;
    float tan_h = safe_sqrt(1.f - ch * ch) / ch / s;
    return 1.f / std::sqrt(1.f + tan_h * tan_h);
}
float emission_cone_pdf(const Lamp& lamp, const Vec3& dir) {
    float c = emission_cone_cos(lamp);
    if (c <= -1.f) return 1.f / (4.f * kPi);
    return dot(dir, lamp.axis) >= c ? cone_pdf(1.f - c) : 0.f;
}

int light_count_lamps(const Scene& scene) { return int(scene.lamps.size()); }
bool is_world_light(const Scene& scene, int index) {
    return scene.environment_is_light && index == scene.num_lights() - 1;
}

}  // namespace

bool sample_emission(const Scene& scene, const Vec3& centre, float radius, float u_select,
                     float u1, float u2, float u3, float u4, EmissionSample& out) {
    float p_select;
    int index = select_light(scene, u_select, p_select);
    if (index < 0) return false;
    LightPoint& lp = out.point;
    lp = LightPoint();
    lp.light = index;
    int num_lamps = light_count_lamps(scene);
    auto infinite = [&](const Vec3& travel) {
        // A disk of the scene's radius beyond the scene, facing it: every ray that can
        // reach the scene from this direction starts on it.
        lp.infinite = true;
        lp.n = travel;
        out.dir = travel;
        out.origin = disk_point(centre - travel * radius, travel, radius, u3, u4);
        out.pdf_dir = 1.f / (kPi * radius * radius);
    };
    if (is_world_light(scene, index)) {
        Vec3 wi;
        float pdf;
        if (!scene.environment.sample(u1, u2, wi, out.le, pdf) || !(pdf > 0.f)) return false;
        infinite(-wi);
        out.pdf_pos = p_select * pdf;
    } else if (index < num_lamps) {
        const Lamp& lamp = scene.lamps[index];
        switch (lamp.type) {
            case LampType::Sphere: {
                if (lamp.radius <= 0.f || lamp.soft()) {
                    // A point lamp, or a soft one whose disk is placed once the ray has hit.
                    float c = emission_cone_cos(lamp);
                    out.dir = c <= -1.f ? uniform_sphere(u1, u2) : sample_cone(lamp.axis, c, u1, u2);
                    out.pdf_dir = emission_cone_pdf(lamp, out.dir);
                    lp.p = out.origin = lamp.position;
                    lp.soft = lamp.soft();
                    lp.delta_position = !lp.soft;
                    out.pdf_pos = lp.soft ? p_select / (kPi * lamp.radius * lamp.radius) : p_select;
                    out.le = lamp.emitted * spot_attenuation(lamp, out.dir);
                    break;
                }
                Vec3 normal = uniform_sphere(u1, u2);
                lp.p = out.origin = lamp.position + normal * lamp.radius;
                lp.n = normal;
                out.dir = cosine_around(normal, u3, u4);
                out.pdf_dir = std::max(dot(out.dir, normal), 0.f) * kInvPi;
                out.pdf_pos = p_select / (4.f * kPi * lamp.radius * lamp.radius);
                out.le = lamp.spot_cos_half < -1.f ? lamp.emitted
                                                   : lamp.emitted * spot_attenuation(lamp, out.dir);
                break;
            }
            case LampType::Sun: {
                if (lamp.sun_cos_max >= 1.f) {
                    lp.delta_direction = true;
                    infinite(lamp.axis);
                    out.le = lamp.emitted;
                    out.pdf_pos = p_select;
                } else {
                    infinite(sample_cone(lamp.axis, lamp.sun_cos_max, u1, u2));
                    out.le = lamp_radiance(lamp, Vec3(0.f), -out.dir);
                    out.pdf_pos = p_select * cone_pdf(1.f - lamp.sun_cos_max);
                }
                break;
            }
            default: {
                float a, b;
                if (lamp.type == LampType::AreaRect) {
                    a = 2.f * u1 - 1.f;
                    b = 2.f * u2 - 1.f;
                } else {
                    float r = std::sqrt(u1), phi = 2.f * kPi * u2;
                    a = r * std::cos(phi);
                    b = r * std::sin(phi);
                }
                lp.p = out.origin = lamp.position + lamp.u * a + lamp.v * b;
                lp.n = lamp.axis;
                out.dir = cosine_around(lamp.axis, u3, u4);
                out.pdf_dir = std::max(dot(out.dir, lamp.axis), 0.f) * kInvPi;
                out.pdf_pos = p_select / lamp.area;
                out.le = lamp_radiance(lamp, Vec3(0.f), -out.dir);
                break;
            }
        }
    } else {
        int e = index - num_lamps;
        int tri = scene.emitter_triangles[e];
        float su = std::sqrt(u1), b1 = 1.f - su, b2 = u2 * su;
        Vec3 v0 = scene.vertex(tri, 0), v1 = scene.vertex(tri, 1), v2 = scene.vertex(tri, 2);
        lp.p = v0 * (1.f - b1 - b2) + v1 * b1 + v2 * b2;
        lp.n = normalize(cross(v1 - v0, v2 - v0));
        // Two-sided: either face, then a cosine-distributed direction around it.
        bool back = u3 >= 0.5f;
        float u = back ? 2.f * u3 - 1.f : 2.f * u3;
        Vec3 side = back ? -lp.n : lp.n;
        out.dir = cosine_around(side, std::min(u, kOneMinusEpsilon), u4);
        out.pdf_dir = 0.5f * std::max(dot(out.dir, side), 0.f) * kInvPi;
        out.origin = lp.p;  // the integrator lifts it off the triangle
        out.pdf_pos = p_select / scene.emitter_area[e];
        out.le = scene.materials[scene.material_ids[tri]].emission;
    }
    return out.pdf_pos > 0.f && out.pdf_dir > 0.f && std::isfinite(out.pdf_pos) &&
           std::isfinite(out.pdf_dir) && is_finite(out.le) && is_finite(out.dir);
}

void place_soft_light_point(const Scene& scene, LightPoint& lp, const Vec3& x, float u1, float u2) {
    const Lamp& lamp = scene.lamps[lp.light];
    Vec3 n = x - lamp.position;
    float len = length(n);
    lp.n = len > 0.f ? n / len : lamp.axis;
    lp.p = disk_point(lamp.position, lp.n, lamp.radius, u1, u2);
}

EmissionPdfs emission_pdfs(const Scene& scene, const LightPoint& lp, const Vec3& x,
                           const Vec3& ng_x, float radius) {
    EmissionPdfs out;
    if (lp.light < 0) {  // a world that is no light: only a ray can find it, per solid angle
        out.to_area = lp.infinite ? 1.f : 0.f;
        return out;
    }
    float p_select = scene.light_pmf[lp.light];
    auto cos_x = [&](const Vec3& w) { return is_black(ng_x) ? 1.f : std::fabs(dot(ng_x, w)); };
    if (lp.infinite) {
        float dir_pdf;
        if (is_world_light(scene, lp.light)) dir_pdf = scene.environment.pdf(-lp.n);
        else {
            const Lamp& lamp = scene.lamps[lp.light];
            dir_pdf = lp.delta_direction ? 1.f : cone_pdf(1.f - lamp.sun_cos_max);
        }
        out.origin = out.nee = p_select * dir_pdf;
        out.x_area = cos_x(lp.n) / (kPi * radius * radius);
        out.to_area = 1.f;
        return out;
    }
    Vec3 w = x - lp.p;
    float d2 = dot(w, w);
    if (!(d2 > 0.f)) return out;
    float dist = std::sqrt(d2);
    w = w / dist;  // from the light point towards x
    int num_lamps = light_count_lamps(scene);
    if (lp.light >= num_lamps) {  // an emissive triangle, two-sided
        int e = lp.light - num_lamps;
        float cos_l = std::fabs(dot(lp.n, w));
        out.origin = out.nee = p_select / scene.emitter_area[e];
        out.x_area = 0.5f * cos_l * kInvPi * cos_x(w) / d2;
        out.to_area = cos_l / d2;
        return out;
    }
    const Lamp& lamp = scene.lamps[lp.light];
    if (lamp.type == LampType::Sphere) {
        if (lp.delta_position) {
            out.origin = out.nee = p_select;
            out.x_area = emission_cone_pdf(lamp, w) * cos_x(w) / d2;
            return out;
        }
        if (lp.soft) {
            // The disk faces x: its normal is the direction from the centre towards x.
            Vec3 wc = x - lamp.position;
            float dc2 = dot(wc, wc), dc = std::sqrt(dc2);
            Vec3 nc = wc / dc;
            float cos_l = std::max(dot(nc, w), 0.f);
            out.origin = p_select / (kPi * lamp.radius * lamp.radius);
            out.x_area = emission_cone_pdf(lamp, nc) * cos_x(nc) / dc2;
            out.to_area = cos_l / d2;
            out.nee = p_select * cone_pdf(one_minus_cos_disk(lamp.radius, dc)) * out.to_area;
            return out;
        }
        float cos_l = std::max(dot(lp.n, w), 0.f);
        float area = 4.f * kPi * lamp.radius * lamp.radius;
        out.origin = p_select / area;
        out.x_area = cos_l * kInvPi * cos_x(w) / d2;
        out.to_area = cos_l / d2;
        float dc = length(lamp.position - x);
        out.nee = dc <= lamp.radius ? p_select / area
                                    : p_select * cone_pdf(one_minus_cos_cap(lamp.radius, dc)) * out.to_area;
        return out;
    }
    // An area lamp, one-sided.
    float cos_l = std::max(dot(lamp.axis, w), 0.f);
    out.origin = out.nee = p_select / lamp.area;
    out.x_area = cos_l * kInvPi * cos_x(w) / d2;
    out.to_area = cos_l / d2;
    return out;
}

Vec3 emitted_radiance(const Scene& scene, const LightPoint& lp, const Vec3& x) {
    if (lp.light < 0) return Vec3(0.f);
    if (is_world_light(scene, lp.light)) return scene.environment.radiance(-lp.n);
    int num_lamps = light_count_lamps(scene);
    if (lp.light >= num_lamps)
        return scene.materials[scene.material_ids[scene.emitter_triangles[lp.light - num_lamps]]].emission;
    const Lamp& lamp = scene.lamps[lp.light];
    if (lamp.type == LampType::Sun)
        return lp.delta_direction ? lamp.emitted : lamp_radiance(lamp, x, -lp.n);
    Vec3 d = lp.p - x;
    float len = length(d);
    if (!(len > 0.f)) return Vec3(0.f);
    if (lamp.type != LampType::Sphere && dot(-d, lamp.axis) <= 0.f) return Vec3(0.f);
    return lamp_radiance(lamp, x, d / len);
}

LightPoint lamp_light_point(const Scene& scene, const LampHit& h, const Vec3& o, const Vec3& d) {
    const Lamp& lamp = scene.lamps[h.lamp];
    LightPoint lp;
    lp.light = h.lamp;
    if (lamp.type == LampType::Sun) {
        lp.infinite = true;
        lp.n = -d;
        return lp;
    }
    lp.p = o + d * h.t;
    if (lamp.type == LampType::Sphere) {
        lp.soft = lamp.soft();
        lp.n = normalize(lp.soft ? o - lamp.position : lp.p - lamp.position);
    } else {
        lp.n = lamp.axis;
    }
    return lp;
}

LightPoint triangle_light_point(const Scene& scene, int triangle, const Vec3& p, const Vec3& ng) {
    LightPoint lp;
    int emitter = scene.triangle_records[size_t(triangle)].emitter;
    if (emitter < 0) return lp;
    lp.light = int(scene.lamps.size()) + emitter;
    lp.p = p;
    lp.n = ng;
    return lp;
}

LightPoint world_light_point(const Scene& scene, const Vec3& d) {
    LightPoint lp;
    lp.light = scene.environment_is_light ? scene.num_lights() - 1 : -1;
    lp.infinite = true;
    lp.n = -d;
    return lp;
}

LightPoint sampled_light_point(const Scene& scene, const LightSample& ls, const Vec3& p) {
    LightPoint lp;
    lp.light = ls.light;
    int num_lamps = light_count_lamps(scene);
    if (is_world_light(scene, ls.light)) {
        lp.infinite = true;
        lp.n = -ls.wi;
        return lp;
    }
    if (ls.light >= num_lamps) {
        lp.p = p + ls.wi * ls.dist;
        lp.n = ls.light_normal;
        return lp;
    }
    const Lamp& lamp = scene.lamps[ls.light];
    switch (lamp.type) {
        case LampType::Sun:
            lp.infinite = true;
            lp.delta_direction = ls.delta;
            lp.n = -ls.wi;
            return lp;
        case LampType::Sphere:
            lp.p = p + ls.wi * ls.dist;
            if (lamp.radius <= 0.f) {
                lp.p = lamp.position;
                lp.delta_position = true;
            } else if (lamp.soft()) {
                lp.soft = true;
                lp.n = normalize(p - lamp.position);
            } else {
                lp.n = normalize(lp.p - lamp.position);
            }
            return lp;
        default:
            lp.p = p + ls.wi * ls.dist;
            lp.n = lamp.axis;
            return lp;
    }
}

bool light_hittable(const Scene& scene, const LightPoint& lp) {
    // The world, sampled or not (a constant world is no light, yet rays see it).
    if (lp.infinite && (lp.light < 0 || is_world_light(scene, lp.light)))
        return scene.environment.visible(kWorldVisibleBounce);
    if (lp.light < 0 || lp.delta_position || lp.delta_direction) return false;
    if (lp.light >= light_count_lamps(scene)) return true;
    return (scene.lamps[lp.light].flags & kLampVisibleBounces) != 0;
}

}  // namespace tempera
