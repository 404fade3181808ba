#include "metropolis.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tempera {

namespace {
// Stream tags, so that no two uses of (seed, worker, index) share a stream.
constexpr uint64_t kTagBootstrap = 0xb0075ull, kTagChain = 0xc4a1ull, kTagLadder = 0x1add3ull;
}

void MltConfig::validate() const {
    if (eps_rel.empty()) throw std::invalid_argument("the eps ladder needs at least one level");
    for (double e : eps_rel)
        if (!(e >= 0.0) || !std::isfinite(e))
            throw std::invalid_argument("eps values must be finite and not negative");
    const MutationParams& m = mutation;
    if (!(m.s1 > 0.0) || !(m.s2 >= m.s1) || !(m.s2 <= 0.5))
        throw std::invalid_argument("mutation sizes need 0 < s1 <= s2 <= 0.5");
    if (!(m.large_step_prob >= 0.0 && m.large_step_prob <= 1.0))
        throw std::invalid_argument("the large-step probability must lie in [0, 1]");
    if (exchange_interval < 0) throw std::invalid_argument("the exchange interval must be >= 0");
    if (chains <= 0) throw std::invalid_argument("chains must be positive");
    if (bootstrap < 0) throw std::invalid_argument("bootstrap samples must be >= 0");
}

PathValue make_path_value(const Vec3& radiance, const CameraSample& at) {
    PathValue v;
    v.radiance = radiance;
    v.at = at;
    bool ok = is_finite(radiance) && radiance.x >= 0.f && radiance.y >= 0.f && radiance.z >= 0.f;
    // Luminance in double: a float sum of three values near FLT_MAX could overflow.
    v.I = ok ? 0.2126 * double(radiance.x) + 0.7152 * double(radiance.y) +
                   0.0722 * double(radiance.z)
             : -1.0;
    return v;
}

ChainPopulation::ChainPopulation(const MltConfig& config, int width, int height, int max_dims,
                                 float splat_width)
    : config_(config), K_(int(config.eps_rel.size())),
      ladders_(std::max(1, config.chains / std::max(1, int(config.eps_rel.size())))),
      film_(width, height, int(config.eps_rel.size()), config.level_images, splat_width) {
    config_.validate();
    chains_.resize(size_t(ladders_) * K_);
    samples_.resize(num_chains(), max_dims, config_.mutation);
    at_level_.resize(chains_.size());
    for (int c = 0; c < num_chains(); ++c) {
        at_level_[c] = c;
        chains_[c].level = c % K_;
    }
    batch_.resize(chains_.size());
    ladder_rng_.resize(ladders_);
    ladder_steps_.assign(ladders_, 0);
    for (int l = 0; l < ladders_; ++l)
        ladder_rng_[l].seed(hash_key(config_.seed, uint64_t(config_.worker), kTagLadder),
                            uint64_t(l));
    int64_t n_boot = std::max<int64_t>(config_.bootstrap, 10 * int64_t(chains_.size()));
    boot_.resize(size_t(n_boot));
    stats_.resize(K_);
    ladder_I_.resize(K_);
    exchange_ = ReplicaExchange(std::vector<double>(K_, 0.0));
    set_levels(0.0);
}

uint64_t ChainPopulation::bootstrap_key(int64_t i) const {
    return hash_key(hash_key(config_.seed, uint64_t(config_.worker), kTagBootstrap), uint64_t(i));
}
uint64_t ChainPopulation::chain_key(int c) const {
    return hash_key(hash_key(config_.seed, uint64_t(config_.worker), kTagChain), uint64_t(c));
}

void ChainPopulation::set_levels(double b) {
    std::vector<double> eps(K_), n(K_, 1.0);  // every level records the same number of steps
    for (int k = 0; k < K_; ++k) eps[k] = config_.eps_rel[k] * b;
    mixture_.set(b, eps, n);
    exchange_.set_eps(eps);
}

