// The Python face of the core: arrays in, arrays out, the GIL released for all real work.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "binding_types.h"
#include "bdpt_bindings.h"
#include "bsdf_bindings.h"
#include "film_bindings.h"
#include "material_bindings.h"
#include "light_path_bindings.h"
#include "pass_bindings.h"
#include "camera_bindings.h"
#include "world_bindings.h"
#include "mlt_bindings.h"
#include "geometry_check.h"
#include "instance_info.h"
#include "path_tracer.h"
#include "scene.h"
#include "texture_bindings.h"

namespace nb = nanobind;
using namespace tempera;

namespace {


template <typename T>
void require_size(const In<T>& a, size_t n, const char* what) {
    if (a.size() != n) throw std::invalid_argument(std::string(what) + " has the wrong size");
}

// The scene plus the numpy arrays it borrows, which this object keeps alive.
struct PyScene {
    Scene scene;
    In<float> positions, normals;
    nb::object world_texture;  // an ImageTexture or None; the environment borrows it
    In<int32_t> triangles, material_ids;
    In<float> uvs, texture_coords;
    In<int32_t> triangle_instance;
    In<float> instance_info, corner_colors, corner_tangents;
    nb::ndarray<const uint8_t, nb::c_contig, nb::device::cpu> triangle_flags;

    PyScene(In<float> positions_, In<int32_t> triangles_, In<float> normals_,
            In<int32_t> material_ids_, In<float> uvs_, In<float> texture_coords_,
            In<int32_t> triangle_instance_, In<float> instance_info_, In<float> corner_colors_,
            In<float> corner_tangents_, std::vector<MaterialDesc> materials,
            In<float> lights, In<float> light_powers, const Camera& camera, const World& world,
            nb::object world_texture_, int max_bounces, float scene_radius, float filter_width,
            bool splat_filter)
        : positions(positions_), normals(normals_), world_texture(world_texture_), triangles(triangles_),
          material_ids(material_ids_), uvs(uvs_), texture_coords(texture_coords_),
          triangle_instance(triangle_instance_), instance_info(instance_info_),
          corner_colors(corner_colors_), corner_tangents(corner_tangents_) {
        size_t T = triangles.size() / 3;
        require_size(triangles, 3 * T, "triangles");
        require_size(normals, 9 * T, "normals");
        require_size(material_ids, T, "material_ids");
        if (uvs.size() != 0) require_size(uvs, 6 * T, "uvs");
        if (texture_coords.size() != 0)
            require_size(texture_coords, 2 * positions.size(), "texture_coords");
        if (corner_colors.size() != 0) require_size(corner_colors, 12 * T, "corner_colors");
        if (corner_tangents.size() != 0) require_size(corner_tangents, 12 * T, "corner_tangents");
        if (instance_info.size() % kInstanceInfoWidth)
            throw std::invalid_argument("instance_info has the wrong row size");
        if (instance_info.size() != 0) {
            require_size(triangle_instance, T, "triangle_instance");
            size_t rows = instance_info.size() / kInstanceInfoWidth;
            for (size_t i = 0; i < T; ++i)
                if (triangle_instance.data()[i] < 0 || size_t(triangle_instance.data()[i]) >= rows)
                    throw std::invalid_argument("a triangle indexes an instance that does not exist");
        }
        if (lights.size() % kLightRecord)
            throw std::invalid_argument("a packed record array has the wrong row size");
        size_t num_lights = lights.size() / kLightRecord;
        require_size(light_powers, num_lights, "light_powers");
        size_t num_materials = materials.size();
        size_t num_vertices = positions.size() / 3;
        const int32_t* tri = triangles.data();
        for (size_t i = 0; i < 3 * T; ++i)
            if (tri[i] < 0 || size_t(tri[i]) >= num_vertices)
                throw std::invalid_argument("a triangle indexes a vertex that does not exist");
        for (size_t i = 0; i < T; ++i)
            if (material_ids.data()[i] < 0 || size_t(material_ids.data()[i]) >= num_materials)
                throw std::invalid_argument("a triangle indexes a material that does not exist");
        camera.validate();
        scene.positions = positions.data();
        scene.triangles = tri;
        scene.normals = normals.data();
        scene.material_ids = material_ids.data();
        scene.uvs = uvs.size() ? uvs.data() : nullptr;
        scene.texture_coords = texture_coords.size() ? texture_coords.data() : nullptr;
        scene.corner_colors = corner_colors.size() ? corner_colors.data() : nullptr;
        scene.corner_tangents = corner_tangents.size() ? corner_tangents.data() : nullptr;
        if (instance_info.size()) {
            scene.instance_info = instance_info.data();
            scene.triangle_instance = triangle_instance.data();
        }
        scene.num_triangles = int(T);
        scene.camera = camera;
        const ImageTexture* map = world_texture.is_none() ? nullptr : &nb::cast<const ImageTexture&>(world_texture);
        scene.environment = Environment(world, map);
        scene.max_bounces = max_bounces;
        scene.scene_radius = scene_radius;
        if (!(filter_width > 0.f && filter_width <= PixelFilter::kMaxWidth))
            throw std::invalid_argument("filter_width must lie in (0, 10] pixels, got " +
                                        std::to_string(filter_width));
        scene.filter_width = filter_width;
        scene.splat_filter = splat_filter;
        scene.build(std::move(materials), lights.data(), int(num_lights), light_powers.data());
    }
};

// One worker: a path tracer and its wavefront buffers.
struct PyPathTracer {
    nb::object scene_ref;  // keeps the PyScene alive
    std::unique_ptr<PathTracer> tracer;

