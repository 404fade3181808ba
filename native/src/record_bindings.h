// Helpers for binding the core's plain records with nanobind, shared by their bindings.
#pragma once
#include <nanobind/nanobind.h>
#include <nanobind/stl/array.h>

#include <array>

#include "math.h"

namespace tempera {

// A Vec3 field as a read-write property that takes and gives three floats.
template <class Record, Vec3 Record::*field>
void vec3_property(nanobind::class_<Record>& c, const char* name) {
    c.def_prop_rw(
        name, [](const Record& r) { const Vec3& v = r.*field; return std::array<float, 3>{v.x, v.y, v.z}; },
        [](Record& r, const std::array<float, 3>& v) { r.*field = Vec3(v[0], v[1], v[2]); });
}

inline std::array<float, 3> to_array(const Vec3& v) { return {v.x, v.y, v.z}; }

}  // namespace tempera
