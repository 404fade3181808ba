// The wavefront path evaluator: a population of paths that advance one bounce per step,
// so that each step's rays go to embree as one large batch.
//
// One step, driven from Python:
//   n = start()                       camera rays for every slot
//   loop:  prim = embree.intersect(rays[:n])
//          m = intersect_done(prim)   shading, next-event estimation, continuation rays
//          occ = embree.occluded(shadow_rays[:m])
//          n = occlusion_done(occ)    shadow results, finished paths, new paths
//          if n == 0: n = advance()   the integrator's next generation (Metropolis), or 0
//
// Paths draw their random numbers from a PathSource by dimension, in a fixed layout (the
// pixel, the filter, then a block per bounce), so that a Metropolis sampler's small
// mutation perturbs the same decision from one proposal to the next.
#pragma once
#include <cstdint>
#include <vector>
#include "film.h"
#include "math.h"
#include "scene.h"

namespace tempera {

enum SampleDim : int {
    kDimPixelX = 0, kDimPixelY = 1, kDimFilterX = 2, kDimFilterY = 3,
    kDimLensU = 4, kDimLensV = 5,  // read only by a camera with an aperture
    kDimTime = 6,                  // the shutter time, read only with motion blur
    kDimsCamera = 7,
    // Per bounce, from kDimsCamera + bounce * kDimsPerBounce:
    kDimLightSelect = 0, kDimLightU = 1, kDimLightV = 2, kDimLobe = 3, kDimBsdfU = 4,
    kDimBsdfV = 5, kDimRoulette = 6,
    kDimsPerHit = 6,  // the light's and the BSDF's, drawn together (PathSource::samples)
    kDimsPerBounce = 7,
};

// Where paths come from and where their results go: the integrators implement this.
class PathSource {
  public:
    virtual ~PathSource() = default;
    // A new path for this slot, or false when the source has none to give now.
    virtual bool start_path(int slot, CameraSample& sample) = 0;
    virtual float sample(int slot, int dim) = 0;
    // Dimensions dim .. dim + count - 1 at once, in that order: one call where the wavefront
    // needs several (the light's and the BSDF's numbers of a bounce).
    virtual void samples(int slot, int dim, int count, float* out) {
        for (int k = 0; k < count; ++k) out[k] = sample(slot, dim + k);
    }
    // A hint that the slot's path will soon read dimensions from `dim` on, so a source that
    // keeps per-slot state can fetch it into cache while other paths are being shaded.
    virtual void prefetch(int slot, int dim) const { (void)slot; (void)dim; }
    // A hint that finish_path will soon be called for this sample (to fetch its film lines).
    virtual void prefetch_finish(int slot, const CameraSample& sample) const { (void)slot; (void)sample; }
    // radiance may be non-finite: the source decides how to reject and count it.
    virtual void finish_path(int slot, const CameraSample& sample, const Vec3& radiance) = 0;
};

struct WavefrontStats {
    uint64_t rays = 0, shadow_rays = 0, paths = 0;
};

class Wavefront {
  public:
    Wavefront(const Scene& scene, int capacity, PathSource& source);

    int start();
    // Starts slots in the given order (a permutation of all slots), so that the first batch
    // of camera rays can be made coherent.
    int start(const int32_t* order);
    int intersect_done(const int32_t* prim, int n);
    int occlusion_done(const int32_t* occluded, int m);
    // Transparent shadows, instead of one occlusion query: the closest hit of each shadow
    // ray (-1: none before its end). A ray that reached its end delivers its light; one that
    // hit a surface with transparent lobes goes on past it, tinted, up to max_bounces
    // surfaces; the others are blocked. Returns the shadow rays left, to intersect again
    // until none are (then occlusion_done with none).
    int shadow_hits_done(const int32_t* prim, int m);

    int capacity() const { return capacity_; }
    int active_rays() const { return num_rays_; }
    float* ray_origins() { return ray_o_.data(); }
    float* ray_directions() { return ray_d_.data(); }
    float* shadow_origins() { return shadow_o_.data(); }
    float* shadow_directions() { return shadow_d_.data(); }
    float* shadow_tfar() { return shadow_t_.data(); }
    // Per ray its path's shutter time (motion blur: the tracer picks the geometry by it).
    float* ray_times() { return ray_time_.data(); }
    float* shadow_times() { return shadow_time_.data(); }
    const WavefrontStats& stats() const { return stats_; }

  private:
    struct PathState {
        CameraSample camera;
        Vec3 beta, radiance;
        int depth = 0;        // scattering events so far
        float bsdf_pdf = 0;   // pdf of the last bounce; 0 after a camera ray or a delta bounce
        float clip = 0;       // the camera ray's length (clip_end); beyond it the ray escapes
        int ray_flag = 0;     // the current ray's type (kWorldVisible* bits) for the world
        float time = 0.5f;    // normalised shutter time (motion blur)
        // The distance the ray has come straight through transparent surfaces, or past
        // surfaces hidden from it, since it scattered: the light pdf for MIS is that of the
        // scattering point.
        float mis_offset = 0;
        // Light Paths (light_paths.h): scatterings per ScatterType, the TriangleFlag bit the
        // current ray tests, whether only pass-throughs came since the camera, and the hidden
        // surfaces passed in a row.
        int bounces_of[4] = {0, 0, 0, 0};
        uint8_t ray_visibility = 0;
        bool camera_chain = true;
        int hidden_passes = 0;
    };
    bool past_type_limit(const PathState& ps) const;
    void add_light(PathState& ps, const Vec3& value, bool direct) const;
    bool begin_path(int slot);
    void push_ray(int slot, const Vec3& o, const Vec3& d);
    void set_shadow(int j, const Vec3& o, const Vec3& d, float tfar, int slot, const Vec3& value,
                    int passed, int hidden = 0);
    void shade(int slot, int tri, const Vec3& o, const Vec3& d);
    float dim(int slot, int bounce, int k) {
        return source_.sample(slot, kDimsCamera + bounce * kDimsPerBounce + k);
    }

    const Scene& scene_;
    int capacity_;
    PathSource& source_;
    std::vector<PathState> paths_;
    std::vector<float> ray_o_, ray_d_, ray_time_;
    std::vector<int32_t> ray_slot_;
    int num_rays_ = 0;
    std::vector<float> shadow_o_, shadow_d_, shadow_t_, shadow_time_;
    std::vector<int32_t> shadow_slot_;
    std::vector<Vec3> shadow_value_;
    std::vector<int32_t> shadow_passed_;   // transparent surfaces each shadow ray passed
    std::vector<int32_t> shadow_hidden_;   // and surfaces that cast no shadow (Light Paths)
    int num_shadow_ = 0;
    std::vector<int32_t> finished_, restart_;  // paths that ended this step
    std::vector<float> registers_;             // a per-hit material's register file
    Lobe hit_lobes_[kMaxHitLobes];             // and its lobes at the current hit
    WavefrontStats stats_;
};

}  // namespace tempera
