// The unidirectional path tracer (--algorithm pt): independent samples, pixel by pixel.
//
// The flat sample index s covers [0, spp * cells); cell = s mod cells, where the cells are
// the film's sample grid (the image's pixels, plus the filter's margin when splatting: see
// film.h). Workers take interleaved chunks of it, and each sample's random numbers derive
// from (seed, s) alone, so a fixed spp gives the same image whatever the thread count.
#pragma once
#include <atomic>
#include <cstdint>
#include "film.h"
#include "rng.h"
#include "scene.h"
#include "wavefront.h"

namespace tempera {

class PathTracer final : public PathSource {
  public:
    // spp <= 0: no sample limit (a time budget ends the render through stop()).
    PathTracer(const Scene& scene, uint64_t seed, int worker, int num_workers, int64_t spp,
               int capacity);

    Wavefront& wavefront() { return wavefront_; }
    Film& film() { return film_; }
    void stop() { stopping_.store(true, std::memory_order_relaxed); }
    uint64_t rejected() const { return rejected_; }

    bool start_path(int slot, CameraSample& sample) override;
    float sample(int slot, int dim) override { (void)dim; return rngs_[slot].uniform(); }
    void prefetch(int slot, int dim) const override { (void)dim; __builtin_prefetch(&rngs_[slot], 1); }
    void samples(int slot, int dim, int count, float* out) override {
        (void)dim;
        Rng& rng = rngs_[slot];
        for (int k = 0; k < count; ++k) out[k] = rng.uniform();
    }
    void finish_path(int slot, const CameraSample& sample, const Vec3& radiance) override;
    void prefetch_finish(int slot, const CameraSample& sample) const override {
        film_.prefetch(sample, group_[slot]);
    }

  private:
    static constexpr int64_t kChunk = 1024;
    static constexpr uint64_t kCellShiftTag = 0x63656c6c;  // "cell": the R2 shifts' stream
    // Where the pass-th sample of a cell lies in it, in [0, 1)^2 (splatting only).
    void cell_position(int64_t cell, int64_t pass, float& ux, float& uy) const;
    // hash_key(seed_, b, c), with the seed's own mixing done once (the same value).
    uint64_t key(uint64_t b, uint64_t c = 0) const { return mix64(mix64(seed_mix_ ^ b) ^ c); }
    const Scene& scene_;
    uint64_t seed_, seed_mix_;
    int worker_, num_workers_;
    int64_t total_samples_;   // -1: unlimited
    int64_t chunk_ = 0, in_chunk_ = 0;
    struct Cursor {
        int64_t s, cell, pass;  // the next sample index s = pass * cells_ + cell
        int x, y;               // cell = y * grid width + x
    } cursor_{-1, 0, 0, 0, 0};
    Film film_;
    int64_t cells_;           // of the film's sample grid
    std::vector<Rng> rngs_;
    std::vector<int8_t> group_;   // per slot: the film group of its sample (film.h)
    std::atomic<bool> stopping_{false};
    uint64_t rejected_ = 0;
    Wavefront wavefront_;
};

}  // namespace tempera
