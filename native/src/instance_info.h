// What the Object Info node reads of the instance a triangle belongs to: one row of
// kInstanceInfoWidth floats per instance, exported only when some material reads it.
// The columns are bound for the exporter as _core.InstanceInfo, so they are defined here only.
#pragma once

namespace tempera {

enum InstanceInfo : int {
    kInstanceLocation = 0,   // 3: the object's world location (its matrix's translation)
    kInstanceColor = 3,      // 4: the object's colour (Object > Viewport Display), RGBA
    kInstanceRandom = 7,     // 1: Cycles' per-instance random number in [0, 1]
    kInstanceInfoWidth = 8,
};

}  // namespace tempera
