#include "material.h"

#include "instance_info.h"

#include <stdexcept>
#include <string>

#include "bump_correction.h"
#include "scene.h"

namespace tempera {

namespace {

template <typename F>
void for_each_parameter(const LobeDesc& d, F&& f) {
    f(d.color, 3);
    f(d.weight, 1);
    f(d.roughness, 1);
    f(d.ior, 1);
    f(d.tint, 3);
    f(d.specular, 1);
    f(d.anisotropy, 1);
    f(d.rotation, 1);
    f(d.diffuse_roughness, 1);
}

bool is_diffuse_like(LobeKind kind) {  // the closures Cycles does not lift the normal of
    return kind == LobeKind::Diffuse || kind == LobeKind::Plastic || kind == LobeKind::Translucent ||
           kind == LobeKind::Sheen;
}

}  // namespace

bool make_lobe(const LobeDesc& d, const float* regs, Lobe& l) {
    float weight = regs[d.weight];
    Vec3 c = load3(regs + d.color) * weight;
    l.kind = d.kind;
    l.color = {std::max(c.x, 0.f), std::max(c.y, 0.f), std::max(c.z, 0.f)};
    // A coat is a layer: black tint or not, it still reflects.
    if (!(weight > 0.f) || !is_finite(l.color) || (d.kind != LobeKind::Coat && is_black(l.color)))
        return false;
    l.weight = weight;
    l.roughness = clamp01(regs[d.roughness]);
    l.alpha = l.roughness * l.roughness;  // Cycles: alpha = clamp(roughness, 0, 1)^2
    l.ior = regs[d.ior] > 0.f ? regs[d.ior] : 1.f;
    l.tint = load3(regs + d.tint);
    l.specular = std::max(regs[d.specular], 0.f);
    l.anisotropy = std::min(std::max(regs[d.anisotropy], -0.99f), 0.99f);
    l.rotation = regs[d.rotation];
    l.multiscatter = d.multiscatter;
    l.group = d.group;
    l.diffuse_roughness = clamp01(regs[d.diffuse_roughness]);
    float albedo = luminance(l.color);
    // Sampling weight: the lobe's albedo estimate; a black plastic still has its specular coat.
    if (l.kind == LobeKind::Plastic) albedo += 0.04f * l.specular * l.weight;
    if (l.kind == LobeKind::Coat) albedo = 0.04f * l.weight;
    l.select_weight = std::max(albedo, 0.f);
    return true;
}

Material build_material(MaterialDesc desc, std::vector<Lobe>& lobes) {
    const std::string owner = "material '" + desc.name + "'";
    ShadingProgram& program = desc.program;
    program.validate(owner);
    const int n = int(program.registers.size());
    auto check = [&](int reg, int width, const char* what) {
        if (reg < 0 || reg + width > n)
            throw std::invalid_argument(owner + ": " + what + " register is out of range");
    };
    int components = 0;
    for (const LobeDesc& d : desc.lobes) {
        if (int(d.kind) < 0 || int(d.kind) >= kNumLobeKinds)
            throw std::invalid_argument(owner + ": unknown lobe kind");
        components += num_components(d.kind);
        for_each_parameter(d, [&](int reg, int width) { check(reg, width, "a lobe parameter"); });
        if (d.normal >= 0) check(d.normal, 3, "a lobe's normal");
    }
    if (components > kMaxComponents || desc.lobes.size() > size_t(kMaxHitLobes))
        throw std::invalid_argument(owner + " has more BSDF lobes than the core supports (" +
                                    std::to_string(kMaxComponents) +
                                    " components); simplify its Mix/Add shaders");
    check(desc.emission, 3, "the emission");
    if (desc.normal >= 0) check(desc.normal, 3, "the normal");
    if (desc.tangent >= 0) check(desc.tangent, 3, "the tangent");
    program.fold();
    std::vector<std::pair<int, int>> roots = {{desc.emission, 3}};
    for (const LobeDesc& d : desc.lobes) {
        for_each_parameter(d, [&](int reg, int width) { roots.emplace_back(reg, width); });
        if (d.normal >= 0) roots.emplace_back(d.normal, 3);
    }
    if (desc.normal >= 0) roots.emplace_back(desc.normal, 3);
    if (desc.tangent >= 0) roots.emplace_back(desc.tangent, 3);
    program.prune(roots);

    Material m;
    for (const LobeDesc& d : desc.lobes) m.transmits |= d.kind == LobeKind::Transparent;
    if (!program.is_constant(desc.emission, 3)) {
        m.emission_per_hit = true;
        m.emission_reg = desc.emission;
        m.emission = Vec3(0.f);
    } else {
        Vec3 e = load3(program.registers.data() + desc.emission);
        if (!is_finite(e)) throw std::invalid_argument(owner + ": the emission is not finite");
        m.emission = {std::max(e.x, 0.f), std::max(e.y, 0.f), std::max(e.z, 0.f)};
    }

    bool constant = desc.normal < 0 && desc.tangent < 0;
    for (const LobeDesc& d : desc.lobes) {
        for_each_parameter(d, [&](int reg, int width) { constant &= program.is_constant(reg, width); });
        constant &= d.normal < 0;  // a lobe's own normal is turned to wo per hit
    }
    if (!constant) {
        m.per_hit = true;
        m.program = std::move(program);
        m.hit_lobes = std::move(desc.lobes);
        m.normal = desc.normal;
        m.tangent = desc.tangent;
        m.has_smooth_lobe = true;  // decided per hit
        return m;
    }
    if (m.emission_per_hit) m.program = program;  // the lobes are constant, the emission not
    m.first_lobe = int(lobes.size());
    for (const LobeDesc& d : desc.lobes) {
        Lobe l;
        if (!make_lobe(d, program.registers.data(), l)) continue;  // model only what is needed
        lobes.push_back(l);
        m.has_smooth_lobe |= is_smooth(l);
        if (l.kind == LobeKind::Transparent) m.transparency += l.color;
    }
    m.transmits = !is_black(m.transparency);
    m.num_lobes = int(lobes.size()) - m.first_lobe;
    return m;
}

int evaluate_material(const Material& m, const ShadingPoint& sp, float* regs, Lobe* out,
                      Vec3& normal, Vec3& tangent) {
    const ShadingProgram& program = m.program;
    std::copy(program.registers.begin(), program.registers.end(), regs);
    program.run(sp, regs);
    int count = 0;
    for (const LobeDesc& d : m.hit_lobes) {
        Lobe& l = out[count];
        if (!make_lobe(d, regs, l)) continue;
        l.own_normal = false;
        if (d.normal >= 0) {
            Vec3 n = load3(regs + d.normal);
            float len = length(n);
            if (len > 0.f && std::isfinite(len)) {
                n = n / len;
                // A coat is specular: Cycles lifts its normal so that wo reflects off it.
                if (l.kind == LobeKind::Coat) n = valid_specular_reflection(sp.ng, sp.wo, n);
                l.normal = sp.backfacing ? -n : n;
                l.own_normal = true;
            }
        }
        ++count;
    }
    // Programs work facing wo, as Cycles does; the BSDF takes the hit's own orientation.
    if (m.normal >= 0) {
        Vec3 n = load3(regs + m.normal);
        float len = length(n);
        if (len > 0.f && std::isfinite(len)) {
            n = n / len;
            // Cycles lifts the normal of specular closures only; the core has one normal per
            // hit, so a material with a diffuse lobe keeps it as it is.
            bool specular = count > 0;
            for (int i = 0; i < count; ++i) specular &= !is_diffuse_like(out[i].kind);
            if (specular) n = valid_specular_reflection(sp.ng, sp.wo, n);
            normal = sp.backfacing ? -n : n;
        }
    }
    if (m.tangent >= 0) tangent = load3(regs + m.tangent);
    return count;
}

Vec3 emission_at(const Scene& scene, const Material& m, int tri, float b1, float b2,
                 const Vec3& d, int depth) {
    SurfaceHit hit = surface_at(scene, tri, b1, b2, 0.f);
    // One register file per thread: light samples are drawn where no scratch is at hand.
    thread_local std::vector<float> regs;
    const ShadingProgram& program = m.program;
    regs.assign(program.registers.begin(), program.registers.end());
    ShadingPoint sp = make_shading_point(scene, hit, d, depth, program.reads_offsets());
    program.run(sp, regs.data());
    Vec3 e = load3(regs.data() + m.emission_reg);
    if (!is_finite(e)) return Vec3(0.f);
    return {std::max(e.x, 0.f), std::max(e.y, 0.f), std::max(e.z, 0.f)};
}

Vec3 emission_estimate(const Scene& scene, const Material& m, int tri) {
    if (!m.emission_per_hit) return m.emission;
    // Seen along the normal: a direction-dependent emission is estimated head on.
    Vec3 v0 = scene.vertex(tri, 0), v1 = scene.vertex(tri, 1), v2 = scene.vertex(tri, 2);
    Vec3 d = -normalize(cross(v1 - v0, v2 - v0));
    if (!is_finite(d)) return Vec3(0.f);
    constexpr float kPoints[4][2] = {{1.f / 3.f, 1.f / 3.f}, {2.f / 3.f, 1.f / 6.f},
                                     {1.f / 6.f, 2.f / 3.f}, {1.f / 6.f, 1.f / 6.f}};
    Vec3 sum(0.f);
    for (const auto& b : kPoints) sum += emission_at(scene, m, tri, b[0], b[1], d, 1);
    return sum * 0.25f;
}

Vec3 shadow_transmittance(const Scene& scene, const SurfaceHit& hit, const Vec3& d, float* regs,
                          Lobe* lobes) {
    const Material& m = scene.materials[scene.material_ids[hit.triangle]];
    if (!m.transmits) return Vec3(0.f);
    if (!m.per_hit) return m.transparency;
    ShadingPoint sp = make_shading_point(scene, hit, d, 0, m.program.reads_offsets());
    Vec3 normal = hit.ns, tangent(0.f);
    int n = evaluate_material(m, sp, regs, lobes, normal, tangent);
    Vec3 t(0.f);
    for (int i = 0; i < n; ++i)
        if (lobes[i].kind == LobeKind::Transparent) t += lobes[i].color;
    return t;
}

ShadingPoint make_shading_point(const Scene& scene, const SurfaceHit& hit, const Vec3& d,
                                int depth, bool offsets) {
    ShadingPoint sp;
    sp.p = hit.p;
    sp.wo = -d;
    sp.backfacing = dot(sp.wo, hit.ng) < 0.f;
    sp.ng = sp.backfacing ? -hit.ng : hit.ng;
    sp.ns = sp.backfacing ? -hit.ns : hit.ns;
    sp.depth = depth;
    sp.ray_length = hit.t;
    Vec3 v0 = scene.vertex(hit.triangle, 0), v1 = scene.vertex(hit.triangle, 1),
         v2 = scene.vertex(hit.triangle, 2);
    sp.dpdu = v0 - v2;
    Vec3 e1 = v1 - v0, e2 = v2 - v0;
    Vec3 dpdu_uv(0.f), dpdv_uv(0.f);
    if (scene.uvs) {
        const float* t = scene.uvs + 6 * size_t(hit.triangle);
        float b0 = 1.f - hit.b1 - hit.b2;
        sp.u = b0 * t[0] + hit.b1 * t[2] + hit.b2 * t[4];
        sp.v = b0 * t[1] + hit.b1 * t[3] + hit.b2 * t[5];
        float du1 = t[2] - t[0], dv1 = t[3] - t[1], du2 = t[4] - t[0], dv2 = t[5] - t[1];
        float det = du1 * dv2 - du2 * dv1;
        if (det != 0.f && std::isfinite(1.f / det)) {
            dpdu_uv = (e1 * dv2 - e2 * dv1) / det;
            dpdv_uv = (e2 * du1 - e1 * du2) / det;
        }
    }
    if (scene.corner_colors) {
        const float* c = scene.corner_colors + 12 * size_t(hit.triangle);
        float b0 = 1.f - hit.b1 - hit.b2;
        for (int k = 0; k < 4; ++k) sp.color[k] = b0 * c[k] + hit.b1 * c[4 + k] + hit.b2 * c[8 + k];
    }
    if (scene.instance_info)
        sp.instance_info = scene.instance_info + kInstanceInfoWidth * size_t(scene.triangle_instance[hit.triangle]);
    if (scene.texture_coords) {
        for (int k = 0; k < 3; ++k)
            sp.texture_coords[k] = scene.texture_coords + 6 * size_t(scene.triangles[3 * size_t(hit.triangle) + k]);
        sp.b1 = hit.b1;
        sp.b2 = hit.b2;
    }
    if (scene.corner_tangents) {
        // Blender's MikkTSpace tangents, interpolated as Cycles interpolates them (and not
        // made orthogonal to the normal: Cycles' normal map uses them as they are).
        const float* c = scene.corner_tangents + 12 * size_t(hit.triangle);
        float b0 = 1.f - hit.b1 - hit.b2;
        Vec3 t = load3(c) * b0 + load3(c + 4) * hit.b1 + load3(c + 8) * hit.b2;
        float t_len = length(t);
        sp.uv_tangent = t_len > 0.f ? t / t_len : Frame(sp.ns).s;
        sp.uv_sign = c[3] < 0.f ? -1.f : 1.f;
    } else {
        // A per-triangle tangent from the UVs.
        Vec3 t = dpdu_uv - sp.ns * dot(sp.ns, dpdu_uv);
        float t_len = length(t);
        sp.uv_tangent = t_len > 0.f ? t / t_len : Frame(sp.ns).s;
        sp.uv_sign = dot(cross(sp.ns, sp.uv_tangent), dpdv_uv) < 0.f ? -1.f : 1.f;
    }
    if (offsets) {
        // Two steps in the tangent plane of a tenth of a pixel's footprint at a camera hit
        // (Cycles' ray differential there, times the Bump node's default Filter Width 0.1),
        // never below the position's precision.
        constexpr float kFilterWidth = 0.1f;
        const Camera& cam = scene.camera;
        float pixel = 2.f * cam.half_width / float(cam.width);
        float scale = 1.f + std::max(std::fabs(hit.p.x), std::max(std::fabs(hit.p.y), std::fabs(hit.p.z)));
        float h = std::max(hit.t * pixel * kFilterWidth, 1e-5f * scale);
        Frame f(sp.ns);
        sp.dp_dx = f.s * h;
        sp.dp_dy = f.t * h;
        // UV steps: the dual basis of (dpdu, dpdv) in the triangle's plane.
        Vec3 n = cross(dpdu_uv, dpdv_uv);
        float nn = dot(n, n);
        if (nn > 0.f) {
            Vec3 gu = cross(dpdv_uv, n) / nn, gv = cross(n, dpdu_uv) / nn;
            sp.du_dx = dot(sp.dp_dx, gu); sp.dv_dx = dot(sp.dp_dx, gv);
            sp.du_dy = dot(sp.dp_dy, gu); sp.dv_dy = dot(sp.dp_dy, gv);
        }
        // Barycentric steps: the dual basis of the triangle's edges (e1, e2).
        Vec3 ne = cross(e1, e2);
        float ne2 = dot(ne, ne);
        if (scene.texture_coords && ne2 > 0.f) {
            Vec3 g1 = cross(e2, ne) / ne2, g2 = cross(ne, e1) / ne2;
            sp.db1_dx = dot(sp.dp_dx, g1); sp.db2_dx = dot(sp.dp_dx, g2);
            sp.db1_dy = dot(sp.dp_dy, g1); sp.db2_dy = dot(sp.dp_dy, g2);
        }
    }
    return sp;
}

}  // namespace tempera
