#include "voronoi_texture.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "hash.h"
#include "point.h"

namespace tempera::procedural {

namespace {

// The parameters after Cycles' clamps, with the normalising distance.
struct Settings {
    VoronoiFeature feature;
    VoronoiMetric metric;
    bool normalize;
    float detail, roughness, lacunarity, smoothness, exponent, randomness, max_distance;
};

template <int N>
float metric_distance(const Point<N>& a, const Point<N>& b, const Settings& s) {
    if constexpr (N == 1) {
        return std::fabs(b[0] - a[0]);     // every metric is the same on a line
    } else {
        Point<N> d = map(a, [&](float x, int i) { return std::fabs(x - b[i]); });
        switch (s.metric) {
            case VoronoiMetric::Euclidean: return length(a - b);
            case VoronoiMetric::Manhattan: {
                float sum = 0.f;
                for (int i = 0; i < N; ++i) sum += d[i];
                return sum;
            }
            case VoronoiMetric::Chebychev: {
                float m = d[0];
                for (int i = 1; i < N; ++i) m = std::max(m, d[i]);
                return m;
            }
            case VoronoiMetric::Minkowski: {
                float sum = 0.f;
                for (int i = 0; i < N; ++i) sum += std::pow(d[i], s.exponent);
                return std::pow(sum, 1.f / s.exponent);
            }
        }
        return 0.f;
    }
}

// Calls f(offset) for every cell offset in [-r, r]^N, the first axis fastest (Cycles'
// loop order, which decides ties).
template <int N, typename F>
void for_each_neighbour(int r, F&& f) {
    int count = 1;
    for (int i = 0; i < N; ++i) count *= 2 * r + 1;
    for (int n = 0; n < count; ++n) {
        Point<N> offset;
        int rest = n;
        for (int i = 0; i < N; ++i) {
            offset[i] = float(rest % (2 * r + 1) - r);
            rest /= 2 * r + 1;
        }
        f(offset);
    }
}

// The hash of a neighbour cell: 1D cells hash their float coordinate (lookup3), 2D-4D
// cells their integer indices (PCG), as Cycles does since Blender 4.1.
template <int N>
std::array<int, N> cell_index(const Point<N>& cell, const Point<N>& offset) {
    std::array<int, N> index;
    for (int i = 0; i < N; ++i) index[i] = int(cell[i]) + int(offset[i]);
    return index;
}

template <int N>
Point<N> cell_hash(const Point<N>& cell, const Point<N>& offset) {
    if constexpr (N == 1) return hash_to_point(cell + offset);
    else return hash_cell<N>(cell_index(cell, offset));
}

template <int N>
Vec3 cell_color(const Point<N>& cell, const Point<N>& offset) {
    if constexpr (N == 1) return hash_to_color(cell + offset);
    else return hash_cell_color<N>(cell_index(cell, offset));
}

template <int N>
Point<N> feature_point(const Point<N>& cell, const Point<N>& offset, const Settings& s) {
    return offset + cell_hash(cell, offset) * s.randomness;
}

struct Octave {
    float distance = 0.f;
    Vec3 color;
    Point<4> position{{0.f, 0.f, 0.f, 0.f}};
};

// The output position of an N-dimensional point: (x, y, z, w); 1D points are w alone.
template <int N>
Point<4> as_position(const Point<N>& p) {
    if constexpr (N == 1) return {{0.f, 0.f, 0.f, p[0]}};
    Point<4> r{{0.f, 0.f, 0.f, 0.f}};
    for (int i = 0; i < N; ++i) r[i] = p[i];
    return r;
}

template <int N>
Octave f1(const Settings& s, const Point<N>& coord) {
    Point<N> cell = floor(coord), local = coord - cell;
    float best = 8.f;
    Point<N> best_offset = splat<N>(0.f), best_point = splat<N>(0.f);
    for_each_neighbour<N>(1, [&](const Point<N>& offset) {
        Point<N> point = feature_point(cell, offset, s);
        float d = metric_distance(point, local, s);
        if (d < best) best = d, best_offset = offset, best_point = point;
    });
    return {best, cell_color(cell, best_offset), as_position(best_point + cell)};
}

template <int N>
Octave f2(const Settings& s, const Point<N>& coord) {
    Point<N> cell = floor(coord), local = coord - cell;
    float d1 = 8.f, d2 = 8.f;
    Point<N> offset1 = splat<N>(0.f), point1 = splat<N>(0.f);
    Point<N> offset2 = splat<N>(0.f), point2 = splat<N>(0.f);
    for_each_neighbour<N>(1, [&](const Point<N>& offset) {
        Point<N> point = feature_point(cell, offset, s);
        float d = metric_distance(point, local, s);
        if (d < d1) {
            d2 = d1, offset2 = offset1, point2 = point1;
            d1 = d, offset1 = offset, point1 = point;
        } else if (d < d2) {
            d2 = d, offset2 = offset, point2 = point;
        }
    });
    return {d2, cell_color(cell, offset2), as_position(point2 + cell)};
}

float smoothstep01(float x) {
    if (x < 0.f) return 0.f;
    if (x >= 1.f) return 1.f;
    return (3.f - 2.f * x) * (x * x);
}

template <int N>
Octave smooth_f1(const Settings& s, const Point<N>& coord) {
    Point<N> cell = floor(coord), local = coord - cell;
    float distance = 8.f;
    Vec3 color(0.f);
    Point<N> position = splat<N>(0.f);
    // A smooth minimum over a 5^N window: each point pulls the result by h.
    for_each_neighbour<N>(2, [&](const Point<N>& offset) {
        Point<N> point = feature_point(cell, offset, s);
        float d = metric_distance(point, local, s);
        float h = smoothstep01(0.5f + 0.5f * (distance - d) / s.smoothness);
        float correction = s.smoothness * h * (1.f - h);
        distance = mix(distance, d, h) - correction;
        correction /= 1.f + 3.f * s.smoothness;
        Vec3 c = cell_color(cell, offset);
        color = Vec3(mix(color.x, c.x, h), mix(color.y, c.y, h), mix(color.z, c.z, h)) - Vec3(correction);
        position = mix(position, point, h) - splat<N>(correction);
    });
    return {distance, color, as_position(cell + position)};
}

template <int N>
float distance_to_edge(const Settings& s, const Point<N>& coord) {
    Point<N> cell = floor(coord), local = coord - cell;
    if constexpr (N == 1) {
        float mid = feature_point(cell, Point<1>{{0.f}}, s)[0];
        float left = feature_point(cell, Point<1>{{-1.f}}, s)[0];
        float right = feature_point(cell, Point<1>{{1.f}}, s)[0];
        return std::min(std::fabs((mid + left) / 2.f - local[0]),
                        std::fabs((mid + right) / 2.f - local[0]));
    } else {
        Point<N> to_closest = splat<N>(0.f);
        float best = 8.f;
        for_each_neighbour<N>(1, [&](const Point<N>& offset) {
            Point<N> to_point = feature_point(cell, offset, s) - local;
            float d = dot(to_point, to_point);
            if (d < best) best = d, to_closest = to_point;
        });
        best = 8.f;
        for_each_neighbour<N>(1, [&](const Point<N>& offset) {
            Point<N> to_point = feature_point(cell, offset, s) - local;
            Point<N> across = to_point - to_closest;
            if (dot(across, across) > 0.0001f) {
                float d = dot((to_closest + to_point) / 2.f, across / length(across));
                best = std::min(best, d);
            }
        });
        return best;
    }
}

template <int N>
float n_sphere_radius(const Settings& s, const Point<N>& coord) {
    Point<N> cell = floor(coord), local = coord - cell;
    Point<N> closest = splat<N>(0.f), closest_offset = splat<N>(0.f);
    float best = 8.f;
    auto euclid = [](const Point<N>& a, const Point<N>& b) {
        if constexpr (N == 1) return std::fabs(a[0] - b[0]);
        else return length(a - b);
    };
    for_each_neighbour<N>(1, [&](const Point<N>& offset) {
        Point<N> point = feature_point(cell, offset, s);
        float d = euclid(point, local);
        if (d < best) best = d, closest = point, closest_offset = offset;
    });
    // The nearest feature point to that one: half their distance is the radius.
    best = 8.f;
    Point<N> nearest_to_closest = splat<N>(0.f);
    for_each_neighbour<N>(1, [&](const Point<N>& offset) {
        bool centre = true;
        for (int i = 0; i < N; ++i) centre = centre && offset[i] == 0.f;
        if (centre) return;
        Point<N> o = offset + closest_offset;
        Point<N> point = feature_point(cell, o, s);
        float d = euclid(closest, point);
        if (d < best) best = d, nearest_to_closest = point;
    });
    return euclid(nearest_to_closest, closest) / 2.f;
}

template <int N>
Octave feature(const Settings& s, const Point<N>& coord) {
    switch (s.feature) {
        case VoronoiFeature::F1: return f1(s, coord);
        case VoronoiFeature::SmoothF1: return smooth_f1(s, coord);
        default: return f2(s, coord);
    }
}

// Octaves of F1, F2 or Smooth F1: distances and colours summed by amplitude, positions
// blended towards each finer octave's.
template <int N>
Octave fractal_feature(const Settings& s, const Point<N>& coord, float input_scale) {
    float amplitude = 1.f, max_amplitude = 0.f, scale = 1.f;
    Octave out;
    const bool single = s.detail == 0.f || s.roughness == 0.f || s.lacunarity == 0.f;
    for (int i = 0; float(i) <= std::ceil(s.detail); ++i) {
        Octave o = feature(s, coord * scale);
        if (single) {
            max_amplitude = 1.f;
            out = o;
            break;
        }
        if (float(i) <= s.detail) {
            max_amplitude += amplitude;
            out.distance += o.distance * amplitude;
            out.color += o.color * amplitude;
            out.position = mix(out.position, o.position / scale, amplitude);
            scale *= s.lacunarity;
            amplitude *= s.roughness;
        } else {
            float rmd = s.detail - std::floor(s.detail);
            if (rmd != 0.f) {
                max_amplitude = mix(max_amplitude, max_amplitude + amplitude, rmd);
                out.distance = mix(out.distance, out.distance + o.distance * amplitude, rmd);
                Vec3 more = out.color + o.color * amplitude;
                out.color = Vec3(mix(out.color.x, more.x, rmd), mix(out.color.y, more.y, rmd),
                                 mix(out.color.z, more.z, rmd));
                out.position = mix(out.position, mix(out.position, o.position / scale, amplitude), rmd);
            }
        }
    }
    if (s.normalize) {
        out.distance /= max_amplitude * s.max_distance;
        out.color = out.color / max_amplitude;
    }
    out.position = input_scale != 0.f ? out.position / input_scale : splat<4>(0.f);
    return out;
}

template <int N>
float fractal_distance_to_edge(const Settings& s, const Point<N>& coord) {
    float amplitude = 1.f, scale = 1.f, distance = 8.f;
    float max_amplitude = 0.5f + 0.5f * s.randomness;
    const bool single = s.detail == 0.f || s.roughness == 0.f || s.lacunarity == 0.f;
    for (int i = 0; float(i) <= std::ceil(s.detail); ++i) {
        float d = distance_to_edge(s, coord * scale);
        if (single) {
            distance = d;
            break;
        }
        if (float(i) <= s.detail) {
            max_amplitude = mix(max_amplitude, (0.5f + 0.5f * s.randomness) / scale, amplitude);
            distance = mix(distance, std::min(distance, d / scale), amplitude);
            scale *= s.lacunarity;
            amplitude *= s.roughness;
        } else {
            float rmd = s.detail - std::floor(s.detail);
            if (rmd != 0.f) {
                float lerp_amplitude = mix(max_amplitude, (0.5f + 0.5f * s.randomness) / scale, amplitude);
                max_amplitude = mix(max_amplitude, lerp_amplitude, rmd);
                float lerp_distance = mix(distance, std::min(distance, d / scale), amplitude);
                distance = mix(distance, std::min(distance, lerp_distance), rmd);
            }
        }
    }
    return s.normalize ? distance / max_amplitude : distance;
}

template <int N>
VoronoiResult evaluate(const Point<N>& coord, Settings s, float input_scale) {
    VoronoiResult r;
    if (s.feature == VoronoiFeature::DistanceToEdge) {
        r.distance = fractal_distance_to_edge(s, coord);
    } else if (s.feature == VoronoiFeature::NSphereRadius) {
        r.radius = n_sphere_radius(s, coord);
    } else {
        // Normalising divides by the largest distance a cell's point can be away.
        float reach = 0.5f + 0.5f * s.randomness;
        s.max_distance = metric_distance(splat<N>(0.f), splat<N>(reach), s) *
                         (s.feature == VoronoiFeature::F2 ? 2.f : 1.f);
        Octave o = fractal_feature(s, coord, input_scale);
        r.distance = o.distance;
        r.color = o.color;
        r.position = {o.position[0], o.position[1], o.position[2]};
        r.w = o.position[3];
    }
    return r;
}

}  // namespace

VoronoiResult voronoi_texture(const Vec3& vector, float w, const VoronoiParams& q) {
    Settings s{q.feature, q.metric, q.normalize,
               std::clamp(q.detail, 0.f, 15.f), std::clamp(q.roughness, 0.f, 1.f), q.lacunarity,
               std::clamp(q.smoothness / 2.f, 0.f, 0.5f), q.exponent,
               std::clamp(q.randomness, 0.f, 1.f), 0.f};
    Vec3 v = vector * q.scale;
    w *= q.scale;
    switch (q.dimensions) {
        case 1: return evaluate(Point<1>{{w}}, s, q.scale);
        case 2: return evaluate(Point<2>{{v.x, v.y}}, s, q.scale);
        case 4: return evaluate(Point<4>{{v.x, v.y, v.z, w}}, s, q.scale);
        default: return evaluate(Point<3>{{v.x, v.y, v.z}}, s, q.scale);
    }
}

}  // namespace tempera::procedural
