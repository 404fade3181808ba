// A population of Metropolis chains over primary sample space: Kelemen PSSMLT, and replica
// exchange on relaxed targets (REMLT) when it has more than one level.
//
// The population is a set of ladders. Ladder l holds one chain per level k = 0..K-1, and
// level k targets f_k(x) = I(x) + eps_k, eps_k = eps_rel[k] * b. PSSMLT is the one-level
// ladder with eps_0 = 0. Ladder l owns chains l*K .. l*K+K-1 (a chain's index is also its
// slot in the caller's batch); exchanges permute which of them sits at which level, so a
// chain keeps its whole sampler state when it moves. The population does not know how a
// point is evaluated: the wavefront integrator
// (mlt_integrator.h) traces paths, and the toy targets (toy_target.h) call a function, and
// both drive exactly this code:
//
//   bootstrap:  for i < bootstrap_size(): record_bootstrap(i, value of keyed point i)
//               finish_bootstrap()     b, and initial states ~ f_k from a bounded pool
//               (bootstrap_reservoir.h): memory does not grow with the bootstrap's length
//   a step:     for every chain c of ladder l: begin_proposal(c); sample(c, dim)...;
//               record_proposal(c, v); then step_ladder(l): accept/reject, expected-value
//               splats, and every exchange_interval steps an exchange sweep.
//               step() steps every ladder: a whole generation.
// Every step of a ladder adds one sample to each of its levels, so all levels hold the same
// number of samples, which the balance-heuristic normalisation relies on.
//
// The independent level (eps = infinity, at the top of a ladder) samples the uniform
// density exactly: every step is a fresh point, the path tracer's own path, never rejected
// (guarded values aside), and only that fresh point is splatted. An exchange from it hands
// the level below an independent state: a tempered restart.
//
// Every random decision comes from streams keyed by (seed, worker, chain) or
// (seed, worker, ladder), so results do not depend on evaluation order.
#pragma once
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>
#include "bootstrap_reservoir.h"
#include "level_mixture.h"
#include "math.h"
#include "mlt_sampler.h"
#include "path_value.h"
#include "replica_exchange.h"
#include "splat_film.h"

namespace tempera {

enum class Combine : int { Mis = 0, Level0 = 1 };

struct MltConfig {
    std::vector<double> eps_rel{0.0};  // eps_k / b, one per level; the last may be infinity
    MutationParams mutation;
    int exchange_interval = 1;         // generations between exchange sweeps; 0: never
    Combine combine = Combine::Mis;
    bool level_images = false;         // keep each level's own estimate as well
    int chains = 4096;                 // all levels; rounded down to whole ladders (>= 1)
    // The pilot: rounds of pilot_round, 2 pilot_round, 4 pilot_round ... generations; after
    // each but the last, the levels move to equal swap rejection (ladder_schedule.h); the
    // last lets the chains settle on the frozen ladder. Its splats are then discarded (its
    // uniform samples of I still refine b). 0 rounds: no pilot; 1 round: burn-in only.
    int adapt_rounds = 0;
    int pilot_round = 8;
    // With a pilot: each level's small-step scale moves toward this acceptance rate after
    // every round (0: the sizes stay [s1, s2] at every level).
    double target_acceptance = 0.0;
    // Extra independent points per ladder step, beyond the top chain's own one: the
    // independent level's share of the paths (it needs an independent top level). They
    // count as n_top = 1 + extra in the balance heuristic.
    int extra_independent = 0;
    // The balance heuristic's weight of a Metropolis (finite-eps) sample relative to an
    // independent one: the mixture counts beta n_k samples at each finite level, and a
    // level-k sample adds beta_k f / sum_j beta_j n_j p_j. Any fixed beta > 0 keeps the
    // weights a partition of unity at every x, so the image stays unbiased; beta < 1
    // discounts correlated samples (a chain's n steps are worth fewer independent ones).
    double metropolis_weight = 1.0;
    // The automatic split (budget_split.h): after split_generation generations at the equal
    // split, the independent level's share of the paths and the levels' weights beta_k are
    // chosen from what the render measured; extra_independent is then the most extra points
    // it may give the independent level per ladder step (the slots traced for them).
    bool auto_split = false;
    int split_generation = 32;
    int64_t bootstrap = 0;             // raised to at least 10 x chains
    uint64_t seed = 0;
    int worker = 0;
    void validate() const;             // throws std::invalid_argument
};

// What settings may ask for: chains per worker, and the chains' primary-sample coordinates
// (chains x dimensions x 16 bytes), which --max-depth multiplies.
constexpr int kMaxChains = 1 << 20;
constexpr double kMaxSampleBytes = 2.0 * (1ull << 30);

// Batch lengths for the autocorrelation time: 4, 16, 64, 256, 1024 steps.
constexpr int kBatchScales = 5;
inline int batch_length(int scale) { return 4 << (2 * scale); }

struct LevelStats {
    uint64_t proposals = 0, accepted = 0, large_steps = 0, rejected = 0;
    double acceptance_sum = 0;        // sum of acceptance probabilities
    // Batch means of h = the expected-value splatted I, for the autocorrelation time.
    double h_sum = 0, h_sq = 0;
    double batch_sum[kBatchScales] = {}, batch_sq[kBatchScales] = {};
    uint64_t batches[kBatchScales] = {};
};

class ChainPopulation {
  public:
    // max_dims: the most primary-sample dimensions a point can read. splat_width: the
    // film's filter width when it splats, 0 for the one-pixel filter (see SplatFilm).
    ChainPopulation(const MltConfig& config, int width, int height, int max_dims,
                    float splat_width = 0.f);

