#include "film.h"

#include <stdexcept>
#include <string>

namespace tempera {

namespace {
// The Blackman-Harris window at x in [0, 1].
double blackman_harris(double x) {
    return 0.35875 - 0.48829 * std::cos(2 * M_PI * x) + 0.14128 * std::cos(4 * M_PI * x) -
           0.01168 * std::cos(6 * M_PI * x);
}
}  // namespace

PixelFilter::PixelFilter(float width) : width_(width) {
    if (!(width > 0.f && width <= kMaxWidth))
        throw std::invalid_argument("the pixel filter width must lie in (0, " +
                                    std::to_string(int(kMaxWidth)) + "] pixels, got " +
                                    std::to_string(width));
    // Tabulate the window's CDF on [-width, width] and invert it.
    const int n = 1024;
    std::vector<double> cdf(n + 1, 0.0);
    for (int i = 0; i < n; ++i) cdf[i + 1] = cdf[i] + std::max(blackman_harris((i + 0.5) / n), 0.0);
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

    // The window for splatting, piecewise linear between kTable + 1 nodes over
    // [-width, width]. Its integral is the trapezoid sum (exact for a piecewise-linear
    // function), so dividing by it makes weight() integrate to 1 exactly, as the unbiased
    // estimator's normalisation assumes.
    table_scale_ = float(kTable) / (2.f * width);
    table_.resize(kTable + 2);
    double area = 0.0;
    for (int i = 0; i <= kTable; ++i) {
        table_[i] = float(std::max(blackman_harris(double(i) / kTable), 0.0));
        if (i > 0) area += 0.5 * (double(table_[i - 1]) + table_[i]);
    }
    area *= 2.0 * width / kTable;
    for (int i = 0; i <= kTable; ++i) table_[i] = float(table_[i] / area);
    table_[kTable + 1] = 0.f;  // read with weight 0 when x rounds to the last node

    // Cell weights: a sample uniform in cell i + d lies at offset d + u - 1/2 from the centre
    // of pixel i, u uniform in [0, 1): integrate weight() over [d - 1/2, d + 1/2].
    margin_ = std::max(int(std::ceil(width - 0.5f)), 0);
    cell_weight_.assign(size_t(2 * margin_ + 1), 0.f);
    const int steps = 1 << 16;  // midpoint rule per cell: error far below float precision
    for (int d = -margin_; d <= margin_; ++d) {
        double s = 0.0;
        for (int k = 0; k < steps; ++k) s += weight(float(d + (k + 0.5) / steps - 0.5));
        cell_weight_[size_t(d + margin_)] = float(s / steps);
    }
}

float PixelFilter::sample(float u) const {
    float x = u * float(inverse_cdf_.size() - 1);
    int i = std::min(int(x), int(inverse_cdf_.size()) - 2);
    float f = x - float(i);
    return inverse_cdf_[i] * (1.f - f) + inverse_cdf_[i + 1] * f;
}

Film::Film(int width, int height, float filter_width, bool splat)
    : width_(width), height_(height), filter_(filter_width), splat_(splat),
      grid_width_(width + 2 * margin()), grid_height_(height + 2 * margin()) {
    sums_.assign(kGroups * kRecord * pixels(), 0.0);
    count_.assign(kGroups * cells(), 0.0);
    sum_sq_.assign(splat ? 0 : 3 * pixels(), 0.0);
}

std::vector<double> Film::expected_weight() const {
    if (!splat_) return count_;  // w = 1: the expected sum of weights is the count
    std::vector<double> d(kGroups * pixels(), 0.0);
    int m = filter_.margin();
    for (int g = 0; g < kGroups; ++g)
    for (int y = 0; y < height_; ++y)
        for (int x = 0; x < width_; ++x) {
            double sum = 0.0;
            // Pixel (x, y) is cell (x + m, y + m); its footprint reaches m cells around.
            for (int dy = -m; dy <= m; ++dy) {
                const double* row = &count_[g * cells() + size_t(y + m + dy) * grid_width_ + (x + m)];
                double wy = filter_.cell_weight(dy), sx = 0.0;
                for (int dx = -m; dx <= m; ++dx) sx += row[dx] * filter_.cell_weight(dx);
                sum += wy * sx;
            }
            d[g * pixels() + size_t(y) * width_ + x] = sum;
        }
    return d;
}

void Film::clear() {
    for (auto* v : {&sums_, &count_, &sum_sq_})
        std::fill(v->begin(), v->end(), 0.0);
}

}  // namespace tempera
