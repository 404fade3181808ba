// The film: Cycles' pixel filter, where samples land, and the path tracer's accumulators.
//
// Two ways to filter (Scene::splat_filter chooses):
// - splatting (the default): samples are spread uniformly over the image plus a margin of
//   the filter's reach, and each is added into every pixel its filter footprint covers,
//   with the filter's value as its weight;
// - importance sampling (Cycles' own): each sample is generated for one pixel, its offset
//   drawn from the filter, and it is recorded in that pixel alone. Same expected image,
//   about twice the per-pixel variance, and noise that matches Cycles sample for sample.
// docs/ALGORITHM.md ("The film") derives the estimators and their variance.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>
#include "math.h"

namespace tempera {

// floor and ceil to int without a libm call (the portable build has no SSE4.1 rounding).
inline int floor_to_int(float f) {
    int i = int(f);
    return float(i) > f ? i - 1 : i;
}
inline int ceil_to_int(float f) {
    int i = int(f);
    return float(i) < f ? i + 1 : i;
}

// Where a sample's ray crosses the film, in pixels (x right, y down; pixel (i, j) covers
// [i, i+1) x [j, j+1)), and the image pixel it belongs to: the one it was generated for
// with the one-pixel filter, the one under it (clamped to the image) when splatting.
struct CameraSample {
    int pixel = 0;
    float film_x = 0, film_y = 0;
};

// Cycles' Blackman-Harris pixel filter: a separable window over 2 x filter_width pixels.
class PixelFilter {
  public:
    static constexpr float kMaxWidth = 10.f;   // Blender's own limit on filter_width
    static constexpr int kMaxTaps = 2 * 11 + 1;  // pixels per axis a footprint can cover

    explicit PixelFilter(float width = 1.5f);  // throws std::invalid_argument outside (0, 10]
    float width() const { return width_; }
    // Maps a uniform number to an offset in pixels, distributed like the window.
    float sample(float u) const;
    // The window at an offset in pixels, normalised to integrate to 1 over the line.
    float weight(float offset) const {
        float x = (offset + width_) * table_scale_;
        if (!(x >= 0.f && x < float(kTable))) return 0.f;
        int i = int(x);
        float f = x - float(i);
        return table_[i] * (1.f - f) + table_[i + 1] * f;
    }
    // Cells of the sample grid beyond each image edge that the footprint of an edge pixel
    // reaches: ceil(width - 1/2).
    int margin() const { return margin_; }
    // The integral of weight() over the source cell at offset d (target pixel i, cell i + d),
    // for |d| <= margin(): the expected weight one uniform sample in that cell brings.
    float cell_weight(int d) const {
        return d >= -margin_ && d <= margin_ ? cell_weight_[size_t(d + margin_)] : 0.f;
    }

    // Calls f(pixel, weight) for every image pixel whose footprint contains (fx, fy).
    template <typename F>
    void for_each_tap(float fx, float fy, int width, int height, F&& f) const {
        std::array<float, kMaxTaps> wx, wy;
        int x0, nx = taps(fx, width, x0, wx), y0, ny = taps(fy, height, y0, wy);
        for (int j = 0; j < ny; ++j) {
            int row = (y0 + j) * width + x0;
            for (int i = 0; i < nx; ++i) f(row + i, wx[i] * wy[j]);
        }
    }

  private:
    static constexpr int kTable = 1024;
    // The pixels in [0, size) whose centre lies within the window of f: their weights.
    int taps(float f, int size, int& first, std::array<float, kMaxTaps>& w) const {
        int lo = std::max(ceil_to_int(f - 0.5f - width_), 0);
        int hi = std::min(floor_to_int(f - 0.5f + width_), size - 1);
        first = lo;
        int n = 0;
        for (int i = lo; i <= hi && n < kMaxTaps; ++i) w[n++] = weight(f - (float(i) + 0.5f));
        return n;
    }
    float width_, table_scale_;
    int margin_;
    std::vector<float> inverse_cdf_, table_, cell_weight_;
};

// The path tracer's film. Samples come in kGroups groups (a sample's pass through the grid,
// modulo kGroups), each with its own random positions, so that the groups' estimates are
// independent: tempera.film uses them for an unbiased control variate that cancels the
// noise of the random weight sums, and for the variance by batch means (splatting shares
// each sample among neighbouring pixels, so per-pixel sums of squares no longer give it).
// Per image pixel and group, in float64: sum of X = w L and sum of w, side by side (one
// 32-byte record, so that a splat's tap touches one cache line, not two); per cell of the
// sample grid and group, the number of samples, from which expected_weight() gives each
// pixel's expected sum of weights D. With the one-pixel filter the grid is the image,
// w = 1, D is the sample count, and a sum of L^2 gives the plain sample variance.
// docs/ALGORITHM.md, "The film", derives all of it.
class Film {
  public:
    static constexpr int kGroups = 4;
    Film(int width, int height, float filter_width, bool splat);

