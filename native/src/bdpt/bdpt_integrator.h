// Bidirectional path tracing (--algorithm bdpt), as a wavefront.
//
// Every sample traces a camera subpath and a light subpath side by side: both rays of a
// sample go to embree in the same batch as every other sample's, one bounce per step. When
// both subpaths have ended, every connection strategy (s, t) is evaluated (path_pdfs.h):
// next-event estimation from each camera vertex (s = 1), connections between the vertices
// of the two subpaths, and light tracing from each light vertex to the camera (t = 1); the
// emission that the camera subpath hits (s = 0) is added as it is found. All connection
// rays of all samples go to embree as one occlusion batch; samples whose connections do
// not fit wait in a queue for the next batch.
//
// The camera samples, their random numbers and the film are the path tracer's (a
// PathTracer owned here does the bookkeeping), so that --algorithm bdpt lands on the film
// exactly as pt does; light tracing splats land on a SplatFilm, normalised by the number
// of samples.
//
// The driver's protocol is the path tracer's (wavefront.h), with one more condition:
// keep stepping while busy() (connections still queued) even when no ray is in flight.
#pragma once
#include <atomic>
#include <cstdint>
#include <optional>
#include <vector>

#include "../bsdf.h"
#include "../lights.h"
#include "../path_tracer.h"
#include "../rng.h"
#include "../splat_film.h"
#include "path_pdfs.h"

namespace tempera {

// Which strategies contribute. Only the first renders images; the others keep one family
// of strategies at weight 1, so that tests can check each against the whole where it alone
// can carry the light (light tracing on a diffuse scene, say).
enum class BdptStrategies : int { Mis = 0, LightTracing = 1, CameraHits = 2 };

struct BdptOptions {
    double mis_exponent = 2.0;  // 2: power heuristic, 1: balance heuristic
    bool strategy_images = false;
    BdptStrategies strategies = BdptStrategies::Mis;
};

// One strategy's own image is kept for paths of up to this many segments (s = 0 .. k).
constexpr int kStrategyImageSegments = 5;
inline int strategy_index(int s, int t) {
    int k = s + t - 1;
    return k * (k + 1) / 2 - 1 + s;
}
constexpr int kNumStrategyImages = kStrategyImageSegments * (kStrategyImageSegments + 3) / 2;

class BdptIntegrator {
  public:
    BdptIntegrator(const Scene& scene, uint64_t seed, int worker, int num_workers, int64_t spp,
                   int capacity, const BdptOptions& options);

    int start();
    int intersect_done(const int32_t* prim, int n);
    int occlusion_done(const int32_t* occluded, int m);
    void stop() { tracer_.stop(); }
    bool busy() const {
        return queue_head_ < queue_.size() || in_flight_ > 0 || !finished_.empty();
    }

    int ray_capacity() const { return 2 * slots_; }
    int shadow_capacity() const { return shadow_capacity_; }
    float* ray_origins() { return ray_o_.data(); }
    float* ray_directions() { return ray_d_.data(); }
    float* shadow_origins() { return shadow_o_.data(); }
    float* shadow_directions() { return shadow_d_.data(); }
    float* shadow_tfar() { return shadow_t_.data(); }

    Film& film() { return tracer_.film(); }
    // Light tracing's splats, per film group of the sample that made them (as levels) and
    // in all; and, if kept, each strategy's own image (as levels). Sums over samples: an
    // image divides them by the number of samples (of the group).
    const SplatFilm& splat_film() const { return splats_; }
    const SplatFilm& strategy_film() const { return strategies_; }
    const WavefrontStats& stats() const { return stats_; }
    uint64_t rejected() const { return tracer_.rejected() + rejected_splats_; }
    double film_area() const { return film_area_; }

