#include "binding_types.h"
#include "pass_bindings.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/vector.h>

#include <memory>
#include <utility>

#include "passes.h"

namespace nb = nanobind;

namespace tempera {

namespace {


struct PyPassTracer {
    nb::object scene_ref;  // keeps the Python Scene alive
    std::unique_ptr<PassTracer> tracer;
};

SceneOf get_scene = nullptr;

template <typename T>
nb::ndarray<nb::numpy, const T> view(const std::vector<T>& v, int h, int w, int channels) {
    size_t shape[3] = {size_t(h), size_t(w), size_t(channels)};
    return nb::ndarray<nb::numpy, const T>(v.data(), channels > 1 ? 3 : 2, shape, nb::handle());
}

}  // namespace

void bind_passes(nb::module_& m, SceneOf scene_of) {
    get_scene = scene_of;
    nb::class_<PyPassTracer>(m, "PassTracer")
        .def("__init__",
             [](PyPassTracer* self, nb::object scene, uint64_t seed, std::vector<float> holdout) {
                 new (self) PyPassTracer{scene, std::make_unique<PassTracer>(
                                                    get_scene(scene), seed, std::move(holdout))};
             },
             nb::arg("scene"), nb::arg("seed"), nb::arg("holdout"))
        .def("start_round", [](PyPassTracer& t) { return t.tracer->start_round(); }, NoGil())
        .def("intersect_done",
             [](PyPassTracer& t, In<int32_t> prim) {
                 return t.tracer->intersect_done(prim.data(), int(prim.size()));
             }, NoGil())
        .def_prop_ro("rounds", [](PyPassTracer& t) { return t.tracer->rounds(); })
        .def_prop_ro("ray_origins", [](PyPassTracer& t) {
                         size_t shape[2] = {size_t(t.tracer->capacity()), 3};
                         return nb::ndarray<nb::numpy, float>(t.tracer->ray_origins(), 2, shape, nb::handle());
                     }, nb::rv_policy::reference_internal)
        .def_prop_ro("ray_directions", [](PyPassTracer& t) {
                         size_t shape[2] = {size_t(t.tracer->capacity()), 3};
                         return nb::ndarray<nb::numpy, float>(t.tracer->ray_directions(), 2, shape, nb::handle());
                     }, nb::rv_policy::reference_internal)
        // Per-pixel sums (passes.h): views into the tracer, (H, W) or (H, W, C).
        .def("sums", [](PyPassTracer& t) {
            const PassTracer& p = *t.tracer;
            const Scene& s = get_scene(t.scene_ref);
            int h = s.camera.height, w = s.camera.width;
            nb::dict d;
            auto put = [&](const char* name, const std::vector<double>& v, int c) {
                d[name] = nb::cast(view(v, h, w, c), nb::rv_policy::reference_internal, nb::find(&t));
            };
            const std::pair<const char*, const std::vector<double>*> sums[] = {
                {"held", &p.held}, {"hits", &p.hits}, {"depth", &p.depth},
                {"normal", &p.normal}, {"position", &p.position}, {"uv", &p.uv},
                {"albedo", &p.albedo}, {"emission", &p.emission},
                {"environment", &p.environment}, {"diffuse_color", &p.diffuse_color},
                {"glossy_color", &p.glossy_color}, {"transmission_color", &p.transmission_color}};
            for (const auto& [name, v] : sums) put(name, *v, int(v->size() / size_t(h * w)));
            d["first_triangle"] = nb::cast(view(p.first_triangle, h, w, 1),
                                           nb::rv_policy::reference_internal, nb::find(&t));
            return d;
        });
}

}  // namespace tempera
