// Replica exchange between the levels of one ladder (REMLT).
//
// Level k targets f_k(x) = I(x) + eps_k. Adjacent levels k, k+1 swap their states with the
// Metropolis probability min(1, f_k(x_{k+1}) f_{k+1}(x_k) / (f_k(x_k) f_{k+1}(x_{k+1}))),
// which leaves the product of the level targets invariant. The ratio is taken in log
// space, so eps from 1e-30 b to 1e30 b and any float radiance stay finite. Sweeps
// alternate between the even pairs (0,1), (2,3), ... and the odd pairs (1,2), (3,4), ...,
// so that within a sweep the pairs are disjoint and each decision sees the states as they are.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>
#include "rng.h"

namespace tempera {

// log of the swap ratio between states with targets I_a (at level a) and I_b (at level b).
// +inf when the current pair has zero density and the swapped pair does not; NaN (never
// accepted) when both do.
double exchange_log_ratio(double I_a, double I_b, double eps_a, double eps_b);

class ReplicaExchange {
  public:
    ReplicaExchange() = default;
    explicit ReplicaExchange(std::vector<double> eps) : eps_(std::move(eps)),
        attempts_(eps_.size() > 1 ? eps_.size() - 1 : 0, 0), accepts_(attempts_.size(), 0),
        accept_prob_(attempts_.size(), 0.0) {}

    // New eps values for the same number of levels, keeping the counts and the storage.
    void set_eps(const std::vector<double>& eps) { eps_.assign(eps.begin(), eps.end()); }
    int levels() const { return int(eps_.size()); }
    const std::vector<double>& eps() const { return eps_; }

    // One sweep over the pairs of the given parity. I[k] is the target of the state at
    // level k; swap(k) is called to exchange the states of levels k and k+1, and I is
    // updated to match. Uses one uniform from rng per attempted pair.
    template <typename Swap>
    void sweep(double* I, int parity, Rng& rng, Swap&& swap) {
        int K = levels();
        for (int k = parity & 1; k + 1 < K; k += 2) {
            double log_r = exchange_log_ratio(I[k], I[k + 1], eps_[k], eps_[k + 1]);
            // u in (0, 1], so log(u) is finite; NaN compares false and is rejected.
            double u = 1.0 - rng.uniform_double();
            ++attempts_[k];
            // The acceptance probability itself, not the 0/1 outcome: a far less noisy
            // estimate of the pair's rejection rate (non-reversible PT, Syed et al. 2021).
            accept_prob_[k] += log_r >= 0.0 ? 1.0 : (log_r < 0.0 ? std::exp(log_r) : 0.0);
            if (log_r >= 0.0 || std::log(u) < log_r) {
                ++accepts_[k];
                std::swap(I[k], I[k + 1]);
                swap(k);
            }
        }
    }

    const std::vector<uint64_t>& attempts() const { return attempts_; }
    void clear_counts() {
        std::fill(attempts_.begin(), attempts_.end(), 0);
        std::fill(accepts_.begin(), accepts_.end(), 0);
        std::fill(accept_prob_.begin(), accept_prob_.end(), 0.0);
    }
    const std::vector<uint64_t>& accepts() const { return accepts_; }
    // Per pair: the sum of the acceptance probabilities over its attempts.
    const std::vector<double>& accept_probability_sums() const { return accept_prob_; }

  private:
    std::vector<double> eps_;
    std::vector<uint64_t> attempts_, accepts_;
    std::vector<double> accept_prob_;
};

}  // namespace tempera
