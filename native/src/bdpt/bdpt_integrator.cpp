#include "bdpt_integrator.h"

#include <algorithm>
#include <limits>

#include "../material.h"
#include "../offset_ray.h"

namespace tempera {

namespace {

constexpr int kRouletteDepth = 3;        // as the path tracer: scatterings before roulette
constexpr size_t kVertexBudget = size_t(512) << 20;  // bytes of subpath vertices per worker
constexpr int kShadowPerSlot = 4;        // connection rays per slot in one occlusion batch
constexpr float kInfinity = std::numeric_limits<float>::infinity();

// Slots in flight: the batch, unless the subpaths of that many would not fit the budget
// (max_bounces in the hundreds).
int slots_for(const Scene& scene, int capacity, size_t vertex_bytes) {
    size_t per_slot = size_t(2 * scene.max_bounces + 5) * vertex_bytes;
    size_t fit = std::max<size_t>(1, kVertexBudget / per_slot);
    return int(std::min<size_t>(size_t(capacity), fit));
}

// The side of a surface a direction leaves from, lifted off it (offset_ray.h).
inline Vec3 lifted(const Vec3& p, const Vec3& ng, const Vec3& towards) {
    return offset_ray_origin(p, dot(towards, ng) > 0.f ? ng : -ng);
}

// |wo.ns| |wi.ng| / |wo.ng|: what a light subpath's vertex multiplies f by where the
// camera's would multiply by |wi.ns|. Shading normals make the BSDF non-symmetric; this is
// the adjoint's correction (Veach 1996, ch. 5), with the cosine of the next segment.
inline float adjoint_cosine(const Bsdf& b, const Vec3& wo, const Vec3& wi) {
    float wo_ng = std::fabs(dot(wo, b.facing_normal()));
    if (!(wo_ng > 0.f)) return 0.f;
    return b.cos_shading(wo) * std::fabs(dot(wi, b.facing_normal())) / wo_ng;
}

inline bool valid_value(const Vec3& v) {
    return is_finite(v) && v.x >= 0.f && v.y >= 0.f && v.z >= 0.f;
}

}  // namespace

BdptIntegrator::BdptIntegrator(const Scene& scene, uint64_t seed, int worker, int num_workers,
                               int64_t spp, int capacity, const BdptOptions& options)
    : scene_(scene), options_(options), slots_(slots_for(scene, capacity, sizeof(Vertex))),
      tracer_(scene, seed, worker, num_workers, spp, slots_),
      splats_(scene.camera.width, scene.camera.height, Film::kGroups, true, scene.filter_width),
      strategies_(scene.camera.width, scene.camera.height,
                  options.strategy_images ? kNumStrategyImages : 1, options.strategy_images,
                  scene.filter_width) {
    film_area_ = double(tracer_.film().grid_width()) * double(tracer_.film().grid_height());
    // A sphere around the geometry: the sun's and the world's rays start beyond it.
    Vec3 lo(kInfinity), hi(-kInfinity);
    for (int t = 0; t < scene.num_triangles; ++t)
        for (int c = 0; c < 3; ++c) {
            Vec3 v = scene.vertex(t, c);
            lo = Vec3(std::min(lo.x, v.x), std::min(lo.y, v.y), std::min(lo.z, v.z));
            hi = Vec3(std::max(hi.x, v.x), std::max(hi.y, v.y), std::max(hi.z, v.z));
        }
    if (scene.num_triangles == 0) lo = hi = Vec3(0.f);
    centre_ = (lo + hi) * 0.5f;
    radius_ = std::max(0.5f * length(hi - lo) * 1.01f, 1e-3f);
    max_light_ = scene.max_bounces + 2;
    max_camera_ = scene.max_bounces + 3;
    state_.resize(slots_);
    light_.resize(size_t(slots_) * max_light_);
    camera_.resize(size_t(slots_) * max_camera_);
    ray_o_.resize(3 * size_t(2 * slots_));
    ray_d_.resize(3 * size_t(2 * slots_));
    ray_slot_.resize(2 * size_t(slots_));
    ray_kind_.resize(2 * size_t(slots_));
    shadow_capacity_ = kShadowPerSlot * slots_;
    shadow_o_.resize(3 * size_t(shadow_capacity_));
    shadow_d_.resize(3 * size_t(shadow_capacity_));
    shadow_t_.resize(size_t(shadow_capacity_));
    flight_.resize(size_t(shadow_capacity_));
    size_t registers = 0;
    for (const Material& m : scene.materials) registers = std::max(registers, m.program.registers.size());
    registers_.resize(registers);
    lamp_hits_.resize(scene.lamps.size());
    shading_light_.resize(max_light_);
    shading_camera_.resize(max_camera_);
    bsdf_light_.resize(max_light_);
    bsdf_camera_.resize(max_camera_);
}

void BdptIntegrator::push_ray(int slot, Kind kind, const Vec3& o, const Vec3& d) {
    float* po = &ray_o_[3 * size_t(num_rays_)];
    float* pd = &ray_d_[3 * size_t(num_rays_)];
    po[0] = o.x; po[1] = o.y; po[2] = o.z;
    pd[0] = d.x; pd[1] = d.y; pd[2] = d.z;
    ray_slot_[num_rays_] = slot;
    ray_kind_[num_rays_++] = kind;
}

bool BdptIntegrator::begin_sample(int slot) {
    Slot& st = state_[slot];
    if (!tracer_.start_path(slot, st.camera)) return false;
    st.radiance = Vec3(0.f);
    st.pending = 0;
    // The light subpath's own stream, keyed by the camera sample's.
    uint64_t key = (uint64_t(float_bits(tracer_.sample(slot, 0))) << 32) | float_bits(tracer_.sample(slot, 0));
    st.light_rng.seed(hash_key(key, 0x6c69676874ull), 1);

    // The camera subpath: z_0 at the camera, and its first ray.
    const Camera& cam = scene_.camera;
    float lens_u = 0.5f, lens_v = 0.5f;
    if (cam.has_lens()) {
        lens_u = tracer_.sample(slot, 0);
        lens_v = tracer_.sample(slot, 0);
    }
    Vertex& z0 = camera_path(slot)[0];
    z0 = Vertex();
    z0.kind = Kind::Camera;
    z0.beta = Vec3(1.f);
    z0.pdf_fwd = 1.f;
    z0.p = cam.position;
    st.num_camera = 1;
    st.camera_beta = Vec3(1.f);
    CameraRay ray;
    st.camera_done = !cam.generate(st.camera.film_x, st.camera.film_y, lens_u, lens_v, ray);
    if (!st.camera_done) {
        st.clip = ray.t_max;
        push_ray(slot, Kind::Camera, ray.origin, ray.direction);
    }

    // The light subpath: y_0 on a light, and the ray it emits.
    st.num_light = 0;
    st.light_done = true;
    float u[5];
    for (float& x : u) x = st.light_rng.uniform();
    EmissionSample es;
    if (sample_emission(scene_, centre_, radius_, u[0], u[1], u[2], u[3], u[4], es)) {
        Vertex& y0 = light_path(slot)[0];
        y0 = Vertex();
        y0.kind = Kind::Light;
        y0.light = es.point;
        y0.p = es.point.infinite ? es.origin : es.point.p;
        y0.ng = es.point.n;
        y0.pdf_fwd = es.pdf_pos;
        y0.pdf_dir = es.pdf_dir;
        y0.hittable = light_hittable(scene_, es.point);
        st.num_light = 1;
        st.light_done = false;
        st.light_scale = Vec3(1.f);
        bool on_triangle = es.point.light >= int(scene_.lamps.size()) && !es.point.infinite;
        Vec3 o = on_triangle ? lifted(es.origin, es.point.n, es.dir) : es.origin;
        push_ray(slot, Kind::Light, o, es.dir);
    }
    if (st.camera_done && st.light_done) subpath_done(slot);
    return true;
}

int BdptIntegrator::start() {
    num_rays_ = 0;
    queue_.clear();
    queue_head_ = 0;
    in_flight_ = 0;
    finished_.clear();
    for (int s = 0; s < slots_; ++s) begin_sample(s);
    return num_rays_;
}

BdptIntegrator::Vertex BdptIntegrator::surface_vertex(const SurfaceHit& hit, const Vec3& d,
                                                     int depth) {
    Vertex v;
    v.hit = hit;
    v.p = hit.p;
    v.ng = hit.ng;
    v.wo = -d;
    v.depth = depth;
    return v;
}

bool BdptIntegrator::evaluate_shading(const Vertex& v, Shading& out) {
    const Material& mat = scene_.materials[scene_.material_ids[v.hit.triangle]];
    out.ns = v.hit.ns;
    out.tangent = Vec3(0.f);
    out.has_tangent = mat.tangent >= 0;
    if (!mat.per_hit) {
        out.ptr = scene_.lobes.data() + mat.first_lobe;
        out.num = mat.num_lobes;
    } else {
        ShadingPoint sp = make_shading_point(scene_, v.hit, -v.wo, v.depth, mat.program.reads_offsets());
        out.num = evaluate_material(mat, sp, registers_.data(), out.lobes, out.ns, out.tangent);
        out.ptr = out.lobes;
    }
    return out.num > 0;
}

Bsdf BdptIntegrator::make_bsdf(const Shading& sh, const Vertex& v, const Vec3& wo) const {
    return Bsdf(sh.ptr, sh.num, sh.ns, v.hit.ng, wo, sh.has_tangent ? &sh.tangent : nullptr);
}

float BdptIntegrator::to_area(float pdf_solid, const Vertex& from, const Vertex& to) const {
    Vec3 w = to.p - from.p;
    float d2 = dot(w, w);
    if (!(d2 > 0.f)) return 0.f;
    return pdf_solid * std::fabs(dot(to.ng, w)) / (d2 * std::sqrt(d2));
}

float BdptIntegrator::camera_pdf_area(const Vertex& z1) const {
    const Camera& cam = scene_.camera;
    if (!cam.connectable()) return 1.f;  // no t = 1: the camera's density cancels
    Vec3 w = z1.p - cam.position;
    float d2 = dot(w, w);
    if (!(d2 > 0.f)) return 0.f;
    Vec3 dir = w / std::sqrt(d2);
    return float(cam.direction_density(dir) / film_area_) * std::fabs(dot(z1.ng, dir)) / d2;
}

bool BdptIntegrator::scatter(int slot, Vertex* path, int index, bool adjoint, Vec3& wi) {
    Slot& st = state_[slot];
    Vertex& v = path[index];
    const Material& mat = scene_.materials[scene_.material_ids[v.hit.triangle]];
    if (!mat.per_hit && mat.num_lobes == 0) return false;
    Shading& sh = adjoint ? shading_light_[0] : shading_camera_[0];  // scratch
    if (!evaluate_shading(v, sh)) return false;
    Bsdf bsdf = make_bsdf(sh, v, v.wo);
    float u_lobe = draw(slot, adjoint), u1 = draw(slot, adjoint), u2 = draw(slot, adjoint);
    BsdfSample bs;
    if (!bsdf.sample(u_lobe, u1, u2, bs)) return false;
    Vec3 weight = bs.weight;
    if (adjoint) {
        float c = bsdf.cos_shading(bs.wi);
        if (!(c > 0.f)) return false;
        weight *= adjoint_cosine(bsdf, v.wo, bs.wi) / c;
    }
    Vec3& beta = adjoint ? st.light_beta : st.camera_beta;
    beta = v.beta * weight;
    if (v.depth + 1 >= kRouletteDepth) {
        Vec3 scale = adjoint ? st.light_scale * weight : beta;
        float q = std::min(max_component(scale), 1.f);
        if (!(draw(slot, adjoint) < q)) return false;
        beta = beta / q;
        if (adjoint) st.light_scale = scale / q;
    } else if (adjoint) {
        st.light_scale *= weight;
    }
    if (!is_finite(beta) || is_black(beta)) return false;
    v.delta = bs.delta;
    v.pdf_dir = bs.delta ? 0.f : bs.pdf;
    // The density of the previous vertex had the path come the other way.
    Vertex& prev = path[index - 1];
    float rev = 1.f;
    if (!bs.delta) {
        make_bsdf(sh, v, bs.wi).eval(v.wo, rev);
        if (prev.kind == Kind::Surface) rev = to_area(rev, v, prev);
        else if (prev.kind == Kind::Light) rev *= prev.to_area;
    }
    prev.pdf_rev = rev;
    wi = bs.wi;
    return true;
}

void BdptIntegrator::extend_light(int slot, int tri, const Vec3& o, const Vec3& d) {
    Slot& st = state_[slot];
    Vertex* L = light_path(slot);
    int i = st.num_light;
    if (tri < 0 || i >= max_light_) {
        st.light_done = true;
        if (st.camera_done) subpath_done(slot);
        return;
    }
    SurfaceHit hit = reconstruct_hit(scene_, tri, o, d);
    Vertex& v = L[i];
    v = surface_vertex(hit, d, i - 1);
    bool alive = true;
    if (i == 1) {
        Vertex& y0 = L[0];
        if (y0.light.soft) {
            // The facing disk's point, now that the lit point is known (lights.h).
            float u1 = st.light_rng.uniform(), u2 = st.light_rng.uniform();
            place_soft_light_point(scene_, y0.light, hit.p, u1, u2);
            y0.p = y0.light.p;
            y0.ng = y0.light.n;
            Vec3 w = y0.p - hit.p;
            float len = length(w);
            if (len > 0.f) v.wo = w / len;
            // The disk point must see the face the centre's ray found: behind its tangent
            // plane the surface itself blocks it (at a glass ball's rim this sent light
            // in from the inside, 8 standard errors of light outside a spot's cone).
            alive = len > 0.f && dot(v.wo, hit.ng) * dot(-d, hit.ng) > 0.f;
        }
        EmissionPdfs ep = emission_pdfs(scene_, y0.light, hit.p, hit.ng, radius_);
        float cos_x = std::fabs(dot(hit.ng, v.wo));
        float g = cos_x;
        if (!y0.light.infinite) {
            Vec3 w = y0.p - hit.p;
            g *= y0.light.delta_position ? 1.f / dot(w, w) : ep.to_area;
        }
        y0.pdf_fwd = ep.origin;
        y0.pdf_nee = ep.nee;
        y0.to_area = ep.to_area;
        v.pdf_fwd = ep.x_area;
        Vec3 le = emitted_radiance(scene_, y0.light, hit.p);
        y0.beta = le / ep.origin;
        v.beta = le * (g / (ep.origin * ep.x_area));
        alive = alive && ep.origin > 0.f && ep.x_area > 0.f && is_finite(v.beta) && !is_black(v.beta);
    } else {
        const Vertex& prev = L[i - 1];
        v.pdf_fwd = prev.delta ? 1.f : to_area(prev.pdf_dir, prev, v);
        v.beta = st.light_beta;
    }
    if (!alive) {
        st.light_done = true;
        if (st.camera_done) subpath_done(slot);
        return;
    }
    st.num_light = i + 1;
    Vec3 wi;
    // A light vertex i scatters only if a vertex i + 1 can still reach the camera within
    // max_bounces + 1 scatterings.
    if (i <= scene_.max_bounces && scatter(slot, L, i, true, wi) &&
        !(i == 1 && L[0].light.soft && !v.delta)) {  // no strategy would use it (path_pdfs.h)
        push_ray(slot, Kind::Light, lifted(hit.p, hit.ng, wi), wi);
        return;
    }
    st.light_done = true;
    if (st.camera_done) subpath_done(slot);
}

void BdptIntegrator::extend_camera(int slot, int tri, const Vec3& o, const Vec3& d) {
    Slot& st = state_[slot];
    Vertex* C = camera_path(slot);
    int j = st.num_camera;
    SurfaceHit hit;
    float t_max = kInfinity;
    if (tri >= 0) {
        hit = reconstruct_hit(scene_, tri, o, d);
        t_max = hit.t;
    }
    if (j == 1 && !(t_max <= st.clip)) {  // beyond clip_end the camera sees the world
        tri = -1;
        t_max = st.clip;
    }
    camera_emission(slot, o, d, t_max, tri < 0, tri, &hit);
    if (tri < 0 || j >= max_camera_) {
        st.camera_done = true;
        if (st.light_done) subpath_done(slot);
        return;
    }
    const Vertex& prev = C[j - 1];
    Vertex& v = C[j];
    v = surface_vertex(hit, d, j - 1);
    v.beta = st.camera_beta;
    v.pdf_fwd = j == 1 ? camera_pdf_area(v) : (prev.delta ? 1.f : to_area(prev.pdf_dir, prev, v));
    st.num_camera = j + 1;
    Vec3 wi;
    // Cycles' max_bounces = B allows B + 1 scatterings (the path tracer's convention).
    if (v.depth <= scene_.max_bounces && scatter(slot, C, j, false, wi)) {
        push_ray(slot, Kind::Camera, lifted(hit.p, hit.ng, wi), wi);
        return;
    }
    st.camera_done = true;
    if (st.light_done) subpath_done(slot);
}

void BdptIntegrator::camera_emission(int slot, const Vec3& o, const Vec3& d, float t_max,
                                     bool escaped, int tri, const SurfaceHit* hit) {
    bool camera_ray = state_[slot].num_camera == 1;
    if (scene_.has_lamps()) {
        int n = lamp_hits(scene_, o, d, t_max, camera_ray, escaped, lamp_hits_.data());
        for (int k = 0; k < n; ++k)
            add_emission_hit(slot, lamp_light_point(scene_, lamp_hits_[k], o, d), lamp_hits_[k].radiance);
    }
    if (escaped) {
        const Environment& env = scene_.environment;
        if (env.visible(camera_ray ? kWorldVisibleCamera : kWorldVisibleBounce))
            add_emission_hit(slot, world_light_point(scene_, d), env.radiance(d));
        return;
    }
    const Material& mat = scene_.materials[scene_.material_ids[tri]];
    if (!is_black(mat.emission))
        add_emission_hit(slot, triangle_light_point(scene_, tri, hit->p, hit->ng), mat.emission);
}

void BdptIntegrator::assemble(const Vertex* light, int s, const Vertex* camera, int t) {
    int k = s + t - 1;
    path_.resize(k);
    for (int i = 0; i < s; ++i) {
        path_.pL[i] = light[i].pdf_fwd;
        path_.pC[i] = light[i].pdf_rev;
        path_.delta[i] = light[i].delta;
    }
    for (int i = s; i <= k; ++i) {
        const Vertex& z = camera[k - i];
        path_.pC[i] = z.pdf_fwd;
        path_.pL[i] = z.pdf_rev;
        path_.delta[i] = z.delta;
    }
    path_.delta[k] = 0;
    path_.pnee = s > 0 ? light[0].pdf_nee : 0.0;
    path_.hittable = s > 0 && light[0].hittable;
    path_.soft_light = s > 0 && light[0].light.soft;
    path_.camera_connectable = scene_.camera.connectable();
}

void BdptIntegrator::add_emission_hit(int slot, const LightPoint& lp, const Vec3& le) {
    Slot& st = state_[slot];
    const Vertex* C = camera_path(slot);
    int j = st.num_camera;  // the ray left C[j - 1]: the path has j segments
    double w = 1.0;
    if (j >= 2) {
        const Vertex& x1 = C[j - 1];
        EmissionPdfs ep = emission_pdfs(scene_, lp, x1.p, x1.ng, radius_);
        Vertex light;
        light.kind = Kind::Light;
        light.pdf_fwd = ep.origin;
        light.pdf_nee = ep.nee;
        light.pdf_rev = x1.delta ? 1.f : x1.pdf_dir * ep.to_area;
        light.hittable = light_hittable(scene_, lp);
        light.light = lp;
        assemble(&light, 1, C, j);
        path_.pL[1] = ep.x_area;
        w = strategy_weight(0);
    }
    if (!(w > 0.0)) return;
    Vec3 value = st.camera_beta * le * float(w);
    st.radiance += value;
    record_strategy(strategy_index(0, j + 1), st.camera, value, false);
}

void BdptIntegrator::subpath_done(int slot) {
    Slot& st = state_[slot];
    if (!(st.light_done && st.camera_done)) return;
    connect(slot);
    if (st.pending == 0) finished_.push_back(slot);
}

void BdptIntegrator::connect(int slot) {
    Slot& st = state_[slot];
    Vertex* L = light_path(slot);
    Vertex* C = camera_path(slot);
    for (int i = 1; i < st.num_light; ++i) {
        bool ok = evaluate_shading(L[i], shading_light_[i]);
        if (ok) bsdf_light_[i].emplace(make_bsdf(shading_light_[i], L[i], L[i].wo));
        L[i].smooth = ok && bsdf_light_[i]->has_smooth_lobe();
    }
    for (int j = 1; j < st.num_camera; ++j) {
        bool ok = evaluate_shading(C[j], shading_camera_[j]);
        if (ok) bsdf_camera_[j].emplace(make_bsdf(shading_camera_[j], C[j], C[j].wo));
        C[j].smooth = ok && bsdf_camera_[j]->has_smooth_lobe();
    }
    const int B = scene_.max_bounces;
    // A strategy (s, t) has s + t - 2 scatterings: at most B + 1.
    for (int t = 2; t <= st.num_camera; ++t)
        if (t - 1 <= B + 1 && C[t - 1].smooth) connect_nee(slot, t);
    for (int s = 2; s <= st.num_light; ++s) {
        if (!L[s - 1].smooth) continue;
        for (int t = 2; t <= st.num_camera && s + t - 2 <= B + 1; ++t)
            if (C[t - 1].smooth) connect_pair(slot, s, t);
        if (s - 1 <= B + 1) connect_camera(slot, s);
    }
}

void BdptIntegrator::connect_nee(int slot, int t) {
    Vertex* C = camera_path(slot);
    const Vertex& z = C[t - 1];
    const Bsdf& bz = *bsdf_camera_[t - 1];
    float u_sel = tracer_.sample(slot, 0), u1 = tracer_.sample(slot, 0), u2 = tracer_.sample(slot, 0);
    LightSample ls;
    if (!sample_light(scene_, z.p, u_sel, u1, u2, ls)) return;
    float pdf_f;
    Vec3 f = bz.eval(ls.wi, pdf_f);
    if (is_black(f)) return;
    Vec3 value = z.beta * f * ls.radiance * (bz.cos_shading(ls.wi) / ls.pdf);
    if (is_black(value)) return;
    LightPoint lp = sampled_light_point(scene_, ls, z.p);
    EmissionPdfs ep = emission_pdfs(scene_, lp, z.p, z.ng, radius_);
    Vertex light;
    light.kind = Kind::Light;
    light.pdf_fwd = ep.origin;
    light.pdf_nee = ep.nee;
    light.pdf_rev = pdf_f * ep.to_area;
    light.hittable = light_hittable(scene_, lp);
    light.light = lp;
    assemble(&light, 1, C, t);
    path_.pL[1] = ep.x_area;
    path_.delta[1] = 0;
    if (t >= 3) {
        float rev;
        make_bsdf(shading_camera_[t - 1], z, ls.wi).eval(z.wo, rev);
        path_.pL[2] = to_area(rev, z, C[t - 2]);
    }
    double w = strategy_weight(1);
    if (!(w > 0.0)) return;
    Vec3 origin = lifted(z.p, z.ng, ls.wi);
    Vec3 dir = ls.wi;
    float tfar = ls.dist;
    if (ls.on_triangle) {
        // Aim at the emitter point lifted off its surface, and stop there (as the path
        // tracer does, so that a grazing ray does not find the emitter itself).
        Vec3 q = z.p + ls.wi * ls.dist;
        Vec3 span = lifted(q, ls.light_normal, -ls.wi) - origin;
        tfar = length(span);
        dir = span / tfar;
    }
    queue_connection(slot, origin, dir, tfar, value * float(w), nullptr, strategy_index(1, t));
}

void BdptIntegrator::connect_pair(int slot, int s, int t) {
    Vertex* L = light_path(slot);
    Vertex* C = camera_path(slot);
    const Vertex& y = L[s - 1];
    const Vertex& z = C[t - 1];
    Vec3 w = z.p - y.p;
    float d2 = dot(w, w);
    if (!(d2 > 0.f)) return;
    w = w / std::sqrt(d2);  // from y towards z
    const Bsdf& by = *bsdf_light_[s - 1];
    const Bsdf& bz = *bsdf_camera_[t - 1];
    float py, pz;
    Vec3 fy = by.eval(w, py), fz = bz.eval(-w, pz);
    if (is_black(fy) || is_black(fz)) return;
    Vec3 value = y.beta * fy * z.beta * fz * (adjoint_cosine(by, y.wo, w) * bz.cos_shading(-w) / d2);
    if (is_black(value)) return;
    assemble(L, s, C, t);
    path_.pL[s] = to_area(py, y, z);
    path_.pC[s - 1] = to_area(pz, z, y);
    path_.delta[s - 1] = path_.delta[s] = 0;
    if (t >= 3) {
        float rev;
        make_bsdf(shading_camera_[t - 1], z, -w).eval(z.wo, rev);
        path_.pL[s + 1] = to_area(rev, z, C[t - 2]);
    }
    path_.pC[s - 2] = light_end_reverse(L, s, w);
    double weight = strategy_weight(s);
    if (!(weight > 0.0)) return;
    Vec3 origin = lifted(y.p, y.ng, w);
    Vec3 span = lifted(z.p, z.ng, -w) - origin;
    float tfar = length(span);
    if (!(tfar > 0.f)) return;
    queue_connection(slot, origin, span / tfar, tfar, value * float(weight), nullptr,
                     strategy_index(s, t));
}

float BdptIntegrator::light_end_reverse(const Vertex* L, int s, const Vec3& w) {
    const Vertex& y = L[s - 1];
    float rev;
    make_bsdf(shading_light_[s - 1], y, w).eval(y.wo, rev);
    return s >= 3 ? to_area(rev, y, L[s - 2]) : rev * L[0].to_area;
}

void BdptIntegrator::connect_camera(int slot, int s) {
    const Camera& cam = scene_.camera;
    if (!cam.connectable()) return;
    Vertex* L = light_path(slot);
    const Vertex& y = L[s - 1];
    CameraProjection pr;
    if (!cam.project(y.p, pr)) return;
    Vec3 w = cam.position - y.p;
    float d2 = dot(w, w);
    if (!(d2 > 0.f)) return;
    w = w / std::sqrt(d2);  // from y towards the camera
    const Bsdf& by = *bsdf_light_[s - 1];
    float py;
    Vec3 fy = by.eval(w, py);
    if (is_black(fy)) return;
    Vec3 value = y.beta * fy * (adjoint_cosine(by, y.wo, w) * pr.importance / d2);
    if (is_black(value)) return;
    assemble(L, s, camera_path(slot), 1);
    path_.pC[s - 1] = camera_pdf_area(y);
    path_.delta[s - 1] = 0;
    path_.pC[s - 2] = light_end_reverse(L, s, w);
    double weight = strategy_weight(s);
    if (!(weight > 0.0)) return;
    Vec3 origin = lifted(y.p, y.ng, w);
    Vec3 span = pr.origin - origin;
    float tfar = length(span);
    if (!(tfar > 0.f)) return;
    CameraSample at;
    at.film_x = pr.film_x;
    at.film_y = pr.film_y;
    at.pixel = 0;  // a splat: spread over its footprint
    queue_connection(slot, origin, span / tfar, tfar, value * float(weight), &at,
                     strategy_index(s, 1));
}

void BdptIntegrator::queue_connection(int slot, const Vec3& origin, const Vec3& dir, float tfar,
                                      const Vec3& value, const CameraSample* at, int strategy) {
    if (is_black(value) || !std::isfinite(dir.x) || !(tfar > 0.f)) return;
    Connection c;
    c.origin = origin;
    c.dir = dir;
    c.tfar = tfar;
    c.slot = slot;
    c.value = value;
    c.splat = at != nullptr;
    if (at) c.at = *at;
    c.group = tracer_.group(slot);
    c.strategy = options_.strategy_images ? strategy : -1;
    queue_.push_back(c);
    state_[slot].pending += 1;
}

void BdptIntegrator::fill_shadow_batch() {
    size_t available = queue_.size() - queue_head_;
    int m = int(std::min(available, size_t(shadow_capacity_)));
    for (int j = 0; j < m; ++j) {
        const Connection& c = queue_[queue_head_ + size_t(j)];
        float* so = &shadow_o_[3 * size_t(j)];
        float* sd = &shadow_d_[3 * size_t(j)];
        so[0] = c.origin.x; so[1] = c.origin.y; so[2] = c.origin.z;
        sd[0] = c.dir.x; sd[1] = c.dir.y; sd[2] = c.dir.z;
        shadow_t_[j] = c.tfar;
        flight_[j] = c;
    }
    queue_head_ += size_t(m);
    if (queue_head_ == queue_.size()) {
        queue_.clear();
        queue_head_ = 0;
    }
    in_flight_ = m;
}

double BdptIntegrator::strategy_weight(int s) const {
    switch (options_.strategies) {
        case BdptStrategies::LightTracing:
            return path_.possible(s) && (s == path_.k || path_.k == 1) ? 1.0 : 0.0;
        case BdptStrategies::CameraHits:
            return path_.possible(s) && s == 0 ? 1.0 : 0.0;
        case BdptStrategies::Mis:
            break;
    }
    return mis_weight(path_, s, options_.mis_exponent);
}

void BdptIntegrator::record_strategy(int strategy, const CameraSample& at, const Vec3& value,
                                     bool splat) {
    if (!options_.strategy_images || strategy < 0 || strategy >= kNumStrategyImages) return;
    if (!valid_value(value)) return;
    strategies_.add_level(strategy, at, value, splat ? 1.0 : film_area_);
}

int BdptIntegrator::intersect_done(const int32_t* prim, int n) {
    int count = std::min(n, num_rays_);
    stats_.rays += uint64_t(count);
    num_rays_ = 0;
    // Rays are compacted in place: ray i writes to index <= i.
    for (int i = 0; i < count; ++i) {
        int slot = ray_slot_[i];
        Kind kind = ray_kind_[i];
        Vec3 o = load3(&ray_o_[3 * size_t(i)]), d = load3(&ray_d_[3 * size_t(i)]);
        if (kind == Kind::Camera) extend_camera(slot, prim[i], o, d);
        else extend_light(slot, prim[i], o, d);
    }
    fill_shadow_batch();
    return in_flight_;
}

int BdptIntegrator::occlusion_done(const int32_t* occluded, int m) {
    int count = std::min(m, in_flight_);
    stats_.shadow_rays += uint64_t(count);
    for (int j = 0; j < in_flight_; ++j) {
        const Connection& c = flight_[j];
        if (j < count && occluded[j] != 0) {  // -1: clear
            if (c.splat) {
                if (valid_value(c.value)) {
                    splats_.add_level(c.group, c.at, c.value, 1.0);
                } else {
                    ++rejected_splats_;
                }
                record_strategy(c.strategy, c.at, c.value, true);
            } else {
                state_[c.slot].radiance += c.value;
                record_strategy(c.strategy, state_[c.slot].camera, c.value, false);
            }
        }
        if (--state_[c.slot].pending == 0) finished_.push_back(c.slot);
    }
    in_flight_ = 0;
    for (int slot : finished_) finish(slot);
    restart_.swap(finished_);
    finished_.clear();
    for (int slot : restart_) begin_sample(slot);
    return num_rays_;
}

void BdptIntegrator::finish(int slot) {
    stats_.paths += 1;
    tracer_.finish_path(slot, state_[slot].camera, state_[slot].radiance);
}

}  // namespace tempera
