// Where the levels of a ladder go: equal swap rejection per gap (non-reversible parallel
// tempering, Syed, Bouchard-Cote, Deligiannidis and Doucet, JRSS-B 2021).
//
// Normalised, level k is w_k I/b + (1 - w_k) uniform, w_k = b / (b + eps_k), from w = 1 (the
// target) down to the hottest level's w (0 for the independent level). The rejection rates
// r_i of the gaps, measured as mean swap acceptance probabilities, sum to the barrier
// Lambda; the cumulative rejection, interpolated linearly in w between the levels, is the
// schedule's communication profile, and the new levels sit at equal steps of it, so every
// gap rejects about Lambda / (K - 1). The round-trip rate is best with about 2 Lambda levels.
#pragma once
#include <vector>

namespace tempera {

// w: the levels' w, decreasing (K >= 2); rejection: the K - 1 gaps' rates in [0, 1].
// Returns the new w, with both ends kept. A ladder that rejects nothing keeps its w.
std::vector<double> equal_rejection_schedule(const std::vector<double>& w,
                                             const std::vector<double>& rejection);

// eps_k / b <-> w_k; eps = infinity is w = 0.
inline double w_of_eps(double eps_rel) { return 1.0 / (1.0 + eps_rel); }
inline double eps_of_w(double w) { return w > 0.0 ? 1.0 / w - 1.0 : 1.0 / 0.0; }

}  // namespace tempera
