// Tempera's data passes and the film's alpha: what camera rays see at their first surface,
// estimated apart from the lighting by rays of their own (a few per pixel, the pixel filter
// importance-sampled, so each sample belongs to one pixel).
//
// Alpha gets its own estimator here, for every integrator alike: a Metropolis film holds
// luminance-weighted path densities, where coverage has no place (a pixel the chains never
// visit has no alpha sample), and coverage does not depend on the light at all, so camera
// rays alone estimate it without noise from the lighting. Alpha = 1 - E[held out], where a
// camera ray's held-out share is what reaches the background with Film > Transparent, or an
// object or material Holdout, after pass-throughs (Transparent BSDF, hidden objects).
//
// Driven from Python like the wavefront: n = start_round(); while n: prim = embree(rays[:n]);
// n = intersect_done(prim). Each round sends one ray per pixel.
#pragma once
#include <cstdint>
#include <vector>
#include "film.h"
#include "math.h"
#include "rng.h"
#include "scene.h"

namespace tempera {

class PassTracer {
  public:
    // holdout: per material, its Holdout weight (the share of alpha it removes).
    PassTracer(const Scene& scene, uint64_t seed, std::vector<float> holdout);

    int start_round();
    int intersect_done(const int32_t* prim, int n);
    int rounds() const { return rounds_; }

    float* ray_origins() { return ray_o_.data(); }
    float* ray_directions() { return ray_d_.data(); }
    int capacity() const { return pixels_; }

    // Per-pixel sums over rounds: held-out share, and over the samples that hit a surface
    // (hits): depth along the view axis, shading normal, position, UV, albedo; the first
    // triangle a sample of the pixel hit (-1: none).
    std::vector<double> held, hits, depth, normal, position, uv, albedo;
    // Over all samples (divided by rounds): the emission the camera sees (surfaces and
    // lamps), the world it sees, and the first surface's lobe colours by Cycles' type.
    std::vector<double> emission, environment, diffuse_color, glossy_color, transmission_color;
    std::vector<int32_t> first_triangle;

  private:
    struct RayState {
        int pixel;
        float throughput;   // the share of the sample still travelling (pass-throughs)
        float travelled;
        float clip;         // the camera ray's clip end
        int passes;         // pass-throughs so far
        int transparent = 0;  // of them through Transparent BSDFs
        bool recorded;      // the data passes took this sample's first surface
    };
    void push(const RayState& s, const Vec3& o, const Vec3& d);
    void record_surface(const RayState& s, const SurfaceHit& hit, const Vec3& d,
                        const Vec3& albedo);
    static void add3(std::vector<double>& v, int pixel, const Vec3& value, float weight);

    const Scene& scene_;
    PixelFilter filter_;
    std::vector<float> holdout_;
    Rng rng_;
    int width_, height_, pixels_, rounds_ = 0;
    std::vector<float> ray_o_, ray_d_;
    std::vector<RayState> state_, next_state_;
    int num_rays_ = 0;
    std::vector<float> registers_;
    Lobe hit_lobes_[kMaxHitLobes];
};

}  // namespace tempera
