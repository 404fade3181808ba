// The levels' normalised targets and the balance heuristic that combines them.
//
// Level j samples p_j(x) = (I(x) + eps_j) / c_j with c_j = b + eps_j: the primary sample
// space is the unit cube, so integral(I + eps_j) = b + eps_j exactly. With n_j samples at
// level j, the balance-heuristic estimate of an integral of f is
//     F = sum_k sum_i f(x_i) / sum_j n_j p_j(x_i),
// and each level on its own gives sum_i f(x_i) c_k / (n_k (I(x_i) + eps_k)).
// The mixture density is linear in I, so it costs one multiply-add per splat. So is its
// derivative with respect to b (eps_j held fixed), which lets an image be corrected to a
// better estimate of b after the fact (see SplatFilm).
//
// eps_j = infinity is the independent level: (I + eps)/(b + eps) -> 1, the uniform density,
// exactly, whatever b is. It adds n_j to the mixture density, nothing to its slope or its
// b-derivative, and its own estimator weight is 1: a path tracer's.
#pragma once
#include <cmath>
#include <cstddef>
#include <vector>

namespace tempera {

class LevelMixture {
  public:
    LevelMixture() = default;
    // eps: absolute eps_j; n: samples per level (any common scale; the population uses 1).
    LevelMixture(double b, const std::vector<double>& eps, const std::vector<double>& n) {
        set(b, eps, n);
    }
    // Reuses the storage: statistics may read a running population from another thread.
    void set(double b, const std::vector<double>& eps, const std::vector<double>& n) {
        b_ = b;
        eps_.assign(eps.begin(), eps.end());
        c_.resize(eps.size());
        slope_ = offset_ = db_slope_ = db_offset_ = 0;
        for (size_t j = 0; j < eps.size(); ++j) {
            c_[j] = b + eps[j];
            if (std::isinf(eps[j])) {  // the uniform density: p = 1
                offset_ += n[j];
                continue;
            }
            slope_ += n[j] / c_[j];
            offset_ += n[j] * (eps[j] / c_[j]);  // eps/c first: stays <= 1 for eps = 1e30 b
            db_slope_ += n[j] / c_[j] / c_[j];
            db_offset_ += n[j] * (eps[j] / c_[j]) / c_[j];
        }
    }
    int levels() const { return int(eps_.size()); }
    double b() const { return b_; }
    double eps(int j) const { return eps_[j]; }
    double c(int j) const { return c_[j]; }
    bool independent(int j) const { return std::isinf(eps_[j]); }
    double density(int j, double I) const { return independent(j) ? 1.0 : (I + eps_[j]) / c_[j]; }
    // sum_j n_j p_j(I)
    double mixture_density(double I) const { return I * slope_ + offset_; }
    // -d/db of mixture_density: sum_j n_j (I + eps_j) / c_j^2.
    double mixture_density_db(double I) const { return I * db_slope_ + db_offset_; }
    // Level k's own estimator weight c_k / (I + eps_k); 0 where that level cannot sample.
    double level_weight(int k, double I) const {
        if (independent(k)) return 1.0;
        double f = I + eps_[k];
        return f > 0.0 ? c_[k] / f : 0.0;
    }

  private:
    double b_ = 0;
    std::vector<double> eps_, c_;
    double slope_ = 0, offset_ = 0, db_slope_ = 0, db_offset_ = 0;
};

}  // namespace tempera
