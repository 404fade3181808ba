// The automatic budget split between the independent level and the Metropolis levels.
//
// Per film tile t, uniform points give the mean m_t and second moment q_t of I. With N
// paths in all, a share s of them independent, the path tracer's relative variance of the
// tile is cv2_t / (s N a_t), cv2_t = q_t / m_t^2 - 1 (a_t: the tile's share of the film
// area). A level-0 chain puts N a_t m_t / b of its (1 - s) N samples in the tile, each
// worth b / I of luminance I: a count whose relative variance is tau b / ((1 - s) N a_t m_t),
// tau = 1 / phi the chains' integrated autocorrelation time (phi: their effective-sample
// fraction). The balance heuristic combines the two about as inverse-variance weighting
// does, so the tile's relative variance is 1 / (N a_t (s e_t + (1 - s) h_t)) with the
// per-path efficiencies e_t = 1 / cv2_t and h_t = phi m_t / b. The image's error, each
// tile's relative variance weighted by its area a_t and by g_t = m_t^2 / (m_t^2 + b^2), is
//     J(s) = sum_t g_t / (s e_t + (1 - s) h_t)      (a_t cancels against 1 / a_t),
// convex in s. g is the usual relative error's floor (pixels darker than the image's mean
// count as if they were that bright): without it, near-black tiles, where neither method
// finds light and cv2 is in the thousands, decided the split (measured on caustic: they
// sent it to 0.9, where the equal split renders it 2x better). Where the path tracer's paths are spread evenly (cv2 small) e wins and s
// rises; where rare bright paths carry the light (a caustic, light through a gap: cv2
// large) h wins and s falls. s is searched between the equal split (1 / K) and kMaxShare.
// The model takes every Metropolis level for level 0, and the within-tile spread includes
// the image's own variation inside a tile: both lean towards the chains.
#pragma once
#include <cmath>
#include <vector>

namespace tempera {

constexpr int kSplitTile = 16;          // film tiles of 16 x 16 pixels
constexpr double kMaxShare = 0.9;       // the independent level's most: the ladder stays alive
constexpr double kMinTileSamples = 8;   // a tile with fewer uniform points is not weighed

struct BudgetSplit {
    double share = 0;  // the independent level's share of all paths
    int extra = 0;     // extra independent points per ladder step for it
};

// Extra points per ladder step that give the independent level the share s of the paths
// (n_top / (K - 1 + n_top) = s, n_top = 1 + extra), at most max_extra.
inline int extra_for_share(double s, int levels, int max_extra) {
    double n_top = s * (levels - 1) / (1.0 - s);
    int extra = int(std::lround(n_top)) - 1;
    return extra < 0 ? 0 : extra > max_extra ? max_extra : extra;
}

inline BudgetSplit choose_budget_split(const std::vector<double>& sum, const std::vector<double>& sq,
                                       const std::vector<double>& count, double phi, double b,
                                       int levels, int max_extra) {
    std::vector<double> e, h, g;
    for (size_t t = 0; t < sum.size(); ++t) {
        if (count[t] < kMinTileSamples || !(sum[t] > 0)) continue;  // black or unseen: no error to weigh
        double m = sum[t] / count[t], q = sq[t] / count[t];
        double cv2 = std::max(q / (m * m) - 1.0, 1e-3);
        e.push_back(1.0 / cv2);
        h.push_back(phi * m / b);
        g.push_back(m * m / (m * m + b * b));
    }
    BudgetSplit best;
    best.share = 1.0 / levels;
    if (e.empty() || !(b > 0)) return best;
    double best_j = INFINITY;
    for (int extra = 0; extra <= max_extra; ++extra) {
        double s = (1.0 + extra) / (levels + extra);
        if (s > kMaxShare + 1e-9) break;
        double j = 0;
        for (size_t t = 0; t < e.size(); ++t) j += g[t] / (s * e[t] + (1.0 - s) * h[t]);
        if (j < best_j) {
            best_j = j;
            best.share = s;
            best.extra = extra;
        }
    }
    return best;
}

}  // namespace tempera
