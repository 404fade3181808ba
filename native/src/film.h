// The film: per-pixel accumulators, and the pixel filter Cycles uses.
#pragma once
#include <vector>
#include "math.h"

namespace tempera {

// Cycles' default pixel filter: a Blackman-Harris window over 2 x filter_width pixels,
// importance-sampled, so each sample lands in the pixel it was generated for.
class PixelFilter {
  public:
    explicit PixelFilter(float width = 1.5f);
    // Maps a uniform number to an offset in pixels, distributed like the window.
    float sample(float u) const;
    float width() const { return width_; }

  private:
    float width_;
    std::vector<float> inverse_cdf_;
};

// Independent samples per pixel: sums for the mean and for its variance.
class Film {
  public:
    Film(int width, int height) : width_(width), height_(height),
        sum_(size_t(width) * height * 3, 0.0), sum_sq_(size_t(width) * height * 3, 0.0),
        count_(size_t(width) * height, 0.0) {}
    void add(int pixel, const Vec3& value) {
        double* s = &sum_[3 * size_t(pixel)];
        double* q = &sum_sq_[3 * size_t(pixel)];
        for (int c = 0; c < 3; ++c) { s[c] += value[c]; q[c] += double(value[c]) * value[c]; }
        count_[pixel] += 1.0;
    }
    int width() const { return width_; }
    int height() const { return height_; }
    const std::vector<double>& sum() const { return sum_; }
    const std::vector<double>& sum_sq() const { return sum_sq_; }
    const std::vector<double>& count() const { return count_; }
    void clear();

  private:
    int width_, height_;
    std::vector<double> sum_, sum_sq_, count_;
};

}  // namespace tempera
