// One evaluation of a point of primary sample space: its contribution, where it lands
// on the film, and the Metropolis target I = its luminance. I < 0 marks a guarded value (NaN,
// infinite or negative radiance): never accepted, always counted.
#pragma once
#include "film.h"
#include "math.h"

namespace tempera {

struct PathValue {
    Vec3 radiance;
    CameraSample at;   // where it lands on the film
    double I = 0;
    bool valid() const { return I >= 0.0; }
};
PathValue make_path_value(const Vec3& radiance, const CameraSample& at);

}  // namespace tempera
