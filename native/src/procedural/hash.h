// The hashes Cycles' procedural textures are built on: Bob Jenkins' lookup3 "final" mix
// of 1-4 32-bit words, and the float-to-float hashes derived from it (Perlin gradients,
// noise seeds, 1D Voronoi); and the PCG hashes of integer lattice cells ("Hash Functions
// for GPU Rendering", JCGT 2020, in Cycles' signed-integer form) that the 2D-4D Voronoi
// texture uses since Blender 4.1. Cycles hashes the bit patterns of float coordinates,
// so 0.0 and -0.0 hash differently, here as there.
#pragma once
#include <array>
#include <cstdint>

#include "../math.h"
#include "point.h"

namespace tempera::procedural {

namespace lookup3 {

constexpr uint32_t rotate(uint32_t x, int k) { return (x << k) | (x >> (32 - k)); }

// lookup3's mix(): the reversible mixing of three words, for keys longer than three.
inline void mix(uint32_t& a, uint32_t& b, uint32_t& c) {
    a -= c; a ^= rotate(c, 4);  c += b;
    b -= a; b ^= rotate(a, 6);  a += c;
    c -= b; c ^= rotate(b, 8);  b += a;
    a -= c; a ^= rotate(c, 16); c += b;
    b -= a; b ^= rotate(a, 19); a += c;
    c -= b; c ^= rotate(b, 4);  b += a;
}

// lookup3's final(): the last avalanche, whose c is the hash.
inline uint32_t finish(uint32_t a, uint32_t b, uint32_t c) {
    c ^= b; c -= rotate(b, 14);
    a ^= c; a -= rotate(c, 11);
    b ^= a; b -= rotate(a, 25);
    c ^= b; c -= rotate(b, 16);
    a ^= c; a -= rotate(c, 4);
    b ^= a; b -= rotate(a, 14);
    c ^= b; c -= rotate(b, 24);
    return c;
}

// The initial value for a key of n words (lookup3's hashword with a zero seed).
constexpr uint32_t start(uint32_t n) { return 0xdeadbeefu + (n << 2) + 13u; }

}  // namespace lookup3

inline uint32_t hash_uint(uint32_t x) {
    uint32_t a = lookup3::start(1), b = a, c = a;
    return lookup3::finish(a + x, b, c);
}
inline uint32_t hash_uint(uint32_t x, uint32_t y) {
    uint32_t a = lookup3::start(2), b = a, c = a;
    return lookup3::finish(a + x, b + y, c);
}
inline uint32_t hash_uint(uint32_t x, uint32_t y, uint32_t z) {
    uint32_t a = lookup3::start(3), b = a, c = a;
    return lookup3::finish(a + x, b + y, c + z);
}
inline uint32_t hash_uint(uint32_t x, uint32_t y, uint32_t z, uint32_t w) {
    uint32_t a = lookup3::start(4) + x, b = lookup3::start(4) + y, c = lookup3::start(4) + z;
    lookup3::mix(a, b, c);
    return lookup3::finish(a + w, b, c);
}

// [0, 2^32 - 1] -> [0, 1], both ends included.
inline float unit_float(uint32_t h) { return float(h) * (1.f / float(0xFFFFFFFFu)); }

// Hashes of float coordinates to [0, 1].
inline float hash_to_float(float x) { return unit_float(hash_uint(float_bits(x))); }
inline float hash_to_float(float x, float y) {
    return unit_float(hash_uint(float_bits(x), float_bits(y)));
}
inline float hash_to_float(float x, float y, float z) {
    return unit_float(hash_uint(float_bits(x), float_bits(y), float_bits(z)));
}
inline float hash_to_float(float x, float y, float z, float w) {
    return unit_float(hash_uint(float_bits(x), float_bits(y), float_bits(z), float_bits(w)));
}

// PCG on signed 32-bit integers with wrapping arithmetic; the shift is arithmetic, as on
// Cycles' int vectors. The result keeps 31 bits.
namespace pcg {

constexpr uint32_t kMultiplier = 1664525u, kIncrement = 1013904223u;
inline uint32_t shift16(uint32_t v) { return uint32_t(int32_t(v) >> 16); }

template <int N>
void hash(uint32_t (&v)[N]) {
    for (int i = 0; i < N; ++i) v[i] = v[i] * kMultiplier + kIncrement;
    auto rounds = [&v] {
        if constexpr (N == 2) {
            v[0] += v[1] * kMultiplier;
            v[1] += v[0] * kMultiplier;
        } else if constexpr (N == 3) {
            v[0] += v[1] * v[2];
            v[1] += v[2] * v[0];
            v[2] += v[0] * v[1];
        } else {
            v[0] += v[1] * v[3];
            v[1] += v[2] * v[0];
            v[2] += v[0] * v[1];
            v[3] += v[1] * v[2];
        }
    };
    rounds();
    for (int i = 0; i < N; ++i) v[i] ^= shift16(v[i]);
    rounds();
    for (int i = 0; i < N; ++i) v[i] &= 0x7FFFFFFFu;
}

}  // namespace pcg

// [0, 2^31 - 1] -> [0, 1].
inline float unit_float31(uint32_t h) { return float(int32_t(h)) * (1.f / float(0x7FFFFFFFu)); }

// An integer cell's N hashed components in [0, 1] (Cycles' hash_intN_to_floatN).
template <int N>
Point<N> hash_cell(const std::array<int, N>& cell) {
    uint32_t v[N];
    for (int i = 0; i < N; ++i) v[i] = uint32_t(cell[i]);
    pcg::hash(v);
    Point<N> r;
    for (int i = 0; i < N; ++i) r[i] = unit_float31(v[i]);
    return r;
}

// An integer cell's colour: 2D cells hash as (x, y, 0), 4D cells keep three components.
template <int N>
Vec3 hash_cell_color(const std::array<int, N>& cell) {
    if constexpr (N == 2) {
        Point<3> p = hash_cell<3>({cell[0], cell[1], 0});
        return {p[0], p[1], p[2]};
    } else {
        Point<N> p = hash_cell<N>(cell);
        return {p[0], p[1], p[2]};
    }
}

// A cell's feature point: N hashed components in [0, 1] (Cycles' hash_floatN_to_floatN).
inline Point<1> hash_to_point(Point<1> k) { return {{hash_to_float(k[0])}}; }
inline Point<2> hash_to_point(Point<2> k) {
    return {{hash_to_float(k[0], k[1]), hash_to_float(k[0], k[1], 1.f)}};
}
inline Point<3> hash_to_point(Point<3> k) {
    return {{hash_to_float(k[0], k[1], k[2]), hash_to_float(k[0], k[1], k[2], 1.f),
             hash_to_float(k[0], k[1], k[2], 2.f)}};
}
inline Point<4> hash_to_point(Point<4> k) {
    return {{hash_to_float(k[0], k[1], k[2], k[3]), hash_to_float(k[3], k[0], k[1], k[2]),
             hash_to_float(k[2], k[3], k[0], k[1]), hash_to_float(k[1], k[2], k[3], k[0])}};
}

// A cell's colour: three hashed components in [0, 1] (Cycles' hash_floatN_to_float3).
inline Vec3 hash_to_color(Point<1> k) {
    return {hash_to_float(k[0]), hash_to_float(k[0], 1.f), hash_to_float(k[0], 2.f)};
}
inline Vec3 hash_to_color(Point<2> k) {
    return {hash_to_float(k[0], k[1]), hash_to_float(k[0], k[1], 1.f), hash_to_float(k[0], k[1], 2.f)};
}
inline Vec3 hash_to_color(Point<3> k) {
    Point<3> p = hash_to_point(k);
    return {p[0], p[1], p[2]};
}
inline Vec3 hash_to_color(Point<4> k) {
    return {hash_to_float(k[0], k[1], k[2], k[3]), hash_to_float(k[2], k[0], k[3], k[1]),
            hash_to_float(k[3], k[2], k[1], k[0])};
}

}  // namespace tempera::procedural
