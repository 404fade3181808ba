#include "metropolis.h"

#include "budget_split.h"
#include "ladder_schedule.h"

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
    for (size_t k = 0; k < eps_rel.size(); ++k) {
        double e = eps_rel[k];
        if (!(e >= 0.0)) throw std::invalid_argument("eps values must not be negative or NaN");
        if (std::isinf(e) && k + 1 != eps_rel.size())
            throw std::invalid_argument("only the last (hottest) level may be independent (eps = infinity)");
    }
    const MutationParams& m = mutation;
    if (!(m.s1 > 0.0) || !(m.s2 >= m.s1) || !(m.s2 <= 0.5))
        throw std::invalid_argument("mutation sizes need 0 < s1 <= s2 <= 0.5");
    if (!(m.large_step_prob >= 0.0 && m.large_step_prob <= 1.0))
        throw std::invalid_argument("the large-step probability must lie in [0, 1]");
    if (exchange_interval < 0) throw std::invalid_argument("the exchange interval must be >= 0");
    if (chains <= 0 || chains > kMaxChains)
        throw std::invalid_argument("chains must lie in 1.." + std::to_string(kMaxChains) +
                                    " per worker, got " + std::to_string(chains));
    if (bootstrap < 0) throw std::invalid_argument("bootstrap samples must be >= 0");
    if (adapt_rounds < 0 || adapt_rounds > 20) throw std::invalid_argument("adapt rounds must lie in 0..20");
    if (!(target_acceptance >= 0.0 && target_acceptance < 1.0))
        throw std::invalid_argument("the target acceptance must lie in [0, 1)");
    if (extra_independent < 0 || extra_independent > 1024)
        throw std::invalid_argument("extra independent points must lie in 0..1024 per ladder step");
    if (auto_split && (eps_rel.size() < 2 || !std::isinf(eps_rel.back())))
        throw std::invalid_argument("the automatic split needs an independent top level (eps = infinity)");
    if (split_generation < 1) throw std::invalid_argument("the split's generation must be >= 1");
    if (extra_independent > 0 && !std::isinf(eps_rel.back()))
        throw std::invalid_argument("extra independent points need an independent top level (eps = infinity)");
    if (!(metropolis_weight > 0.0) || !std::isfinite(metropolis_weight))
        throw std::invalid_argument("the Metropolis weight must be positive and finite");
    if (pilot_round < 1) throw std::invalid_argument("the pilot's first round needs at least one generation");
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
    double sample_bytes = double(ladders_) * K_ * double(max_dims) * 16.0;
    if (sample_bytes > kMaxSampleBytes)
        throw std::invalid_argument(
            "the Metropolis chains' sample vectors would need " +
            std::to_string(int64_t(sample_bytes / (1 << 20))) + " MB (chains x path depth): lower "
            "the chains or the max bounces (at most " + std::to_string(int64_t(kMaxSampleBytes / (1 << 20))) +
            " MB per worker)");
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
    step_scale_.assign(K_, 1.f);
    round_accept_.assign(K_, 0.0);
    round_proposals_.assign(K_, 0.0);
    independent_.resize(K_);
    for (int k = 0; k < K_; ++k) independent_[k] = std::isinf(config_.eps_rel[k]);
    // The bootstrap streams through a bounded pool: its length costs time, not memory.
    // A ladder of one independent level needs neither b nor first states.
    bool needs_b = !(K_ == 1 && independent_[0]);
    n_boot_ = needs_b ? std::max<int64_t>(config_.bootstrap, 10 * int64_t(chains_.size())) : 0;
    boot_.reset(10 * int64_t(chains_.size()));
    boot_image_.assign(size_t(width) * height * 3, 0.0);
    stats_.resize(K_);
    ladder_I_.resize(K_);
    active_extra_ = config_.auto_split ? 0 : config_.extra_independent;  // auto: equal split first
    split_pending_ = config_.auto_split;
    tiles_x_ = (width + kSplitTile - 1) / kSplitTile;
    size_t tiles = size_t(tiles_x_) * ((height + kSplitTile - 1) / kSplitTile);
    if (config_.auto_split) {
        tile_sum_.assign(tiles, 0.0);
        tile_sq_.assign(tiles, 0.0);
        tile_n_.assign(tiles, 0.0);
    }
    exchange_ = ReplicaExchange(std::vector<double>(K_, 0.0));
    set_levels(0.0);
    bool adapt_steps = config_.target_acceptance > 0.0;
    if (config_.adapt_rounds > 0 && ((K_ > 1 && config_.exchange_interval > 0) || adapt_steps)) {
        pilot_rounds_left_ = config_.adapt_rounds;
        pilot_length_ = pilot_end_ = config_.pilot_round;
    }
}

