// Python binding of the world record (tempera._core.World and its enums): Python fills its
// fields by name, and the core reads the same struct (environment.h).
#pragma once
#include <nanobind/nanobind.h>

namespace tempera {

void bind_world(nanobind::module_& m);

}  // namespace tempera
