#include "bsdf.h"

#include "albedo_tables.h"
#include "bump_correction.h"
#include "lobes/sheen.h"
#include "microfacet.h"

namespace tempera {

namespace {

using Component = Bsdf::Component;
using Model = Bsdf::Model;

inline Vec3 cosine_hemisphere(float u1, float u2) {
    float r = std::sqrt(u1), phi = 2.f * kPi * u2;
    return {r * std::cos(phi), r * std::sin(phi), safe_sqrt(1.f - u1)};
}
inline float average(const Vec3& v) { return (v.x + v.y + v.z) * (1.f / 3.f); }
inline Vec3 saturate(const Vec3& v) { return {clamp01(v.x), clamp01(v.y), clamp01(v.z)}; }
inline Vec3 min1(const Vec3& v) { return {std::min(v.x, 1.f), std::min(v.y, 1.f), std::min(v.z, 1.f)}; }
inline bool is_white(const Vec3& v) { return v.x == 1.f && v.y == 1.f && v.z == 1.f; }

// A vector in the frame of a component whose tangent is turned from the shading frame's.
inline Vec3 to_lobe(const Component& c, const Vec3& v) {
    return {c.cos_rot * v.x + c.sin_rot * v.y, c.cos_rot * v.y - c.sin_rot * v.x, v.z};
}
inline Vec3 from_lobe(const Component& c, const Vec3& v) {
    return {c.cos_rot * v.x - c.sin_rot * v.y, c.sin_rot * v.x + c.cos_rot * v.y, v.z};
}

inline Vec3 fresnel(const Component& c, float cos_oh) {
    switch (c.fresnel) {
        case Bsdf::Fresnel::F82: return fresnel_f82(cos_oh, c.f0, c.b);
        case Bsdf::Fresnel::Remapped:
            return mix(c.f0, Vec3(1.f), dielectric_remap(fresnel_dielectric(cos_oh, c.eta), c.eta));
        case Bsdf::Fresnel::Dielectric: return Vec3(fresnel_dielectric(cos_oh, c.eta));
        case Bsdf::Fresnel::One: break;
    }
    return Vec3(1.f);
}

// Multiple-scattering energy compensation as Cycles applies it (after Kulla and Conty 2017):
// 1 / E(wo) makes a white lobe reflect all it receives; with a coloured Fresnel whose
// cosine-weighted average is Fss, each further bounce inside the microsurface takes Fss once
// more. The factor multiplies f; E times it is what Cycles calls the darkening.
Vec3 energy_factor(float E, float E_average, const Vec3& Fss_in) {
    float missing = (1.f - E) / std::max(E, 1e-4f);
    if (is_white(Fss_in)) return Vec3(1.f + missing);
    // A colour above 1 (Cycles allows it) would make the series below diverge.
    Vec3 Fss = saturate(Fss_in);
    Vec3 Fms = Fss * E_average / (Vec3(1.f) - Fss * (1.f - E_average));
    return Vec3(1.f) + Fms * missing;
}

// Reflection by a GGX component. Both wo.z, wi.z > 0.
Vec3 eval_reflection(const Component& c, const Vec3& wo_frame, const Vec3& wi_frame, float& pdf) {
    Vec3 wo = to_lobe(c, wo_frame), wi = to_lobe(c, wi_frame);
    Vec3 h = normalize(wo + wi);
    GGX ggx(c.ax, c.ay);
    float cos_oh = dot(wo, h);
    if (cos_oh <= 0.f) { pdf = 0.f; return Vec3(0.f); }
    pdf = ggx.pdf_visible(wo, h) / (4.f * cos_oh);
    return fresnel(c, cos_oh) * (ggx.D(h) * ggx.G2(wo, wi) / (4.f * wo.z * wi.z));
}

// A rough dielectric (Walter et al. 2007). eta = n_t / n_i seen from wo. No 1/eta^2
// radiance scaling: it cancels on every path that enters and leaves a closed object.
float eval_rough_glass(float alpha, float eta, const Vec3& wo, const Vec3& wi, float& pdf) {
    GGX ggx(alpha);
    pdf = 0.f;
    if (wi.z > 0.f) {
        Vec3 h = normalize(wo + wi);
        float cos_oh = dot(wo, h);
        if (cos_oh <= 0.f) return 0.f;
        float F = fresnel_dielectric(cos_oh, eta);
        pdf = F * ggx.pdf_visible(wo, h) / (4.f * cos_oh);
        return F * ggx.D(h) * ggx.G2(wo, wi) / (4.f * wo.z * wi.z);
    }
    Vec3 h = wo + wi * eta;
    float hl = length(h);
    if (!(hl > 0.f)) return 0.f;
    h = h / hl;
    if (h.z < 0.f) h = -h;
    float cos_oh = dot(wo, h), cos_ih = dot(wi, h);
    if (cos_oh <= 0.f || cos_ih >= 0.f) return 0.f;
    float F = fresnel_dielectric(cos_oh, eta);
    float denom = cos_oh + eta * cos_ih;
    float jacobian = eta * eta * std::fabs(cos_ih) / (denom * denom);
    pdf = (1.f - F) * ggx.pdf_visible(wo, h) * jacobian;
    return (1.f - F) * ggx.D(h) * ggx.G2(wo, wi) * std::fabs(cos_oh) * jacobian /
           (wo.z * std::fabs(wi.z));
}

}  // namespace

Bsdf::Bsdf(const Lobe* lobes, int num_lobes, const Vec3& ns_in, const Vec3& ng, const Vec3& wo,
           const Vec3* tangent, const Vec3* smooth) {
    bool front = dot(wo, ng) >= 0.f;
    ng_ = front ? ng : -ng;
    Vec3 ns = front ? ns_in : -ns_in;
    // A shading normal facing away from wo would make the local frame meaningless.
    if (dot(ns, wo) <= 0.f) ns = ng_;
    Frame& frame = frames_[0];
    frame = Frame(ns);
    if (tangent) {
        Vec3 t = *tangent - ns * dot(*tangent, ns);
        float len = length(t);
        if (len > 1e-6f && std::isfinite(len)) {
            frame.s = t / len;
            frame.t = cross(ns, frame.s);
            anisotropic_frame_ = true;
        }
    }
    wo_world_ = wo;
    if (smooth) {
        smooth_normal_ = front ? *smooth : -*smooth;
        has_smooth_normal_ = true;
        bumped_[0] = !(ns_in.x == smooth->x && ns_in.y == smooth->y && ns_in.z == smooth->z);
    }
    wo_[0] = frame.to_local(wo);
    wo_[0].z = std::max(wo_[0].z, 1e-7f);
    smooth_ = false;
    Vec3 layer(1.f);  // what the layers above (coat, sheen) leave to the next lobe
    for (int i = 0; i < num_lobes; ++i) {
        if (i > 0 && lobes[i].group != lobes[i - 1].group) layer = Vec3(1.f);
        smooth_ |= is_smooth(lobes[i]);
        frame_ = frame_of(lobes[i], front);
        add_lobe(lobes[i], layer, front);
    }
    for (int i = 0; i < num_; ++i) total_select_ += comps_[i].select;
}

int Bsdf::frame_of(const Lobe& l, bool front) {
    if (!l.own_normal) return 0;
    Vec3 n = front ? l.normal : -l.normal;
    if (dot(n, wo_world_) <= 0.f) n = ng_;  // as for the shading normal
    if (dot(n, frames_[0].n) > 1.f - 1e-7f) return 0;
    for (int k = 1; k < num_frames_; ++k)
        if (dot(n, frames_[k].n) > 1.f - 1e-7f) return k;
    if (num_frames_ == kMaxFrames) return 0;
    int k = num_frames_++;
    frames_[k] = Frame(n);
    bumped_[k] = has_smooth_normal_;  // its own normal is not the smooth one
    wo_[k] = frames_[k].to_local(wo_world_);
    wo_[k].z = std::max(wo_[k].z, 1e-7f);
    return k;
}

Component& Bsdf::add(Model model, const Vec3& weight) {
    Component& c = comps_[num_++];
    c.model = model;
    c.fresnel = Fresnel::One;
    c.delta = model == Model::Transparent;
    c.frame = uint8_t(frame_);
    c.weight = weight;
    c.select = average(weight);
    c.ax = c.ay = 0.f;
    c.cos_rot = 1.f;
    c.sin_rot = 0.f;
    c.f0 = c.b = Vec3(0.f);
    c.eta = 1.f;
    return c;
}

void Bsdf::add_lobe(const Lobe& l, Vec3& layer, bool front) {
    const Vec3 raw = l.color / l.weight;  // the colour before the mix weight
    const Vec3& wo = wo_[frame_];
    const float mu = wo.z;
    // GGX alphas: Cycles' Glossy BSDF convention for anisotropy, isotropic without a tangent.
    auto setup_ggx = [&](Component& c, bool may_be_anisotropic) {
        c.ax = c.ay = l.alpha;
        float a = l.anisotropy;
        if (may_be_anisotropic && anisotropic_frame_ && std::fabs(a) > 1e-4f) {
            c.ax = clamp01(a > 0.f ? l.alpha * (1.f - a) : l.alpha / (1.f + a));
            c.ay = clamp01(a > 0.f ? l.alpha / (1.f - a) : l.alpha * (1.f + a));
            c.cos_rot = std::cos(2.f * kPi * l.rotation);
            c.sin_rot = std::sin(2.f * kPi * l.rotation);
        }
        c.delta = c.ax * c.ay < kDeltaAlpha * kDeltaAlpha;
    };
    auto rough_of = [](const Component& c) { return std::sqrt(std::sqrt(c.ax * c.ay)); };
    // Compensates a reflection component; returns its darkening (see energy_factor).
    auto compensate_reflection = [&](Component& c, const Vec3& Fss) {
        float rough = rough_of(c);
        float E = albedo::ggx_E(rough, mu);
        Vec3 factor = energy_factor(E, albedo::ggx_E_average(rough), Fss);
        c.weight *= factor;
        return factor * E;
    };
    auto diffuse = [&](const Vec3& weight, float sigma) {
        if (sigma < 1e-5f) { add(Model::Lambert, weight); return; }
        add(Model::OrenNayar, weight).oren_nayar = OrenNayar(raw, sigma, mu);
    };

    switch (l.kind) {
        case LobeKind::Diffuse:
            diffuse(l.color * layer, l.roughness);
            break;
        case LobeKind::Translucent:
            add(Model::Translucent, l.color * layer);
            break;
        case LobeKind::Transparent:
            add(Model::Transparent, l.color * layer);
            break;
        case LobeKind::Glossy: {  // no Fresnel: the colour weights the lobe
            Component& c = add(Model::Reflection, l.color * layer);
            setup_ggx(c, true);
            if (l.multiscatter) compensate_reflection(c, raw);
            break;
        }
        case LobeKind::Metal: {
            Component& c = add(Model::Reflection, layer * l.weight);
            setup_ggx(c, true);
            c.fresnel = Fresnel::F82;
            c.f0 = saturate(raw);
            Vec3 tint = saturate(l.tint);
            c.b = is_white(tint) ? Vec3(0.f) : f82_tint_b(c.f0, tint);
            if (l.multiscatter) compensate_reflection(c, fresnel_f82_average(c.f0, c.b));
            c.select = std::max(average(c.weight * fresnel_f82(mu, c.f0, c.b)), 1e-3f * c.select);
            break;
        }
        case LobeKind::Glass: {  // reflection tinted by l.tint, transmission by l.color
            Component& c = add(Model::Glass, layer * l.weight);
            setup_ggx(c, false);
            c.eta = front ? l.ior : 1.f / l.ior;
            c.f0 = l.tint;
            c.b = raw;
            float F = fresnel_dielectric(mu, c.eta);
            c.select = average(c.weight * (c.f0 * F + c.b * (1.f - F)));
            c.select = std::max(c.select, 1e-3f * average(c.weight));
            if (l.multiscatter && !c.delta) {
                // Cycles: the transmission tint stands for the lobe's colour.
                float rough = rough_of(c);
                c.weight *= energy_factor(albedo::glass_E(rough, mu, c.eta),
                                          albedo::glass_E_average(rough, c.eta), c.b);
            }
            break;
        }
        case LobeKind::Plastic: {
            // The Principled BSDF's dielectric base: a GGX specular layer whose Fresnel is the
            // real curve of the IOR, rescaled by Specular IOR Level and tinted at normal
            // incidence, over a diffuse base that receives what the layer does not reflect.
            float f0 = f0_from_ior(l.ior), eta = l.ior;
            if (l.specular != 1.f) {
                f0 *= l.specular;
                eta = ior_from_f0(f0);
                if (l.ior < 1.f) eta = 1.f / eta;
            }
            Vec3 below(1.f);
            if (eta != 1.f) {
                Component& c = add(Model::Reflection, layer * l.weight);
                setup_ggx(c, true);
                c.fresnel = Fresnel::Remapped;
                c.f0 = saturate(l.tint * f0);
                c.eta = eta;
                Vec3 darkening(1.f);
                if (l.multiscatter) {
                    float s = dielectric_remap(fresnel_dielectric_average(eta), eta);
                    darkening = compensate_reflection(c, mix(c.f0, Vec3(1.f), s));
                }
                Vec3 albedo = darkening * mix(c.f0, Vec3(1.f), albedo::dielectric_s(rough_of(c), mu, eta));
                c.select = std::max(average(layer * l.weight * albedo), 1e-3f * c.select);
                below = Vec3(clamp01(1.f - max_component(albedo)));
            }
            diffuse(l.color * layer * below, l.diffuse_roughness);
            break;
        }
        case LobeKind::Coat: {
            // A clear dielectric layer (always energy-compensated, as Cycles does), whose tint
            // absorbs along the path through a coat of unit thickness: tint^(1 / cos_t).
            float ior = std::max(l.ior, 1.f);
            Component& c = add(Model::Reflection, layer * l.weight);
            setup_ggx(c, false);
            c.fresnel = Fresnel::Dielectric;
            c.eta = ior;
            Vec3 darkening = compensate_reflection(c, Vec3(fresnel_dielectric_average(ior)));
            float F = ior > 1.f ? f0_from_ior(ior) + (1.f - f0_from_ior(ior)) *
                                                     albedo::dielectric_s(rough_of(c), mu, ior)
                                : 0.f;
            Vec3 albedo = darkening * F;
            c.select = std::max(average(layer * l.weight * albedo), 1e-3f * c.select);
            layer *= Vec3(clamp01(1.f - l.weight * max_component(albedo)));
            if (!is_white(raw)) {
                float cos_t = safe_sqrt(1.f - (1.f - mu * mu) / (ior * ior));
                float depth = 1.f / std::max(cos_t, 1e-4f);
                Vec3 through(std::pow(std::max(raw.x, 0.f), depth), std::pow(std::max(raw.y, 0.f), depth),
                             std::pow(std::max(raw.z, 0.f), depth));
                layer *= mix(Vec3(1.f), through, std::min(l.weight, 1.f));
            }
            break;
        }
        case LobeKind::Sheen: {
            // The top layer of Cycles' Principled BSDF (and the Sheen BSDF alone): the lobes
            // below get what its albedo leaves, 1 - max(weight x tint x albedo).
            SheenLtc ltc(mu, l.roughness);
            if (!ltc.valid()) break;
            Component& c = add(Model::Sheen, l.color * layer * ltc.albedo);
            c.ax = ltc.a;
            c.ay = ltc.b;
            float txy = std::sqrt(wo.x * wo.x + wo.y * wo.y);
            if (txy > 1e-7f) {  // the lobe's x axis: wo's tangent direction
                c.cos_rot = wo.x / txy;
                c.sin_rot = wo.y / txy;
            }
            layer *= Vec3(clamp01(1.f - max_component(l.color * ltc.albedo)));
            break;
        }
    }
}

Vec3 Bsdf::eval_component(const Component& c, const Vec3& wi, bool reflect, float& pdf) const {
    pdf = 0.f;
    const Vec3& wo = wo_[c.frame];
    switch (c.model) {
        case Model::Lambert:
        case Model::OrenNayar:
            if (!reflect || wi.z <= 0.f) return Vec3(0.f);
            pdf = wi.z * kInvPi;
            return c.model == Model::Lambert ? Vec3(kInvPi) : c.oren_nayar.f(wo, wi);
        case Model::Translucent:
            if (reflect || wi.z >= 0.f) return Vec3(0.f);
            pdf = -wi.z * kInvPi;
            return Vec3(kInvPi);
        case Model::Reflection:
            if (!reflect || wi.z <= 0.f) return Vec3(0.f);
            return eval_reflection(c, wo, wi, pdf);
        case Model::Glass:
            if (reflect != (wi.z > 0.f)) return Vec3(0.f);
            return (reflect ? c.f0 : c.b) * eval_rough_glass(c.ax, c.eta, wo, wi, pdf);
        case Model::Sheen: {
            if (!reflect || wi.z <= 0.f) return Vec3(0.f);
            SheenLtc ltc;
            ltc.a = c.ax;
            ltc.b = c.ay;
            pdf = ltc.eval_cos(to_lobe(c, wi));
            return Vec3(pdf / wi.z);
        }
        case Model::Transparent:
            break;
    }
    return Vec3(0.f);
}

int Bsdf::ray_flags(Model model, bool reflect) {
    switch (model) {
        case Model::Lambert:
        case Model::OrenNayar:
        case Model::Sheen: return kWorldVisibleDiffuse;   // Cycles labels sheen diffuse
        case Model::Translucent: return kWorldVisibleDiffuse | kWorldVisibleTransmission;
        case Model::Reflection: return kWorldVisibleGlossy;
        case Model::Glass: return reflect ? kWorldVisibleGlossy : kWorldVisibleTransmission;
        case Model::Transparent: return 0;
    }
    return 0;
}

// Cycles' bounce types (its per-type limits, per-object ray visibility): translucency
// counts as transmission, a pass-through as transparent, sheen as diffuse (Cycles' label),
// every specular or glossy reflection as glossy.
ScatterType Bsdf::scatter_type(Model model, bool reflect) {
    switch (model) {
        case Model::Lambert:
        case Model::OrenNayar:
        case Model::Sheen: return ScatterType::Diffuse;
        case Model::Translucent: return ScatterType::Transmission;
        case Model::Reflection: return ScatterType::Glossy;
        case Model::Glass: return reflect ? ScatterType::Glossy : ScatterType::Transmission;
        case Model::Transparent: return ScatterType::Transparent;
    }
    return ScatterType::Diffuse;
}

int Bsdf::closure_flag(Model model) {
    switch (model) {
        case Model::Lambert:
        case Model::OrenNayar:
        case Model::Sheen:
        case Model::Translucent: return kWorldVisibleDiffuse;
        case Model::Reflection: return kWorldVisibleGlossy;
        // Cycles' glass closures lie outside both its glossy and its transmission ranges,
        // so no ray visibility excludes them (measured: excluding them leaves Tempera 3%
        // darker than Cycles with the world hidden from transmission).
        case Model::Glass:
        case Model::Transparent: return kWorldVisibleAll;
    }
    return kWorldVisibleAll;
}

Vec3 Bsdf::eval(const Vec3& wi_world, float& pdf, int visible) const {
    return eval_mixture(wi_world, pdf, -1, visible);
}

Vec3 Bsdf::eval_mixture(const Vec3& wi_world, float& pdf, int sampled, int visible) const {
    pdf = 0.f;
    if (!(total_select_ > 0.f)) return Vec3(0.f);
    Vec3 wi[kMaxFrames];
    for (int k = 0; k < num_frames_; ++k) wi[k] = frames_[k].to_local(wi_world);
    bool reflect = dot(wi_world, ng_) > 0.f;
    Vec3 f(0.f);
    for (int i = 0; i < num_; ++i) {
        const Component& c = comps_[i];
        if (c.delta) continue;
        float p;
        Vec3 value = eval_component(c, wi[c.frame], reflect, p);
        if (p > 0.f && bumped_[c.frame]) {
            bool diffuse = c.model == Model::Lambert || c.model == Model::OrenNayar ||
                           c.model == Model::Translucent || c.model == Model::Sheen;
            // Cycles tests the side in evaluation, and in sampling for diffuse lobes only.
            float term = i == sampled && !diffuse
                             ? 1.f
                             : bump_shadowing(smooth_normal_, frames_[c.frame].n, wi_world, diffuse);
            if (term == 0.f) continue;  // Cycles drops its eval and its pdf
            value *= term;
        }
        if (p > 0.f) {
            // f multiplies the shading normal's cosine; a lobe with its own normal has its.
            if (c.frame != 0)
                value *= std::fabs(wi[c.frame].z) / std::max(std::fabs(wi[0].z), 1e-7f);
            if (visible & closure_flag(c.model)) f += c.weight * value;
            pdf += c.select * p;
        }
    }
    pdf /= total_select_;
    return f;
}

bool Bsdf::sample(float u_lobe, float u1, float u2, BsdfSample& out) const {
    if (!(total_select_ > 0.f)) return false;
    // Pick a component, then reuse the leftover of u_lobe for choices inside it.
    float target = u_lobe * total_select_;
    int chosen = num_ - 1;
    float before = 0.f;
    for (int i = 0; i < num_; ++i) {
        if (target < before + comps_[i].select || i == num_ - 1) { chosen = i; break; }
        before += comps_[i].select;
    }
    const Component& c = comps_[chosen];
    float p_lobe = c.select / total_select_;
    float u_inner = clamp01((target - before) / std::max(c.select, 1e-30f));
    u_inner = std::min(u_inner, kOneMinusEpsilon);
    const Frame& frame = frames_[c.frame];
    const Vec3& wo = wo_[c.frame];
    Vec3 wi;
    switch (c.model) {
        case Model::Lambert:
            wi = cosine_hemisphere(u1, u2);
            if (num_ == 1 && !bumped_[c.frame]) {
                // A lone unbumped Lambert lobe (most constant materials): f |cos| / pdf is
                // its weight, so the eval() below would only recompute it (measured: 40% of
                // sample()).
                Vec3 wi_world = frame.to_world(wi);
                if (!(wi.z > 0.f) || !(dot(wi_world, ng_) > 0.f) || is_black(c.weight)) return false;
                out = {wi_world, c.weight, wi.z * kInvPi, false, kWorldVisibleDiffuse, false,
                       ScatterType::Diffuse};
                return is_finite(out.weight);
            }
            break;
        case Model::OrenNayar:
            wi = cosine_hemisphere(u1, u2);
            break;
        case Model::Translucent:
            wi = cosine_hemisphere(u1, u2);
            wi.z = -wi.z;
            break;
        case Model::Transparent:
            // Straight on: the ray continues as if the surface were not there.
            out = {-wo_world_, c.weight / p_lobe, p_lobe, true, 0, true, ScatterType::Transparent};
            return true;
        case Model::Reflection:
            if (c.delta) {
                wi = Vec3(-wo.x, -wo.y, wo.z);
                out = {frame.to_world(wi), c.weight * fresnel(c, wo.z) / p_lobe, p_lobe, true,
                       kWorldVisibleGlossy, false, ScatterType::Glossy};
                return dot(out.wi, ng_) > 0.f;
            } else {
                Vec3 wo_lobe = to_lobe(c, wo);
                wi = from_lobe(c, reflect(wo_lobe, GGX(c.ax, c.ay).sample_visible(wo_lobe, u1, u2)));
            }
            break;
        case Model::Sheen: {
            SheenLtc ltc;
            ltc.a = c.ax;
            ltc.b = c.ay;
            wi = from_lobe(c, ltc.sample(u1, u2));
            break;
        }
        case Model::Glass: {
            Vec3 h = c.delta ? Vec3(0.f, 0.f, 1.f) : GGX(c.ax).sample_visible(wo, u1, u2);
            float F = fresnel_dielectric(dot(wo, h), c.eta);
            bool reflected = u_inner < F;
            if (reflected) wi = reflect(wo, h);
            else if (!refract(wo, h, c.eta, wi)) return false;
            if (c.delta) {
                out = {frame.to_world(wi), c.weight * (reflected ? c.f0 : c.b) / p_lobe,
                       p_lobe * (reflected ? F : 1.f - F), true,
                       reflected ? kWorldVisibleGlossy : kWorldVisibleTransmission, false,
                       reflected ? ScatterType::Glossy : ScatterType::Transmission};
                return (dot(out.wi, ng_) > 0.f) == reflected;
            }
            // A rough facet can send either branch to the other side of the macro surface;
            // eval() would take such a direction for the other branch, so it is dropped.
            if ((wi.z > 0.f) != reflected) return false;
            break;
        }
    }
    Vec3 wi_world = frame.to_world(wi);
    float pdf;
    Vec3 f = eval_mixture(wi_world, pdf, chosen);
    if (!(pdf > 0.f) || is_black(f)) return false;
    bool reflect = dot(wi_world, ng_) > 0.f;
    out = {wi_world, f * (cos_shading(wi_world) / pdf), pdf, false, ray_flags(c.model, reflect),
           false, scatter_type(c.model, reflect)};
    return is_finite(out.weight);
}

}  // namespace tempera
