#include "ladder_schedule.h"

#include <algorithm>
#include <cmath>

namespace tempera {

std::vector<double> equal_rejection_schedule(const std::vector<double>& w,
                                             const std::vector<double>& rejection) {
    size_t K = w.size();
    std::vector<double> cumulative(K, 0.0);
    for (size_t i = 0; i + 1 < K; ++i)
        cumulative[i + 1] = cumulative[i] + std::clamp(rejection[i], 0.0, 1.0);
    double barrier = cumulative[K - 1];
    if (K < 3 || !(barrier > 0.0)) return w;
    std::vector<double> out(w);
    size_t seg = 0;
    for (size_t k = 1; k + 1 < K; ++k) {
        double target = barrier * double(k) / double(K - 1);
        while (seg + 2 < K && cumulative[seg + 1] < target) ++seg;
        double gap = cumulative[seg + 1] - cumulative[seg];
        double t = gap > 0.0 ? (target - cumulative[seg]) / gap : 0.0;
        out[k] = w[seg] + t * (w[seg + 1] - w[seg]);
    }
    // Strictly decreasing, so that no two levels coincide.
    for (size_t k = 1; k + 1 < K; ++k)
        out[k] = std::max(std::min(out[k], out[k - 1] * (1.0 - 1e-9)), w[K - 1]);
    return out;
}

}  // namespace tempera
