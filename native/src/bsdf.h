// A material's BSDF at one surface point: its lobes, expanded into components the way Cycles
// builds closures. A component is one scattering model with a weight that already holds
// everything that depends only on wo: the colour, the layers above it (coat and sheen pass
// on the light they do not reflect; a plastic's specular layer does the same for its
// diffuse base) and multiple-scattering energy compensation. Sampling picks one component by
// its albedo estimate; evaluation sums all smooth components, so the mixture pdf is exact
// and MIS works.
#pragma once
#include "light_paths.h"
#include "lobes/oren_nayar.h"
#include "math.h"
#include "scene.h"

namespace tempera {

struct BsdfSample {
    Vec3 wi;       // world space
    Vec3 weight;   // f * |cos| / pdf
    float pdf = 0; // solid-angle pdf (the discrete probability for a delta lobe)
    bool delta = false;
    // The ray's type for the world's ray visibility (kWorldVisible* bits, Cycles' labels:
    // diffuse, glossy reflection, transmission; translucent is diffuse and transmission);
    // 0 for a transparent pass-through, which keeps the type of the ray that arrived.
    int ray_flags = 0;
    bool pass_through = false;  // a transparent lobe: the ray goes on as if nothing were there
    // The bounce type Cycles would count (its per-type limits, per-object ray visibility).
    ScatterType type = ScatterType::Diffuse;
};

class Bsdf {
  public:
    // wo points away from the surface, towards where the ray came from. tangent (optional,
    // world space) orients anisotropic lobes; without it they are isotropic, as in Cycles.
    // lobes: the hit's (a material's constant lobes, or those its program evaluated); ns the
    // shading normal (bumped, if the material bumps) and ng the geometric normal, both in the
    // triangle's own orientation.
    // smooth: the interpolated normal before bump or normal mapping, when the material
    // perturbs it (Cycles' sd->N): lobes whose normal differs from it get Cycles' bump
    // shadowing term (bump_correction.h).
    Bsdf(const Lobe* lobes, int num_lobes, const Vec3& ns, const Vec3& ng, const Vec3& wo,
         const Vec3* tangent = nullptr, const Vec3* smooth = nullptr);

    bool has_smooth_lobe() const { return smooth_; }
    // f (without the cosine) and the mixture pdf for a direction wi; smooth lobes only.
    // visible (kWorldVisible* bits): f sums only the components whose closure type that
    // light is visible to (Cycles' per-closure light exclusion, by type and not by
    // direction: translucent is diffuse, glass is never excluded); the pdf is always the
    // mixture's.
    Vec3 eval(const Vec3& wi, float& pdf, int visible = kWorldVisibleAll) const;
    bool sample(float u_lobe, float u1, float u2, BsdfSample& out) const;
    // The shading cosine |wi . ns| that multiplies f.
    float cos_shading(const Vec3& wi) const { return std::fabs(dot(wi, frames_[0].n)); }
    // The geometric normal turned to the side of wo.
    const Vec3& facing_normal() const { return ng_; }

    enum class Model : uint8_t { Lambert, OrenNayar, Translucent, Reflection, Glass, Transparent, Sheen };
    enum class Fresnel : uint8_t { One, F82, Remapped, Dielectric };
    // Plain data, set in full by add(): a Bsdf is built at every hit.
    struct Component {
        Model model;
        Fresnel fresnel;
        bool delta;
        uint8_t frame;              // which normal's frame (0: the shading normal's)
        Vec3 weight;                // multiplies f
        float select;               // relative sampling weight
        float ax, ay;               // GGX alphas along the (rotated) tangent and bitangent;
                                    // Sheen: its transform's a and b
        float cos_rot, sin_rot;     // the lobe's tangent, turned from the frame's
        Vec3 f0, b;                 // F82: f0 and b; Remapped: the tinted f0; Glass: the
                                    // reflection and transmission tints
        float eta;                  // Remapped, Dielectric, Glass: n_t / n_i seen from wo
        OrenNayar oren_nayar;
    };

  private:
    // Lobes with their own normal (coat, sheen) get a frame of their own.
    static constexpr int kMaxFrames = 3;
    void add_lobe(const Lobe& lobe, Vec3& layer, bool front);
    Component& add(Model model, const Vec3& weight);
    int frame_of(const Lobe& lobe, bool front);
    Vec3 eval_component(const Component& c, const Vec3& wi, bool reflect, float& pdf) const;
    static int ray_flags(Model model, bool reflect);
    static ScatterType scatter_type(Model model, bool reflect);
    static int closure_flag(Model model);
    // eval(), but for component `sampled` (a direction sample() drew from it) the bump
    // shadowing term as Cycles applies it to a sampled direction.
    Vec3 eval_mixture(const Vec3& wi_world, float& pdf, int sampled,
                      int visible = kWorldVisibleAll) const;

    // In unions, so that the arrays are not zeroed at every hit: only num_frames_ are set.
    union { Frame frames_[kMaxFrames]; };
    union { Vec3 wo_[kMaxFrames]; };  // wo in each frame
    int num_frames_ = 1;
    int frame_ = 0;        // the frame of the lobe being added
    Vec3 ng_;
    Vec3 wo_world_;
    union { Vec3 smooth_normal_; };  // the smooth normal, facing wo, when one was given
    bool has_smooth_normal_ = false;
    bool bumped_[kMaxFrames] = {false, false, false};  // a frame's normal is not smooth_
    bool anisotropic_frame_ = false;
    // In a union, so that the array is not constructed: a Bsdf is built at every hit and
    // sets only the components its material has (add() fills each in full).
    union { Component comps_[kMaxComponents]; };
    int num_ = 0;
    float total_select_ = 0;
    bool smooth_;
};

}  // namespace tempera
