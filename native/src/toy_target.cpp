#include "toy_target.h"

#include <numeric>
#include <stdexcept>

namespace tempera {

ToyTarget::ToyTarget(std::vector<double> grid, int rows, int cols, int extra_dims)
    : grid_(std::move(grid)), rows_(rows), cols_(cols), extra_(extra_dims) {
    if (rows <= 0 || cols <= 0 || grid_.size() != size_t(rows) * cols)
        throw std::invalid_argument("the toy grid must be rows x cols");
    if (extra_dims < 0) throw std::invalid_argument("extra dimensions must be >= 0");
    for (double v : grid_)
        if (!(v >= 0.0) || !std::isfinite(v)) throw std::invalid_argument("the toy density must be finite and >= 0");
}

ToyMetropolis::ToyMetropolis(const ToyTarget& target, const MltConfig& config)
    : target_(target), population_(config, target.cols(), 1, target.dims()) {}

bool ToyMetropolis::bootstrap() {
    int64_t n = population_.bootstrap_size();
    for (int64_t i = 0; i < n; ++i) {
        uint64_t key = population_.bootstrap_key(i);
        population_.record_bootstrap(i, target_.evaluate([key](int d) { return keyed_uniform(key, d); }));
    }
    return population_.finish_bootstrap();
}

void ToyMetropolis::start_at(const float* x, double b) {
    PathValue v = target_.evaluate([x](int d) { return x[d]; });
    population_.start_at_point(x, target_.dims(), v, b);
}

void ToyMetropolis::run(int64_t generations) {
    if (!population_.running()) return;
    int n = population_.num_chains();
    for (int64_t g = 0; g < generations; ++g) {
        for (int c = 0; c < n; ++c) {
            population_.begin_proposal(c);
            population_.record_proposal(
                c, target_.evaluate([this, c](int d) { return population_.sample(c, d); }));
        }
        // The extra independent points: fresh keyed points, splatted at the independent level.
        int extras = population_.extra_independent() * population_.ladders();
        for (int e = 0; e < extras; ++e) {
            uint64_t key = hash_key(population_.bootstrap_key(-1), extra_next_++);
            population_.record_extra(target_.evaluate([key](int d) { return keyed_uniform(key, d); }));
        }
        population_.step();
    }
}

std::vector<int32_t> exchange_sweep_states(const double* I, int N, const std::vector<double>& eps,
                                           int parity, uint64_t seed) {
    int K = int(eps.size());
    ReplicaExchange exchange(eps);
    std::vector<int32_t> where(size_t(N) * K);
    std::vector<double> level_I(K);
    for (int n = 0; n < N; ++n) {
        Rng rng(hash_key(seed, uint64_t(n)), 0);
        int32_t* perm = &where[size_t(n) * K];
        std::iota(perm, perm + K, 0);
        for (int k = 0; k < K; ++k) level_I[k] = I[size_t(n) * K + k];
        exchange.sweep(level_I.data(), parity, rng, [perm](int k) { std::swap(perm[k], perm[k + 1]); });
    }
    return where;
}

}  // namespace tempera
