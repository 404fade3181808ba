// The bootstrap as a stream: uniform points of primary sample space, as many as the budget
// gives, in memory that does not grow with their number.
//
// From every point it keeps only sums: b = mean(I), and batch sums for b's error. For the
// chains' first states it keeps two bounded samples of the stream, both chosen by keyed
// uniforms u_i (a hash of the point's key), so that neither depends on the order in which
// points arrive, only on which points arrived:
// - a uniform sample: the `capacity` points with the largest u_i;
// - a sample in proportion to I, by priority sampling (Duffield, Lund and Thorup, JACM 2007):
//   priority q_i = I_i / u_i, the `capacity` largest kept. With tau the next-largest
//   priority, a kept point stands for the weight max(I_i, tau), and sums of those weights
//   over the kept points are unbiased for sums of I over the whole stream. Resampling in
//   proportion to them draws from the stream in proportion to I (exactly when every point
//   with I > 0 was kept, since then tau = 0).
// Level k's normalised target is (I + eps_k) / (b + eps_k) = w I/b + (1 - w) with
// w = b / (b + eps_k): its first states come from the I-sample with probability w and
// from the uniform sample otherwise (see ChainPopulation::finish_bootstrap).
//
// Memory: 2 (capacity + 1) entries of 48 bytes. The old bootstrap stored every point, 24
// bytes each: a tenth of the path budget, 5.3 GB at 1920x1080 and 1024 spp.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>
#include "path_value.h"
#include "rng.h"

namespace tempera {

class BootstrapReservoir {
  public:
    struct Entry {
        double priority;
        int64_t index;       // the point's bootstrap index: its key is rebuilt from it
        PathValue value;
    };
    // Batches for b's error: sample i goes to batch i mod kBatches (see ChainPopulation).
    static constexpr int kBatches = 16;

    void reset(int64_t capacity) {
        capacity_ = std::max<int64_t>(capacity, 1);
        uniform_.clear();
        weighted_.clear();
        count_ = rejected_ = 0;
        sum_ = sum_sq_ = sum_cube_ = 0;
        std::fill(batch_sum_, batch_sum_ + kBatches, 0.0);
        std::fill(batch_count_, batch_count_ + kBatches, 0);
    }

    // Point i, with key `key` (its coordinates), evaluated to v.
    void offer(int64_t i, uint64_t key, const PathValue& v) {
        ++count_;
        ++batch_count_[i % kBatches];
        if (!v.valid()) { ++rejected_; return; }  // counted as a zero: never a first state
        sum_ += v.I;
        sum_sq_ += v.I * v.I;
        sum_cube_ += v.I * v.I * v.I;
        batch_sum_[i % kBatches] += v.I;
        // u in (0, 1]: 53 bits of a hash of the key, independent of the path's own uniforms.
        double u = double((hash_key(key, 0x7e5e7a0ull) >> 11) + 1) * 0x1p-53;
        push(uniform_, capacity_, Entry{u, i, v});
        if (v.I > 0.0) push(weighted_, capacity_ + 1, Entry{v.I / u, i, v});
    }

    int64_t count() const { return count_; }
    int64_t rejected() const { return rejected_; }
    double sum() const { return sum_; }
    double sum_sq() const { return sum_sq_; }
    double sum_cube() const { return sum_cube_; }
    const double* batch_sums() const { return batch_sum_; }
    const int64_t* batch_counts() const { return batch_count_; }

    // Sorts both samples best first, once the stream has ended, so that draws index them
    // in an order that depends on the kept points only.
    void finish() {
        std::sort_heap(uniform_.begin(), uniform_.end(), ranks_ahead);
        std::sort_heap(weighted_.begin(), weighted_.end(), ranks_ahead);
    }
    // After finish():
    const std::vector<Entry>& uniform_sample() const { return uniform_; }
    // The I-sample's kept points (the threshold entry, if any, is not one of them),
    // tau, and kept point j's weight max(I_j, tau).
    int64_t weighted_size() const { return std::min<int64_t>(int64_t(weighted_.size()), capacity_); }
    double threshold() const {
        return int64_t(weighted_.size()) > capacity_ ? weighted_.back().priority : 0.0;
    }
    const Entry& weighted_entry(int64_t j) const { return weighted_[size_t(j)]; }
    double weight(int64_t j) const { return std::max(weighted_[size_t(j)].value.I, threshold()); }
    void release() {
        std::vector<Entry>().swap(uniform_);
        std::vector<Entry>().swap(weighted_);
    }

  private:
    // True when a ranks ahead of b: a higher priority, ties broken on the index so that the
    // kept set does not depend on the arrival order. As a heap order, front() is the entry
    // that ranks last: the one to drop first.
    static bool ranks_ahead(const Entry& a, const Entry& b) {
        return a.priority != b.priority ? a.priority > b.priority : a.index < b.index;
    }
    static void push(std::vector<Entry>& heap, int64_t cap, const Entry& e) {
        if (int64_t(heap.size()) < cap) {
            heap.push_back(e);
            std::push_heap(heap.begin(), heap.end(), ranks_ahead);
        } else if (ranks_ahead(e, heap.front())) {
            std::pop_heap(heap.begin(), heap.end(), ranks_ahead);
            heap.back() = e;
            std::push_heap(heap.begin(), heap.end(), ranks_ahead);
        }
    }

    int64_t capacity_ = 1;
    std::vector<Entry> uniform_, weighted_;
    int64_t count_ = 0, rejected_ = 0;
    double sum_ = 0, sum_sq_ = 0, sum_cube_ = 0;
    double batch_sum_[kBatches] = {};
    int64_t batch_count_[kBatches] = {};
};

}  // namespace tempera
