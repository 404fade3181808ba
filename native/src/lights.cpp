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

bool sample_light(const Scene& scene, const Vec3& p, float u_select, float u1, float u2,
                  LightSample& out) {
    int n = scene.num_lights();
    if (n == 0) return false;
    int index = 0;  // one light (the common case) needs no search
    if (n > 1) {
        auto it = std::upper_bound(scene.light_cdf.begin(), scene.light_cdf.end(), double(u_select));
        index = std::min(int(it - scene.light_cdf.begin()), n - 1);
    }
    float p_select = scene.light_pmf[index];
    if (!(p_select > 0.f)) return false;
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

Vec3 lamp_emission_along_ray(const Scene& scene, const Vec3& o, const Vec3& d, float t_max,
                             bool camera_ray, bool escaped, float bsdf_pdf, float mis_offset) {
    Vec3 total(0.f);
    int visibility = camera_ray ? kLampVisibleCamera : kLampVisibleBounces;
    for (size_t i = 0; i < scene.lamps.size(); ++i) {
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
        float weight = 1.f;
        if (bsdf_pdf > 0.f) {
            float light_pdf = scene.light_pmf[i] * lamp_direction_pdf(lamp, o - d * mis_offset, d,
                                                                      t + mis_offset);
            weight = power_heuristic(bsdf_pdf, light_pdf);
        }
        total += le * weight;
    }
    return total;
}

}  // namespace tempera
