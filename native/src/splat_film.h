// The Metropolis film: weighted splats summed per pixel in float64, for the combined
// estimate and (optionally) for each level's own estimate. Separate from the path tracer's
// Film, which counts independent samples per pixel; here the normalisation (sample area /
// steps per level) is applied when an image is read, because it is only known then.
//
// A splat lands at a film position: when splatting, the film spreads it over the pixels of
// the filter's footprint (the chains then choose positions uniformly over the image and its
// margin, see MltIntegrator::camera_sample); with the one-pixel filter it lands in the
// sample's own pixel.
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
#include "film.h"
#include "math.h"

namespace tempera {

class SplatFilm {
  public:
    // filter_width <= 0: the one-pixel filter (the toy target's columns, say).
    SplatFilm(int width, int height, int levels, bool keep_levels, float filter_width = 0.f)
        : width_(width), height_(height), levels_(levels), keep_levels_(keep_levels),
          splat_(filter_width > 0.f), filter_(splat_ ? filter_width : 1.5f),
          combined_(size_t(width) * height * 3, 0.0), combined_db_(size_t(width) * height * 3, 0.0),
          per_level_(keep_levels ? size_t(levels) * width * height * 3 : 0, 0.0) {}

    // weight_db: the derivative of weight with respect to b.
    void add(const CameraSample& at, const Vec3& value, double weight, double weight_db) {
        if (!splat_) {
            add_to(&combined_[3 * size_t(at.pixel)], value, weight);
            add_to(&combined_db_[3 * size_t(at.pixel)], value, weight_db);
            return;
        }
        filter_.for_each_tap(at.film_x, at.film_y, width_, height_, [&](int pixel, float w) {
            add_to(&combined_[3 * size_t(pixel)], value, weight * w);
            add_to(&combined_db_[3 * size_t(pixel)], value, weight_db * w);
        });
    }
    void add_level(int level, const CameraSample& at, const Vec3& value, double weight) {
        double* base = &per_level_[3 * size_t(level) * width_ * height_];
        if (!splat_) {
            add_to(base + 3 * size_t(at.pixel), value, weight);
            return;
        }
        filter_.for_each_tap(at.film_x, at.film_y, width_, height_, [&](int pixel, float w) {
            add_to(base + 3 * size_t(pixel), value, weight * w);
        });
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
    bool splats() const { return splat_; }
    // The area, in pixels, that sample positions are uniform over: the image and, when
    // splatting, the filter's margin around it. Images are sum * area / steps.
    double sample_area() const {
        int m = splat_ ? filter_.margin() : 0;
        return double(width_ + 2 * m) * double(height_ + 2 * m);
    }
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
    bool keep_levels_, splat_;
    PixelFilter filter_;
    std::vector<double> combined_, combined_db_, per_level_;
};

}  // namespace tempera