    // -- bootstrap ------------------------------------------------------------------
    int64_t bootstrap_size() const { return n_boot_; }
    uint64_t bootstrap_key(int64_t i) const;
    void record_bootstrap(int64_t i, const PathValue& v) {
        boot_.offer(i, bootstrap_key(i), v);
        ++boot_recorded_;
        add_to_bootstrap_image(v);
    }
    // Estimates b from every recorded sample and draws each chain's initial state in
    // proportion to its level's target. False, with message(), when b = 0: the image is
    // black, and there is nothing to run. A ladder whose only level is independent needs
    // no bootstrap (bootstrap_size() is 0) and starts at once.
    bool finish_bootstrap();
    // Toy targets: every chain starts at one point whose value is known, with b given.
    void start_at_point(const float* x, int dims, const PathValue& value, double b);

    // -- generations ----------------------------------------------------------------
    int num_chains() const { return int(chains_.size()); }
    int levels() const { return K_; }
    int ladders() const { return ladders_; }
    bool running() const { return running_; }
    void begin_proposal(int c) {
        int k = chains_[c].level;
        samples_.start_iteration(c, independent_[k], step_scale_[k]);
    }
    float step_scale(int level) const { return step_scale_[level]; }
    // True when ladder l's coming step ends in an exchange sweep that includes the pair
    // (K-2, K-1): then its independent level's proposal must be independent of the past
    // (a restart offers it to level K-2); at other steps it may be stratified.
    bool top_pair_exchanges_next(int l) const {
        int interval = config_.exchange_interval;
        int64_t t = ladder_steps_[l] + 1;
        return K_ > 1 && interval > 0 && t % interval == 0 &&
               int((t / interval) & 1) == ((K_ - 2) & 1);
    }
    bool independent(int level) const { return independent_[level]; }
    float sample(int c, int dim) { return samples_.get(c, dim); }
    void set_sample(int c, int dim, float value) { samples_.set(c, dim, value); }
    void prefetch(int c, int dim) const { samples_.prefetch(c, dim); }
    int level_of(int c) const { return chains_[c].level; }
    void record_proposal(int c, const PathValue& v) { chains_[c].proposal = v; }
    // One of the extra independent points (a fresh uniform point, evaluated to v).
    void record_extra(const PathValue& v);
    // Extra points per ladder step now (the automatic split may change it once), and the
    // most there can be (the slots the integrator keeps for them).
    int extra_independent() const { return active_extra_; }
    int max_extra_independent() const { return config_.extra_independent; }
    // The automatic split's outcome: the independent level's share of the paths (NaN
    // before it is decided or without it) and each level's balance-heuristic weight.
    double independent_share() const { return split_share_; }
    const std::vector<double>& mis_weights() const { return mis_weight_; }
    uint64_t extra_samples() const { return extra_samples_; }
    void step_ladder(int l);
    void step() {
        for (int l = 0; l < ladders_; ++l) {
            if (l + kPrefetchLadders < ladders_) prefetch_ladder(l + kPrefetchLadders);
            step_ladder(l);
        }
        if (pilot_rounds_left_ > 0 && total_steps_ >= pilot_end_ * ladders_) end_pilot_round();
        if (split_pending_ && pilot_rounds_left_ == 0 &&
            total_steps_ >= int64_t(config_.split_generation) * ladders_)
            choose_split();
    }
    // Moves the levels to equal swap rejection, from the mean acceptance probabilities
    // since the last call, and clears those counts. Returns the barrier they measured.
    double adapt_ladder();
    bool in_pilot() const { return pilot_rounds_left_ > 0; }
    double barrier() const { return barrier_; }  // Lambda at the last adaptation
    // Forgets the splats and statistics so far but keeps the chains: a burn-in.
    void clear_estimates();
    int64_t ladder_steps(int l) const { return ladder_steps_[l]; }

