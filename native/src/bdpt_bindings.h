// Python bindings of bidirectional path tracing (tempera._core.BdptIntegrator) and its
// test hook (bdpt_mis_weights). Kept apart from bindings.cpp, which only calls bind_bdpt
// and tells it how to reach a Scene.
#pragma once
#include <nanobind/nanobind.h>
#include "scene.h"

namespace tempera {

using BdptSceneOf = const Scene& (*)(nanobind::handle scene_object);
void bind_bdpt(nanobind::module_& m, BdptSceneOf scene_of);

}  // namespace tempera
