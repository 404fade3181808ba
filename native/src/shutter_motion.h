// Motion blur's two pieces in the core: the shutter, which turns a primary sample into a
// time (normalised, 0 at the shutter's opening and 1 at its closing), and the camera's
// rigid motion over that time, interpolated between the exporter's motion steps as Cycles
// interpolates decomposed transforms (positions linearly, rotations by slerp).
//
// The shutter's curve (Blender's Shutter Curve: how open it is over the shutter time) is
// sampled by its inverse CDF, a table the exporter builds (addon/export/motion.py) with
// uniform steps in the primary sample, as Cycles' shutter table is.
#pragma once
#include <cmath>
#include <vector>

#include "math.h"

namespace tempera {

// inverse_cdf[i] is the time at sample i / (size - 1); empty: no motion blur.
inline float shutter_time(const std::vector<float>& inverse_cdf, float u) {
    size_t n = inverse_cdf.size();
    if (n == 0) return 0.5f;
    if (n == 1) return inverse_cdf[0];
    float x = std::min(std::max(u, 0.f), 1.f) * float(n - 1);
    size_t i = std::min(size_t(x), n - 2);
    float f = x - float(i);
    return inverse_cdf[i] + (inverse_cdf[i + 1] - inverse_cdf[i]) * f;
}

// One motion step of a rigid frame: position, then a unit quaternion (x, y, z, w).
constexpr int kRigidStep = 7;

// The frame at time tau in [0, 1] from steps equally spaced over [0, 1]; rotation as
// right/up/back axes.
inline void rigid_frame_at(const std::vector<float>& steps, float tau, Vec3& position, Vec3& right,
                           Vec3& up, Vec3& back) {
    int n = int(steps.size()) / kRigidStep;
    float x = std::min(std::max(tau, 0.f), 1.f) * float(n - 1);
    int i = std::min(int(x), n - 2);
    float f = x - float(i);
    const float* a = &steps[size_t(i) * kRigidStep];
    const float* b = a + kRigidStep;
    position = Vec3(a[0], a[1], a[2]) * (1.f - f) + Vec3(b[0], b[1], b[2]) * f;
    float qa[4] = {a[3], a[4], a[5], a[6]}, qb[4] = {b[3], b[4], b[5], b[6]};
    float c = qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3];
    if (c < 0.f) {  // the shorter arc
        for (float& q : qb) q = -q;
        c = -c;
    }
    float wa = 1.f - f, wb = f;
    if (c < 0.9995f) {
        float theta = std::acos(c), s = std::sin(theta);
        wa = std::sin((1.f - f) * theta) / s;
        wb = std::sin(f * theta) / s;
    }
    float q[4];
    float norm = 0.f;
    for (int k = 0; k < 4; ++k) {
        q[k] = wa * qa[k] + wb * qb[k];
        norm += q[k] * q[k];
    }
    norm = 1.f / std::sqrt(norm);
    float qx = q[0] * norm, qy = q[1] * norm, qz = q[2] * norm, qw = q[3] * norm;
    right = Vec3(1.f - 2.f * (qy * qy + qz * qz), 2.f * (qx * qy + qz * qw), 2.f * (qx * qz - qy * qw));
    up = Vec3(2.f * (qx * qy - qz * qw), 1.f - 2.f * (qx * qx + qz * qz), 2.f * (qy * qz + qx * qw));
    back = Vec3(2.f * (qx * qz + qy * qw), 2.f * (qy * qz - qx * qw), 1.f - 2.f * (qx * qx + qy * qy));
}

}  // namespace tempera
