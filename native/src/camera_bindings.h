// Python binding of the camera record (tempera._core.Camera and Projection): Python fills
// its fields by name, and the core reads the same struct (camera.h).
#pragma once
#include <nanobind/nanobind.h>

namespace tempera {

void bind_camera(nanobind::module_& m);

}  // namespace tempera
