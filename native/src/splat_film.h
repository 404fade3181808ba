// The Metropolis film: weighted splats summed per pixel in float64, for the combined
// estimate and (optionally) for each level's own estimate. Separate from the path tracer's
// Film, which counts independent samples per pixel; here the normalisation (pixels / steps
// per level) is applied when an image is read, because it is only known then.
//
// The combined sums also carry their derivative with respect to b (the estimate of the
// integral of I that normalises every level). b comes from the bootstrap at first, but
// every large-step proposal is another uniform sample of I, so a better b is known later;
// image + (b_better - b) * derivative applies it (exactly for level 0, to second order in
// the change for the balance heuristic), shrinking the global brightness error as the
// render runs instead of freezing it at the bootstrap's.
#pragma once
#include <algorithm>
#include <vector>
#include "math.h"

namespace tempera {

class SplatFilm {
  public:
    SplatFilm(int width, int height, int levels, bool keep_levels)
        : width_(width), height_(height), levels_(levels), keep_levels_(keep_levels),
          combined_(size_t(width) * height * 3, 0.0), combined_db_(size_t(width) * height * 3, 0.0),
          per_level_(keep_levels ? size_t(levels) * width * height * 3 : 0, 0.0) {}

    // weight_db: the derivative of weight with respect to b.
    void add(int pixel, const Vec3& value, double weight, double weight_db) {
        add_to(&combined_[3 * size_t(pixel)], value, weight);
        add_to(&combined_db_[3 * size_t(pixel)], value, weight_db);
    }
    void add_level(int level, int pixel, const Vec3& value, double weight) {
        add_to(&per_level_[3 * (size_t(level) * width_ * height_ + size_t(pixel))], value, weight);
    }

    // Splats land on random pixels: a step fetches the next chains' pixels ahead of time.
    void prefetch(int pixel) const {
        __builtin_prefetch(&combined_[3 * size_t(pixel)], 1);
        __builtin_prefetch(&combined_db_[3 * size_t(pixel)], 1);
    }
    int width() const { return width_; }
    int height() const { return height_; }
    int levels() const { return levels_; }
    bool keeps_levels() const { return keep_levels_; }
    const std::vector<double>& combined() const { return combined_; }
    const std::vector<double>& combined_db() const { return combined_db_; }
    const std::vector<double>& per_level() const { return per_level_; }  // (levels, H, W, 3)
    void clear() {
        std::fill(combined_.begin(), combined_.end(), 0.0);
        std::fill(combined_db_.begin(), combined_db_.end(), 0.0);
        std::fill(per_level_.begin(), per_level_.end(), 0.0);
    }

  private:
    static void add_to(double* p, const Vec3& v, double w) {
        p[0] += w * double(v.x);
        p[1] += w * double(v.y);
        p[2] += w * double(v.z);
    }
    int width_, height_, levels_;
    bool keep_levels_;
    std::vector<double> combined_, combined_db_, per_level_;
};

}  // namespace tempera
