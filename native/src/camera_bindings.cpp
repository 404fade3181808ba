#include "camera_bindings.h"

#include <nanobind/stl/array.h>

#include <array>

#include "camera.h"

namespace nb = nanobind;

namespace tempera {

namespace {

// A Vec3 field as a read-write property that takes and gives three floats.
template <Vec3 Camera::*field>
void vec3_field(nb::class_<Camera>& c, const char* name) {
    c.def_prop_rw(
        name, [](const Camera& cam) { const Vec3& v = cam.*field; return std::array<float, 3>{v.x, v.y, v.z}; },
        [](Camera& cam, const std::array<float, 3>& v) { cam.*field = Vec3(v[0], v[1], v[2]); });
}

}  // namespace

void bind_camera(nb::module_& m) {
    nb::enum_<Projection>(m, "Projection")
        .value("PERSPECTIVE", Projection::Perspective)
        .value("ORTHOGRAPHIC", Projection::Orthographic)
        .value("EQUIRECTANGULAR", Projection::Equirectangular)
        .value("FISHEYE_EQUIDISTANT", Projection::FisheyeEquidistant)
        .value("FISHEYE_EQUISOLID", Projection::FisheyeEquisolid)
        .value("MIRRORBALL", Projection::MirrorBall);

    nb::class_<Camera> c(m, "Camera", "The camera record the core renders with (camera.h).");
    c.def(nb::init<>());
    vec3_field<&Camera::position>(c, "position");
    vec3_field<&Camera::right>(c, "right");
    vec3_field<&Camera::up>(c, "up");
    vec3_field<&Camera::back>(c, "back");
    c.def_rw("projection", &Camera::projection)
        .def_rw("width", &Camera::width)
        .def_rw("height", &Camera::height)
        .def_rw("half_width", &Camera::half_width)
        .def_rw("half_height", &Camera::half_height)
        .def_rw("shift_x", &Camera::shift_x)
        .def_rw("shift_y", &Camera::shift_y)
        .def_rw("clip_start", &Camera::clip_start)
        .def_rw("clip_end", &Camera::clip_end)
        .def_rw("aperture_radius", &Camera::aperture_radius)
        .def_rw("focus_distance", &Camera::focus_distance)
        .def_rw("aperture_ratio", &Camera::aperture_ratio)
        .def_rw("blades", &Camera::blades)
        .def_rw("blade_rotation", &Camera::blade_rotation)
        .def_rw("longitude_min", &Camera::longitude_min)
        .def_rw("longitude_max", &Camera::longitude_max)
        .def_rw("latitude_min", &Camera::latitude_min)
        .def_rw("latitude_max", &Camera::latitude_max)
        .def_rw("fisheye_fov", &Camera::fisheye_fov)
        .def_rw("fisheye_lens", &Camera::fisheye_lens)
        .def_rw("sensor_width", &Camera::sensor_width)
        .def_rw("sensor_height", &Camera::sensor_height)
        .def("validate", &Camera::validate)
        .def("generate",
             [](const Camera& cam, float fx, float fy, float lu, float lv) -> nb::object {
                 CameraRay ray;
                 if (!cam.generate(fx, fy, lu, lv, ray)) return nb::none();
                 return nb::make_tuple(std::array<float, 3>{ray.origin.x, ray.origin.y, ray.origin.z},
                                       std::array<float, 3>{ray.direction.x, ray.direction.y, ray.direction.z},
                                       ray.t_max);
             },
             nb::arg("film_x"), nb::arg("film_y"), nb::arg("lens_u") = 0.5f, nb::arg("lens_v") = 0.5f,
             "(origin, direction, t_max) of the ray through a film position, or None.");
}

}  // namespace tempera
