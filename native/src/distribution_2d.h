// A piecewise-constant density over the unit square, from a grid of non-negative values:
// a marginal distribution over rows and one conditional distribution per row (pbrt's
// Distribution2D). Sampling inverts both CDFs, so neighbouring uniforms map to
// neighbouring points, which Metropolis mutations rely on.
#pragma once
#include <vector>

namespace tempera {

class Distribution2D {
  public:
    Distribution2D() = default;
    // values: rows of nu cells, row 0 first (v in [0, 1/nv)). Negative or non-finite
    // values count as 0.
    Distribution2D(const std::vector<float>& values, int nu, int nv);

    bool empty() const { return !(integral_ > 0.0); }
    // The mean of the values over the unit square.
    double integral() const { return integral_; }
    // A point (u, v) in [0, 1)^2 with density pdf; false if the distribution is empty.
    bool sample(float u1, float u2, float& u, float& v, float& pdf) const;
    // The density at (u, v).
    float pdf(float u, float v) const;

  private:
    int nu_ = 0, nv_ = 0;
    std::vector<float> values_;
    std::vector<double> row_cdf_;       // nv rows of nu + 1 entries, each from 0 to 1
    std::vector<double> marginal_cdf_;  // nv + 1 entries, from 0 to 1
    double integral_ = 0.0;
};

}  // namespace tempera
