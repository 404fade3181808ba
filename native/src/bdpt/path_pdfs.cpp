#include "path_pdfs.h"

#include <cmath>
#include <limits>

namespace tempera {

bool PathPdfs::possible(int s) const {
    if (s < 0 || s > k) return false;          // t = 0: the camera cannot be hit
    if (k == 1) return s == 0;                 // a light seen directly: its emission alone
    if (s == 0) return hittable;
    if (soft_light && s >= 2 && !delta[1]) return false;
    if (s == k) return camera_connectable && !delta[k - 1];
    // A connection joins x_{s-1} and x_s with smooth lobes (x_0 is a light: any light can be
    // sampled by next-event estimation).
    return !delta[s] && (s == 1 || !delta[s - 1]);
}

double mis_weight(const PathPdfs& path, int s, double exponent) {
    const int k = path.k;
    if (!path.possible(s)) return 0.0;
    // A delta vertex makes the densities on both sides of it a discrete probability that
    // every strategy able to produce the path shares: they count as 1.
    std::vector<double> pL = path.pL, pC = path.pC;
    for (int i = 1; i < k; ++i) {
        if (!path.delta[i]) continue;
        pL[i + 1] = 1.0;
        pC[i - 1] = 1.0;
    }
    constexpr double kNegInf = -std::numeric_limits<double>::infinity();
    auto lg = [&](double p) { return p > 0.0 && std::isfinite(p) ? std::log(p) : kNegInf; };
    // log p_j for every j: prefix sums of the light side, suffix sums of the camera side.
    std::vector<double> prefix(size_t(k) + 2, 0.0), suffix(size_t(k) + 2, 0.0);
    for (int i = 0; i <= k; ++i) prefix[i + 1] = prefix[i] + lg(pL[i]);
    for (int i = k; i >= 0; --i) suffix[i] = suffix[i + 1] + lg(pC[i]);
    auto log_p = [&](int j) {
        if (j == 1) return lg(path.pnee) + suffix[1];
        return prefix[j] + suffix[j];
    };
    double own = log_p(s);
    if (!(own > kNegInf)) return 0.0;
    double sum = 0.0;
    for (int j = 0; j <= k; ++j) {
        if (!path.possible(j)) continue;
        double l = log_p(j);
        if (!(l > kNegInf)) continue;
        sum += std::exp(exponent * (l - own));
    }
    double w = 1.0 / sum;
    return std::isfinite(w) ? w : 0.0;
}

}  // namespace tempera
