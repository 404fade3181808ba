// Python bindings of the material records (tempera._core.MaterialDesc, LobeDesc, Instruction,
// ShadingProgram and the opcode enums) and the program test hook run_program.
#pragma once
#include <nanobind/nanobind.h>

namespace tempera {

void bind_materials(nanobind::module_& m);

}  // namespace tempera
