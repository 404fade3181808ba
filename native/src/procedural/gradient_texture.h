// Blender's Gradient Texture, all seven types, clamped to [0, 1] as Cycles clamps it.
#pragma once
#include "../math.h"

namespace tempera::procedural {

// Blender's gradient_type identifiers, in its enum order.
enum class GradientType : int { Linear, Quadratic, Easing, Diagonal, Spherical, QuadraticSphere, Radial };

float gradient_texture(const Vec3& vector, GradientType type);

}  // namespace tempera::procedural
