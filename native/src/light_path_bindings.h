// Python binding of the Light Paths record (tempera._core.LightPaths, light_paths.h) and
// the TriangleFlag bits: Python fills fields by name and reads the bits from here.
#pragma once
#include <nanobind/nanobind.h>

namespace tempera {

void bind_light_paths(nanobind::module_& m);

}  // namespace tempera
