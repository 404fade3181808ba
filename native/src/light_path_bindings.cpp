#include "light_path_bindings.h"

#include "light_paths.h"
#include "scene.h"

namespace nb = nanobind;

namespace tempera {

void bind_light_paths(nb::module_& m) {
    nb::class_<LightPaths>(m, "LightPaths")
        .def(nb::init<>())
        .def_rw("diffuse_bounces", &LightPaths::diffuse_bounces)
        .def_rw("glossy_bounces", &LightPaths::glossy_bounces)
        .def_rw("transmission_bounces", &LightPaths::transmission_bounces)
        .def_rw("transparent_bounces", &LightPaths::transparent_bounces)
        .def_rw("clamp_direct", &LightPaths::clamp_direct)
        .def_rw("clamp_indirect", &LightPaths::clamp_indirect)
        .def_rw("film_transparent", &LightPaths::film_transparent)
        .def_rw("exposure", &LightPaths::exposure);
    m.attr("TRI_VISIBLE_CAMERA") = int(kTriVisibleCamera);
    m.attr("TRI_VISIBLE_DIFFUSE") = int(kTriVisibleDiffuse);
    m.attr("TRI_VISIBLE_GLOSSY") = int(kTriVisibleGlossy);
    m.attr("TRI_VISIBLE_TRANSMISSION") = int(kTriVisibleTransmission);
    m.attr("TRI_VISIBLE_SHADOW") = int(kTriVisibleShadow);
    m.attr("TRI_HOLDOUT") = int(kTriHoldout);
    m.attr("TRI_DEFAULT") = int(kTriDefault);
    m.attr("LAMP_NO_SHADOW") = int(kLampNoShadow);
}

}  // namespace tempera
