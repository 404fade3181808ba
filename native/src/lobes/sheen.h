// Cycles' microfiber sheen (Zeltner, Burley and Chiang 2022): a linearly transformed cosine
// in the frame whose x axis is wo's tangent direction. The transform's two coefficients and
// the lobe's directional albedo come from a 32 x 32 table over (cos of wo, roughness) that
// tools/measure_cycles_sheen.py measured from Cycles' own renders, read with bilinear
// interpolation as Cycles reads its table.
#pragma once
#include <algorithm>
#include <cmath>

#include "../math.h"
#include "sheen_table.inc"

namespace tempera {

struct SheenLtc {
    float a = 1, b = 0, albedo = 0;

    SheenLtc() = default;
    // cos_o = wo.z; roughness in [0, 1] (Cycles clamps it to at least 1e-3).
    SheenLtc(float cos_o, float roughness) {
        float x = clamp01(cos_o) * 31.f, y = std::min(std::max(roughness, 1e-3f), 1.f) * 31.f;
        int i = std::min(int(x), 30), j = std::min(int(y), 30);
        float tx = x - float(i), ty = y - float(j);
        auto read = [&](const float (&t)[32][32]) {
            float lo = t[j][i] + (t[j][i + 1] - t[j][i]) * tx;
            float hi = t[j + 1][i] + (t[j + 1][i + 1] - t[j + 1][i]) * tx;
            return lo + (hi - lo) * ty;
        };
        a = read(kSheenA);
        b = read(kSheenB);
        albedo = read(kSheenAlbedo);
    }
    // Cycles skips a lobe whose transform or albedo vanishes.
    bool valid() const { return std::fabs(a) >= 1e-5f && albedo >= 1e-5f; }

    // f * cos, which is also the pdf: the lobe is normalised (its albedo is apart). wi in the
    // lobe's frame.
    float eval_cos(const Vec3& wi) const {
        if (wi.z <= 0.f) return 0.f;
        float x = a * wi.x + b * wi.z, y = a * wi.y;
        float len2 = x * x + y * y + wi.z * wi.z;
        return kInvPi * wi.z * (a * a) / (len2 * len2);
    }
    // A direction from the lobe: a cosine-distributed one, transformed.
    Vec3 sample(float u1, float u2) const {
        float r = std::sqrt(u1), phi = 2.f * kPi * u2;
        float dx = r * std::cos(phi), dy = r * std::sin(phi);
        float dz = safe_sqrt(1.f - dx * dx - dy * dy);
        return normalize(Vec3(dx - dz * b, dy, dz * a));
    }
};

}  // namespace tempera
