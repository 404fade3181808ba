#include "passes.h"

#include <limits>
#include <stdexcept>

#include "lights.h"
#include "material.h"
#include "offset_ray.h"
#include "shading_point.h"

namespace tempera {

namespace {
constexpr int kMaxPassThroughs = 256;  // as the wavefront's guard on hidden surfaces
}

PassTracer::PassTracer(const Scene& scene, uint64_t seed, std::vector<float> holdout)
    : scene_(scene), filter_(scene.filter_width), holdout_(std::move(holdout)),
      rng_(seed, 0x9a55e5ull), width_(scene.camera.width), height_(scene.camera.height) {
    if (holdout_.size() != scene.materials.size())
        throw std::invalid_argument("PassTracer: one holdout weight per material");
    pixels_ = width_ * height_;
    size_t n = size_t(pixels_);
    held.assign(n, 0.0);
    hits.assign(n, 0.0);
    depth.assign(n, 0.0);
    normal.assign(3 * n, 0.0);
    position.assign(3 * n, 0.0);
    uv.assign(2 * n, 0.0);
    albedo.assign(3 * n, 0.0);
    for (auto* v : {&emission, &environment, &diffuse_color, &glossy_color, &transmission_color})
        v->assign(3 * n, 0.0);
    first_triangle.assign(n, -1);
    ray_o_.resize(3 * n);
    ray_d_.resize(3 * n);
    state_.resize(n);
    next_state_.resize(n);
    size_t registers = 0;
    for (const Material& m : scene.materials) registers = std::max(registers, m.program.registers.size());
    registers_.resize(registers);
}

void PassTracer::push(const RayState& s, const Vec3& o, const Vec3& d) {
    float* po = &ray_o_[3 * size_t(num_rays_)];
    float* pd = &ray_d_[3 * size_t(num_rays_)];
    po[0] = o.x; po[1] = o.y; po[2] = o.z;
    pd[0] = d.x; pd[1] = d.y; pd[2] = d.z;
    next_state_[num_rays_++] = s;
}

int PassTracer::start_round() {
    num_rays_ = 0;
    const Camera& cam = scene_.camera;
    for (int p = 0; p < pixels_; ++p) {
        float fx = float(p % width_) + 0.5f + filter_.sample(rng_.uniform());
        float fy = float(p / width_) + 0.5f + filter_.sample(rng_.uniform());
        float lu = 0.5f, lv = 0.5f;
        if (cam.has_lens()) { lu = rng_.uniform(); lv = rng_.uniform(); }
        CameraRay ray;
        // Outside a fisheye's circle there is no ray: black and opaque, as Cycles' film.
        if (!cam.generate(fx, fy, lu, lv, ray)) continue;
        push(RayState{p, 1.f, 0.f, ray.t_max, 0, false}, ray.origin, ray.direction);
    }
    rounds_ += 1;
    state_.swap(next_state_);
    return num_rays_;
}

void PassTracer::record_surface(const RayState& s, const SurfaceHit& hit, const Vec3& d,
                                const Vec3& alb) {
    size_t p = size_t(s.pixel);
    // Cycles' Depth is the distance along the camera's view axis (perspective).
    float t = s.travelled + hit.t;
    float z = t * std::fabs(dot(d, scene_.camera.back));
    hits[p] += s.throughput;
    depth[p] += s.throughput * z;
    Vec3 n = dot(hit.ns, d) > 0.f ? -hit.ns : hit.ns;  // towards the camera
    const float* nv = &n.x;
    const float* pv = &hit.p.x;
    const float* av = &alb.x;
    for (int k = 0; k < 3; ++k) {
        normal[3 * p + k] += s.throughput * nv[k];
        position[3 * p + k] += s.throughput * pv[k];
        albedo[3 * p + k] += s.throughput * av[k];
    }
    if (scene_.uvs) {
        const float* u = scene_.uvs + 6 * size_t(hit.triangle);
        float b0 = 1.f - hit.b1 - hit.b2;
        uv[2 * p] += s.throughput * (b0 * u[0] + hit.b1 * u[2] + hit.b2 * u[4]);
        uv[2 * p + 1] += s.throughput * (b0 * u[1] + hit.b1 * u[3] + hit.b2 * u[5]);
    }
    if (first_triangle[p] < 0) first_triangle[p] = hit.triangle;
}

void PassTracer::add3(std::vector<double>& v, int pixel, const Vec3& value, float weight) {
    size_t p = 3 * size_t(pixel);
    v[p] += double(weight) * value.x;
    v[p + 1] += double(weight) * value.y;
    v[p + 2] += double(weight) * value.z;
}

int PassTracer::intersect_done(const int32_t* prim, int n) {
    int count = std::min(n, num_rays_);
    num_rays_ = 0;
    const bool transparent_film = scene_.light_paths.film_transparent;
    for (int i = 0; i < count; ++i) {
        RayState s = state_[i];
        Vec3 o = load3(&ray_o_[3 * size_t(i)]), d = load3(&ray_d_[3 * size_t(i)]);
        int tri = prim[i];
        SurfaceHit hit;
        if (tri >= 0) {
            hit = reconstruct_hit(scene_, tri, o, d);
            if (!(s.travelled + hit.t <= s.clip)) tri = -1;  // beyond clip end: the world
        }
        if (scene_.has_lamps()) {  // lamps the camera sees on this segment
            float t_max = tri >= 0 ? hit.t : std::numeric_limits<float>::infinity();
            add3(emission, s.pixel, lamp_emission_along_ray(scene_, o, d, t_max, true, tri < 0, 0.f),
                 s.throughput);
        }
        if (tri < 0) {  // the background: held out on a transparent film
            if (transparent_film) held[size_t(s.pixel)] += s.throughput;
            if (scene_.environment.visible(kWorldVisibleCamera))
                add3(environment, s.pixel, scene_.environment.radiance(d), s.throughput);
            continue;
        }
        uint8_t flags = scene_.triangle_flags ? scene_.triangle_flags[tri] : kTriDefault;
        bool hidden = !(flags & kTriVisibleCamera);
        float pass = 0.f;            // the share that continues straight on
        float hold = 0.f;            // the share held out here
        Vec3 alb(0.f);
        if (hidden) {
            pass = 1.f;
        } else if (flags & kTriHoldout) {
            hold = 1.f;
        } else {
            int mid = scene_.triangle_records[size_t(tri)].material;
            const Material& mat = scene_.materials[size_t(mid)];
            hold = std::min(std::max(holdout_[size_t(mid)], 0.f), 1.f);
            const Lobe* lobes = scene_.lobes.data() + mat.first_lobe;
            int num = mat.num_lobes;
            if (mat.per_hit) {
                Vec3 ns = hit.ns, tangent(0.f);
                ShadingPoint sp = make_shading_point(scene_, hit, d, 0, false);
                num = evaluate_material(mat, sp, registers_.data(), hit_lobes_, ns, tangent);
                lobes = hit_lobes_;
            }
            // A pass-through's weight is its colour's average (Cycles' transparency); the
            // albedo sums the other lobes' colours (the denoiser's guide).
            Vec3 by_type[3] = {Vec3(0.f), Vec3(0.f), Vec3(0.f)};
            for (int k = 0; k < num; ++k) {
                const Lobe& l = lobes[k];
                if (l.kind == LobeKind::Transparent)
                    pass += (l.color.x + l.color.y + l.color.z) / 3.f;
                else if (l.kind != LobeKind::Coat && l.kind != LobeKind::Sheen)
                    alb += l.color;
                switch (l.kind) {
                    case LobeKind::Diffuse: case LobeKind::Plastic: by_type[0] += l.color; break;
                    case LobeKind::Glossy: case LobeKind::Metal: by_type[1] += l.color; break;
                    case LobeKind::Glass: case LobeKind::Translucent: by_type[2] += l.color; break;
                    default: break;
                }
            }
            // Every surface on the camera's chain, by the share that reaches it (the lobe
            // colours already hold their mix weights; a holdout's share has no lobes).
            add3(diffuse_color, s.pixel, by_type[0], s.throughput);
            add3(glossy_color, s.pixel, by_type[1], s.throughput);
            add3(transmission_color, s.pixel, by_type[2], s.throughput);
            if (mat.emits())
                add3(emission, s.pixel, surface_emission(scene_, mat, tri, hit.b1, hit.b2, d, 0),
                     s.throughput * (1.f - hold));
            pass = std::min(std::max(pass, 0.f), 1.f - hold);
            alb = Vec3(std::min(alb.x, 1.f), std::min(alb.y, 1.f), std::min(alb.z, 1.f));
        }
        held[size_t(s.pixel)] += s.throughput * hold;
        float surface = 1.f - pass - hold;  // the opaque share: the data passes' weight
        if (surface > 0.f && !s.recorded) {
            RayState w = s;
            w.throughput = s.throughput * (1.f - pass);
            record_surface(w, hit, d, alb);
            s.recorded = true;
        }
        // Transparent Max Bounces ends a chain of pass-throughs (hidden surfaces do not count).
        if (pass > 0.f && s.passes < kMaxPassThroughs &&
            (hidden || s.transparent <= scene_.light_paths.transparent_bounces)) {
            s.throughput *= pass;
            s.travelled += hit.t;
            s.passes += 1;
            if (!hidden) s.transparent += 1;
            Vec3 side = dot(d, hit.ng) > 0.f ? hit.ng : -hit.ng;
            push(s, offset_ray_origin(hit.p, side), d);
        }
    }
    state_.swap(next_state_);
    return num_rays_;
}

}  // namespace tempera