    PyPathTracer(nb::object scene_obj, uint64_t seed, int worker, int num_workers, int64_t spp,
                 int capacity) : scene_ref(scene_obj) {
        if (capacity <= 0) throw std::invalid_argument("capacity must be positive");
        if (num_workers <= 0 || worker < 0 || worker >= num_workers)
            throw std::invalid_argument("worker index out of range");
        PyScene& ps = nb::cast<PyScene&>(scene_obj);
        // Allocating and clearing the films takes ~50 ms at 960x540 (the viewport makes
        // a tracer per restart): other Python threads, Blender's among them, run meanwhile.
        nb::gil_scoped_release release;
        tracer = std::make_unique<PathTracer>(ps.scene, seed, worker, num_workers, spp, capacity);
    }
    Wavefront& wf() { return tracer->wavefront(); }
};

}  // namespace

NB_MODULE(_core, m) {
    m.doc() = "Tempera's native core: scene, path evaluation and integrators.";
    bind_camera(m);
    bind_world(m);

    m.def("check_geometry",
          [](In<float> positions, In<int32_t> triangles,
             nb::ndarray<float, nb::c_contig, nb::device::cpu> normals,
             nb::ndarray<uint8_t, nb::c_contig, nb::device::cpu> degenerate) {
              size_t T = triangles.size() / 3;
              if (normals.size() != 9 * T || degenerate.size() != T)
                  throw std::invalid_argument("check_geometry: arrays of different lengths");
              size_t V = positions.size() / 3;
              for (size_t i = 0; i < 3 * T; ++i)
                  if (triangles.data()[i] < 0 || size_t(triangles.data()[i]) >= V)
                      throw std::invalid_argument("a triangle indexes a vertex that does not exist");
              GeometryCheck r;
              {
                  nb::gil_scoped_release release;
                  r = check_geometry(positions.data(), triangles.data(), normals.data(),
                                     int64_t(T), degenerate.data());
              }
              return nb::make_tuple(r.first_nonfinite, r.degenerate, r.normals_repaired);
          },
          nb::arg("positions"), nb::arg("triangles"), nb::arg("normals"), nb::arg("degenerate"),
          "Checks triangles in one pass: (first non-finite triangle or -1, degenerate count, "
          "repaired corner normals); fills `degenerate` and repairs `normals` in place.");

    bind_materials(m);
    bind_light_paths(m);

    nb::class_<PyScene>(m, "Scene")
        .def(nb::init<In<float>, In<int32_t>, In<float>, In<int32_t>, In<float>, In<float>,
                      In<int32_t>, In<float>, In<float>, In<float>, std::vector<MaterialDesc>,
                      In<float>, In<float>, const Camera&, const World&, nb::object, int, float, float, bool>(),
             nb::arg("positions"), nb::arg("triangles"), nb::arg("normals"), nb::arg("material_ids"),
             nb::arg("uvs"), nb::arg("texture_coords"), nb::arg("triangle_instance"),
             nb::arg("instance_info"), nb::arg("corner_colors"), nb::arg("corner_tangents"),
             nb::arg("materials"), nb::arg("lights"), nb::arg("light_powers"),
             nb::arg("camera"), nb::arg("world"), nb::arg("world_texture").none(),
             nb::arg("max_bounces"), nb::arg("scene_radius") = 1.0f, nb::arg("filter_width") = 1.5f,
             nb::arg("splat_filter") = true)
        .def_prop_ro("num_triangles", [](const PyScene& s) { return s.scene.num_triangles; })
        // Set before any integrator is made (light_paths.h); integrators read them live.
        .def_prop_rw("light_paths", [](const PyScene& s) { return s.scene.light_paths; },
                     [](PyScene& s, const LightPaths& lp) { s.scene.light_paths = lp; })
        .def("set_triangle_flags",
             [](PyScene& s, nb::ndarray<const uint8_t, nb::c_contig, nb::device::cpu> flags) {
                 if (flags.size() != size_t(s.scene.num_triangles))
                     throw std::invalid_argument("triangle_flags has the wrong size");
                 s.triangle_flags = flags;
                 s.scene.triangle_flags = flags.size() ? flags.data() : nullptr;
             }, nb::arg("flags"))
        .def_prop_ro("num_lights", [](const PyScene& s) { return s.scene.num_lights(); })
        .def_prop_ro("num_emissive_triangles",
                     [](const PyScene& s) { return int(s.scene.emitter_triangles.size()); });

    nb::class_<PyPathTracer> tracer(m, "PathTracer");
    tracer
        .def(nb::init<nb::object, uint64_t, int, int, int64_t, int>(), nb::arg("scene"),
             nb::arg("seed"), nb::arg("worker"), nb::arg("num_workers"), nb::arg("spp"),
             nb::arg("capacity"))
        .def("start", [](PyPathTracer& t) { return t.wf().start(); }, NoGil())
        .def("intersect_done",
             [](PyPathTracer& t, In<int32_t> prim) { return t.wf().intersect_done(prim.data(), int(prim.size())); },
             NoGil())
        .def("occlusion_done",
             [](PyPathTracer& t, In<int32_t> occ) { return t.wf().occlusion_done(occ.data(), int(occ.size())); },
             NoGil())
        .def("shadow_hits_done",
             [](PyPathTracer& t, In<int32_t> prim) { return t.wf().shadow_hits_done(prim.data(), int(prim.size())); },
             NoGil())
        .def("stop", [](PyPathTracer& t) { t.tracer->stop(); })
        // Independent samples have no generations: the driver's outer loop ends at once.
        .def("advance", [](PyPathTracer&) { return 0; })
        .def_prop_ro("ray_origins", [](PyPathTracer& t) { return rows3(t.wf().ray_origins(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("ray_directions", [](PyPathTracer& t) { return rows3(t.wf().ray_directions(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_origins", [](PyPathTracer& t) { return rows3(t.wf().shadow_origins(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_directions", [](PyPathTracer& t) { return rows3(t.wf().shadow_directions(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("ray_times",
                     [](PyPathTracer& t) {
                         size_t shape[1] = {size_t(t.wf().capacity())};
                         return nb::ndarray<nb::numpy, float>(t.wf().ray_times(), 1, shape, nb::handle());
                     },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_times",
                     [](PyPathTracer& t) {
                         size_t shape[1] = {size_t(t.wf().capacity())};
                         return nb::ndarray<nb::numpy, float>(t.wf().shadow_times(), 1, shape, nb::handle());
                     },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_tfar",
                     [](PyPathTracer& t) {
                         size_t shape[1] = {size_t(t.wf().capacity())};
                         return nb::ndarray<nb::numpy, float>(t.wf().shadow_tfar(), 1, shape, nb::handle());
                     },
                     nb::rv_policy::reference_internal);
    bind_film_views(tracer, [](PyPathTracer& t) -> Film& { return t.tracer->film(); });
    tracer.def("stats", [](PyPathTracer& t) {
            const WavefrontStats& s = t.wf().stats();
            nb::dict d;
            d["rays"] = s.rays;
            d["shadow_rays"] = s.shadow_rays;
            d["paths"] = s.paths;
            d["rejected"] = t.tracer->rejected();
            return d;
        });

    bind_bsdf_probe(m);
    bind_mlt(m, [](nb::handle h) -> const Scene& { return nb::cast<PyScene&>(h).scene; });
    bind_passes(m, [](nb::handle h) -> const Scene& { return nb::cast<PyScene&>(h).scene; });
    bind_textures(m);
    bind_bdpt(m, [](nb::handle h) -> const Scene& { return nb::cast<PyScene&>(h).scene; });
}
