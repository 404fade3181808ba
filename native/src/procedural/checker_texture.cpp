#include "checker_texture.h"

#include <cmath>
#include <cstdlib>

namespace tempera::procedural {

float checker_texture(const Vec3& vector, float scale) {
    Vec3 p = vector * scale;
    // Cycles nudges the point so that integer coordinates fall on a definite side.
    auto parity = [](float x) { return std::abs(int(std::floor((x + 0.000001f) * 0.999999f))) % 2; };
    int xi = parity(p.x), yi = parity(p.y), zi = parity(p.z);
    return ((xi == yi) == (zi != 0)) ? 1.f : 0.f;
}

}  // namespace tempera::procedural
