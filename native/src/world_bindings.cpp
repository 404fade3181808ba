#include "world_bindings.h"

#include <nanobind/ndarray.h>

#include <stdexcept>

#include "environment.h"
#include "record_bindings.h"

namespace nb = nanobind;

namespace tempera {

namespace {

using Pixels = nb::ndarray<const float, nb::ndim<3>, nb::c_contig, nb::device::cpu>;

// An environment outside any scene, for tests of its lookup and sampling.
struct PyEnvironment {
    Pixels pixels;  // kept alive: the environment borrows them
    Environment env;
    PyEnvironment(const World& world, Pixels p) : pixels(p) {
        if (p.shape(2) != 4) throw std::invalid_argument("the map must be (height, width, 4)");
        env = Environment(world, p.data(), int(p.shape(1)), int(p.shape(0)));
    }
};

}  // namespace

void bind_world(nb::module_& m) {
    nb::enum_<EnvironmentProjection>(m, "EnvironmentProjection")
        .value("EQUIRECTANGULAR", EnvironmentProjection::Equirectangular)
        .value("MIRRORBALL", EnvironmentProjection::MirrorBall);
    nb::enum_<TexelInterpolation>(m, "TexelInterpolation")
        .value("LINEAR", TexelInterpolation::Linear)
        .value("CLOSEST", TexelInterpolation::Closest);
    m.attr("WORLD_VISIBLE_CAMERA") = kWorldVisibleCamera;
    m.attr("WORLD_VISIBLE_DIFFUSE") = kWorldVisibleDiffuse;
    m.attr("WORLD_VISIBLE_GLOSSY") = kWorldVisibleGlossy;
    m.attr("WORLD_VISIBLE_TRANSMISSION") = kWorldVisibleTransmission;

    nb::class_<World> c(m, "World", "The world record the core renders with (environment.h).");
    c.def(nb::init<>());
    vec3_property<World, &World::color>(c, "color");
    vec3_property<World, &World::map_scale>(c, "map_scale");
    c.def_rw("projection", &World::projection)
        .def_rw("interpolation", &World::interpolation)
        .def_rw("to_texture", &World::to_texture)
        .def_rw("visibility", &World::visibility);

    nb::class_<PyEnvironment>(m, "EnvironmentMap", "An environment map alone, for tests.")
        .def(nb::init<const World&, Pixels>(), nb::arg("world"), nb::arg("pixels"))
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
