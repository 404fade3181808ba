// The unidirectional path tracer (--algorithm pt): independent samples, pixel by pixel.
//
// The flat sample index s covers [0, spp * pixels); pixel = s mod pixels. Workers take
// interleaved chunks of it, and each sample's random numbers derive from (seed, s) alone,
// so a fixed spp gives the same image whatever the thread count.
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
    void finish_path(int slot, const CameraSample& sample, const Vec3& radiance) override;

  private:
    static constexpr int64_t kChunk = 1024;
    const Scene& scene_;
    uint64_t seed_;
    int worker_, num_workers_;
    int64_t total_samples_;   // -1: unlimited
    int64_t chunk_ = 0, in_chunk_ = 0;
    int64_t pixels_;
    PixelFilter filter_;
    Film film_;
    std::vector<Rng> rngs_;
    std::atomic<bool> stopping_{false};
    uint64_t rejected_ = 0;
    Wavefront wavefront_;
};

}  // namespace tempera
