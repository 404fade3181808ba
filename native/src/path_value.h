// One evaluation of a point of primary sample space: its contribution, the pixel it lands
// in, and the Metropolis target I = its luminance. I < 0 marks a guarded value (NaN,
// infinite or negative radiance): never accepted, always counted.
#pragma once
#include "math.h"

namespace tempera {

struct PathValue {
    Vec3 radiance;
    int pixel = 0;
    double I = 0;
    bool valid() const { return I >= 0.0; }
};
PathValue make_path_value(const Vec3& radiance, int pixel);

}  // namespace tempera
