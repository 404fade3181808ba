// One Markov chain's point in primary sample space, evaluated lazily (Kelemen et al. 2002).
//
// A path reads coordinates by dimension. Only the coordinates a proposal actually reads are
// mutated, and each one remembers the iteration that last changed it (its stamp). When a
// coordinate is read again after k accepted iterations without it, it owes k small steps:
// this is exactly the chain in which every coordinate is mutated at every iteration, the
// one whose stationary distribution is the target, at the cost of the coordinates in use.
// A rejection restores the coordinates it touched and un-counts the iteration, so stamps
// count accepted iterations only.
//
// The whole object (values, stamps, counters and its random stream) is one chain's state:
// replica exchange swaps whole samplers, never bare coordinate vectors, because stamps
// are only meaningful against their own sampler's counters.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>
#include "rng.h"

namespace tempera {

// Kelemen's mutation sizes and the large-step probability.
struct MutationParams {
    double s1 = 1.0 / 1024.0;      // smallest small-step offset
    double s2 = 1.0 / 64.0;        // largest small-step offset
    double large_step_prob = 0.3;  // probability that a proposal is a fresh uniform point
};

// The counter-based uniform the bootstrap uses for sample `key`, dimension `dim`. A chain
// that starts from a bootstrap sample reproduces that sample's coordinates from the key alone.
inline float keyed_uniform(uint64_t key, int dim) {
    uint64_t h = hash_key(key, uint64_t(dim) + 0x5851f42d4c957f2dull);
    return float(h >> 40) * 0x1p-24f;
}

class PrimarySampleVector {
  public:
    // The point of bootstrap sample `init_key`, at iteration 0, with its own random stream.
    void reset(uint64_t init_key, uint64_t rng_key) {
        init_key_ = init_key;
        x_.clear();
        touched_.clear();
        iteration_ = 0;
        last_large_ = 0;
        large_ = false;
        rng_.seed(rng_key, 0x9e3779b97f4a7c15ull);
    }
    // Overrides the initial value of one coordinate (toy targets start chains at a point).
    void set_initial(int dim, float value) {
        grow(dim);
        x_[dim].value = value;
    }

    void set_params(const MutationParams& p) {
        s2_ = p.s2;
        log_ratio_ = std::log(p.s2 / p.s1);
        large_step_prob_ = p.large_step_prob;
        // Variance of one small step, for the Gaussian stand-in when many steps are owed.
        double l2 = 2.0 * log_ratio_;
        step_variance_ = p.s2 * p.s2 * (l2 > 0 ? (1.0 - std::exp(-l2)) / l2 : 1.0);
    }

    void start_iteration() {
        ++iteration_;
        touched_.clear();
        large_ = large_step_prob_ > 0 && rng_.uniform_double() < large_step_prob_;
    }
    bool large_step() const { return large_; }

    // The proposal's value of coordinate `dim`, mutated on first use in this iteration.
    float get(int dim) {
        grow(dim);
        Coordinate& c = x_[dim];
        if (c.stamp == iteration_) return c.value;  // already read in this proposal
        c.backup_value = c.value;
        c.backup_stamp = c.stamp;
        touched_.push_back(dim);
        if (c.stamp < last_large_) {
            // Not read since the last accepted large step: it is a fresh uniform point there,
            // and small steps applied to a uniform point leave it uniform.
            c.value = rng_.uniform();
        } else if (large_) {
            c.value = rng_.uniform();
        } else {
            c.value = perturb(c.value, iteration_ - c.stamp);
        }
        c.stamp = iteration_;
        return c.value;
    }

    void accept() {
        if (large_) last_large_ = iteration_;
    }
    void reject() {
        for (int dim : touched_) {
            Coordinate& c = x_[dim];
            c.value = c.backup_value;
            c.stamp = c.backup_stamp;
        }
        touched_.clear();
        --iteration_;
    }

    // The chain's own stream: it also draws the acceptance decisions.
    Rng& rng() { return rng_; }
    int64_t iteration() const { return iteration_; }
    int size() const { return int(x_.size()); }

  private:
    struct Coordinate {
        float value = 0;
        int64_t stamp = 0;
        float backup_value = 0;
        int64_t backup_stamp = 0;
    };
    // Coordinates beyond the end start at the bootstrap sample's values, stamped 0.
    void grow(int dim) {
        while (int(x_.size()) <= dim) {
            Coordinate c;
            c.value = keyed_uniform(init_key_, int(x_.size()));
            x_.push_back(c);
        }
    }
    // Kelemen's exponential offset: magnitude s2 * exp(-ln(s2/s1) u), in [s1, s2], random
    // sign, wrapped onto the unit torus so the proposal stays symmetric.
    float kelemen_step(float v) {
        uint32_t bits = rng_.next_u32();
        double u = double(bits >> 1) * 0x1p-31;
        double offset = s2_ * std::exp(-log_ratio_ * u);
        double w = double(v) + ((bits & 1u) ? offset : -offset);
        return wrap(w);
    }
    float perturb(float v, int64_t owed) {
        // Owed steps beyond a few dozen are replaced by their sum's Gaussian limit: exact
        // enough for a coordinate the current state does not use, and O(1) to draw.
        constexpr int64_t kExactSteps = 16;
        if (owed <= kExactSteps) {
            for (int64_t i = 0; i < owed; ++i) v = kelemen_step(v);
            return v;
        }
        double u1 = 1.0 - rng_.uniform_double(), u2 = rng_.uniform_double();
        double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
        return wrap(double(v) + g * std::sqrt(step_variance_ * double(owed)));
    }
    static float wrap(double w) {
        w -= std::floor(w);
        float f = float(w);
        // A value that rounds up to exactly 1.0 is clamped just below it.
        return f < 1.f ? f : kOneMinusEpsilon;
    }

    std::vector<Coordinate> x_;
    std::vector<int32_t> touched_;
    int64_t iteration_ = 0, last_large_ = 0;
    bool large_ = false;
    uint64_t init_key_ = 0;
    Rng rng_;
    double s2_ = 1.0 / 64.0, log_ratio_ = std::log(16.0), large_step_prob_ = 0.3;
    double step_variance_ = 0;
};

}  // namespace tempera
