// One BSDF lobe, as the core evaluates it: the material's lobes at a hit (evaluated by its
// program, or once at build time for a constant material).
#pragma once
#include "math.h"

namespace tempera {

// The lobe kinds of Blender's BSDF nodes. Sheen and Coat are layers: they scale every lobe
// listed after them in the same material by the light they leave (Cycles' closure layering).
enum class LobeKind : int {
    Diffuse = 0, Glossy = 1, Glass = 2, Metal = 3, Plastic = 4, Sheen = 5, Coat = 6,
    Translucent = 7, Transparent = 8,
};
constexpr int kNumLobeKinds = 9;

struct Lobe {
    LobeKind kind;
    Vec3 color;          // albedo, specular colour or tint, times the mix weight
    float alpha;         // GGX alpha = roughness^2; below kDeltaAlpha the lobe is a mirror
    float ior;
    Vec3 tint;           // metal: F82 tint; plastic: specular tint
    float specular;      // plastic: Fresnel scale (2 x Specular IOR Level)
    float weight = 1;    // the mix weight in color, for the terms that are not linear in it
    // Glossy BSDF convention: alpha_x = alpha (1 - a), alpha_y = alpha / (1 - a) for a > 0,
    // alpha_x = alpha / (1 + a), alpha_y = alpha (1 + a) for a < 0; |a| <= 0.99.
    float anisotropy = 0;
    float rotation = 0;  // of the tangent around the normal, in turns
    bool multiscatter = false;  // multiple-scattering GGX energy compensation
    float roughness = 0; // diffuse, translucent: Oren-Nayar sigma; sheen: its roughness
    float diffuse_roughness = 0;  // plastic: Oren-Nayar sigma of its diffuse base
    // A lobe with its own normal (a coat's Coat Normal, a sheen over such a coat), in the
    // hit's own orientation like the shading normal; the others use the shading normal.
    bool own_normal = false;
    Vec3 normal{0.f, 0.f, 1.f};
    // The BSDF node the lobe comes from: a layer (coat, sheen) covers only the lobes of its
    // own node, not those another node adds beside it in a Mix or Add shader.
    int group = 0;
    float select_weight; // how often sampling picks this lobe, before the per-hit albedo
};
constexpr float kDeltaAlpha = 1e-4f;
// A material's lobes, expanded per hit into at most this many BSDF components.
constexpr int kMaxComponents = 24;

// A lobe next-event estimation can use: one that is not a mirror or a pass-through.
inline bool is_smooth(const Lobe& lobe) {
    switch (lobe.kind) {
        case LobeKind::Diffuse: case LobeKind::Plastic: case LobeKind::Sheen:
        case LobeKind::Translucent:
            return true;
        case LobeKind::Transparent:
            return false;
        default:
            return lobe.alpha >= kDeltaAlpha;
    }
}

// How many BSDF components a lobe becomes at a hit (a plastic is a specular and a diffuse).
inline int num_components(LobeKind kind) { return kind == LobeKind::Plastic ? 2 : 1; }

}  // namespace tempera
