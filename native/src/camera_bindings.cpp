#include "camera_bindings.h"

#include <nanobind/stl/vector.h>

#include "camera.h"
#include "record_bindings.h"

namespace nb = nanobind;

namespace tempera {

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
    vec3_property<Camera, &Camera::position>(c, "position");
    vec3_property<Camera, &Camera::right>(c, "right");
    vec3_property<Camera, &Camera::up>(c, "up");
    vec3_property<Camera, &Camera::back>(c, "back");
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
        .def_rw("shutter", &Camera::shutter)
        .def_rw("motion", &Camera::motion)
        .def("validate", &Camera::validate)
        .def("generate",
             [](const Camera& cam, float fx, float fy, float lu, float lv, float time) -> nb::object {
                 CameraRay ray;
                 if (!cam.generate(fx, fy, lu, lv, ray, time)) return nb::none();
                 return nb::make_tuple(to_array(ray.origin), to_array(ray.direction), ray.t_max);
             },
             nb::arg("film_x"), nb::arg("film_y"), nb::arg("lens_u") = 0.5f, nb::arg("lens_v") = 0.5f, nb::arg("time") = 0.5f,
             "(origin, direction, t_max) of the ray through a film position, or None.");
}

}  // namespace tempera
