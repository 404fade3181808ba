// Python binding of the pass tracer (tempera._core.PassTracer, passes.h).
#pragma once
#include <nanobind/nanobind.h>
#include "mlt_bindings.h"

namespace tempera {

void bind_passes(nanobind::module_& m, SceneOf scene_of);

}  // namespace tempera
