#include "mlt_integrator.h"

#include <algorithm>
#include <cmath>

namespace tempera {

namespace {
// A path scatters at most max_bounces + 1 times (Cycles' convention, see wavefront.cpp),
// and each scattering reads one block.
int max_path_dims(const Scene& scene) {
    return kDimsCamera + (std::max(scene.max_bounces, 0) + 2) * kDimsPerBounce;
}
}  // namespace

namespace {
// Slots for the chains and for the most extra independent points there may be.
int slots_of(const ChainPopulation& p) { return p.num_chains() + p.max_extra_independent() * p.ladders(); }
constexpr uint64_t kTagExtra = 0xe7a3ull;
}  // namespace

MltIntegrator::MltIntegrator(const Scene& scene, const MltConfig& config, int num_workers,
                             int64_t proposals)
    : scene_(scene), filter_(scene.filter_width),
      population_(config, scene.camera.width, scene.camera.height, max_path_dims(scene),
                  scene.splat_filter ? scene.filter_width : 0.f),
      slot_sample_(slots_of(population_)), slot_key_(slots_of(population_)),
      ready_(slots_of(population_), 0), camera_(slots_of(population_)),
      order_(slots_of(population_)), tile_(slots_of(population_)),
      extras_(slots_of(population_) - population_.num_chains()),
      wavefront_(scene, slots_of(population_), *this) {
    stratified_offset_ = int64_t(hash_key(config.seed, uint64_t(config.worker), 0x57a7ull) %
                                 uint64_t(stratified_cells()));
    config_seed_key_ = hash_key(config.seed, uint64_t(config.worker), kTagExtra);
    if (proposals > 0) {
        int64_t share = (proposals + num_workers - 1) / num_workers;
        path_share_ = share;
        int64_t paths = population_.num_chains() + population_.extra_independent() * population_.ladders();
        generation_budget_ = std::max<int64_t>(1, (share + paths - 1) / paths);
    }
}

template <typename Uniform>
CameraSample MltIntegrator::camera_sample(Uniform&& u, int& x, int& y) const {
    const Camera& cam = scene_.camera;
    float ux = u(kDimPixelX), uy = u(kDimPixelY);
    CameraSample cs;
    if (scene_.splat_filter) {
        // Uniform over the image and the filter's margin: the film splats the footprint.
        int m = filter_.margin();
        cs.film_x = ux * float(cam.width + 2 * m) - float(m);
        cs.film_y = uy * float(cam.height + 2 * m) - float(m);
        x = std::min(std::max(int(std::floor(cs.film_x)), 0), cam.width - 1);
        y = std::min(std::max(int(std::floor(cs.film_y)), 0), cam.height - 1);
        cs.pixel = y * cam.width + x;
        return cs;
    }
    x = std::min(int(ux * float(cam.width)), cam.width - 1);
    y = std::min(int(uy * float(cam.height)), cam.height - 1);
    cs.pixel = y * cam.width + x;
    cs.film_x = float(x) + 0.5f + filter_.sample(u(kDimFilterX));
    cs.film_y = float(y) + 0.5f + filter_.sample(u(kDimFilterY));
    return cs;
}

int64_t MltIntegrator::stratified_cells() const {
    int m = scene_.splat_filter ? filter_.margin() : 0;
    return int64_t(scene_.camera.width + 2 * m) * (scene_.camera.height + 2 * m);
}

void MltIntegrator::stratify(float& ux, float& uy) {
    // The cells are the pixels, plus the splatting film's margin: the area camera_sample
    // maps the pixel coordinates onto. Each point is uniform within its cell, from a jitter
    // keyed by its place in the sweep (a fixed offset would put every point at the same
    // place in its cell: a lattice, which the splatting film's weights turn into bias).
    int m = scene_.splat_filter ? filter_.margin() : 0;
    int64_t gw = scene_.camera.width + 2 * m, gh = scene_.camera.height + 2 * m;
    uint64_t key = hash_key(config_seed_key_, ~uint64_t(stratified_next_));
    ux = keyed_uniform(key, 0);
    uy = keyed_uniform(key, 1);
    int64_t p = (stratified_offset_ + stratified_next_++) % (gw * gh);
    constexpr float kBelowOne = 0x1.fffffep-1f;
    ux = std::min((float(p % gw) + ux) / float(gw), kBelowOne);
    uy = std::min((float(p / gw) + uy) / float(gh), kBelowOne);
}

int MltIntegrator::start() {
    phase_ = Phase::Bootstrap;
    next_boot_ = 0;
    int n = wavefront_.start();
    return n ? n : advance();  // no bootstrap (one independent level): the chains at once
}

int MltIntegrator::begin_generation() {
    // Proposals start here rather than in start_path, so that their camera rays can be
    // traced in film order: chains land on random pixels, and embree traces a batch of
    // neighbouring camera rays much faster than a scattered one on large meshes (measured:
    // a sixth less time in all on a 100k-triangle scene).
    int n = population_.num_chains();
    const Camera& cam = scene_.camera;
    int tiles_x = (cam.width + kTile - 1) / kTile, tiles = tiles_x * ((cam.height + kTile - 1) / kTile);
    tile_start_.assign(size_t(tiles) + 1, 0);
    for (int c = 0; c < n; ++c) {
        if (c + 4 < n) population_.prefetch(c + 4, 0);
        population_.begin_proposal(c);
        int level = population_.level_of(c);
        if (population_.independent(level) && !population_.top_pair_exchanges_next(c / population_.levels())) {
            float ux, uy;
            stratify(ux, uy);
            population_.set_sample(c, kDimPixelX, ux);
            population_.set_sample(c, kDimPixelY, uy);
        }
        int x, y;
        camera_[c] = camera_sample([this, c](int dim) { return population_.sample(c, dim); }, x, y);
        tile_[c] = (y / kTile) * tiles_x + x / kTile;  // kTile is a power of two: shifts
        ++tile_start_[size_t(tile_[c]) + 1];
    }
    int active = population_.extra_independent() * population_.ladders();  // <= extras_
    for (int e = 0; e < extras_; ++e) {
        int slot = n + e;
        tile_[slot] = 0;  // a slot kept for the automatic split, idle this generation
        if (e < active) {
            camera_[slot] = begin_extra(slot);
            int x = camera_[slot].pixel % cam.width, y = camera_[slot].pixel / cam.width;
            tile_[slot] = (y / kTile) * tiles_x + x / kTile;
        }
        ++tile_start_[size_t(tile_[slot]) + 1];
    }
    for (int t = 0; t < tiles; ++t) tile_start_[t + 1] += tile_start_[t];
    for (int c = 0; c < n + extras_; ++c) order_[tile_start_[tile_[c]]++] = c;  // stable counting sort
    std::fill(ready_.begin(), ready_.end(), uint8_t(0));
    std::fill(ready_.begin(), ready_.begin() + n + active, uint8_t(1));
    paths_started_ += n + active;
    return wavefront_.start(order_.data());
}

int MltIntegrator::advance() {
    switch (phase_) {
        case Phase::Bootstrap:
            // Every started sample has finished: the batch drained.
            if (!population_.finish_bootstrap()) {
                phase_ = Phase::Done;  // b = 0: a black image, and the population says why
                return 0;
            }
            if (stopping()) {
                population_.set_message("the render stopped before the first mutation: the image is the "
                                        "bootstrap's path-traced estimate");
                phase_ = Phase::Done;
                return 0;
            }
            phase_ = Phase::Chains;
            return begin_generation();
        case Phase::Chains: {
            int extra = population_.extra_independent();
            population_.step();
            if (population_.extra_independent() != extra && generation_budget_ > 0) {
                // The automatic split changed the paths per generation: the rest of this
                // worker's path budget is spread over generations of the new size.
                int64_t paths = population_.num_chains() + population_.extra_independent() * population_.ladders();
                int64_t left = std::max<int64_t>(0, path_share_ - paths_started_);
                generation_budget_ = population_.generations() + (left + paths - 1) / paths;
            }
            if (stopping() || (generation_budget_ > 0 && population_.generations() >= generation_budget_)) {
                phase_ = Phase::Done;
                return 0;
            }
            return begin_generation();
        }
        case Phase::Done:
            break;
    }
    return 0;
}

CameraSample MltIntegrator::begin_extra(int slot) {
    // A fresh point from its key, its pixel from the independent level's sweep: these
    // points are never offered to another level, so all of them may be swept.
    uint64_t key = hash_key(config_seed_key_, extra_next_++);
    slot_key_[slot] = key;
    float px, py;
    stratify(px, py);
    int x, y;
    return camera_sample([key, px, py](int dim) {
        return dim == kDimPixelX ? px : dim == kDimPixelY ? py : keyed_uniform(key, dim);
    }, x, y);
}

bool MltIntegrator::start_path(int slot, CameraSample& sample) {
    if (phase_ == Phase::Bootstrap) {
        if (stopping() || next_boot_ >= population_.bootstrap_size()) return false;
        int64_t i = next_boot_++;
        uint64_t key = population_.bootstrap_key(i);
        slot_sample_[slot] = i;
        slot_key_[slot] = key;
        int x, y;
        sample = camera_sample([key](int dim) { return keyed_uniform(key, dim); }, x, y);
        return true;
    }
    if (phase_ == Phase::Chains) {
        if (!ready_[slot]) return false;  // its proposal for this generation is done
        ready_[slot] = 0;
        sample = camera_[slot];  // begun by begin_generation
        return true;
    }
    return false;
}

void MltIntegrator::prefetch(int slot, int dim) const {
    if (phase_ == Phase::Chains && slot < population_.num_chains()) population_.prefetch(slot, dim);
}

float MltIntegrator::sample(int slot, int dim) {
    if (phase_ == Phase::Bootstrap || slot >= chains()) return keyed_uniform(slot_key_[slot], dim);
    return population_.sample(slot, dim);
}

void MltIntegrator::finish_path(int slot, const CameraSample& sample, const Vec3& radiance) {
    PathValue v = make_path_value(radiance, sample);
    if (phase_ == Phase::Bootstrap) {
        population_.record_bootstrap(slot_sample_[slot], v);
        return;
    }
    if (slot >= chains()) {
        population_.record_extra(v);
        return;
    }
    population_.record_proposal(slot, v);
}

}  // namespace tempera
