// PSSMLT and REMLT on the wavefront (--algorithm pssmlt | remlt): a ChainPopulation
// whose points are evaluated by tracing paths.
//
// Phases, each ended by the batch draining (n == 0), when the Python driver calls advance():
// - bootstrap: independent uniform points, refilling slots like the path tracer;
//   advance() estimates b, draws the initial states and starts the chains;
// - chains, in lockstep generations: slot c traces one proposal of chain c, then stays
//   idle; advance() steps every ladder (accept/reject, splats, exchanges) and starts the
//   next generation, or returns 0 when the budget is spent or stop() was called.
// Lockstep keeps every chain at the same number of steps even when a time budget stops the
// render. Letting each ladder run on as soon as its own proposals are in keeps batches
// fuller, but measured only ~5% less CPU time, and then a time budget would stop chains in
// regions of long paths after fewer steps than the others: a bias.
//
// The pixel is part of the primary sample: dimensions kDimPixelX/Y choose the film
// position uniformly over the image, and the filter dimensions use the path tracer's
// Blackman-Harris PixelFilter, so a small step moves the path across the film smoothly.
// A generation's camera rays start in film-tile order, for embree's sake (begin_generation).
//
// The independent level's fresh points choose their pixel from a rotated sweep over the
// film rather than at random, as the path tracer gives every pixel its share (random
// pixels cost 1.7x the path tracer's variance per path on cornell_area): marginally still
// uniform, so the splats stay unbiased. A point that an exchange will offer to the level
// below must be independent of that level's past, which a sweep is not: at the steps whose
// exchange sweep includes the top pair, the independent level draws its pixel at random.
#pragma once
#include <atomic>
#include <cstdint>
#include <vector>
#include "film.h"
#include "metropolis.h"
#include "scene.h"
#include "wavefront.h"

namespace tempera {

class MltIntegrator final : public PathSource {
  public:
    // proposals: the whole render's path budget over all workers (<= 0: unlimited, a
    // time budget ends it through stop()). Each worker runs ceil(its share / chains)
    // generations, so a fixed budget and thread count give a fixed image.
    MltIntegrator(const Scene& scene, const MltConfig& config, int num_workers, int64_t proposals);

    Wavefront& wavefront() { return wavefront_; }
    ChainPopulation& population() { return population_; }
    int start();
    int advance();
    void stop() { stopping_.store(true, std::memory_order_relaxed); }
    bool done() const { return phase_ == Phase::Done; }
    bool in_bootstrap() const { return phase_ == Phase::Bootstrap; }
    int64_t generation_budget() const { return generation_budget_; }
    int64_t bootstrap_done() const { return next_boot_; }

    bool start_path(int slot, CameraSample& sample) override;
    float sample(int slot, int dim) override;
    void prefetch(int slot, int dim) const override;
    void finish_path(int slot, const CameraSample& sample, const Vec3& radiance) override;

  private:
    enum class Phase { Bootstrap, Chains, Done };
    static constexpr int kTile = 8;     // film tile, in pixels, for ordering camera rays
    template <typename Uniform>
    CameraSample camera_sample(Uniform&& u, int& x, int& y) const;
    int begin_generation();
    CameraSample begin_extra(int slot);
    // The independent level's next pixel coordinates: its next cell, jittered.
    void stratify(float& ux, float& uy);
    int64_t stratified_cells() const;
    int chains() const { return population_.num_chains(); }
    bool stopping() const { return stopping_.load(std::memory_order_relaxed); }

    const Scene& scene_;
    PixelFilter filter_;
    ChainPopulation population_;
    Phase phase_ = Phase::Bootstrap;
    int64_t generation_budget_ = -1;  // -1: unlimited
    int64_t path_share_ = 0, paths_started_ = 0;  // this worker's path budget, and its chains' paths so far
    int64_t next_boot_ = 0;
    // The independent level's stratified film positions: sample n of this worker goes to
    // pixel (offset + n) mod pixels, the offset uniform per worker (Cranley-Patterson), so
    // every pixel's expected count is the same and the counts differ by at most one.
    int64_t stratified_next_ = 0, stratified_offset_ = 0;
    // Slots past the chains trace the extra independent points: fresh keyed points.
    int extras_ = 0;
    uint64_t extra_next_ = 0, config_seed_key_ = 0;
    std::vector<int64_t> slot_sample_;  // bootstrap: the sample each slot traces
    std::vector<uint64_t> slot_key_;
    std::vector<uint8_t> ready_;        // chains: the slot has not started this generation
    std::vector<CameraSample> camera_;  // chains: this generation's camera samples
    std::vector<int32_t> order_, tile_, tile_start_;  // chains: start order by film tile
    std::atomic<bool> stopping_{false};
    Wavefront wavefront_;
};

}  // namespace tempera