uint64_t ChainPopulation::bootstrap_key(int64_t i) const {
    return hash_key(hash_key(config_.seed, uint64_t(config_.worker), kTagBootstrap), uint64_t(i));
}
uint64_t ChainPopulation::chain_key(int c) const {
    return hash_key(hash_key(config_.seed, uint64_t(config_.worker), kTagChain), uint64_t(c));
}

void ChainPopulation::set_levels(double b) {
    // Every level records one sample per ladder step; the independent one 1 + extra.
    // The mixture counts them with the weights beta_k (metropolis_weight): beta_k n_k.
    std::vector<double> eps(K_), n(K_, 1.0), counted(K_);
    bool split_chosen = int(mis_weight_.size()) == K_ && !std::isnan(split_share_);
    n[K_ - 1] += active_extra_;
    level_share_.resize(K_);
    mis_weight_.resize(K_);
    for (int k = 0; k < K_; ++k) {
        eps[k] = independent_[k] ? config_.eps_rel[k] : config_.eps_rel[k] * b;
        level_share_[k] = 1.0 / n[k];
        if (!split_chosen) mis_weight_[k] = independent_[k] ? 1.0 : config_.metropolis_weight;
        counted[k] = mis_weight_[k] * n[k];
    }
    mixture_.set(b, eps, counted);
    exchange_.set_eps(eps);
}

// The bootstrap's points are uniform over the film's sample area: path-traced samples, whose
// per-pixel sums (a box filter when the film splats: positions in its margin fall outside)
// are the image a render stopped before its first mutation shows.
void ChainPopulation::add_to_bootstrap_image(const PathValue& v) {
    add_tile_sample(v);
    if (!v.valid()) return;
    int pixel = v.at.pixel;
    if (film_.splats()) {
        int x = int(std::floor(v.at.film_x)), y = int(std::floor(v.at.film_y));
        if (x < 0 || y < 0 || x >= film_.width() || y >= film_.height()) return;
        pixel = y * film_.width() + x;
    }
    double* p = &boot_image_[3 * size_t(pixel)];
    p[0] += double(v.radiance.x);
    p[1] += double(v.radiance.y);
    p[2] += double(v.radiance.z);
}

