#include "binding_types.h"
#include "bdpt_bindings.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "bdpt/bdpt_integrator.h"
#include "film_bindings.h"

namespace nb = nanobind;

namespace tempera {

namespace {


double mis_exponent(const std::string& heuristic) {
    if (heuristic == "power") return 2.0;
    if (heuristic == "balance") return 1.0;
    throw std::invalid_argument("mis must be 'power' or 'balance', got '" + heuristic + "'");
}

// One worker: the integrator and the scene object it borrows from.
struct PyBdpt {
    nb::object scene_ref;
    std::unique_ptr<BdptIntegrator> bdpt;
};

nb::ndarray<nb::numpy, const double> image_view(const double* p, size_t levels, const SplatFilm& f) {
    size_t shape[4] = {levels, size_t(f.height()), size_t(f.width()), 3};
    return nb::ndarray<nb::numpy, const double>(p, 4, shape, nb::handle());
}

}  // namespace

void bind_bdpt(nb::module_& m, BdptSceneOf scene_of) {
    nb::class_<PyBdpt> c(m, "BdptIntegrator");
    c.def("__init__",
          [scene_of](PyBdpt* self, nb::object scene, uint64_t seed, int worker, int num_workers,
                     int64_t spp, int capacity, const std::string& mis, bool strategy_images,
                     const std::string& strategies) {
              if (capacity <= 0) throw std::invalid_argument("capacity must be positive");
              if (num_workers <= 0 || worker < 0 || worker >= num_workers)
                  throw std::invalid_argument("worker index out of range");
              BdptOptions options;
              options.mis_exponent = mis_exponent(mis);
              options.strategy_images = strategy_images;
              if (strategies == "light_tracing") options.strategies = BdptStrategies::LightTracing;
              else if (strategies == "camera_hits") options.strategies = BdptStrategies::CameraHits;
              else if (strategies != "mis")
                  throw std::invalid_argument("strategies must be 'mis', 'light_tracing' or "
                                              "'camera_hits', got '" + strategies + "'");
              new (self) PyBdpt();
              self->scene_ref = scene;
              self->bdpt = std::make_unique<BdptIntegrator>(scene_of(scene), seed, worker, num_workers,
                                                            spp, capacity, options);
          },
          nb::arg("scene"), nb::arg("seed"), nb::arg("worker"), nb::arg("num_workers"),
          nb::arg("spp"), nb::arg("capacity"), nb::arg("mis") = "power",
          nb::arg("strategy_images") = false, nb::arg("strategies") = "mis")
        .def("start", [](PyBdpt& b) { return b.bdpt->start(); }, NoGil())
        .def("intersect_done",
             [](PyBdpt& b, In<int32_t> prim) { return b.bdpt->intersect_done(prim.data(), int(prim.size())); },
             NoGil())
        .def("occlusion_done",
             [](PyBdpt& b, In<int32_t> occ) { return b.bdpt->occlusion_done(occ.data(), int(occ.size())); },
             NoGil())
        .def("stop", [](PyBdpt& b) { b.bdpt->stop(); })
        .def("advance", [](PyBdpt&) { return 0; })
        // Connections still queued or in flight: step on even with no ray to trace.
        .def_prop_ro("busy", [](PyBdpt& b) { return b.bdpt->busy(); })
        .def_prop_ro("ray_origins", [](PyBdpt& b) { return rows3(b.bdpt->ray_origins(), b.bdpt->ray_capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("ray_directions", [](PyBdpt& b) { return rows3(b.bdpt->ray_directions(), b.bdpt->ray_capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_origins", [](PyBdpt& b) { return rows3(b.bdpt->shadow_origins(), b.bdpt->shadow_capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_directions", [](PyBdpt& b) { return rows3(b.bdpt->shadow_directions(), b.bdpt->shadow_capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_tfar",
                     [](PyBdpt& b) {
                         size_t shape[1] = {size_t(b.bdpt->shadow_capacity())};
                         return nb::ndarray<nb::numpy, float>(b.bdpt->shadow_tfar(), 1, shape, nb::handle());
                     },
                     nb::rv_policy::reference_internal)
        // Light tracing's splat sums per film group (groups, H, W, 3): the image adds each
        // group's sum / the group's samples.
        .def_prop_ro("splat_sum", [](PyBdpt& b) {
                         const SplatFilm& f = b.bdpt->splat_film();
                         return image_view(f.per_level().data(), size_t(f.levels()), f);
                     }, nb::rv_policy::reference_internal)
        // Each strategy's own image as sums (strategies, H, W, 3), / samples; None unless kept.
        .def_prop_ro("strategy_sums", [](PyBdpt& b) -> nb::object {
                         const SplatFilm& f = b.bdpt->strategy_film();
                         if (!f.keeps_levels()) return nb::none();
                         return nb::cast(image_view(f.per_level().data(), size_t(f.levels()), f),
                                         nb::rv_policy::reference_internal, nb::find(&b));
                     })
        .def("stats", [](PyBdpt& b) {
            const WavefrontStats& s = b.bdpt->stats();
            nb::dict d;
            d["rays"] = s.rays;
            d["shadow_rays"] = s.shadow_rays;
            d["paths"] = s.paths;
            d["rejected"] = b.bdpt->rejected();
            return d;
        });
    bind_film_views(c, [](PyBdpt& b) -> Film& { return b.bdpt->film(); });

    // The (s, t) of each strategy image, in order.
    m.def("bdpt_strategies", []() {
        nb::list out;
        for (int k = 1; k <= kStrategyImageSegments; ++k)
            for (int s = 0; s <= k; ++s) out.append(nb::make_tuple(s, k + 1 - s));
        return out;
    });

    // Test hook: every strategy's MIS weight for one path given its densities (path_pdfs.h).
    m.def("bdpt_mis_weights",
          [](In<double> pL, In<double> pC, In<uint8_t> delta, double pnee, bool hittable,
             bool camera_connectable, const std::string& mis) {
              size_t n = pL.size();
              if (n < 2 || pC.size() != n || delta.size() != n)
                  throw std::invalid_argument("pL, pC and delta need the same length, at least 2");
              PathPdfs path;
              path.resize(int(n) - 1);
              for (size_t i = 0; i < n; ++i) {
                  path.pL[i] = pL.data()[i];
                  path.pC[i] = pC.data()[i];
                  path.delta[i] = char(delta.data()[i] != 0);
              }
              path.pnee = pnee;
              path.hittable = hittable;
              path.camera_connectable = camera_connectable;
              double exponent = mis_exponent(mis);
              nb::list out;
              for (int s = 0; s <= path.k; ++s) out.append(mis_weight(path, s, exponent));
              return out;
          },
          nb::arg("pL"), nb::arg("pC"), nb::arg("delta"), nb::arg("pnee"), nb::arg("hittable"),
          nb::arg("camera_connectable"), nb::arg("mis") = "power");
}

}  // namespace tempera
