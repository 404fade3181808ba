#include "bsdf.h"

#include "microfacet.h"

namespace tempera {

namespace {

inline Vec3 cosine_hemisphere(float u1, float u2) {
    float r = std::sqrt(u1), phi = 2.f * kPi * u2;
    return {r * std::cos(phi), r * std::sin(phi), safe_sqrt(1.f - u1)};
}

// Plastic: a white GGX coat with dielectric Fresnel over a Lambertian base, which receives
// the energy the coat lets through as seen from wo (an albedo-scaling approximation).
inline float coat_fresnel(const Lobe& l, float cos_i) {
    return std::min(1.f, l.specular * fresnel_dielectric(cos_i, l.ior));
}
inline float coat_probability(const Lobe& l, const Vec3& wo) {
    float f = coat_fresnel(l, wo.z);
    float p = f / (f + (1.f - f) * luminance(l.color) + 1e-8f);
    return std::min(std::max(p, 0.05f), 0.95f);
}

inline Vec3 microfacet_fresnel(const Lobe& l, float cos_oh) {
    if (l.kind == LobeKind::Metal) return fresnel_f82(cos_oh, l.color, l.tint);
    if (l.kind == LobeKind::Plastic) return Vec3(coat_fresnel(l, cos_oh));
    return l.color;  // Glossy BSDF: no Fresnel, weighted by its colour
}

// Reflection by a GGX lobe (glossy, metal, or the plastic coat). Both wo.z, wi.z > 0.
inline Vec3 eval_ggx_reflection(const Lobe& l, const Vec3& wo, const Vec3& wi, float& pdf) {
    Vec3 h = normalize(wo + wi);
    GGX ggx{l.alpha};
    float cos_oh = dot(wo, h);
    if (cos_oh <= 0.f) { pdf = 0.f; return Vec3(0.f); }
    pdf = ggx.pdf_visible(wo, h) / (4.f * cos_oh);
    float scale = ggx.D(h) * ggx.G2(wo, wi) / (4.f * wo.z * wi.z);
    return microfacet_fresnel(l, cos_oh) * scale;
}

// A rough dielectric (Walter et al. 2007). eta = n_t / n_i seen from wo. No 1/eta^2
// radiance scaling: it cancels on every path that enters and leaves a closed object.
Vec3 eval_rough_glass(const Lobe& l, float eta, const Vec3& wo, const Vec3& wi, float& pdf) {
    GGX ggx{l.alpha};
    pdf = 0.f;
    if (wi.z > 0.f) {
        Vec3 h = normalize(wo + wi);
        float cos_oh = dot(wo, h);
        if (cos_oh <= 0.f) return Vec3(0.f);
        float F = fresnel_dielectric(cos_oh, eta);
        pdf = F * ggx.pdf_visible(wo, h) / (4.f * cos_oh);
        return l.color * (F * ggx.D(h) * ggx.G2(wo, wi) / (4.f * wo.z * wi.z));
    }
    Vec3 h = wo + wi * eta;
    float hl = length(h);
    if (!(hl > 0.f)) return Vec3(0.f);
    h = h / hl;
    if (h.z < 0.f) h = -h;
    float cos_oh = dot(wo, h), cos_ih = dot(wi, h);
    if (cos_oh <= 0.f || cos_ih >= 0.f) return Vec3(0.f);
    float F = fresnel_dielectric(cos_oh, eta);
    float denom = cos_oh + eta * cos_ih;
    float jacobian = eta * eta * std::fabs(cos_ih) / (denom * denom);
    pdf = (1.f - F) * ggx.pdf_visible(wo, h) * jacobian;
    float value = (1.f - F) * ggx.D(h) * ggx.G2(wo, wi) * std::fabs(cos_oh) * jacobian /
                  (wo.z * std::fabs(wi.z));
    return l.color * value;
}

// One lobe's f and pdf (smooth parts only). reflect tells the geometric side of wi.
Vec3 eval_lobe(const Lobe& l, float eta, const Vec3& wo, const Vec3& wi, bool reflect, float& pdf) {
    pdf = 0.f;
    bool delta = l.alpha < kDeltaAlpha;
    switch (l.kind) {
        case LobeKind::Diffuse:
            if (!reflect || wi.z <= 0.f) return Vec3(0.f);
            pdf = wi.z * kInvPi;
            return l.color * kInvPi;
        case LobeKind::Glossy:
        case LobeKind::Metal:
            if (delta || !reflect || wi.z <= 0.f) return Vec3(0.f);
            return eval_ggx_reflection(l, wo, wi, pdf);
        case LobeKind::Glass:
            if (delta || reflect != (wi.z > 0.f)) return Vec3(0.f);
            return eval_rough_glass(l, eta, wo, wi, pdf);
        case LobeKind::Plastic: {
            if (!reflect || wi.z <= 0.f) return Vec3(0.f);
            float p_coat = coat_probability(l, wo);
            Vec3 f = l.color * (kInvPi * (1.f - coat_fresnel(l, wo.z)));
            pdf = (1.f - p_coat) * wi.z * kInvPi;
            if (!delta) {
                float coat_pdf;
                f += eval_ggx_reflection(l, wo, wi, coat_pdf);
                pdf += p_coat * coat_pdf;
            }
            return f;
        }
        default:  // kinds carried for the layered BSDF, not evaluated yet
            return Vec3(0.f);
    }
    return Vec3(0.f);
}

}  // namespace

Bsdf::Bsdf(const Lobe* lobes, int num_lobes, const Vec3& ns_in, const Vec3& ng, const Vec3& tangent,
           const Vec3& wo) {
    (void)tangent;  // for anisotropic lobes
    bool front = dot(wo, ng) >= 0.f;
    ng_ = front ? ng : -ng;
    Vec3 ns = front ? ns_in : -ns_in;
    // A shading normal facing away from wo would make the local frame meaningless.
    if (dot(ns, wo) <= 0.f) ns = ng_;
    frame_ = Frame(ns);
    wo_ = frame_.to_local(wo);
    wo_.z = std::max(wo_.z, 1e-7f);
    lobes_ = lobes;
    num_lobes_ = num_lobes;
    smooth_ = false;
    for (int i = 0; i < num_lobes_; ++i) {
        total_weight_ += lobes_[i].select_weight;
        smooth_ |= is_smooth(lobes_[i]);
        if (lobes_[i].kind == LobeKind::Glass) eta_ = front ? lobes_[i].ior : 1.f / lobes_[i].ior;
    }
}

Vec3 Bsdf::eval(const Vec3& wi_world, float& pdf) const {
    pdf = 0.f;
    if (!(total_weight_ > 0.f)) return Vec3(0.f);
    Vec3 wi = frame_.to_local(wi_world);
    bool reflect = dot(wi_world, ng_) > 0.f;
    Vec3 f(0.f);
    for (int i = 0; i < num_lobes_; ++i) {
        float lobe_pdf;
        f += eval_lobe(lobes_[i], eta_, wo_, wi, reflect, lobe_pdf);
        pdf += lobes_[i].select_weight * lobe_pdf;
    }
    pdf /= total_weight_;
    return f;
}

bool Bsdf::sample(float u_lobe, float u1, float u2, BsdfSample& out) const {
    if (!(total_weight_ > 0.f)) return false;
    // Pick a lobe, then reuse the leftover of u_lobe for choices inside the lobe.
    float target = u_lobe * total_weight_;
    int chosen = num_lobes_ - 1;
    float before = 0.f;
    for (int i = 0; i < num_lobes_; ++i) {
        if (target < before + lobes_[i].select_weight || i == num_lobes_ - 1) { chosen = i; break; }
        before += lobes_[i].select_weight;
    }
    const Lobe& l = lobes_[chosen];
    float p_lobe = l.select_weight / total_weight_;
    float u_inner = clamp01((target - before) / std::max(l.select_weight, 1e-30f));
    u_inner = std::min(u_inner, kOneMinusEpsilon);
    bool delta = l.alpha < kDeltaAlpha;
    Vec3 wi;
    switch (l.kind) {
        case LobeKind::Diffuse:
            wi = cosine_hemisphere(u1, u2);
            break;
        case LobeKind::Glossy:
        case LobeKind::Metal:
            if (delta) {
                wi = Vec3(-wo_.x, -wo_.y, wo_.z);
                out = {frame_.to_world(wi), microfacet_fresnel(l, wo_.z) / p_lobe, p_lobe, true};
                return dot(out.wi, ng_) > 0.f;
            }
            wi = reflect(wo_, GGX{l.alpha}.sample_visible(wo_, u1, u2));
            break;
        case LobeKind::Glass: {
            Vec3 h = delta ? Vec3(0.f, 0.f, 1.f) : GGX{l.alpha}.sample_visible(wo_, u1, u2);
            float F = fresnel_dielectric(dot(wo_, h), eta_);
            bool reflected = u_inner < F;
            if (reflected) wi = reflect(wo_, h);
            else if (!refract(wo_, h, eta_, wi)) return false;
            if (delta) {
                out = {frame_.to_world(wi), l.color / p_lobe, p_lobe * (reflected ? F : 1.f - F), true};
                bool side_ok = (dot(out.wi, ng_) > 0.f) == reflected;
                return side_ok;
            }
            break;
        }
        case LobeKind::Plastic: {
            float p_coat = coat_probability(l, wo_);
            if (u_inner < p_coat) {
                if (delta) {
                    wi = Vec3(-wo_.x, -wo_.y, wo_.z);
                    out = {frame_.to_world(wi), Vec3(coat_fresnel(l, wo_.z) / (p_lobe * p_coat)),
                           p_lobe * p_coat, true};
                    return dot(out.wi, ng_) > 0.f;
                }
                wi = reflect(wo_, GGX{l.alpha}.sample_visible(wo_, u1, u2));
            } else {
                wi = cosine_hemisphere(u1, u2);
            }
            break;
        }
        default:
            return false;
    }
    Vec3 wi_world = frame_.to_world(wi);
    float pdf;
    Vec3 f = eval(wi_world, pdf);
    if (!(pdf > 0.f) || is_black(f)) return false;
    out = {wi_world, f * (std::fabs(wi.z) / pdf), pdf, false};
    return is_finite(out.weight);
}

}  // namespace tempera
