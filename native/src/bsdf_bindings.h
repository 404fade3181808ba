// Test-only Python bindings of one BSDF (tempera._core.BsdfProbe): evaluate and sample a lobe
// set on arrays of directions, so that native/tests can check each lobe on its own (chi-square
// against the pdf, f cos / pdf against the sample weight, furnace energy, reciprocity).
#pragma once
#include <nanobind/nanobind.h>

namespace tempera {

void bind_bsdf_probe(nanobind::module_& m);

}  // namespace tempera
