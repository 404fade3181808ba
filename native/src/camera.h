// A Blender perspective camera: looks along its local -Z with +Y up.
#pragma once
#include "math.h"

namespace tempera {

struct Camera {
    Vec3 position, right, up, back;  // world-space basis of the camera (columns of to_world)
    float half_width = 1, half_height = 1, shift_x = 0, shift_y = 0, clip_start = 0;
    int width = 1, height = 1;

    // Film coordinates (x right, y down, in pixels) to a unit world-space direction.
    Vec3 direction(float fx, float fy) const {
        float px = (2.f * fx / float(width) - 1.f) * half_width + shift_x;
        float py = (1.f - 2.f * fy / float(height)) * half_height + shift_y;
        return normalize(right * px + up * py - back);
    }
    // Cycles starts camera rays at clip_start measured along the view axis.
    Vec3 origin(const Vec3& dir) const {
        float along_axis = -dot(dir, back);
        return position + dir * (clip_start / std::max(along_axis, 1e-6f));
    }
};

}  // namespace tempera
