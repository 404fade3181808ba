#include "path_tracer.h"

namespace tempera {

PathTracer::PathTracer(const Scene& scene, uint64_t seed, int worker, int num_workers,
                       int64_t spp, int capacity)
    : scene_(scene), seed_(seed), worker_(worker), num_workers_(num_workers),
      pixels_(int64_t(scene.camera.width) * scene.camera.height),
      film_(scene.camera.width, scene.camera.height), rngs_(capacity),
      wavefront_(scene, capacity, *this) {
    total_samples_ = spp > 0 ? spp * pixels_ : -1;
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
    rng.seed(hash_key(seed_, uint64_t(s)), 0);
    int64_t pixel = s % pixels_;
    int x = int(pixel % scene_.camera.width), y = int(pixel / scene_.camera.width);
    // Match the dimension layout even though independent samples do not need it.
    rng.uniform();
    rng.uniform();
    sample.pixel = int(pixel);
    sample.film_x = float(x) + 0.5f + filter_.sample(rng.uniform());
    sample.film_y = float(y) + 0.5f + filter_.sample(rng.uniform());
    return true;
}

void PathTracer::finish_path(int slot, const CameraSample& sample, const Vec3& radiance) {
    (void)slot;
    bool valid = is_finite(radiance) && radiance.x >= 0.f && radiance.y >= 0.f && radiance.z >= 0.f;
    if (!valid) ++rejected_;
    film_.add(sample.pixel, valid ? radiance : Vec3(0.f));
}

}  // namespace tempera
