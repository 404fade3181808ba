// Toy targets for testing the Metropolis code without a scene: the same ChainPopulation,
// driven by a plain loop that evaluates a density on [0,1]^d instead of tracing paths.
//
// The density is piecewise constant on a grid given by the caller (rows x cols):
//   f(u) = grid[floor(u1 * rows)][floor(u0 * cols)]   (rows = 1: a 1-D target in u0)
// times prod_{d=2}^{2+extra-1} 2 u_d, which integrates to 1. The extra coordinates are read
// only where the grid is non-zero, so, like light paths, different states read different
// dimensions. Zero cells make modes separated by gaps of zero density, and the integral of
// any union of cells is known exactly. The film has one "pixel" per column (u0), so the
// film is the estimate of the density's marginal in u0, times cols.
#pragma once
#include <algorithm>
#include <cstdint>
#include <vector>
#include "metropolis.h"

namespace tempera {

class ToyTarget {
  public:
    ToyTarget(std::vector<double> grid, int rows, int cols, int extra_dims);
    int dims() const { return (rows_ > 1 ? 2 : 1) + extra_; }
    int cols() const { return cols_; }
    // Reads the coordinates it needs through u(dim), like a path would.
    template <typename Uniform>
    PathValue evaluate(Uniform&& u) const {
        float u0 = u(0);
        int col = std::min(int(u0 * float(cols_)), cols_ - 1);
        int row = 0;
        if (rows_ > 1) row = std::min(int(u(1) * float(rows_)), rows_ - 1);
        double f = grid_[size_t(row) * cols_ + col];
        int first_extra = rows_ > 1 ? 2 : 1;
        if (f != 0.0)
            for (int d = 0; d < extra_; ++d) f *= 2.0 * double(u(first_extra + d));
        CameraSample at;
        at.pixel = col;  // the toy's film has the one-pixel filter: one pixel per column
        return make_path_value(Vec3(float(f)), at);
    }

  private:
    std::vector<double> grid_;
    int rows_, cols_, extra_;
};

class ToyMetropolis {
  public:
    ToyMetropolis(const ToyTarget& target, const MltConfig& config);
    // Uniform bootstrap through the population's keyed points; false when b = 0.
    bool bootstrap();
    // Every chain starts at x (dims() values) with b given: isolates mixing from the bootstrap.
    void start_at(const float* x, double b);
    void run(int64_t generations);
    ChainPopulation& population() { return population_; }
    const ToyTarget& target() const { return target_; }

  private:
    ToyTarget target_;
    ChainPopulation population_;
    uint64_t extra_next_ = 0;
};

// Test hook for the exchange move alone: N independent ladders whose level k holds the
// state with target I[n*K + k]; one sweep of the given parity permutes them. Returns, for
// each ladder and level, the index of the level whose state ended up there.
std::vector<int32_t> exchange_sweep_states(const double* I, int N, const std::vector<double>& eps,
                                           int parity, uint64_t seed);

}  // namespace tempera