    // A sample with its radiance: film_x/film_y when splatting, pixel otherwise.
    void add(const CameraSample& s, int group, const Vec3& value) {
        if (!splat_) {
            count_[size_t(group) * cells() + size_t(s.pixel)] += 1.0;
            accumulate(s.pixel, group, value, 1.f);
            double* q = &sum_sq_[3 * size_t(s.pixel)];
            for (int c = 0; c < 3; ++c) q[c] += double(value[c]) * value[c];
            return;
        }
        int cx = cell(s.film_x, grid_width_), cy = cell(s.film_y, grid_height_);
        count_[size_t(group) * cells() + size_t(cy) * grid_width_ + cx] += 1.0;
        double* base = &sums_[kRecord * size_t(group) * pixels()];
        double vx = value.x, vy = value.y, vz = value.z;
        filter_.for_each_tap(s.film_x, s.film_y, width_, height_, [&](int pixel, float w) {
            double* r = base + kRecord * size_t(pixel);
            double dw = w;
            r[0] += dw * vx;
            r[1] += dw * vy;
            r[2] += dw * vz;
            r[3] += dw;
        });
    }

    // Fetches the lines add() will write for this sample: its count and the first two
    // lines of each footprint row (a row of 3 or 4 taps spans at most 128 bytes).
    void prefetch(const CameraSample& s, int group) const {
        if (!splat_) {
            __builtin_prefetch(&sums_[kRecord * (size_t(group) * pixels() + size_t(s.pixel))], 1);
            return;
        }
        int cx = cell(s.film_x, grid_width_), cy = cell(s.film_y, grid_height_);
        __builtin_prefetch(&count_[size_t(group) * cells() + size_t(cy) * grid_width_ + cx], 1);
        float w = filter_.width();
        int x0 = std::max(ceil_to_int(s.film_x - 0.5f - w), 0);
        int y0 = std::max(ceil_to_int(s.film_y - 0.5f - w), 0);
        int y1 = std::min(floor_to_int(s.film_y - 0.5f + w), height_ - 1);
        if (x0 >= width_) return;
        for (int y = y0; y <= y1 && y < y0 + 4; ++y) {
            const double* p = &sums_[kRecord * (size_t(group) * pixels() + size_t(y) * width_ + x0)];
            __builtin_prefetch(p, 1);
            __builtin_prefetch(p + 8, 1);
        }
    }

    int width() const { return width_; }
    int height() const { return height_; }
    bool splats() const { return splat_; }
    const PixelFilter& filter() const { return filter_; }
    // The grid samples are generated over: the image, with margin() cells around it when
    // splatting.
    int grid_width() const { return grid_width_; }
    int grid_height() const { return grid_height_; }
    int margin() const { return splat_ ? filter_.margin() : 0; }

    size_t pixels() const { return size_t(width_) * height_; }
    size_t cells() const { return size_t(grid_width_) * grid_height_; }
    // (groups, H, W, 4): the sum of X (3) and the sum of w per pixel and group.
    static constexpr int kRecord = 4;
    const std::vector<double>& sums() const { return sums_; }
    const std::vector<double>& count() const { return count_; }         // (groups, grid H, W)
    // One-pixel filter only: sum of L^2 per pixel, (H, W, 3); empty when splatting.
    const std::vector<double>& sum_sq() const { return sum_sq_; }
    // D per group and pixel, (groups, H, W): the sum over cells of count x cell weight,
    // computed when called.
    std::vector<double> expected_weight() const;
    void clear();

  private:
    void accumulate(int pixel, int group, const Vec3& v, float w) {
        double* s = &sums_[kRecord * (size_t(group) * pixels() + size_t(pixel))];
        double dw = w;
        s[0] += dw * v.x;
        s[1] += dw * v.y;
        s[2] += dw * v.z;
        s[3] += dw;
    }
    int cell(float f, int cells) const {
        return std::min(std::max(floor_to_int(f) + filter_.margin(), 0), cells - 1);
    }

    int width_, height_;
    PixelFilter filter_;
    bool splat_;
    int grid_width_, grid_height_;
    std::vector<double> sums_, count_, sum_sq_;
};

}  // namespace tempera
