#include "film.h"

#include <algorithm>
#include <cmath>

namespace tempera {

PixelFilter::PixelFilter(float width) : width_(width) {
    // Tabulate the window's CDF on [-width, width] and invert it.
    const int n = 1024;
    std::vector<double> cdf(n + 1, 0.0);
    for (int i = 0; i < n; ++i) {
        double x = (i + 0.5) / n;  // window coordinate in [0, 1]
        double w = 0.35875 - 0.48829 * std::cos(2 * M_PI * x) + 0.14128 * std::cos(4 * M_PI * x) -
                   0.01168 * std::cos(6 * M_PI * x);
        cdf[i + 1] = cdf[i] + std::max(w, 0.0);
    }
    for (double& c : cdf) c /= cdf[n];
    const int m = 1024;
    inverse_cdf_.resize(m + 1);
    int j = 0;
    for (int k = 0; k <= m; ++k) {
        double u = double(k) / m;
        while (j < n && cdf[j + 1] < u) ++j;
        double span = cdf[j + 1] - cdf[j];
        double frac = span > 0 ? (u - cdf[j]) / span : 0.0;
        double x = (j + std::min(std::max(frac, 0.0), 1.0)) / n;
        inverse_cdf_[k] = float((2.0 * x - 1.0) * width);
    }
}

float PixelFilter::sample(float u) const {
    float x = u * float(inverse_cdf_.size() - 1);
    int i = std::min(int(x), int(inverse_cdf_.size()) - 2);
    float f = x - float(i);
    return inverse_cdf_[i] * (1.f - f) + inverse_cdf_[i + 1] * f;
}

void Film::clear() {
    std::fill(sum_.begin(), sum_.end(), 0.0);
    std::fill(sum_sq_.begin(), sum_sq_.end(), 0.0);
    std::fill(count_.begin(), count_.end(), 0.0);
}

}  // namespace tempera