  private:
    enum class Kind : uint8_t { Camera, Light, Surface };
    struct Vertex {
        Kind kind = Kind::Surface;
        bool delta = false;      // the scattering sampled here was a delta lobe
        bool smooth = false;     // surface: has a lobe a connection can evaluate
        bool hittable = false;   // light: a ray can hit it (s = 0)
        Vec3 p, ng;              // ng: surface geometric normal; light: LightPoint::n
        Vec3 wo;                 // surface: towards the previous vertex of its subpath
        Vec3 beta;               // the subpath's throughput up to here
        float pdf_fwd = 0;       // density of this vertex from its own subpath
        float pdf_rev = 0;       // density of this vertex from the other side
        float pdf_dir = 0;       // solid-angle pdf of the direction sampled here
        float pdf_nee = 0;       // light: density by next-event estimation from x_1
        float to_area = 0;       // light: solid angle at x_1 to its own measure
        int depth = 0;           // scatterings before this vertex
        SurfaceHit hit;
        LightPoint light;
    };
    struct Slot {
        CameraSample camera;
        Rng light_rng;
        int num_light = 0, num_camera = 0;
        bool light_done = true, camera_done = true;
        float clip = 0;          // the camera ray's length
        Vec3 camera_beta, light_beta;  // the throughput the ray in flight carries
        Vec3 light_scale;        // light subpath: product of scattering weights (roulette)
        Vec3 radiance;           // camera-side contributions
        int pending = 0;         // connections queued or in flight
    };
    struct Connection {
        Vec3 origin, dir;
        float tfar;
        int slot;
        Vec3 value;
        CameraSample at;         // light tracing: where it lands
        int group;               // the film group of the sample
        int strategy;            // strategy image index, or -1
        bool splat;
    };
    // A vertex's material at its hit (its lobes evaluated once per connection phase).
    struct Shading {
        Lobe lobes[kMaxHitLobes];
        const Lobe* ptr = nullptr;
        int num = 0;
        Vec3 ns, tangent;
        bool has_tangent = false;
    };

    bool begin_sample(int slot);
    void push_ray(int slot, Kind kind, const Vec3& o, const Vec3& d);
    void extend_camera(int slot, int tri, const Vec3& o, const Vec3& d);
    void extend_light(int slot, int tri, const Vec3& o, const Vec3& d);
    // Shades a new surface vertex and samples the next direction; false: the subpath ends.
    bool scatter(int slot, Vertex* path, int index, bool adjoint, Vec3& wi);
    float draw(int slot, bool light) {
        return light ? state_[slot].light_rng.uniform() : tracer_.sample(slot, 0);
    }
    void camera_emission(int slot, const Vec3& o, const Vec3& d, float t_max, bool escaped,
                         int tri, const SurfaceHit* hit);
    void add_emission_hit(int slot, const LightPoint& lp, const Vec3& le);
    void subpath_done(int slot);
    void connect(int slot);
    void connect_nee(int slot, int t);
    void connect_pair(int slot, int s, int t);
    void connect_camera(int slot, int s);
    // The density of y_{s-2} from y_{s-1} when the path leaves y_{s-1} along w (towards
    // the camera side): the connection's light-side reverse density.
    float light_end_reverse(const Vertex* L, int s, const Vec3& w);
    void queue_connection(int slot, const Vec3& origin, const Vec3& dir, float tfar,
                          const Vec3& value, const CameraSample* at, int strategy);
    void fill_shadow_batch();
    void finish(int slot);

    static Vertex surface_vertex(const SurfaceHit& hit, const Vec3& d, int depth);
    bool evaluate_shading(const Vertex& v, Shading& out);
    Bsdf make_bsdf(const Shading& sh, const Vertex& v, const Vec3& wo) const;
    float to_area(float pdf_solid, const Vertex& from, const Vertex& to) const;
    // Fills path_ for strategy (s, t) from the stored subpath densities (endpoints are the
    // caller's to patch).
    void assemble(const Vertex* light, int s, const Vertex* camera, int t);
    float camera_pdf_area(const Vertex& z1) const;
    // The weight of strategy s for the path in path_.
    double strategy_weight(int s) const;
    void record_strategy(int strategy, const CameraSample& at, const Vec3& value, bool splat);

    Vertex* light_path(int slot) { return &light_[size_t(slot) * max_light_]; }
    Vertex* camera_path(int slot) { return &camera_[size_t(slot) * max_camera_]; }

    const Scene& scene_;
    BdptOptions options_;
    int slots_;
    PathTracer tracer_;      // camera samples, their random numbers, the film
    SplatFilm splats_, strategies_;
    double film_area_;       // the sample grid's area in pixels (camera density per sample)
    Vec3 centre_;            // a sphere around the scene, for the sun and the world
    float radius_;
    int max_light_, max_camera_;
    std::vector<Slot> state_;
    std::vector<Vertex> light_, camera_;
    std::vector<float> ray_o_, ray_d_;
    std::vector<int32_t> ray_slot_;
    std::vector<Kind> ray_kind_;
    int num_rays_ = 0;
    int shadow_capacity_;
    std::vector<float> shadow_o_, shadow_d_, shadow_t_;
    std::vector<Connection> queue_, flight_;
    size_t queue_head_ = 0;
    int in_flight_ = 0;
    std::vector<int32_t> finished_, restart_;
    std::vector<float> registers_;
    std::vector<LampHit> lamp_hits_;
    std::vector<Shading> shading_light_, shading_camera_;
    std::vector<std::optional<Bsdf>> bsdf_light_, bsdf_camera_;
    PathPdfs path_;
    WavefrontStats stats_;
    uint64_t rejected_splats_ = 0;
};

}  // namespace tempera