bool ChainPopulation::finish_bootstrap() {
    boot_.finish();
    int64_t recorded = boot_.count();
    boot_used_ = recorded;
    boot_rejected_ = uint64_t(boot_.rejected());
    b_sum_ = boot_.sum();
    b_sq_ = boot_.sum_sq();
    b_cube_ = boot_.sum_cube();
    b_samples_ = uint64_t(recorded);
    for (int j = 0; j < kBBatches; ++j) {
        b_batch_sum_[j] = boot_.batch_sums()[j];
        b_batch_n_[j] = uint64_t(boot_.batch_counts()[j]);
    }
    if (n_boot_ == 0) {  // one independent level: every chain starts at a fresh point
        for (int c = 0; c < num_chains(); ++c) {
            samples_.reset(c, chain_key(c) ^ kTagBootstrap, chain_key(c));
            chains_[c].current = PathValue{};
        }
        boot_.release();
        running_ = true;
        return true;
    }
    double b = recorded > 0 ? b_sum_ / double(recorded) : 0.0;
    if (recorded > 1) {
        double var = std::max(b_sq_ / double(recorded) - b * b, 0.0);
        b_stderr_ = std::sqrt(var / double(recorded - 1));
    }
    if (!(b > 0.0) || !std::isfinite(b) || boot_.weighted_size() == 0) {
        message_ = recorded == 0
                       ? "the render stopped before the bootstrap finished: the image is black"
                       : "the bootstrap found no light reaching the camera in " +
                             std::to_string(recorded) + " samples: the image is black";
        boot_.release();
        return false;
    }
    set_levels(b);
    // Initial states. Level k's normalised target is w I/b + (1 - w) uniform with
    // w = b / (b + eps_k): a draw takes the I-sample with probability w (in proportion to
    // its weights max(I, tau)), the uniform sample otherwise. The independent level's state
    // is never splatted nor used before its first fresh step: any point does.
    int64_t nw = boot_.weighted_size();
    std::vector<double> cdf(static_cast<size_t>(nw));
    double total = 0;
    for (int64_t j = 0; j < nw; ++j) cdf[static_cast<size_t>(j)] = total += boot_.weight(j);
    const std::vector<BootstrapReservoir::Entry>& uniform = boot_.uniform_sample();
    for (int k = 0; k < K_; ++k) {
        double w = independent_[k] ? 0.0 : b / (b + mixture_.eps(k));
        for (int l = 0; l < ladders_; ++l) {
            Rng& rng = ladder_rng_[l];
            double pick = rng.uniform_double(), u = rng.uniform_double();
            const BootstrapReservoir::Entry* e;
            if (pick < w) {
                int64_t j = std::upper_bound(cdf.begin(), cdf.end(), u * total) - cdf.begin();
                e = &boot_.weighted_entry(std::min(j, nw - 1));  // u * total can round up
            } else {
                size_t j = std::min(size_t(u * double(uniform.size())), uniform.size() - 1);
                e = &uniform[j];
            }
            int c = at_level_[size_t(l) * K_ + k];
            samples_.reset(c, bootstrap_key(e->index), chain_key(c));
            chains_[c].current = e->value;
        }
    }
    boot_.release();
    running_ = true;
    return true;
}

void ChainPopulation::start_at_point(const float* x, int dims, const PathValue& value, double b) {
    if (!value.valid() || !(b > 0.0)) throw std::invalid_argument("the start point needs I >= 0 and b > 0");
    set_levels(b);
    b_sum_ = b;  // as if from one sample: the toy's b is given, not estimated
    b_sq_ = b * b;
    b_cube_ = b * b * b;
    b_samples_ = 1;
    for (int c = 0; c < num_chains(); ++c) {
        samples_.reset(c, chain_key(c) ^ kTagBootstrap, chain_key(c));
        for (int d = 0; d < dims; ++d) samples_.set_initial(c, d, x[d]);
        chains_[c].current = value;
    }
    boot_.release();
    running_ = true;
}

