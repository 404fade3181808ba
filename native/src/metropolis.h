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
//               finish_bootstrap(n)    b, its standard error, initial states ~ f_k
//   a step:     for every chain c of ladder l: begin_proposal(c); sample(c, dim)...;
//               record_proposal(c, v); then step_ladder(l): accept/reject, expected-value
//               splats, and every exchange_interval steps an exchange sweep.
//               step() steps every ladder: a whole generation.
// Every step of a ladder adds one sample to each of its levels, so all levels hold the same
// number of samples, which the balance-heuristic normalisation relies on.
//
// Every random decision comes from streams keyed by (seed, worker, chain) or
// (seed, worker, ladder), so results do not depend on evaluation order.
#pragma once
#include <cstdint>
#include <string>
#include <vector>
#include "level_mixture.h"
#include "math.h"
#include "mlt_sampler.h"
#include "replica_exchange.h"
#include "splat_film.h"

namespace tempera {

enum class Combine : int { Mis = 0, Level0 = 1 };

struct MltConfig {
    std::vector<double> eps_rel{0.0};  // eps_k / b, one per level
    MutationParams mutation;
    int exchange_interval = 1;         // generations between exchange sweeps; 0: never
    Combine combine = Combine::Mis;
    bool level_images = false;         // keep each level's own estimate as well
    int chains = 4096;                 // all levels; rounded down to whole ladders (>= 1)
    int64_t bootstrap = 0;             // raised to at least 10 x chains
    uint64_t seed = 0;
    int worker = 0;
    void validate() const;             // throws std::invalid_argument
};

// One evaluation of a point: its contribution, the pixel it lands in, and the target
// I = luminance. I < 0 marks a guarded value (NaN, infinite or negative): never accepted.
struct PathValue {
    Vec3 radiance;
    CameraSample at;   // where it lands on the film
    double I = 0;
    bool valid() const { return I >= 0.0; }
};
PathValue make_path_value(const Vec3& radiance, const CameraSample& at);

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
    int64_t bootstrap_size() const { return int64_t(boot_.size()); }
    uint64_t bootstrap_key(int64_t i) const;
    void record_bootstrap(int64_t i, const PathValue& v) { boot_[size_t(i)] = v; }
    // Estimates b from the first `recorded` samples and draws each chain's initial state
    // in proportion to its level's target. False, with message(), when b = 0: the image
    // is black, and there is nothing to run.
    bool finish_bootstrap(int64_t recorded);
    // Toy targets: every chain starts at one point whose value is known, with b given.
    void start_at_point(const float* x, int dims, const PathValue& value, double b);

    // -- generations ----------------------------------------------------------------
    int num_chains() const { return int(chains_.size()); }
    int levels() const { return K_; }
    int ladders() const { return ladders_; }
    bool running() const { return running_; }
    void begin_proposal(int c) { samples_.start_iteration(c); }
    float sample(int c, int dim) { return samples_.get(c, dim); }
    void prefetch(int c, int dim) const { samples_.prefetch(c, dim); }
    int level_of(int c) const { return chains_[c].level; }
    void record_proposal(int c, const PathValue& v) { chains_[c].proposal = v; }
    void step_ladder(int l);
    void step() {
        for (int l = 0; l < ladders_; ++l) {
            if (l + kPrefetchLadders < ladders_) prefetch_ladder(l + kPrefetchLadders);
            step_ladder(l);
        }
    }
    // Forgets the splats and statistics so far but keeps the chains: a burn-in.
    void clear_estimates();
    int64_t ladder_steps(int l) const { return ladder_steps_[l]; }

    // -- results --------------------------------------------------------------------
    const SplatFilm& film() const { return film_; }
    // Steps per ladder, on average (ladders may be a step apart while a render runs).
    int64_t generations() const { return total_steps_ / ladders_; }
    // Steps recorded at each level: the normalisation of the film's sums.
    double steps_per_level() const { return double(total_steps_); }
    double b() const { return mixture_.b(); }  // the bootstrap's, which the films use
    // Every uniform sample of I so far (the bootstrap's and the large-step proposals'):
    // their count, sum and sum of squares, for a better b.
    uint64_t b_samples() const { return b_samples_; }
    double b_sum() const { return b_sum_; }
    double b_sum_sq() const { return b_sq_; }
    double b_stderr() const { return b_stderr_; }
    int64_t bootstrap_used() const { return boot_used_; }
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
    uint64_t chain_key(int c) const;

    MltConfig config_;
    int K_, ladders_;
    std::vector<Chain> chains_;
    PrimarySamplePool samples_;        // every chain's point: values, stamps, streams
    std::vector<int32_t> at_level_;    // ladder l, level k -> chain index
    std::vector<SlotBatch> batch_;
    std::vector<Rng> ladder_rng_;      // resampling and exchange decisions
    std::vector<PathValue> boot_;
    int64_t boot_used_ = 0;
    uint64_t boot_rejected_ = 0;
    double b_stderr_ = 0;
    double b_sum_ = 0, b_sq_ = 0;
    uint64_t b_samples_ = 0;
    LevelMixture mixture_;
    ReplicaExchange exchange_;
    SplatFilm film_;
    std::vector<LevelStats> stats_;
    std::vector<double> ladder_I_;     // scratch for the exchange sweep
    std::vector<int64_t> ladder_steps_;
    int64_t total_steps_ = 0;          // over all ladders
    bool running_ = false;
    std::string message_;
};

}  // namespace tempera
