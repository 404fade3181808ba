// A material's BSDF at one surface point: the sum of its lobes (diffuse, GGX glossy,
// dielectric glass, F82 metal, and a Fresnel-coated diffuse "plastic" for the Principled
// BSDF's dielectric base). Sampling picks one lobe by its albedo estimate; evaluation sums
// all smooth lobes, so the mixture pdf is exact and MIS works.
#pragma once
#include "math.h"
#include "scene.h"

namespace tempera {

struct BsdfSample {
    Vec3 wi;       // world space
    Vec3 weight;   // f * |cos| / pdf
    float pdf = 0; // solid-angle pdf (the discrete probability for a delta lobe)
    bool delta = false;
};

class Bsdf {
  public:
    // The hit's lobes (the material's constant lobes, or those its program evaluated), the
    // shading normal ns (bumped, if the material bumps) and the geometric normal ng in the
    // triangle's own orientation, the anisotropy tangent, and wo: it points away from the
    // surface, towards where the ray came from.
    Bsdf(const Lobe* lobes, int num_lobes, const Vec3& ns, const Vec3& ng, const Vec3& tangent,
         const Vec3& wo);

    bool has_smooth_lobe() const { return smooth_; }
    // f (without the cosine) and the mixture pdf for a direction wi; smooth lobes only.
    Vec3 eval(const Vec3& wi, float& pdf) const;
    bool sample(float u_lobe, float u1, float u2, BsdfSample& out) const;
    // The shading cosine |wi . ns| that multiplies f.
    float cos_shading(const Vec3& wi) const { return std::fabs(dot(wi, frame_.n)); }
    // The geometric normal turned to the side of wo.
    const Vec3& facing_normal() const { return ng_; }

  private:
    Frame frame_;
    Vec3 ng_;
    Vec3 wo_;            // local
    float eta_ = 1.5f;   // n_transmitted / n_incident for glass lobes, from the side of wo
    const Lobe* lobes_;
    int num_lobes_;
    float total_weight_ = 0;
    bool smooth_;
};

}  // namespace tempera
