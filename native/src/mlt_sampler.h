// The Markov chains' points in primary sample space, evaluated lazily (Kelemen et al. 2002).
//
// A path reads coordinates by dimension. Only the coordinates a proposal actually reads are
// mutated, and each one remembers the iteration that last changed it (its stamp). When a
// coordinate is read again after k accepted iterations without it, it owes k small steps:
// this is exactly the chain in which every coordinate is mutated at every iteration, the
// one whose stationary distribution is the target, at the cost of the coordinates in use.
// A rejection restores the coordinates it touched and un-counts the iteration, so stamps
// count accepted iterations only.
//
// One chain's sampler state is its block of coordinates (values, stamps, backups) plus its
// counters and random stream; stamps are only meaningful against their own counters, so
// that whole state always travels together. Replica exchange moves chains between levels
// by index, which keeps each chain's state intact without copying it.
//
// Layout: all chains' blocks live in one array, chain after chain, max_dims coordinates
// each. The wavefront visits chains in increasing slot order and each bounce reads a few
// adjacent coordinates, so the reads stream through memory (and prefetch() hides the gaps).
// Thousands of separately allocated vectors made this the renderer's hottest cache miss.
#pragma once
#include <algorithm>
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

class PrimarySamplePool {
  public:
    // chains x max_dims coordinates. A path that reads beyond max_dims gets independent
    // uniforms there (callers size max_dims so that no path does).
    void resize(int chains, int max_dims, const MutationParams& p) {
        max_dims_ = max_dims;
        coords_.assign(size_t(chains) * max_dims, Coordinate{});
        state_.assign(size_t(chains), ChainState{});
        s2_ = float(p.s2);
        // exp(-ln(s2/s1) t) on a grid of t in [0, 1]; linear interpolation between nodes
        // is within 1e-6 relative (the curvature over a cell is (ln(s2/s1)/1024)^2 / 8).
        double log_ratio = std::log(p.s2 / p.s1);
        for (int i = 0; i <= kExpCells; ++i)
            exp_table_[i] = float(p.s2 * std::exp(-log_ratio * double(i) / kExpCells));
        large_step_prob_ = p.large_step_prob;
        // Variance of one small step, for the Gaussian stand-in when many steps are owed.
        double l2 = 2.0 * std::log(p.s2 / p.s1);
        step_sigma_ = float(p.s2 * std::sqrt(l2 > 0 ? (1.0 - std::exp(-l2)) / l2 : 1.0));
    }
    int chains() const { return int(state_.size()); }
    // The largest step scale: the wrap onto the torus needs offsets of at most 1/2.
    float max_scale() const { return 0.5f / s2_; }
    int max_dims() const { return max_dims_; }

    // Chain c at iteration 0, at the point of bootstrap sample `init_key`, with its own stream.
    void reset(int c, uint64_t init_key, uint64_t rng_key) {
        ChainState& s = state_[c];
        s = ChainState{};
        s.rng.seed(rng_key, 0x9e3779b97f4a7c15ull);
        Coordinate* x = block(c);
        for (int d = 0; d < max_dims_; ++d) x[d] = Coordinate{keyed_uniform(init_key, d), 0, 0, 0};
    }
    // Overrides one initial coordinate (toy targets start chains at a chosen point).
    void set_initial(int c, int dim, float value) {
        if (dim < max_dims_) block(c)[dim].value = value;
    }

    // always_large: the chain sits at the independent level, where every step is a fresh point.
    // scale: its level's small-step size, as a multiple of [s1, s2] (at most max_scale()).
    void start_iteration(int c, bool always_large = false, float scale = 1.f) {
        ChainState& s = state_[c];
        s.scale = scale;
        ++s.iteration;
        s.touched_end = 0;
        s.large = large_step_prob_ > 0 && s.rng.uniform_double() < large_step_prob_;
        s.large = s.large || always_large;
    }
    bool large_step(int c) const { return state_[c].large; }

    // The proposal's value of coordinate `dim` of chain c, mutated on first use this iteration.
    float get(int c, int dim) {
        ChainState& s = state_[c];
        if (__builtin_expect(dim >= max_dims_, 0)) return s.rng.uniform();
        Coordinate& x = coords_[size_t(c) * max_dims_ + dim];
        int32_t it = s.iteration, stamp = x.stamp;
        if (stamp == it) return x.value;  // already read in this proposal
        float v = x.value;
        x.backup_value = v;
        x.backup_stamp = stamp;
        s.touched_end = std::max(s.touched_end, dim + 1);
        uint32_t bits = s.rng.next_u32();
        if (__builtin_expect(it - stamp == 1, 1)) {
            // The common case: the current state read it too. Both candidates are cheap,
            // and selecting avoids a branch the random large steps would mispredict.
            float fresh = float(bits >> 8) * 0x1p-24f;
            float moved = kelemen_step(bits, v, s.scale);
            v = (s.large || stamp < s.last_large) ? fresh : moved;
        } else if (s.large || stamp < s.last_large) {
            // A large step draws afresh; so does a coordinate not read since the last
            // accepted large step, which is a fresh uniform there, and small steps applied
            // to a uniform point leave it uniform.
            v = float(bits >> 8) * 0x1p-24f;
        } else {
            v = perturb(s.rng, bits, v, it - stamp, s.scale);
        }
        x.value = v;
        x.stamp = it;
        return v;
    }