    // -- results --------------------------------------------------------------------
    const SplatFilm& film() const { return film_; }
    // Steps per ladder, on average (ladders may be a step apart while a render runs),
    // the pilot's included.
    int64_t generations() const { return total_steps_ / ladders_ + pilot_generations_; }
    // Steps recorded at each level: the normalisation of the film's sums.
    // With the automatic split, a step after it carries (K + extra) / K times the paths of
    // one before, and counts that much: every splat is weighted by its step's weight, and
    // this is their sum (the plain step count without the split).
    double steps_per_level() const { return weighted_steps_; }
    double b() const { return mixture_.b(); }  // the bootstrap's, which the films use
    // Every uniform sample of I so far (the bootstrap's and the large-step proposals'):
    // their count, sum and sum of squares, for a better b.
    uint64_t b_samples() const { return b_samples_; }
    double b_sum() const { return b_sum_; }
    double b_sum_sq() const { return b_sq_; }
    double b_sum_cube() const { return b_cube_; }  // for b's skewness (its interval)
    double b_stderr() const { return b_stderr_; }
    // b's samples in batches (bootstrap sample i in batch i mod kBatches, the large steps
    // of chain c in batch c mod kBatches): independent streams, for b's error.
    static constexpr int kBBatches = BootstrapReservoir::kBatches;
    const double* b_batch_sums() const { return b_batch_sum_; }
    const uint64_t* b_batch_counts() const { return b_batch_n_; }
    // Swaps accepted into the level below the independent one: tempered restarts.
    uint64_t tempered_restarts() const;
    // Chains that went from level 0 to the hottest level and back, since the estimates began.
    uint64_t round_trips() const { return round_trips_; }
    int64_t bootstrap_used() const { return boot_used_; }
    // Bootstrap samples recorded so far, and their radiance summed per pixel (H, W, 3):
    // times the film's sample area / recorded, the path tracer's estimate of the image.
    uint64_t bootstrap_recorded() const { return boot_recorded_; }
    const std::vector<double>& bootstrap_image() const { return boot_image_; }
    uint64_t bootstrap_rejected() const { return boot_rejected_; }
    const std::vector<LevelStats>& level_stats() const { return stats_; }
    const ReplicaExchange& exchange() const { return exchange_; }
    const LevelMixture& mixture() const { return mixture_; }
    const std::string& message() const { return message_; }
    void set_message(const std::string& m) { message_ = m; }
    // Effective samples per level: steps / integrated autocorrelation time of h, from
    // batch means at the longest batch length with at least two batches per chain (shorter
    // batches underestimate long correlations). NaN before the run is long enough (8 steps).
    double effective_samples(int level) const;