void ChainPopulation::splat(int level, const PathValue& v, double weight) {
    if (!(weight > 0.0) || !(v.I > 0.0)) return;  // nothing to add, or a guarded value
    weight *= step_weight_;
    if (config_.combine == Combine::Mis || K_ == 1) {  // one level: the same estimator
        double d = mixture_.mixture_density(v.I), beta = mis_weight_[level] * weight;
        film_.add(v.at, v.radiance, beta / d, beta * mixture_.mixture_density_db(v.I) / (d * d));
    } else if (level == 0) {
        double f = v.I + mixture_.eps(0);  // weight c_0 / f, c_0 = b + eps_0
        film_.add(v.at, v.radiance, weight * mixture_.level_weight(0, v.I), weight / f);
    }
    if (film_.keeps_levels())
        film_.add_level(level, v.at, v.radiance,
                        weight * level_share_[level] * mixture_.level_weight(level, v.I));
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
    bool fresh = independent_[k];
    double a = 0.0;
    if (!y.valid()) {
        ++s.rejected;
    } else if (fresh) {
        a = 1.0;  // the uniform density: every valid point is accepted
    } else {
        double eps = mixture_.eps(k), fx = x.I + eps, fy = y.I + eps;
        a = fx > 0.0 ? std::min(1.0, fy / fx) : 1.0;
    }
    ++s.proposals;
    if (samples_.large_step(c)) {
        // A large step proposes a uniform point: one more sample for estimating b.
        ++s.large_steps;
        add_b_sample(c % kBBatches, y);
    }
    s.acceptance_sum += a;
    // Expected-value splatting: the proposal with weight a, the current state with 1 - a.
    // The independent level splats its fresh point alone, like a path tracer (a guarded
    // one adds nothing, as the path tracer's zero).
    double keep = fresh ? 0.0 : 1.0 - a;
    if (fresh && split_pending_) add_tile_sample(y);
    splat(k, y, a);
    splat(k, x, keep);
    record_h(c, a * (y.valid() ? y.I : 0.0) + keep * x.I);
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

void ChainPopulation::add_b_sample(int batch, const PathValue& v) {
    ++b_samples_;
    ++b_batch_n_[batch];
    if (!v.valid()) return;  // a zero, as in the bootstrap
    b_sum_ += v.I;
    b_sq_ += v.I * v.I;
    b_cube_ += v.I * v.I * v.I;
    b_batch_sum_[batch] += v.I;
}

void ChainPopulation::record_extra(const PathValue& v) {
    if (!running_) return;
    int k = K_ - 1;
    add_b_sample(int(extra_samples_ % kBBatches), v);
    if (split_pending_) add_tile_sample(v);
    if (v.valid()) {
        splat(k, v, 1.0);
    } else {
        ++stats_[k].rejected;
    }
    ++extra_samples_;
}

void ChainPopulation::step_ladder(int l) {
    if (!running_) return;
    int32_t* at = &at_level_[size_t(l) * K_];
    for (int k = 0; k < K_; ++k) step_chain(at[k]);
    int64_t t = ++ladder_steps_[l];
    ++total_steps_;
    weighted_steps_ += step_weight_;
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
        // Round trips: a chain back at the bottom whose last end was the top.
        Chain& bottom = chains_[at[0]];
        if (bottom.last_end == 1) ++round_trips_;
        bottom.last_end = 0;
        chains_[at[K_ - 1]].last_end = 1;
    }
}

void ChainPopulation::clear_estimates() {
    film_.clear();
    for (LevelStats& s : stats_) s = LevelStats{};
    for (SlotBatch& b : batch_) b = SlotBatch{};
    exchange_.clear_counts();
    round_trips_ = 0;
    extra_samples_ = 0;
    total_steps_ = 0;
    weighted_steps_ = 0;
    // ladder_steps_ keeps counting: it only schedules the exchanges' parity.
}

double ChainPopulation::adapt_ladder() {
    const std::vector<uint64_t>& attempts = exchange_.attempts();
    const std::vector<double>& prob = exchange_.accept_probability_sums();
    std::vector<double> w(K_), rejection(size_t(K_ - 1));
    for (int k = 0; k < K_; ++k) w[k] = w_of_eps(config_.eps_rel[k]);
    double barrier = 0;
    for (int i = 0; i + 1 < K_; ++i) {
        if (attempts[i] == 0) return barrier_;  // nothing measured yet
        rejection[i] = 1.0 - prob[i] / double(attempts[i]);
        barrier += rejection[i];
    }
    std::vector<double> placed = equal_rejection_schedule(w, rejection);
    for (int k = 1; k + 1 < K_; ++k) config_.eps_rel[k] = eps_of_w(placed[k]);
    set_levels(mixture_.b());
    exchange_.clear_counts();
    barrier_ = barrier;
    return barrier;
}

