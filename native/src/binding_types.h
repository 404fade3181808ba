// The array and GIL types every binding file uses, defined once.
#pragma once
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

namespace tempera {

// A read-only, C-contiguous CPU array argument (the exporter's numpy arrays, borrowed).
template <typename T>
using In = nanobind::ndarray<const T, nanobind::c_contig, nanobind::device::cpu>;
// Releases the GIL for the call: long native work runs while Python goes on.
using NoGil = nanobind::call_guard<nanobind::gil_scoped_release>;

}  // namespace tempera
