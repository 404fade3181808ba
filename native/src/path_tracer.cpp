#include "path_tracer.h"

#include <cmath>
#include <limits>

namespace tempera {

namespace {
// The float just below v (std::nextafter towards -inf, without its libm call).
inline float next_below(float v) {
    if (v > 0.f) return bits_float(float_bits(v) - 1u);
    if (v == 0.f) return -std::numeric_limits<float>::denorm_min();
    return bits_float(float_bits(v) + 1u);
}
}  // namespace

PathTracer::PathTracer(const Scene& scene, uint64_t seed, int worker, int num_workers,
                       int64_t spp, int capacity)
    : scene_(scene), seed_(seed), seed_mix_(mix64(seed)), worker_(worker), num_workers_(num_workers),
      film_(scene.camera.width, scene.camera.height, scene.filter_width, scene.splat_filter),
      cells_(int64_t(film_.grid_width()) * film_.grid_height()), rngs_(capacity),
      group_(capacity, 0),
      wavefront_(scene, capacity, *this) {
    total_samples_ = spp > 0 ? spp * cells_ : -1;
    chunk_ = worker_;
}

bool PathTracer::start_path(int slot, CameraSample& sample) {
    if (stopping_.load(std::memory_order_relaxed)) return false;
    if (in_chunk_ == kChunk) {
        in_chunk_ = 0;
        chunk_ += num_workers_;
    }
    int64_t s = chunk_ * kChunk + in_chunk_;
    if (total_samples_ >= 0 && s >= total_samples_) return false;
    ++in_chunk_;
    Rng& rng = rngs_[slot];
    rng.seed(key(uint64_t(s)), 0);
    // s's cell, pass and grid position, kept up incrementally from the previous sample: four
    // 64-bit divisions per path were a visible share of starting one (perf).
    if (s != cursor_.s) {
        cursor_ = {s, s % cells_, s / cells_, 0, 0};
        cursor_.x = int(cursor_.cell % film_.grid_width());
        cursor_.y = int(cursor_.cell / film_.grid_width());
    }
    int64_t cell = cursor_.cell, pass = cursor_.pass;
    group_[slot] = int8_t(pass % Film::kGroups);
    int m = film_.margin();
    int x = cursor_.x - m, y = cursor_.y - m;
    cursor_.s += 1;
    cursor_.cell += 1;
    if (++cursor_.x == film_.grid_width()) {
        cursor_.x = 0;
        cursor_.y += 1;
    }
    if (cursor_.cell == cells_) cursor_ = {cursor_.s, 0, pass + 1, 0, 0};
    // The dimension layout: the position in the cell, then the filter offset.
    float ux = rng.uniform(), uy = rng.uniform();
    float fx = rng.uniform(), fy = rng.uniform();
    if (film_.splats()) {
        cell_position(cell, pass, ux, uy);
        // Kept below the cell's far edge, where float rounding of x + u could otherwise
        // land it in the next cell.
        sample.film_x = std::min(float(x) + ux, next_below(float(x + 1)));
        sample.film_y = std::min(float(y) + uy, next_below(float(y + 1)));
        int px = std::min(std::max(x, 0), scene_.camera.width - 1);
        int py = std::min(std::max(y, 0), scene_.camera.height - 1);
        sample.pixel = py * scene_.camera.width + px;
    } else {
        sample.pixel = y * scene_.camera.width + x;
        sample.film_x = float(x) + 0.5f + film_.filter().sample(fx);
        sample.film_y = float(y) + 0.5f + film_.filter().sample(fy);
    }
    return true;
}

void PathTracer::cell_position(int64_t cell, int64_t pass, float& ux, float& uy) const {
    // Roberts' R2 sequence, randomly shifted per cell and group (a Cranley-Patterson
    // rotation): each point is uniform in the cell, so the splatting estimator stays
    // unbiased, the groups are independent, and the points of one cell are evenly spread,
    // so a pixel's sum of weights stays close to its expectation (docs/ALGORITHM.md,
    // "The film").
    constexpr double kPhi2 = 1.32471795724474602596;  // the plastic number
    Rng shift(key(uint64_t(cell), kCellShiftTag + uint64_t(pass % Film::kGroups)), 0);
    double k = double(pass / Film::kGroups);
    double sx = shift.uniform_double() + k / kPhi2;
    double sy = shift.uniform_double() + k / (kPhi2 * kPhi2);
    ux = std::min(float(sx - std::floor(sx)), 0x1.fffffep-1f);
    uy = std::min(float(sy - std::floor(sy)), 0x1.fffffep-1f);
}

void PathTracer::finish_path(int slot, const CameraSample& sample, const Vec3& radiance) {
    bool valid = is_finite(radiance) && radiance.x >= 0.f && radiance.y >= 0.f && radiance.z >= 0.f;
    if (!valid) ++rejected_;
    film_.add(sample, group_[slot], valid ? radiance : Vec3(0.f));
}

}  // namespace tempera
