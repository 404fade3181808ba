// Blender's Checker Texture: 1 on the cells where the parities of floor(x), floor(y) and
// floor(z) agree as Cycles' formula says, 0 on the others (Color picks Color1 or Color2).
#pragma once
#include "../math.h"

namespace tempera::procedural {

float checker_texture(const Vec3& vector, float scale);

}  // namespace tempera::procedural