  private:
    struct Chain {
        PathValue current, proposal;
        int level = 0;                 // where exchanges have put it in its ladder
        int8_t last_end = -1;          // the last end of the ladder it visited: 0 bottom, 1 top
    };
    struct SlotBatch {                 // per (ladder, level): does not move with a swap
        double sum[kBatchScales] = {};
        int64_t steps = 0;
    };
    static constexpr int kPrefetchLadders = 4;
    void prefetch_ladder(int l) const {
        for (int k = 0; k < K_; ++k) {
            int c = at_level_[size_t(l) * K_ + k];
            const Chain& ch = chains_[c];
            film_.prefetch(ch.current.at.pixel);
            film_.prefetch(ch.proposal.at.pixel);
            samples_.prefetch_restore(c);
        }
    }
    void set_levels(double b);
    void splat(int level, const PathValue& v, double weight);
    void step_chain(int c);
    void record_h(int c, double h);
    void add_b_sample(int batch, const PathValue& v);  // one more uniform sample of I
    // Per film tile: sums of I and I^2 over the uniform points (bootstrap and independent
    // level), the within-tile spread the automatic split weighs against the chains.
    void add_tile_sample(const PathValue& v);
    void choose_split();
    std::vector<double> tile_sum_, tile_sq_, tile_n_;
    int tiles_x_ = 0;
    int active_extra_ = 0;
    bool split_pending_ = false;
    double split_share_ = std::nan("");
    double step_weight_ = 1.0, weighted_steps_ = 0.0;
    uint64_t chain_key(int c) const;

    MltConfig config_;
    int K_, ladders_;
    std::vector<Chain> chains_;
    PrimarySamplePool samples_;        // every chain's point: values, stamps, streams
    std::vector<int32_t> at_level_;    // ladder l, level k -> chain index
    std::vector<SlotBatch> batch_;
    std::vector<Rng> ladder_rng_;      // resampling and exchange decisions
    BootstrapReservoir boot_;
    int64_t n_boot_ = 0;
    std::vector<char> independent_;    // per level: eps = infinity
    double b_batch_sum_[kBBatches] = {};
    uint64_t b_batch_n_[kBBatches] = {};
    int64_t boot_used_ = 0;
    uint64_t boot_rejected_ = 0;
    uint64_t boot_recorded_ = 0;
    void add_to_bootstrap_image(const PathValue& v);
    std::vector<double> boot_image_;
    double b_stderr_ = 0;
    double b_sum_ = 0, b_sq_ = 0, b_cube_ = 0;
    uint64_t b_samples_ = 0;
    LevelMixture mixture_;
    ReplicaExchange exchange_;
    SplatFilm film_;
    std::vector<LevelStats> stats_;
    std::vector<double> ladder_I_;     // scratch for the exchange sweep
    std::vector<int64_t> ladder_steps_;
    int64_t total_steps_ = 0;          // over all ladders, since the pilot
    void end_pilot_round();
    void barrier_from_burn_in();
    static constexpr int64_t kSettleSteps = 64;
    uint64_t round_trips_ = 0;
    uint64_t extra_samples_ = 0;
    std::vector<double> level_share_;  // 1 / n_k: a level's own image is normalised per step
    std::vector<double> mis_weight_;   // beta_k: metropolis_weight, 1 at the independent level
    int pilot_rounds_left_ = 0;
    std::vector<float> step_scale_;    // per level
    std::vector<double> round_accept_, round_proposals_;  // the stats when the round began
    int64_t pilot_end_ = 0, pilot_length_ = 0, pilot_generations_ = 0;
    double barrier_ = std::nan("");
    bool running_ = false;
    std::string message_;
};

}  // namespace tempera