bool ChainPopulation::finish_bootstrap(int64_t recorded) {
    recorded = std::min<int64_t>(recorded, bootstrap_size());
    boot_used_ = recorded;
    double sum = 0, sum_sq = 0;
    for (int64_t i = 0; i < recorded; ++i) {
        const PathValue& v = boot_[size_t(i)];
        if (!v.valid()) { ++boot_rejected_; continue; }
        sum += v.I;
        sum_sq += v.I * v.I;
    }
    double b = recorded > 0 ? sum / double(recorded) : 0.0;
    b_sum_ = sum;
    b_sq_ = sum_sq;
    b_samples_ = uint64_t(recorded);
    if (recorded > 1) {
        double var = std::max(sum_sq / double(recorded) - b * b, 0.0);
        b_stderr_ = std::sqrt(var / double(recorded - 1));
    }
    if (!(b > 0.0) || !std::isfinite(b)) {
        message_ = recorded == 0
                       ? "the render stopped before the bootstrap finished: the image is black"
                       : "the bootstrap found no light reaching the camera in " +
                             std::to_string(recorded) + " samples: the image is black";
        return false;
    }
    set_levels(b);
    // Initial states: each level draws from the bootstrap samples in proportion to its
    // own target I + eps_k (guarded samples have weight 0), one draw per ladder.
    std::vector<double> cdf(static_cast<size_t>(recorded));
    for (int k = 0; k < K_; ++k) {
        double eps = mixture_.eps(k), total = 0;
        for (int64_t i = 0; i < recorded; ++i) {
            const PathValue& v = boot_[size_t(i)];
            total += v.valid() ? v.I + eps : 0.0;
            cdf[size_t(i)] = total;
        }
        for (int l = 0; l < ladders_; ++l) {
            double u = ladder_rng_[l].uniform_double() * total;
            int64_t i = std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin();
            i = std::min(i, recorded - 1);
            // u can round up to the total: step back over zero-weight entries.
            auto weight = [&](int64_t j) { const PathValue& v = boot_[size_t(j)];
                                           return v.valid() ? v.I + eps : 0.0; };
            while (i > 0 && !(weight(i) > 0.0)) --i;
            int c = at_level_[size_t(l) * K_ + k];
            samples_.reset(c, bootstrap_key(i), chain_key(c));
            chains_[c].current = boot_[size_t(i)];
        }
    }
    boot_.clear();
    boot_.shrink_to_fit();
    running_ = true;
    return true;
}

void ChainPopulation::start_at_point(const float* x, int dims, const PathValue& value, double b) {
    if (!value.valid() || !(b > 0.0)) throw std::invalid_argument("the start point needs I >= 0 and b > 0");
    set_levels(b);
    b_sum_ = b;  // as if from one sample: the toy's b is given, not estimated
    b_sq_ = b * b;
    b_samples_ = 1;
    for (int c = 0; c < num_chains(); ++c) {
        samples_.reset(c, chain_key(c) ^ kTagBootstrap, chain_key(c));
        for (int d = 0; d < dims; ++d) samples_.set_initial(c, d, x[d]);
        chains_[c].current = value;
    }
    boot_.clear();
    running_ = true;
}

void ChainPopulation::splat(int level, const PathValue& v, double weight) {
    if (!(weight > 0.0) || !(v.I > 0.0)) return;  // nothing to add, or a guarded value
    if (config_.combine == Combine::Mis) {
        double d = mixture_.mixture_density(v.I);
        film_.add(v.at, v.radiance, weight / d, weight * mixture_.mixture_density_db(v.I) / (d * d));
    } else if (level == 0) {
        double f = v.I + mixture_.eps(0);  // weight c_0 / f, c_0 = b + eps_0
        film_.add(v.at, v.radiance, weight * mixture_.level_weight(0, v.I), weight / f);
    }
    if (film_.keeps_levels())
        film_.add_level(level, v.at, v.radiance, weight * mixture_.level_weight(level, v.I));
}

