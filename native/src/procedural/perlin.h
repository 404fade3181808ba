// Cycles' Perlin noise in 1-4 dimensions: the improved fade curve, gradients picked by the
// lookup3 hash of the lattice point, and the per-dimension scales that map it to about
// [-1, 1]. snoise is signed, noise is remapped to [0, 1].
#pragma once
#include "point.h"

namespace tempera::procedural {

float perlin(Point<1> p);
float perlin(Point<2> p);
float perlin(Point<3> p);
float perlin(Point<4> p);

// Signed noise. Coordinates wrap every 100000 on each axis, as in Cycles, where float
// precision would otherwise break the lattice.
template <int N>
float snoise(Point<N> p) {
    // Experimental scales (from OSL, as Cycles uses them) to a range of about [-1, 1].
    constexpr float kScale[5] = {0.f, 0.2500f, 0.6616f, 0.9820f, 0.8344f};
    for (int i = 0; i < N; ++i) p[i] = std::fmod(p[i], 100000.f);
    return kScale[N] * perlin(p);
}

template <int N>
float noise(Point<N> p) { return 0.5f * snoise(p) + 0.5f; }

}  // namespace tempera::procedural
