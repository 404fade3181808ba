// Point<N>: the 1-4 dimensional coordinates the procedural textures work in (Blender's
// textures have 1D, 2D, 3D and 4D variants of the same definitions).
#pragma once
#include <cmath>

namespace tempera::procedural {

template <int N>
struct Point {
    float c[N];
    float operator[](int i) const { return c[i]; }
    float& operator[](int i) { return c[i]; }
};

template <int N, typename F>
Point<N> map(const Point<N>& a, F&& f) {
    Point<N> r;
    for (int i = 0; i < N; ++i) r[i] = f(a[i], i);
    return r;
}
template <int N> Point<N> operator+(const Point<N>& a, const Point<N>& b) { return map(a, [&](float x, int i) { return x + b[i]; }); }
template <int N> Point<N> operator-(const Point<N>& a, const Point<N>& b) { return map(a, [&](float x, int i) { return x - b[i]; }); }
template <int N> Point<N> operator*(const Point<N>& a, float s) { return map(a, [&](float x, int) { return x * s; }); }
template <int N> Point<N> operator/(const Point<N>& a, float s) { return map(a, [&](float x, int) { return x / s; }); }
template <int N> Point<N> floor(const Point<N>& a) { return map(a, [](float x, int) { return std::floor(x); }); }
template <int N> Point<N> splat(float v) { Point<N> r; for (int i = 0; i < N; ++i) r[i] = v; return r; }

template <int N> float dot(const Point<N>& a, const Point<N>& b) {
    float s = 0.f;
    for (int i = 0; i < N; ++i) s += a[i] * b[i];
    return s;
}
template <int N> float length(const Point<N>& a) { return std::sqrt(dot(a, a)); }

// Cycles' mix: a + t (b - a).
inline float mix(float a, float b, float t) { return a + t * (b - a); }
template <int N> Point<N> mix(const Point<N>& a, const Point<N>& b, float t) {
    return map(a, [&](float x, int i) { return mix(x, b[i], t); });
}

}  // namespace tempera::procedural
