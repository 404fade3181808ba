#include "world_bindings.h"

#include "environment.h"
#include "record_bindings.h"

namespace nb = nanobind;

namespace tempera {

namespace {

// An environment outside any scene, for tests of its lookup and sampling.
struct PyEnvironment {
    nb::object texture;  // kept alive: the environment borrows it
    Environment env;
    PyEnvironment(const World& world, nb::object t) : texture(t) {
        env = Environment(world, t.is_none() ? nullptr : &nb::cast<const ImageTexture&>(t));
    }
};

}  // namespace

void bind_world(nb::module_& m) {
    nb::enum_<EnvironmentProjection>(m, "EnvironmentProjection")
        .value("EQUIRECTANGULAR", EnvironmentProjection::Equirectangular)
        .value("MIRRORBALL", EnvironmentProjection::MirrorBall);
    m.attr("WORLD_VISIBLE_CAMERA") = kWorldVisibleCamera;
    m.attr("WORLD_VISIBLE_DIFFUSE") = kWorldVisibleDiffuse;
    m.attr("WORLD_VISIBLE_GLOSSY") = kWorldVisibleGlossy;
    m.attr("WORLD_VISIBLE_TRANSMISSION") = kWorldVisibleTransmission;

    nb::class_<SunDisc> sun(m, "SunDisc", "A Sky Texture's sun disc (sun_disc.h).");
    sun.def(nb::init<>())
        .def_rw("half_angle", &SunDisc::half_angle)
        .def_rw("elevation", &SunDisc::elevation)
        .def_rw("above_horizon_only", &SunDisc::above_horizon_only)
        .def_rw("to_texture", &SunDisc::to_texture);
    vec3_property<SunDisc, &SunDisc::direction>(sun, "direction");
    vec3_property<SunDisc, &SunDisc::world_direction>(sun, "world_direction");
    vec3_property<SunDisc, &SunDisc::bottom>(sun, "bottom");
    vec3_property<SunDisc, &SunDisc::top>(sun, "top");

    nb::class_<World> c(m, "World", "The world record the core renders with (environment.h).");
    c.def(nb::init<>());
    vec3_property<World, &World::color>(c, "color");
    vec3_property<World, &World::map_scale>(c, "map_scale");
    c.def_rw("projection", &World::projection)
        .def_rw("interpolation", &World::interpolation)
        .def_rw("to_texture", &World::to_texture)
        .def_rw("visibility", &World::visibility)
        .def_rw("sun", &World::sun);

    nb::class_<PyEnvironment>(m, "EnvironmentMap", "An environment map alone, for tests.")
        .def(nb::init<const World&, nb::object>(), nb::arg("world"), nb::arg("texture"))
        .def("radiance", [](const PyEnvironment& e, const std::array<float, 3>& d) {
            return to_array(e.env.radiance(Vec3(d[0], d[1], d[2])));
        })
        .def("pdf", [](const PyEnvironment& e, const std::array<float, 3>& d) {
            return e.env.pdf(Vec3(d[0], d[1], d[2]));
        })
        .def("sample", [](const PyEnvironment& e, float u1, float u2) -> nb::object {
            Vec3 wi, le;
            float pdf;
            if (!e.env.sample(u1, u2, wi, le, pdf)) return nb::none();
            return nb::make_tuple(to_array(wi), to_array(le), pdf);
        })
        .def_prop_ro("luminance_integral", [](const PyEnvironment& e) { return e.env.luminance_integral(); });
}

}  // namespace tempera
