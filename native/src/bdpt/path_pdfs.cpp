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
    // Scratch reused across calls (a weight is computed per connection: no allocation).
    thread_local std::vector<double> pL, pC, prefix, suffix;
    pL = path.pL;
    pC = path.pC;
    for (int i = 1; i < k; ++i) {
        if (!path.delta[i]) continue;
        pL[i + 1] = 1.0;
        pC[i - 1] = 1.0;
    }
    // p_j for every j from prefix products of the light side and suffix products of the
    // camera side, in doubles; the power heuristic needs them only relative to p_s. Paths
    // long or extreme enough to leave double's range take the same sums in log space.
    prefix.assign(size_t(k) + 2, 1.0);
    suffix.assign(size_t(k) + 2, 1.0);
    for (int i = 0; i <= k; ++i) prefix[i + 1] = prefix[i] * pL[i];
    for (int i = k; i >= 0; --i) suffix[i] = suffix[i + 1] * pC[i];
    auto p = [&](int j) { return j == 1 ? path.pnee * suffix[1] : prefix[j] * suffix[j]; };
    double own = p(s);
    if (std::isnormal(own) && std::isfinite(prefix[k + 1]) && std::isfinite(suffix[0])) {
        double sum = 0.0;
        for (int j = 0; j <= k; ++j) {
            if (!path.possible(j)) continue;
            double r = p(j) / own;
            sum += exponent == 2.0 ? r * r : std::pow(r, exponent);
        }
        double w = 1.0 / sum;
        if (std::isfinite(w) && sum > 0.0) return w;
    }
    constexpr double kNegInf = -std::numeric_limits<double>::infinity();
    auto lg = [&](double x) { return x > 0.0 && std::isfinite(x) ? std::log(x) : kNegInf; };
    for (int i = 0; i <= k; ++i) prefix[i + 1] = (i == 0 ? 0.0 : prefix[i]) + lg(pL[i]);
    prefix[0] = 0.0;
    suffix[k + 1] = 0.0;
    for (int i = k; i >= 0; --i) suffix[i] = suffix[i + 1] + lg(pC[i]);
    auto log_p = [&](int j) { return j == 1 ? lg(path.pnee) + suffix[1] : prefix[j] + suffix[j]; };
    double own_log = log_p(s);
    if (!(own_log > kNegInf)) return 0.0;
    double sum = 0.0;
    for (int j = 0; j <= k; ++j) {
        if (!path.possible(j)) continue;
        double l = log_p(j);
        if (!(l > kNegInf)) continue;
        sum += std::exp(exponent * (l - own_log));
    }
    double w = 1.0 / sum;
    return std::isfinite(w) ? w : 0.0;
}

}  // namespace tempera