void ChainPopulation::end_pilot_round() {
    // The last round adapts nothing: it lets the chains settle on the frozen ladder before
    // the image begins. Chains whose target just changed hold states of the old one (at
    // sharper levels, too many dim ones), and splatting at once biased the levels low:
    // -5% after 42 steps on the gappy toy, -7% on indirect_door at 32 spp.
    if (pilot_rounds_left_ == 1) {
        pilot_rounds_left_ = 0;
        pilot_generations_ = total_steps_ / ladders_;
        barrier_from_burn_in();
        clear_estimates();
        std::fill(round_accept_.begin(), round_accept_.end(), 0.0);
        std::fill(round_proposals_.begin(), round_proposals_.end(), 0.0);
        return;
    }
    if (K_ > 1 && config_.exchange_interval > 0) adapt_ladder();
    if (config_.target_acceptance > 0.0) {
        // Each finite level's step scale moves by exp(2 (acceptance - target)) per round, from
        // the round's own acceptance; bounded by 1/64 and the torus wrap's limit.
        for (int k = 0; k < K_; ++k) {
            const LevelStats& st = stats_[k];
            double n = double(st.proposals) - round_proposals_[k];
            if (independent_[k] || !(n > 0)) continue;
            double acceptance = (st.acceptance_sum - round_accept_[k]) / n;
            double scale = step_scale_[k] * std::exp(2.0 * (acceptance - config_.target_acceptance));
            step_scale_[k] = float(std::clamp(scale, 1.0 / 64.0, double(samples_.max_scale())));
            round_accept_[k] = st.acceptance_sum;
            round_proposals_[k] = double(st.proposals);
        }
    }
    --pilot_rounds_left_;
    pilot_length_ *= 2;
    // The settling round lasts at least kSettleSteps: the chains of a level whose eps moved
    // relax over tens of steps, the ladder as a whole (measured on the gappy toy, levels
    // 1-3 after 42 more steps: -5% with 8 settling steps, -1.5% with 32, none with 64).
    if (pilot_rounds_left_ == 1) pilot_length_ = std::max<int64_t>(pilot_length_, kSettleSteps);
    pilot_end_ += pilot_length_;
}

void ChainPopulation::barrier_from_burn_in() {
    // Lambda as the frozen ladder measured it in the settling round.
    const std::vector<uint64_t>& attempts = exchange_.attempts();
    const std::vector<double>& prob = exchange_.accept_probability_sums();
    double barrier = 0;
    for (size_t i = 0; i < attempts.size(); ++i) {
        if (attempts[i] == 0) return;
        barrier += 1.0 - prob[i] / double(attempts[i]);
    }
    barrier_ = barrier;
}

void ChainPopulation::add_tile_sample(const PathValue& v) {
    if (tile_n_.empty()) return;
    int x, y;
    if (film_.splats()) {
        x = std::clamp(int(std::floor(v.at.film_x)), 0, film_.width() - 1);
        y = std::clamp(int(std::floor(v.at.film_y)), 0, film_.height() - 1);
    } else {
        x = v.at.pixel % film_.width();
        y = v.at.pixel / film_.width();
    }
    size_t t = size_t(y / kSplitTile) * tiles_x_ + x / kSplitTile;
    tile_n_[t] += 1.0;
    if (!v.valid()) return;  // a guarded value counts as a zero, as in b
    tile_sum_[t] += v.I;
    tile_sq_[t] += v.I * v.I;
}

void ChainPopulation::choose_split() {
    // phi: the Metropolis levels' effective-sample fraction, from the autocorrelation of I
    // (effective_samples); it is also each level's balance-heuristic weight from here on.
    split_pending_ = false;
    double ess = 0, n = 0;
    std::vector<double> phi(K_, 1.0);
    for (int k = 0; k < K_; ++k) {
        if (independent_[k]) continue;
        double e = effective_samples(k), p = double(stats_[k].proposals);
        if (!std::isfinite(e) || !(p > 0)) continue;
        phi[k] = std::clamp(e / p, 0.02, 1.0);
        ess += e;
        n += p;
    }
    double mean_phi = n > 0 ? std::clamp(ess / n, 0.02, 1.0) : 1.0;
    BudgetSplit split = choose_budget_split(tile_sum_, tile_sq_, tile_n_, mean_phi, mixture_.b(), K_,
                                            config_.extra_independent);
    split_share_ = split.share;
    active_extra_ = split.extra;
    // The steps from here on carry (K + extra) / K times the paths of the ones before: they
    // count that much in the image (each step's estimate is unbiased, so any fixed weights
    // are; these are in proportion to the paths behind each).
    step_weight_ = double(K_ + active_extra_) / K_;
    for (int k = 0; k < K_; ++k) mis_weight_[k] = independent_[k] ? 1.0 : phi[k];
    set_levels(mixture_.b());
    std::vector<double>().swap(tile_sum_);
    std::vector<double>().swap(tile_sq_);
    std::vector<double>().swap(tile_n_);
}

uint64_t ChainPopulation::tempered_restarts() const {
    if (K_ < 2 || !independent_[K_ - 1]) return 0;
    return exchange_.accepts()[size_t(K_) - 2];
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
