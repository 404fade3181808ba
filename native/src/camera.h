// The scene camera, as Cycles defines it: perspective, orthographic and panoramic
// projections, a thin lens for depth of field, and near/far clipping.
//
// This is the one definition of the camera record: Python fills its fields by name through
// nanobind (camera_bindings.cpp). Everything is in the camera's own frame, Blender's: it
// looks along local -Z with +Y up; position/right/up/back are its world-space frame.
#pragma once
#include <limits>
#include <vector>

#include "math.h"

namespace tempera {

enum class Projection : int {
    Perspective = 0,
    Orthographic = 1,
    Equirectangular = 2,
    FisheyeEquidistant = 3,
    FisheyeEquisolid = 4,
    MirrorBall = 5,
};

struct CameraRay {
    Vec3 origin, direction;  // unit direction
    float t_max;             // clip_end, measured as Cycles does (along the ray)
};

struct Camera {
    Vec3 position{0.f, 0.f, 0.f};
    Vec3 right{1.f, 0.f, 0.f}, up{0.f, 1.f, 0.f}, back{0.f, 0.f, 1.f};
    Projection projection = Projection::Perspective;
    int width = 1, height = 1;
    // The image plane spans [-half_width, half_width] + shift_x (and the same in y): at
    // distance 1 for a perspective camera, in scene units for an orthographic one.
    // Panoramic cameras map the image to [0, 1]^2 and add the shift to that.
    float half_width = 1, half_height = 1, shift_x = 0, shift_y = 0;
    float clip_start = 0, clip_end = std::numeric_limits<float>::infinity();
    // Thin lens: radius in scene units (0: a pinhole), the focus plane's distance along the
    // view axis, Cycles' aperture ratio (anamorphic bokeh), and a polygonal aperture with
    // `blades` corners (below 3: a disk) turned by blade_rotation radians.
    float aperture_radius = 0, focus_distance = 1, aperture_ratio = 1, blade_rotation = 0;
    int blades = 0;
    // Panoramic projections (radians; the fisheye lens and sensor in millimetres, the
    // sensor already fitted to the image as Blender does).
    float longitude_min = -kPi, longitude_max = kPi;
    float latitude_min = -0.5f * kPi, latitude_max = 0.5f * kPi;
    float fisheye_fov = kPi, fisheye_lens = 10.5f, sensor_width = 36.f, sensor_height = 24.f;

    // Motion blur (shutter_motion.h): the shutter's inverse CDF over normalised time
    // (empty: no motion blur, every ray at time 0.5), and the camera's rigid motion steps
    // over the shutter (kRigidStep floats each; empty: the frame above at every time).
    std::vector<float> shutter;
    std::vector<float> motion;

    bool has_lens() const { return aperture_radius > 0.f; }
    bool has_motion_blur() const { return !shutter.empty(); }

    // The ray through film position (fx, fy) (pixels, x right, y down) and lens sample
    // (lens_u, lens_v) in [0, 1)^2, at normalised shutter time `time`. False where the
    // projection has no ray (outside a fisheye's circle): such a sample sees black, as in
    // Cycles.
    bool generate(float fx, float fy, float lens_u, float lens_v, CameraRay& ray,
                  float time = 0.5f) const;

    // Throws std::invalid_argument naming the field at fault.
    void validate() const;

  private:
    Vec3 to_world(const Vec3& local) const { return right * local.x + up * local.y + back * local.z; }
    // A point on the aperture, in the lens plane's (x, y), radius aperture_radius.
    void sample_aperture(float u, float v, float& x, float& y) const;
    // Cycles' panoramic direction for image coordinates (u, v) in [0, 1]^2 (v up), in
    // Cycles' panorama frame (see generate); zero outside the projection.
    Vec3 panorama_direction(float u, float v) const;
};

}  // namespace tempera