    // Sets coordinate `dim` of chain c's proposal (read it first, so that a rejection restores it).
    void set(int c, int dim, float value) {
        get(c, dim);
        if (dim < max_dims_) coords_[size_t(c) * max_dims_ + dim].value = value;
    }

    void accept(int c) {
        ChainState& s = state_[c];
        if (s.large) s.last_large = s.iteration;
    }
    void reject(int c) {
        ChainState& s = state_[c];
        Coordinate* x = block(c);
        for (int d = 0; d < s.touched_end; ++d)
            if (x[d].stamp == s.iteration) {
                x[d].value = x[d].backup_value;
                x[d].stamp = x[d].backup_stamp;
            }
        s.touched_end = 0;
        --s.iteration;
    }

    // The chain's own stream: it also draws the acceptance decisions.
    Rng& rng(int c) { return state_[c].rng; }
    // Hints that chain c will soon restore coordinates [0, touched_end) (a rejection).
    void prefetch_restore(int c) const {
        const char* x = reinterpret_cast<const char*>(coords_.data() + size_t(c) * max_dims_);
        int lines = std::min(state_[c].touched_end * int(sizeof(Coordinate)), 8 * 64) / 64 + 1;
        for (int i = 0; i < lines; ++i) __builtin_prefetch(x + 64 * i, 1);
    }
    // Hints that chain c will soon read coordinates from `dim` on (a bounce's block).
    void prefetch(int c, int dim) const {
        if (dim >= max_dims_) return;
        // A bounce reads 7 coordinates, 112 bytes: up to three cache lines.
        const char* x = reinterpret_cast<const char*>(coords_.data() + size_t(c) * max_dims_ + dim);
        __builtin_prefetch(x, 1);
        __builtin_prefetch(x + 64, 1);
        __builtin_prefetch(x + 111, 1);
        __builtin_prefetch(&state_[c], 1);
    }

  private:
    struct Coordinate {
        float value;
        int32_t stamp;          // accepted iterations of its chain: far below 2^31
        float backup_value;     // the value before this iteration touched it
        int32_t backup_stamp;
    };
    struct ChainState {
        Rng rng;
        int32_t iteration = 0, last_large = 0;
        int32_t touched_end = 0;  // coordinates [0, touched_end) may need restoring
        bool large = false;
        float scale = 1.f;        // this iteration's small-step scale (its level's)
    };
    Coordinate* block(int c) { return coords_.data() + size_t(c) * max_dims_; }

    // Kelemen's exponential offset: magnitude s2 * exp(-ln(s2/s1) u), in [s1, s2], random
    // sign, wrapped onto the unit torus so the proposal stays symmetric. The exponential
    // comes from a table: one call per coordinate per proposal made expf a hot spot.
    float kelemen_step(uint32_t bits, float v, float scale) const {
        // Bits 31..22 pick the cell, 21..1 the position in it, bit 0 the sign.
        uint32_t cell = bits >> 22;
        float frac = float((bits >> 1) & 0x1fffffu) * 0x1p-21f;
        float offset = scale * (exp_table_[cell] + frac * (exp_table_[cell + 1] - exp_table_[cell]));
        // The sign goes straight into the float's sign bit, and the wrap (|offset| <= 0.5,
        // so one add or subtract of 1 suffices) uses selects: random signs would make
        // branches mispredict half the time.
        float w = v + bits_float(float_bits(offset) ^ (bits << 31));
        w += w < 0.f ? 1.f : 0.f;
        w -= w >= 1.f ? 1.f : 0.f;
        return std::min(w, kOneMinusEpsilon);  // -tiny + 1 rounds to 1
    }
    // `owed` > 1 small steps, the first drawn from `bits`.
    float perturb(Rng& rng, uint32_t bits, float v, int32_t owed, float scale) const {
        // More than 16 owed steps are replaced by their sum's Gaussian limit (same variance):
        // close enough for a coordinate the current state does not use, and O(1) to draw.
        constexpr int32_t kExactSteps = 16;
        if (owed <= kExactSteps) {
            v = kelemen_step(bits, v, scale);
            for (int32_t i = 1; i < owed; ++i) v = kelemen_step(rng.next_u32(), v, scale);
            return v;
        }
        double u1 = 1.0 - double(bits) * 0x1p-32, u2 = rng.uniform_double();
        double g = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
        double w = double(v) + g * double(step_sigma_ * scale) * std::sqrt(double(owed));
        w -= std::floor(w);
        float f = float(w);
        return f < 1.f ? f : kOneMinusEpsilon;  // a value that rounds up to 1 stays below it
    }

    int max_dims_ = 0;
    std::vector<Coordinate> coords_;
    std::vector<ChainState> state_;
    static constexpr int kExpCells = 1024;
    float exp_table_[kExpCells + 1] = {};
    float s2_ = 1.f / 64.f, step_sigma_ = 0.f;
    double large_step_prob_ = 0.3;
};

}  // namespace tempera