void ChainPopulation::record_h(int c, double h) {
    int k = chains_[c].level;
    LevelStats& s = stats_[k];
    s.h_sum += h;
    s.h_sq += h * h;
    SlotBatch& bt = batch_[size_t(c / K_) * K_ + k];  // the (ladder, level) time series
    ++bt.steps;
    for (int j = 0; j < kBatchScales; ++j) {
        bt.sum[j] += h;
        int B = batch_length(j);
        if ((bt.steps & (B - 1)) == 0) {  // powers of two: a mask, not a division
            double m = bt.sum[j] / B;
            s.batch_sum[j] += m;
            s.batch_sq[j] += m * m;
            ++s.batches[j];
            bt.sum[j] = 0;
        }
    }
}

void ChainPopulation::step_chain(int c) {
    Chain& ch = chains_[c];
    int k = ch.level;
    LevelStats& s = stats_[k];
    const PathValue& x = ch.current;
    const PathValue& y = ch.proposal;
    double a = 0.0;
    if (!y.valid()) {
        ++s.rejected;
    } else {
        double eps = mixture_.eps(k), fx = x.I + eps, fy = y.I + eps;
        a = fx > 0.0 ? std::min(1.0, fy / fx) : 1.0;
    }
    ++s.proposals;
    if (samples_.large_step(c)) {
        // A large step proposes a uniform point: one more sample for estimating b.
        ++s.large_steps;
        ++b_samples_;
        if (y.valid()) {
            b_sum_ += y.I;
            b_sq_ += y.I * y.I;
        }
    }
    s.acceptance_sum += a;
    // Expected-value splatting: the proposal with weight a, the current state with 1 - a.
    splat(k, y, a);
    splat(k, x, 1.0 - a);
    record_h(c, a * (y.valid() ? y.I : 0.0) + (1.0 - a) * x.I);
    // Always draw the decision, so the streams do not depend on a.
    double u = samples_.rng(c).uniform_double();
    if (u < a) {
        ch.current = y;
        samples_.accept(c);
        ++s.accepted;
    } else {
        samples_.reject(c);
    }
}

void ChainPopulation::step_ladder(int l) {
    if (!running_) return;
    int32_t* at = &at_level_[size_t(l) * K_];
    for (int k = 0; k < K_; ++k) step_chain(at[k]);
    int64_t t = ++ladder_steps_[l];
    ++total_steps_;
    int interval = config_.exchange_interval;
    if (K_ > 1 && interval > 0 && t % interval == 0) {
        int parity = int((t / interval) & 1);
        for (int k = 0; k < K_; ++k) ladder_I_[k] = chains_[at[k]].current.I;
        // Whole chains move: sampler state, stamps, stream and current value together.
        exchange_.sweep(ladder_I_.data(), parity, ladder_rng_[l], [this, at](int k) {
            std::swap(at[k], at[k + 1]);
            chains_[at[k]].level = k;
            chains_[at[k + 1]].level = k + 1;
        });
    }
}

void ChainPopulation::clear_estimates() {
    film_.clear();
    for (LevelStats& s : stats_) s = LevelStats{};
    for (SlotBatch& b : batch_) b = SlotBatch{};
    exchange_.clear_counts();
    total_steps_ = 0;
    // ladder_steps_ keeps counting: it only schedules the exchanges' parity.
}

double ChainPopulation::effective_samples(int level) const {
    const LevelStats& s = stats_[level];
    double n = double(s.proposals);
    int scale = -1;
    for (int j = 0; j < kBatchScales; ++j)
        if (s.batches[j] >= 2 * uint64_t(ladders_) && s.batches[j] >= 2) scale = j;
    if (scale < 0) return std::nan("");
    double mean = s.h_sum / n;
    double var = s.h_sq / n - mean * mean;
    if (!(var > 1e-12 * mean * mean)) return n;  // a constant (up to rounding): all count
    double nb = double(s.batches[scale]);
    double bm = s.batch_sum[scale] / nb;
    double bvar = (s.batch_sq[scale] / nb - bm * bm) * nb / (nb - 1.0);
    // Integrated autocorrelation time from batch means: tau = B var(batch mean) / var(h).
    double tau = std::max(1.0, batch_length(scale) * std::max(bvar, 0.0) / var);
    return n / tau;
}

}  // namespace tempera
