#include "wavefront.h"

#include <limits>

#include "bsdf.h"
#include "lights.h"
#include "offset_ray.h"
#include "shutter_motion.h"

namespace tempera {

namespace {
constexpr int kRouletteDepth = 3;  // scatterings before Russian roulette may end a path
// Surfaces hidden from a ray that it may pass in a row before it is dropped (a guard against
// a ray stuck between coincident hidden faces; Cycles' traversal skips them without count).
constexpr int kMaxHiddenPasses = 256;

uint8_t visibility_bit(ScatterType type) {
    switch (type) {
        case ScatterType::Diffuse: return kTriVisibleDiffuse;
        case ScatterType::Glossy: return kTriVisibleGlossy;
        default: return kTriVisibleTransmission;
    }
}
}

bool Wavefront::past_type_limit(const PathState& ps) const {
    const LightPaths& lp = scene_.light_paths;
    return ps.bounces_of[int(ScatterType::Diffuse)] > lp.diffuse_bounces ||
           ps.bounces_of[int(ScatterType::Glossy)] > lp.glossy_bounces ||
           ps.bounces_of[int(ScatterType::Transmission)] > lp.transmission_bounces ||
           ps.bounces_of[int(ScatterType::Transparent)] > lp.transparent_bounces;
}

void Wavefront::add_light(PathState& ps, const Vec3& value, bool direct) const {
    const LightPaths& lp = scene_.light_paths;
    ps.radiance += clamp_contribution(value, direct ? lp.clamp_direct : lp.clamp_indirect);
}

Wavefront::Wavefront(const Scene& scene, int capacity, PathSource& source)
    : scene_(scene), capacity_(capacity), source_(source), paths_(capacity),
      ray_o_(3 * size_t(capacity)), ray_d_(3 * size_t(capacity)), ray_time_(capacity, 0.5f),
      ray_slot_(capacity), shadow_o_(3 * size_t(capacity)), shadow_d_(3 * size_t(capacity)),
      shadow_t_(capacity), shadow_time_(capacity, 0.5f),
      shadow_slot_(capacity), shadow_value_(capacity), shadow_passed_(capacity),
      shadow_hidden_(capacity) {
    finished_.reserve(capacity);
    size_t registers = 0;
    for (const Material& m : scene.materials) registers = std::max(registers, m.program.registers.size());
    registers_.resize(registers);
    restart_.reserve(capacity);
}

void Wavefront::set_shadow(int j, const Vec3& o, const Vec3& d, float tfar, int slot,
                           const Vec3& value, int passed, int hidden) {
    float* so = &shadow_o_[3 * size_t(j)];
    float* sd = &shadow_d_[3 * size_t(j)];
    so[0] = o.x; so[1] = o.y; so[2] = o.z;
    sd[0] = d.x; sd[1] = d.y; sd[2] = d.z;
    shadow_t_[j] = tfar;
    shadow_time_[j] = paths_[slot].time;
    shadow_slot_[j] = slot;
    shadow_value_[j] = value;
    shadow_passed_[j] = passed;
    shadow_hidden_[j] = hidden;
}

void Wavefront::push_ray(int slot, const Vec3& o, const Vec3& d) {
    float* po = &ray_o_[3 * size_t(num_rays_)];
    float* pd = &ray_d_[3 * size_t(num_rays_)];
    po[0] = o.x; po[1] = o.y; po[2] = o.z;
    pd[0] = d.x; pd[1] = d.y; pd[2] = d.z;
    ray_time_[num_rays_] = paths_[slot].time;
    ray_slot_[num_rays_++] = slot;
}

bool Wavefront::begin_path(int slot) {
    PathState& ps = paths_[slot];
    if (!source_.start_path(slot, ps.camera)) return false;
    ps.beta = Vec3(1.f);
    ps.radiance = Vec3(0.f);
    ps.depth = 0;
    ps.bsdf_pdf = 0.f;
    ps.mis_offset = 0.f;
    ps.ray_flag = kWorldVisibleCamera;
    for (int& n : ps.bounces_of) n = 0;
    ps.ray_visibility = kTriVisibleCamera;
    ps.camera_chain = true;
    ps.hidden_passes = 0;
    const Camera& cam = scene_.camera;
    float lens_u = 0.5f, lens_v = 0.5f;
    if (cam.has_lens()) {
        lens_u = source_.sample(slot, kDimLensU);
        lens_v = source_.sample(slot, kDimLensV);
    }
    ps.time = cam.has_motion_blur() ? shutter_time(cam.shutter, source_.sample(slot, kDimTime)) : 0.5f;
    CameraRay ray;
    if (!cam.generate(ps.camera.film_x, ps.camera.film_y, lens_u, lens_v, ray, ps.time)) {
        // No ray here (outside a fisheye's circle): the sample is black. It still goes
        // through the wavefront, with zero throughput, so that it is counted like any other.
        ps.beta = Vec3(0.f);
        ray.origin = cam.position;
        ray.direction = -cam.back;
        ray.t_max = 0.f;
    }
    ps.clip = ray.t_max;
    push_ray(slot, ray.origin, ray.direction);
    return true;
}

int Wavefront::start() {
    num_rays_ = 0;
    num_shadow_ = 0;
    finished_.clear();
    for (int s = 0; s < capacity_; ++s) begin_path(s);
    return num_rays_;
}

int Wavefront::start(const int32_t* order) {
    num_rays_ = 0;
    num_shadow_ = 0;
    finished_.clear();
    for (int i = 0; i < capacity_; ++i) begin_path(order[i]);
    return num_rays_;
}

void Wavefront::shade(int slot, int tri, const Vec3& o, const Vec3& d) {
    PathState& ps = paths_[slot];
    if (ps.depth == 0 && is_black(ps.beta)) {  // a camera sample without a ray
        finished_.push_back(slot);
        return;
    }
    SurfaceHit hit;
    float t_max = std::numeric_limits<float>::infinity();
    if (tri >= 0) {
        hit = reconstruct_hit(scene_, tri, o, d);
        t_max = hit.t;
    }
    if (ps.depth == 0 && !(t_max <= ps.clip)) {  // beyond clip_end the camera sees the world
        tri = -1;
        t_max = ps.clip;
    }
    bool direct = ps.depth <= 1;  // clamping: what the camera sees and direct light
    if (scene_.has_lamps())
        add_light(ps, ps.beta * lamp_emission_along_ray(scene_, o, d, t_max, ps.depth == 0, tri < 0,
                                                        ps.bsdf_pdf, ps.mis_offset),
                  direct);
    if (tri < 0) {
        const Environment& env = scene_.environment;
        bool held_out = ps.camera_chain && scene_.light_paths.film_transparent;
        if (env.seen_by(ps.ray_flag) && !held_out) {
            float w = 1.f;
            if (ps.bsdf_pdf > 0.f && scene_.environment_is_light)
                w = power_heuristic(ps.bsdf_pdf, environment_light_pdf(scene_, d));
            add_light(ps, ps.beta * env.radiance(d) * w, direct);
        }
        finished_.push_back(slot);
        return;
    }
    if (scene_.triangle_flags) {
        uint8_t flags = scene_.triangle_flags[tri];
        if (!(flags & ps.ray_visibility)) {  // hidden from this ray: it goes on past
            if (++ps.hidden_passes > kMaxHiddenPasses) {
                finished_.push_back(slot);
                return;
            }
            ps.mis_offset += hit.t;  // the light pdf stays the last scattering point's
            if (ps.depth == 0) ps.clip -= hit.t;
            Vec3 side = dot(d, hit.ng) > 0.f ? hit.ng : -hit.ng;
            push_ray(slot, offset_ray_origin(hit.p, side), d);
            return;
        }
        if ((flags & kTriHoldout) && ps.camera_chain) {  // held out: black, alpha 0 (passes)
            finished_.push_back(slot);
            return;
        }
    }
    const Material& mat = scene_.materials[scene_.triangle_records[size_t(tri)].material];
    if (mat.emits()) {
        float w = 1.f;
        if (ps.bsdf_pdf > 0.f)
            w = power_heuristic(ps.bsdf_pdf, emitter_pdf(scene_, tri, d, hit.t + ps.mis_offset, hit.ng));
        add_light(ps, ps.beta * surface_emission(scene_, mat, tri, hit.b1, hit.b2, d, ps.depth) * w,
                  direct);
    }
    // Cycles' max_bounces = B allows B + 1 scatterings; the last one still sees emission.
    // The per-type limits stop a path the same way.
    if (ps.depth > scene_.max_bounces || (!mat.per_hit && mat.num_lobes == 0) ||
        past_type_limit(ps)) {
        finished_.push_back(slot);
        return;
    }
    // A constant material uses its lobes as they are; only a per-hit one runs its program.
    const Lobe* lobes = scene_.lobes.data() + mat.first_lobe;
    int num_lobes = mat.num_lobes;
    Vec3 ns = hit.ns, tangent(0.f);
    if (mat.per_hit) {
        ShadingPoint sp = make_shading_point(scene_, hit, d, ps.depth, mat.program.reads_offsets());
        num_lobes = evaluate_material(mat, sp, registers_.data(), hit_lobes_, ns, tangent);
        lobes = hit_lobes_;
        if (num_lobes == 0) {
            finished_.push_back(slot);
            return;
        }
    }
    Bsdf bsdf(lobes, num_lobes, ns, hit.ng, -d, mat.tangent >= 0 ? &tangent : nullptr,
              mat.per_hit ? &hit.ns : nullptr);
    int b = ps.depth;
    float u[kDimsPerHit];
    source_.samples(slot, kDimsCamera + b * kDimsPerBounce, kDimsPerHit, u);
    LightSample ls;
    if (bsdf.has_smooth_lobe() &&
        sample_light(scene_, hit.p, u[kDimLightSelect], u[kDimLightU], u[kDimLightV], ls)) {
        float bsdf_pdf;
        // The world lights only the lobes whose ray type sees it (Cycles' light exclusion).
        Vec3 f = bsdf.eval(ls.wi, bsdf_pdf,
                           ls.environment ? scene_.environment.world().visibility : kWorldVisibleAll);
        if (!is_black(f)) {
            float w = ls.delta ? 1.f : power_heuristic(ls.pdf, bsdf_pdf);
            Vec3 value = ps.beta * f * ls.radiance * (bsdf.cos_shading(ls.wi) * w / ls.pdf);
            value = clamp_contribution(value, ps.depth == 0 ? scene_.light_paths.clamp_direct
                                                            : scene_.light_paths.clamp_indirect);
            if (ls.unshadowed && is_finite(value)) {  // Cast Shadow off: never occluded
                ps.radiance += value;
            } else if (!is_black(value) && is_finite(value)) {
                Vec3 side = dot(ls.wi, hit.ng) > 0.f ? hit.ng : -hit.ng;
                Vec3 origin = offset_ray_origin(hit.p, side);
                Vec3 dir = ls.wi;
                float tfar = ls.dist;
                if (ls.on_triangle) {
                    // Aim at the emitter point lifted off its surface, and stop there: a ray
                    // aimed at the surface point from the lifted origin would cross the
                    // emitter's plane early at grazing angles and report it as a blocker.
                    Vec3 q = hit.p + ls.wi * ls.dist;
                    Vec3 back = dot(ls.wi, ls.light_normal) < 0.f ? ls.light_normal : -ls.light_normal;
                    Vec3 span = offset_ray_origin(q, back) - origin;
                    tfar = length(span);
                    dir = span / tfar;
                }
                if (tfar > 0.f && std::isfinite(dir.x))
                    set_shadow(num_shadow_++, origin, dir, tfar, slot, value, 0);
            }
        }
    }
    BsdfSample bs;
    if (!bsdf.sample(u[kDimLobe], u[kDimBsdfU], u[kDimBsdfV], bs)) {
        finished_.push_back(slot);
        return;
    }
    ps.beta *= bs.weight;
    if (ps.depth + 1 >= kRouletteDepth) {
        float q = std::min(max_component(ps.beta), 1.f);
        if (!(dim(slot, b, kDimRoulette) < q)) {
            finished_.push_back(slot);
            return;
        }
        ps.beta = ps.beta / q;
    }
    if (bs.pass_through) {
        ps.mis_offset += hit.t;  // the light pdf stays the last scattering point's
    } else {
        ps.bsdf_pdf = bs.delta ? 0.f : bs.pdf;
        ps.mis_offset = 0.f;
    }
    ps.depth += 1;
    ps.bounces_of[int(bs.type)] += 1;
    if (bs.type != ScatterType::Transparent) {  // a pass-through keeps the ray's type
        ps.camera_chain = false;
        ps.ray_visibility = visibility_bit(bs.type);
    }
    ps.hidden_passes = 0;
    if (bs.ray_flags != 0) ps.ray_flag = bs.ray_flags;  // a pass-through keeps the ray's type
    Vec3 side = dot(bs.wi, hit.ng) > 0.f ? hit.ng : -hit.ng;
    push_ray(slot, offset_ray_origin(hit.p, side), bs.wi);
}

int Wavefront::intersect_done(const int32_t* prim, int n) {
    // Continuation rays are compacted in place: ray i writes to index <= i.
    int count = std::min(n, num_rays_);
    stats_.rays += uint64_t(count);
    num_rays_ = 0;
    num_shadow_ = 0;
    // Rays ahead whose state is fetched early: the sampler's, the path's and the hit
    // triangle's lie at scattered addresses. Measured (perf, Cornell box): without the
    // path's prefetch, its first load was a quarter of shade()'s own time.
    constexpr int kLookahead = 8, kPathLookahead = 16;
    for (int i = 0; i < count; ++i) {
        if (i + kPathLookahead < count) {
            __builtin_prefetch(&paths_[ray_slot_[i + kPathLookahead]]);
            int tri = prim[i + kPathLookahead];
            if (tri >= 0) __builtin_prefetch(&scene_.triangle_records[size_t(tri)]);
        }
        if (i + kLookahead < count) {
            int ahead = ray_slot_[i + kLookahead];
            source_.prefetch(ahead, kDimsCamera + paths_[ahead].depth * kDimsPerBounce);
        }
        int slot = ray_slot_[i];
        Vec3 o = load3(&ray_o_[3 * size_t(i)]), d = load3(&ray_d_[3 * size_t(i)]);
        shade(slot, prim[i], o, d);
    }
    return num_shadow_;
}

int Wavefront::shadow_hits_done(const int32_t* prim, int m) {
    // Cycles stops a shadow ray at Transparent Max Bounces surfaces; Tempera's own limit
    // (max_bounces) caps it too.
    const int max_passed = std::min(scene_.max_bounces, scene_.light_paths.transparent_bounces);
    int count = std::min(m, num_shadow_);
    stats_.shadow_rays += uint64_t(count);
    int kept = 0;  // compacted in place: ray j writes to index <= j
    for (int j = 0; j < count; ++j) {
        int slot = shadow_slot_[j];
        if (prim[j] < 0) {
            paths_[slot].radiance += shadow_value_[j];
            continue;
        }
        // A surface that casts no shadow (its object's Shadow visibility off) is passed as
        // if it were not there; a transparent one tints the light, up to the limit.
        bool casts = !scene_.triangle_flags || (scene_.triangle_flags[prim[j]] & kTriVisibleShadow);
        if (casts ? shadow_passed_[j] >= max_passed : shadow_hidden_[j] >= kMaxHiddenPasses)
            continue;  // opaque past the limit
        Vec3 o = load3(&shadow_o_[3 * size_t(j)]), d = load3(&shadow_d_[3 * size_t(j)]);
        SurfaceHit hit = reconstruct_hit(scene_, prim[j], o, d);
        Vec3 value = shadow_value_[j];
        if (casts) value *= shadow_transmittance(scene_, hit, d, registers_.data(), hit_lobes_);
        if (is_black(value)) continue;
        Vec3 origin = offset_ray_origin(hit.p, dot(d, hit.ng) > 0.f ? hit.ng : -hit.ng);
        float tfar = shadow_t_[j] - dot(origin - o, d);
        if (!(tfar > 0.f)) {
            paths_[slot].radiance += value;
            continue;
        }
        set_shadow(kept++, origin, d, tfar, slot, value, shadow_passed_[j] + (casts ? 1 : 0),
                   shadow_hidden_[j] + (casts ? 0 : 1));
    }
    num_shadow_ = kept;
    return kept;
}

int Wavefront::occlusion_done(const int32_t* occluded, int m) {
    int count = std::min(m, num_shadow_);
    stats_.shadow_rays += uint64_t(count);
    for (int j = 0; j < count; ++j)
        if (occluded[j] != 0) paths_[shadow_slot_[j]].radiance += shadow_value_[j];  // -1: clear
    num_shadow_ = 0;
    const float exposure = scene_.light_paths.exposure;
    // Finished paths are scattered over the slots, and their samples over the film: fetch
    // both ahead (perf: the first loads of each were a quarter of the film's time).
    constexpr int kPathAhead = 8, kFilmAhead = 4;
    int finished = int(finished_.size());
    for (int i = 0; i < std::min(kPathAhead, finished); ++i) __builtin_prefetch(&paths_[finished_[i]]);
    for (int i = 0; i < std::min(kFilmAhead, finished); ++i)
        source_.prefetch_finish(finished_[i], paths_[finished_[i]].camera);
    for (int i = 0; i < finished; ++i) {
        if (i + kPathAhead < finished) __builtin_prefetch(&paths_[finished_[i + kPathAhead]]);
        if (i + kFilmAhead < finished)
            source_.prefetch_finish(finished_[i + kFilmAhead], paths_[finished_[i + kFilmAhead]].camera);
        int slot = finished_[i];
        stats_.paths += 1;
        source_.finish_path(slot, paths_[slot].camera, paths_[slot].radiance * exposure);
    }
    restart_.swap(finished_);
    finished_.clear();
    for (int slot : restart_) begin_path(slot);
    return num_rays_;
}

}  // namespace tempera
