// Materials as the exporter describes them (MaterialDesc, LobeDesc: the records Python fills
// by name through the bindings) and as the core keeps them (Material).
//
// Every lobe parameter is a register of the material's shading program. After folding, a
// material whose lobes all read constant registers becomes constant lobes in Scene::lobes,
// shaded exactly as before programs existed; the others keep their program and evaluate
// their lobes at each hit (evaluate_material).
#pragma once
#include <string>
#include <vector>
#include "lobe.h"
#include "shading_program.h"

namespace tempera {

struct SurfaceHit;
struct Scene;

// Register indices of a lobe's parameters; colours and tints are vec3.
struct LobeDesc {
    LobeKind kind = LobeKind::Diffuse;
    int color = 0, weight = 0, roughness = 0, ior = 0, tint = 0, specular = 0;
    int anisotropy = 0, rotation = 0, diffuse_roughness = 0;
    int normal = -1;  // vec3 register of the lobe's own normal (coat, sheen), or -1
    int group = 0;    // its BSDF node (see Lobe::group)
    bool multiscatter = false;
};

struct MaterialDesc {
    std::string name;
    ShadingProgram program;
    std::vector<LobeDesc> lobes;  // top to bottom
    int emission = 0;             // vec3 register; must fold to a constant
    int normal = -1;              // vec3 register of the shading normal (bump), or -1
    int tangent = -1;             // vec3 register of the anisotropy tangent, or -1
};

constexpr int kMaxHitLobes = kMaxComponents;  // per-hit lobes (never more than components)

struct Material {
    Vec3 emission;       // two-sided radiance (when it varies: 0, see emission_per_hit)
    int first_lobe = 0;  // constant lobes in Scene::lobes
    int num_lobes = 0;
    bool has_smooth_lobe = false;  // at least one lobe that next-event estimation can use
    // Per-hit evaluation; `per_hit` false means the constant lobes above.
    bool per_hit = false;
    ShadingProgram program;
    std::vector<LobeDesc> hit_lobes;
    int normal = -1, tangent = -1;
    // Shadow rays pass a surface with transparent lobes (Transparent BSDF, Principled Alpha),
    // keeping their colour: `transparency` for a constant material, per hit otherwise.
    bool transmits = false;
    Vec3 transparency{0.f, 0.f, 0.f};
    // Emission that varies over the surface (a texture on the colour or strength): the
    // program's register `emission_reg`, run where a ray hits or a light sample lands.
    bool emission_per_hit = false;
    int emission_reg = -1;
    bool emits() const { return emission_per_hit || !is_black(emission); }
};

// Validates and folds `desc`; constant lobes are appended to `lobes`. Throws
// std::invalid_argument naming the material on a bad record.
Material build_material(MaterialDesc desc, std::vector<Lobe>& lobes);

// A lobe from its parameters' registers; false if it contributes nothing.
bool make_lobe(const LobeDesc& d, const float* regs, Lobe& out);

// The lobes of a per-hit material at sp, into out (kMaxHitLobes); returns their number.
// `normal` receives the shading normal (in the hit's own orientation) and `tangent` the
// anisotropy tangent, when the material links one (it is left as it is otherwise).
int evaluate_material(const Material& m, const ShadingPoint& sp, float* regs, Lobe* out,
                      Vec3& normal, Vec3& tangent);

// The emission of triangle tri (of material m) at barycentrics (b1, b2), seen along
// direction d (towards the surface), by a path after `depth` scatterings.
Vec3 emission_at(const Scene& scene, const Material& m, int tri, float b1, float b2,
                 const Vec3& d, int depth);
inline Vec3 surface_emission(const Scene& scene, const Material& m, int tri, float b1, float b2,
                             const Vec3& d, int depth) {
    return m.emission_per_hit ? emission_at(scene, m, tri, b1, b2, d, depth) : m.emission;
}
// A triangle's emission for light selection: the constant emission, or the mean of the
// varying one at four points of the triangle.
Vec3 emission_estimate(const Scene& scene, const Material& m, int tri);

// What a shadow ray along d keeps when it passes the surface at hit: the sum of the hit
// material's transparent lobes (0: opaque). regs and lobes are scratch space, as for
// evaluate_material.
Vec3 shadow_transmittance(const Scene& scene, const SurfaceHit& hit, const Vec3& d, float* regs,
                          Lobe* lobes);

// The shading point of a hit; `offsets` adds the bump offsets.
ShadingPoint make_shading_point(const Scene& scene, const SurfaceHit& hit, const Vec3& d,
                                int depth, bool offsets);

}  // namespace tempera
