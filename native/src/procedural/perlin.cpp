#include "perlin.h"

#include <cmath>
#include <cstdint>

#include "hash.h"

namespace tempera::procedural {

namespace {

// 6t^5 - 15t^4 + 10t^3: C2 between lattice cells.
float fade(float t) { return t * t * t * (t * (t * 6.f - 15.f) + 10.f); }

// The lattice cell (as an int) and the position within it.
float floor_fraction(float x, int* cell) {
    float f = std::floor(x);
    *cell = int(f);
    return x - f;
}

float negate_if(float v, int condition) { return condition ? -v : v; }

// Gradient dot offset, the gradient chosen by the hash's low bits.
float gradient(uint32_t hash, float x) {
    int h = int(hash & 15);
    float g = float(1 + (h & 7));
    return negate_if(g, h & 8) * x;
}
float gradient(uint32_t hash, float x, float y) {
    int h = int(hash & 7);
    float u = h < 4 ? x : y;
    float v = 2.f * (h < 4 ? y : x);
    return negate_if(u, h & 1) + negate_if(v, h & 2);
}
float gradient(uint32_t hash, float x, float y, float z) {
    int h = int(hash & 15);
    float u = h < 8 ? x : y;
    float v = h < 4 ? y : ((h == 12 || h == 14) ? x : z);
    return negate_if(u, h & 1) + negate_if(v, h & 2);
}
float gradient(uint32_t hash, float x, float y, float z, float w) {
    int h = int(hash & 31);
    float u = h < 24 ? x : y;
    float v = h < 16 ? y : z;
    float s = h < 8 ? z : w;
    return negate_if(u, h & 1) + negate_if(v, h & 2) + negate_if(s, h & 4);
}

uint32_t u32(int i) { return uint32_t(i); }

}  // namespace

float perlin(Point<1> p) {
    int X;
    float fx = floor_fraction(p[0], &X);
    return mix(gradient(hash_uint(u32(X)), fx), gradient(hash_uint(u32(X + 1)), fx - 1.f), fade(fx));
}

float perlin(Point<2> p) {
    int X, Y;
    float fx = floor_fraction(p[0], &X), fy = floor_fraction(p[1], &Y);
    float u = fade(fx), v = fade(fy);
    auto g = [&](int i, int j) {
        return gradient(hash_uint(u32(X + i), u32(Y + j)), fx - float(i), fy - float(j));
    };
    return mix(mix(g(0, 0), g(1, 0), u), mix(g(0, 1), g(1, 1), u), v);
}

float perlin(Point<3> p) {
    int X, Y, Z;
    float fx = floor_fraction(p[0], &X), fy = floor_fraction(p[1], &Y), fz = floor_fraction(p[2], &Z);
    float u = fade(fx), v = fade(fy), w = fade(fz);
    auto g = [&](int i, int j, int k) {
        return gradient(hash_uint(u32(X + i), u32(Y + j), u32(Z + k)), fx - float(i),
                        fy - float(j), fz - float(k));
    };
    auto layer = [&](int k) { return mix(mix(g(0, 0, k), g(1, 0, k), u), mix(g(0, 1, k), g(1, 1, k), u), v); };
    return mix(layer(0), layer(1), w);
}

float perlin(Point<4> p) {
    int X, Y, Z, W;
    float fx = floor_fraction(p[0], &X), fy = floor_fraction(p[1], &Y);
    float fz = floor_fraction(p[2], &Z), fw = floor_fraction(p[3], &W);
    float u = fade(fx), v = fade(fy), t = fade(fz), s = fade(fw);
    auto g = [&](int i, int j, int k, int l) {
        return gradient(hash_uint(u32(X + i), u32(Y + j), u32(Z + k), u32(W + l)), fx - float(i),
                        fy - float(j), fz - float(k), fw - float(l));
    };
    auto layer = [&](int k, int l) {
        return mix(mix(g(0, 0, k, l), g(1, 0, k, l), u), mix(g(0, 1, k, l), g(1, 1, k, l), u), v);
    };
    return mix(mix(layer(0, 0), layer(1, 0), t), mix(layer(0, 1), layer(1, 1), t), s);
}

}  // namespace tempera::procedural
