// Multiple importance sampling over the strategies of bidirectional path tracing.
//
// A path x_0 ... x_k has x_0 on a light and x_k at the camera. Strategy s (0 <= s <= k)
// builds it from s light-subpath vertices x_0 .. x_{s-1} and t = k + 1 - s camera-subpath
// vertices x_s .. x_k, joined by one connection (s = 0: the camera subpath hits the light;
// s = 1: next-event estimation; t = 1: light tracing onto the film). Its density is
//     p_s = pL'[0] pL[1] ... pL[s-1] * pC[s] ... pC[k],
// where pL[i] is x_i's density when generated from the light side (from x_{i-1} and
// x_{i-2}), pC[i] its density from the camera side, both per unit area (per solid angle
// for a direction, the world's and the sun's x_0), and pL'[0] is pL[0] except for s = 1,
// where x_0 comes from next-event estimation (pnee) instead of the light's own sampler.
// The weight of strategy s is the power (or balance) heuristic over the strategies that
// can produce the path; the weights of one path sum to one (test_bdpt_mis.py).
#pragma once
#include <cstddef>
#include <vector>

namespace tempera {

struct PathPdfs {
    int k = 0;                  // segments; k + 1 vertices
    std::vector<double> pL, pC; // k + 1 entries each
    std::vector<char> delta;    // x_i scattered by a delta lobe (a mirror, smooth glass)
    double pnee = 0;            // x_0's density by next-event estimation from x_1
    bool hittable = false;      // a ray can hit x_0 (s = 0 is possible)
    bool camera_connectable = false;  // t = 1 is possible
    // x_0 is on a soft-falloff lamp (a disk facing x_1): light subpaths (s >= 2) carry only
    // the paths whose x_1 is a delta vertex; the others belong to s = 0 and s = 1 alone
    // (lights.h, place_soft_light_point: the light subpath's first segment is exact only
    // where nothing but x_1's own surface can block it).
    bool soft_light = false;

    void resize(int segments) {
        k = segments;
        pL.assign(size_t(k) + 1, 0.0);
        pC.assign(size_t(k) + 1, 0.0);
        delta.assign(size_t(k) + 1, 0);
    }
    // Whether strategy s can produce this path at all.
    bool possible(int s) const;
};

// The weight of strategy s for the path (0 when s cannot produce it). exponent 2: the power
// heuristic, 1: the balance heuristic.
double mis_weight(const PathPdfs& path, int s, double exponent);

}  // namespace tempera
