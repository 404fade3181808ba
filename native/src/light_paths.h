// Cycles' Light Paths settings that change which paths a render follows and what they add:
// the per-type bounce limits, clamping, Film > Transparent, and per-triangle ray visibility
// and holdout. One record, bound by nanobind (light_path_bindings.cpp), that Python fills
// by name; the defaults change nothing.
#pragma once
#include <cstdint>
#include "math.h"

namespace tempera {

struct LightPaths {
    // Cycles' meaning, as for max_bounces: a limit N allows N + 1 scatterings of that type
    // (Cycles compares a type's count against its limit + 1 after each bounce).
    int diffuse_bounces = 1 << 20;
    int glossy_bounces = 1 << 20;
    int transmission_bounces = 1 << 20;
    int transparent_bounces = 1 << 20;
    // Cycles' Clamp Direct / Indirect: a contribution whose channel sum |r|+|g|+|b| exceeds
    // the limit is scaled down to it (biased); 0 is off. Direct: emission the camera sees,
    // next-event estimation at the first hit and the emission its BSDF ray finds.
    float clamp_direct = 0.f;
    float clamp_indirect = 0.f;
    // Film > Transparent: the world seen by camera rays (through pass-throughs) is held out.
    bool film_transparent = false;
    // Film > Exposure: every path's radiance is scaled by it as it reaches the film (after
    // clamping, as Cycles scales its film).
    float exposure = 1.f;
};

// How a sampled BSDF direction scattered, in Cycles' bounce types.
enum class ScatterType : uint8_t { Diffuse = 0, Glossy = 1, Transmission = 2, Transparent = 3 };

// Per-triangle flags (an optional array, one byte a triangle): the object's ray visibility,
// cleared bits hide it from that ray type, and object holdout.
enum TriangleFlag : uint8_t {
    kTriVisibleCamera = 1, kTriVisibleDiffuse = 2, kTriVisibleGlossy = 4,
    kTriVisibleTransmission = 8, kTriVisibleShadow = 16, kTriHoldout = 32,
    kTriDefault = 31,  // visible to every ray, not held out
};

// Scales a contribution so that its channel sum stays within limit (0: unclamped).
inline Vec3 clamp_contribution(const Vec3& value, float limit) {
    if (!(limit > 0.f)) return value;
    float sum = std::fabs(value.x) + std::fabs(value.y) + std::fabs(value.z);
    return sum > limit ? value * (limit / sum) : value;
}

}  // namespace tempera
