// Python bindings of the Metropolis integrators (tempera._core.MltIntegrator) and their
// test hooks (ToyMetropolis, exchange_sweep_states, level_mixture_density). Kept apart
// from bindings.cpp, which only calls bind_mlt and tells it how to reach a Scene.
#pragma once
#include <nanobind/nanobind.h>
#include "scene.h"

namespace tempera {

using SceneOf = const Scene& (*)(nanobind::handle scene_object);
void bind_mlt(nanobind::module_& m, SceneOf scene_of);

}  // namespace tempera
