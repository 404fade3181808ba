// Python bindings of the textures (tempera._core.ImageTexture) and their test-only,
// vectorised evaluators. Kept apart from bindings.cpp, which only calls bind_textures.
#pragma once
#include <nanobind/nanobind.h>

namespace tempera {

void bind_textures(nanobind::module_& m);

}  // namespace tempera
