#include "camera.h"

#include <stdexcept>
#include <string>

#include "shutter_motion.h"

namespace tempera {

namespace {

// Shirley and Chiu's concentric map: the unit square to the unit disk, area-preserving, so
// that a small step in the primary sample is a small step on the lens.
void concentric_disk(float u, float v, float& x, float& y) {
    float a = 2.f * u - 1.f, b = 2.f * v - 1.f;
    if (a == 0.f && b == 0.f) {
        x = y = 0.f;
        return;
    }
    float r, phi;
    if (std::fabs(a) > std::fabs(b)) {
        r = a;
        phi = 0.25f * kPi * (b / a);
    } else {
        r = b;
        phi = 0.5f * kPi - 0.25f * kPi * (a / b);
    }
    x = r * std::cos(phi);
    y = r * std::sin(phi);
}

// A uniform point in the regular polygon with `corners` vertices on the unit circle, the
// first at angle `rotation` + pi / corners: pick a corner triangle (centre and two
// neighbouring vertices), then a uniform point in it. Cycles' aperture polygon.
void polygon_point(int corners, float rotation, float u, float v, float& x, float& y) {
    float n = float(corners);
    float corner = std::min(std::floor(u * n), n - 1.f);
    u = u * n - corner;
    float s = std::sqrt(u);             // uniform in the triangle (centre, p0, p1)
    float a = 1.f - s, b = v * s;
    float half = kPi / n;
    float px = (a + b) * std::cos(half), py = (a - b) * std::sin(half);
    float turn = rotation + corner * 2.f * kPi / n;
    float c = std::cos(turn), sn = std::sin(turn);
    x = c * px - sn * py;
    y = sn * px + c * py;
}

// Cycles' fisheye direction: radius r in the image plane at polar angle from (u, v), theta
// off the forward axis.
Vec3 fisheye_direction(float theta, float u, float v, float r) {
    float phi = std::acos(std::min(std::max(r != 0.f ? u / r : 0.f, -1.f), 1.f));
    if (v < 0.f) phi = -phi;
    return {std::cos(theta), -std::cos(phi) * std::sin(theta), std::sin(phi) * std::sin(theta)};
}

}  // namespace

void Camera::sample_aperture(float u, float v, float& x, float& y) const {
    if (blades < 3)
        concentric_disk(u, v, x, y);
    else
        polygon_point(blades, blade_rotation, u, v, x, y);
    x *= aperture_radius / aperture_ratio;  // Cycles squeezes the bokeh along x
    y *= aperture_radius;
}

Vec3 Camera::panorama_direction(float u, float v) const {
    switch (projection) {
        case Projection::Equirectangular: {
            float phi = (longitude_min - longitude_max) * u - longitude_min;
            float theta = (latitude_min - latitude_max) * v - latitude_min + 0.5f * kPi;
            return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
        }
        case Projection::FisheyeEquidistant: {
            u = 2.f * (u - 0.5f);
            v = 2.f * (v - 0.5f);
            float r = std::sqrt(u * u + v * v);
            if (r > 1.f) return Vec3(0.f);
            return fisheye_direction(0.5f * r * fisheye_fov, u, v, r);
        }
        case Projection::FisheyeEquisolid: {
            u = (u - 0.5f) * sensor_width;
            v = (v - 0.5f) * sensor_height;
            float r = std::sqrt(u * u + v * v);
            if (r > 2.f * fisheye_lens * std::sin(0.25f * fisheye_fov)) return Vec3(0.f);
            float theta = 2.f * std::asin(std::min(r / (2.f * fisheye_lens), 1.f));
            return fisheye_direction(theta, u, v, r);
        }
        case Projection::MirrorBall: {
            // The ball's normal at (u, v), seen along -y; the reflected view ray.
            Vec3 n(2.f * u - 1.f, 0.f, 2.f * v - 1.f);
            float r2 = n.x * n.x + n.z * n.z;
            if (r2 > 1.f) return Vec3(0.f);
            n.y = -std::sqrt(std::max(1.f - r2, 0.f));
            Vec3 i(0.f, -1.f, 0.f);
            return n * (2.f * dot(n, i)) - i;
        }
        default:
            return Vec3(0.f);
    }
}

bool Camera::generate(float fx, float fy, float lens_u, float lens_v, CameraRay& ray,
                      float time) const {
    float ax = 0.f, ay = 0.f;
    if (has_lens()) sample_aperture(lens_u, lens_v, ax, ay);
    Vec3 origin(0.f), dir;
    float near = clip_start, clip_length = clip_end - clip_start;
    if (projection == Projection::Perspective || projection == Projection::Orthographic) {
        float px = (2.f * fx / float(width) - 1.f) * half_width + shift_x;
        float py = (1.f - 2.f * fy / float(height)) * half_height + shift_y;
        Vec3 lens(ax, ay, 0.f);
        if (projection == Projection::Perspective) {
            Vec3 pinhole(px, py, -1.f);
            // Cycles clips along the pinhole ray's axis: distances scale by 1 / cos.
            float inv_cos = length(pinhole);
            dir = has_lens() ? pinhole * focus_distance - lens : pinhole;
            origin = lens;
            near *= inv_cos;
            clip_length *= inv_cos;
            dir = normalize(dir);
            origin = origin + dir * near;
        } else {
            dir = has_lens() ? normalize(Vec3(0.f, 0.f, -focus_distance) - lens) : Vec3(0.f, 0.f, -1.f);
            // Start on the near plane, so that clipping does not depend on the lens sample.
            origin = Vec3(px, py, 0.f) + lens + dir * (near / -dir.z);
        }
    } else {
        float u = fx / float(width) + shift_x, v = 1.f - fy / float(height) + shift_y;
        Vec3 d = panorama_direction(u, v);
        if (is_black(d)) return false;
        Vec3 p(0.f);
        if (has_lens()) {
            // Cycles' panoramic lens: perpendicular to the pinhole ray, focused along it.
            Vec3 focus_dir = normalize(d);
            Vec3 ux = Vec3(1.f, 0.f, 0.f) - focus_dir * focus_dir.x;
            if (!(dot(ux, ux) > 1e-12f)) ux = Vec3(0.f, 1.f, 0.f);
            ux = normalize(ux);
            Vec3 vy = normalize(cross(focus_dir, ux));
            p = ux * ax + vy * ay;
            d = focus_dir * focus_distance - p;
        }
        // Cycles' panorama frame in the camera's own frame: x forward, y left, z up; for the
        // mirror ball (which looks along -y) x right, y back, z up (blender/camera.cpp).
        if (projection == Projection::MirrorBall) {
            origin = Vec3(p.x, p.z, p.y);
            dir = normalize(Vec3(d.x, d.z, d.y));
        } else {
            origin = Vec3(-p.y, p.z, -p.x);
            dir = normalize(Vec3(-d.y, d.z, -d.x));
        }
        origin = origin + dir * near;
    }
    if (motion.size() >= size_t(2 * kRigidStep)) {
        Vec3 p, r, u, b;
        rigid_frame_at(motion, time, p, r, u, b);
        ray.origin = p + r * origin.x + u * origin.y + b * origin.z;
        ray.direction = normalize(r * dir.x + u * dir.y + b * dir.z);
    } else {
        ray.origin = position + to_world(origin);
        ray.direction = normalize(to_world(dir));
    }
    ray.t_max = clip_length;
    return std::isfinite(ray.direction.x) && std::isfinite(ray.origin.x);
}

void Camera::validate() const {
    auto fail = [](const std::string& what) { throw std::invalid_argument("camera: " + what); };
    if (width <= 0 || height <= 0) fail("the resolution is empty");
    if (!(is_finite(position) && is_finite(right) && is_finite(up) && is_finite(back)))
        fail("the transform is not finite");
    int p = int(projection);
    if (p < 0 || p > int(Projection::MirrorBall)) fail("unknown projection");
    if (projection == Projection::Perspective || projection == Projection::Orthographic) {
        if (!(half_width > 0.f && half_height > 0.f && std::isfinite(half_width) && std::isfinite(half_height)))
            fail("the field of view is not finite and positive");
    }
    if (!(clip_start >= 0.f && clip_end > clip_start)) fail("clip_end must lie beyond clip_start >= 0");
    if (!(aperture_radius >= 0.f && std::isfinite(aperture_radius))) fail("the aperture is not finite");
    if (has_lens() && !(focus_distance > 0.f && aperture_ratio > 0.f)) fail("focus distance and aperture ratio must be positive");
    if (motion.size() % kRigidStep != 0 || motion.size() == size_t(kRigidStep))
        fail("camera motion needs two or more steps of 7 floats");
    for (float v : motion)
        if (!std::isfinite(v)) fail("the camera's motion is not finite");
    for (float t : shutter)
        if (!(t >= 0.f && t <= 1.f)) fail("shutter times must lie in [0, 1]");
    if (projection == Projection::FisheyeEquisolid && !(fisheye_lens > 0.f && sensor_width > 0.f && sensor_height > 0.f))
        fail("the fisheye lens and sensor must be positive");
}

}  // namespace tempera
