// One BSDF lobe, as the core evaluates it: the material's lobes at a hit, evaluated (by its
// program, or once at build time for a constant material).
#pragma once
#include "math.h"

namespace tempera {

// Layers (Coat, Sheen) scale every lobe listed after them in the same material by their
// albedo, so a material lists its lobes top to bottom. Kinds the BSDF does not evaluate yet
// get no sampling weight: they are carried, and ignored.
enum class LobeKind : int {
    Diffuse = 0, Glossy = 1, Glass = 2, Metal = 3, Plastic = 4,
    Sheen = 5, Coat = 6, Translucent = 7, Transparent = 8,
};

struct Lobe {
    LobeKind kind;
    Vec3 color;          // albedo or specular colour, times the mix weight
    float alpha;         // GGX alpha = roughness^2; below kDeltaAlpha the lobe is a mirror
    float ior;
    Vec3 tint;           // metal: F82 tint; plastic: specular tint
    float specular;      // plastic: Fresnel scale
    float roughness = 0; // Blender roughness (diffuse: Oren-Nayar; sheen)
    float anisotropy = 0, rotation = 0;
    bool multiscatter = false;  // Multiscatter GGX energy compensation
    float select_weight; // how often sampling picks this lobe
};
constexpr float kDeltaAlpha = 1e-4f;

inline bool is_smooth(const Lobe& lobe) {
    return lobe.kind == LobeKind::Diffuse || lobe.kind == LobeKind::Plastic ||
           ((lobe.kind == LobeKind::Glossy || lobe.kind == LobeKind::Metal ||
             lobe.kind == LobeKind::Glass) && lobe.alpha >= kDeltaAlpha);
}

}  // namespace tempera
