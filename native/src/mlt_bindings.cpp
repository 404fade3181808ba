#include "binding_types.h"
#include "mlt_bindings.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "budget_split.h"
#include "mlt_integrator.h"
#include "toy_target.h"

namespace nb = nanobind;

namespace tempera {

namespace {


Combine parse_combine(const std::string& s) {
    if (s == "mis") return Combine::Mis;
    if (s == "level0") return Combine::Level0;
    throw std::invalid_argument("combine must be 'mis' or 'level0', got '" + s + "'");
}

MltConfig make_config(uint64_t seed, int worker, In<double> eps, double large_step_prob, double s1,
                      double s2, int exchange_interval, const std::string& combine,
                      bool level_images, int chains, int64_t bootstrap, int adapt_rounds,
                      int pilot_round, double target_acceptance, int extra_independent,
                      double metropolis_weight, bool auto_split, int split_generation) {
    MltConfig c;
    c.seed = seed;
    c.worker = worker;
    c.eps_rel.assign(eps.data(), eps.data() + eps.size());
    c.mutation.large_step_prob = large_step_prob;
    c.mutation.s1 = s1;
    c.mutation.s2 = s2;
    c.exchange_interval = exchange_interval;
    c.combine = parse_combine(combine);
    c.level_images = level_images;
    c.chains = chains;
    c.bootstrap = bootstrap;
    c.adapt_rounds = adapt_rounds;
    c.pilot_round = pilot_round;
    c.target_acceptance = target_acceptance;
    c.extra_independent = extra_independent;
    c.metropolis_weight = metropolis_weight;
    c.auto_split = auto_split;
    c.split_generation = split_generation;
    c.validate();
    return c;
}

// Owning numpy arrays from C++ vectors (the capsule frees them).
template <typename T>
nb::ndarray<nb::numpy, T> owned(std::vector<T>&& v, std::initializer_list<size_t> shape) {
    auto* heap = new std::vector<T>(std::move(v));
    nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
    return nb::ndarray<nb::numpy, T>(heap->data(), shape.size(), shape.begin(), owner);
}

nb::ndarray<nb::numpy, float> rows3(float* p, int n) {
    size_t shape[2] = {size_t(n), 3};
    return nb::ndarray<nb::numpy, float>(p, 2, shape, nb::handle());
}

// Views of the population's film sums, shaped like images.
nb::ndarray<nb::numpy, const double> combined_view(const ChainPopulation& p, bool db = false) {
    const SplatFilm& f = p.film();
    size_t shape[3] = {size_t(f.height()), size_t(f.width()), 3};
    const double* data = db ? f.combined_db().data() : f.combined().data();
    return nb::ndarray<nb::numpy, const double>(data, 3, shape, nb::handle());
}
// (levels, H, W, 3); (0, H, W, 3) when the film keeps no per-level sums.
nb::ndarray<nb::numpy, const double> levels_view(const ChainPopulation& p) {
    const SplatFilm& f = p.film();
    size_t shape[4] = {f.keeps_levels() ? size_t(f.levels()) : 0, size_t(f.height()), size_t(f.width()), 3};
    const double* data = f.keeps_levels() ? f.per_level().data() : f.combined().data();
    return nb::ndarray<nb::numpy, const double>(data, 4, shape, nb::handle());
}

nb::dict population_stats(const ChainPopulation& p) {
    nb::dict d;
    int K = p.levels();
    nb::list proposals, accepted, acceptance, large, rejected, ess, eps, attempts, accepts, scales;
    uint64_t total_rejected = 0, total_proposals = 0;
    for (int k = 0; k < K; ++k) {
        const LevelStats& s = p.level_stats()[k];
        proposals.append(s.proposals);
        accepted.append(s.accepted);
        acceptance.append(s.proposals ? s.acceptance_sum / double(s.proposals) : 0.0);
        large.append(s.large_steps);
        rejected.append(s.rejected);
        ess.append(p.effective_samples(k));
        eps.append(p.mixture().levels() ? p.mixture().eps(k) : 0.0);
        scales.append(p.step_scale(k));
        total_rejected += s.rejected;
        total_proposals += s.proposals;
    }
    nb::list accept_prob;
    for (size_t k = 0; k < p.exchange().attempts().size(); ++k) {
        attempts.append(p.exchange().attempts()[k]);
        accepts.append(p.exchange().accepts()[k]);
        accept_prob.append(p.exchange().accept_probability_sums()[k]);
    }
    d["swap_accept_probability_sums"] = accept_prob;
    // Lambda, the sum of the gaps' rejection rates (mean acceptance probabilities), and the
    // level count that non-reversible PT's round trips favour, about 2 Lambda.
    double barrier = 0;
    bool measured = K > 1;
    for (size_t k = 0; k < p.exchange().attempts().size(); ++k) {
        uint64_t n = p.exchange().attempts()[k];
        if (n == 0) { measured = false; break; }
        barrier += 1.0 - p.exchange().accept_probability_sums()[k] / double(n);
    }
    d["barrier"] = measured ? barrier : std::nan("");
    d["recommended_levels"] = measured ? std::max(2, int(std::ceil(2.0 * barrier))) : K;
    d["barrier_at_adaptation"] = p.barrier();
    d["in_pilot"] = p.in_pilot();
    d["levels"] = K;
    d["ladders"] = p.ladders();
    d["chains"] = p.num_chains();
    d["generations"] = p.generations();
    d["steps_per_level"] = p.steps_per_level();
    d["b"] = p.b();
    d["b_stderr"] = p.b_stderr();
    d["bootstrap_samples"] = p.bootstrap_used();
    d["bootstrap_recorded"] = p.bootstrap_recorded();
    d["b_samples"] = p.b_samples();
    d["b_sum"] = p.b_sum();
    d["b_sum_sq"] = p.b_sum_sq();
    d["b_sum_cube"] = p.b_sum_cube();
    d["bootstrap_rejected"] = p.bootstrap_rejected();
    d["eps"] = eps;
    d["step_scale"] = scales;
    d["proposals"] = proposals;
    d["accepted"] = accepted;
    d["acceptance"] = acceptance;
    d["large_steps"] = large;
    d["rejected"] = rejected;
    d["effective_samples"] = ess;
    d["swap_attempts"] = attempts;
    d["swap_accepts"] = accepts;
    d["mutations"] = total_proposals;
    d["rejected_proposals"] = total_rejected;
    nb::list batch_sums, batch_counts;
    for (int j = 0; j < ChainPopulation::kBBatches; ++j) {
        batch_sums.append(p.b_batch_sums()[j]);
        batch_counts.append(p.b_batch_counts()[j]);
    }
    d["b_batch_sums"] = batch_sums;
    d["b_batch_counts"] = batch_counts;
    d["tempered_restarts"] = p.tempered_restarts();
    d["round_trips"] = p.round_trips();
    d["extra_independent_samples"] = p.extra_samples();
    d["independent_level"] = K > 0 && p.independent(K - 1);
    d["independent_share"] = p.independent_share();  // the automatic split's; NaN otherwise
    d["extra_per_step"] = p.extra_independent();
    nb::list weights;
    for (double w : p.mis_weights()) weights.append(w);
    d["mis_weights"] = weights;
    d["message"] = p.message();
    return d;
}

struct PyMlt {
    nb::object scene_ref;  // keeps the Python Scene alive
    std::unique_ptr<MltIntegrator> mlt;
    Wavefront& wf() { return mlt->wavefront(); }
};

struct PyToy {
    std::unique_ptr<ToyMetropolis> toy;
};

}  // namespace

void bind_mlt(nb::module_& m, SceneOf scene_of) {
    static SceneOf get_scene = scene_of;

    // The automatic split's rule alone (budget_split.h), for tests: per-tile sums of I, I^2
    // and counts of uniform points -> (share, extra points per ladder step).
    m.def("budget_split", [](In<double> sum, In<double> sq, In<double> count, double phi, double b,
                             int levels, int max_extra) {
        auto vec = [](In<double> a) { return std::vector<double>(a.data(), a.data() + a.size()); };
        BudgetSplit s = choose_budget_split(vec(sum), vec(sq), vec(count), phi, b, levels, max_extra);
        return std::make_pair(s.share, s.extra);
    }, nb::arg("sum"), nb::arg("sq"), nb::arg("count"), nb::arg("phi"), nb::arg("b"),
       nb::arg("levels"), nb::arg("max_extra"));

    nb::class_<PyMlt>(m, "MltIntegrator")
        .def("__init__",
             [](PyMlt* self, nb::object scene, uint64_t seed, int worker, int num_workers, int64_t proposals,
                In<double> eps, double large_step_prob, double s1, double s2, int exchange_interval,
                const std::string& combine, bool level_images, int chains, int64_t bootstrap,
                int adapt_rounds, int pilot_round, double target_acceptance, int extra_independent,
                double metropolis_weight, bool auto_split, int split_generation) {
                 if (num_workers <= 0 || worker < 0 || worker >= num_workers)
                     throw std::invalid_argument("worker index out of range");
                 const Scene& sc = get_scene(scene);
                 MltConfig c = make_config(seed, worker, eps, large_step_prob, s1, s2, exchange_interval,
                                           combine, level_images, chains, bootstrap, adapt_rounds,
                                           pilot_round, target_acceptance, extra_independent,
                                           metropolis_weight, auto_split, split_generation);
                 new (self) PyMlt{scene, std::make_unique<MltIntegrator>(sc, c, num_workers, proposals)};
             },
             nb::arg("scene"), nb::arg("seed"), nb::arg("worker"), nb::arg("num_workers"), nb::arg("proposals"),
             nb::arg("eps"), nb::arg("large_step_prob") = 0.3, nb::arg("s1") = 1.0 / 1024,
             nb::arg("s2") = 1.0 / 64, nb::arg("exchange_interval") = 1, nb::arg("combine") = "mis",
             nb::arg("level_images") = false, nb::arg("chains") = 4096, nb::arg("bootstrap") = 0,
             nb::arg("adapt_rounds") = 0, nb::arg("pilot_round") = 8,
             nb::arg("target_acceptance") = 0.0, nb::arg("extra_independent") = 0,
             nb::arg("metropolis_weight") = 1.0, nb::arg("auto_split") = false,
             nb::arg("split_generation") = 32)
        .def("start", [](PyMlt& t) { return t.mlt->start(); }, NoGil())
        .def("intersect_done",
             [](PyMlt& t, In<int32_t> prim) { return t.wf().intersect_done(prim.data(), int(prim.size())); },
             NoGil())
        .def("occlusion_done",
             [](PyMlt& t, In<int32_t> occ) { return t.wf().occlusion_done(occ.data(), int(occ.size())); },
             NoGil())
        .def("shadow_hits_done",
             [](PyMlt& t, In<int32_t> prim) { return t.wf().shadow_hits_done(prim.data(), int(prim.size())); },
             NoGil())
        .def("advance", [](PyMlt& t) { return t.mlt->advance(); }, NoGil())
        .def("stop", [](PyMlt& t) { t.mlt->stop(); })
        .def_prop_ro("ray_origins", [](PyMlt& t) { return rows3(t.wf().ray_origins(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("ray_directions", [](PyMlt& t) { return rows3(t.wf().ray_directions(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_origins", [](PyMlt& t) { return rows3(t.wf().shadow_origins(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_directions", [](PyMlt& t) { return rows3(t.wf().shadow_directions(), t.wf().capacity()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("ray_times",
                     [](PyMlt& t) {
                         size_t shape[1] = {size_t(t.wf().capacity())};
                         return nb::ndarray<nb::numpy, float>(t.wf().ray_times(), 1, shape, nb::handle());
                     },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_times",
                     [](PyMlt& t) {
                         size_t shape[1] = {size_t(t.wf().capacity())};
                         return nb::ndarray<nb::numpy, float>(t.wf().shadow_times(), 1, shape, nb::handle());
                     },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("shadow_tfar",
                     [](PyMlt& t) {
                         size_t shape[1] = {size_t(t.wf().capacity())};
                         return nb::ndarray<nb::numpy, float>(t.wf().shadow_tfar(), 1, shape, nb::handle());
                     },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("film_area", [](PyMlt& t) { return t.mlt->population().film().sample_area(); })
        .def_prop_ro("film_combined", [](PyMlt& t) { return combined_view(t.mlt->population()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("film_combined_db", [](PyMlt& t) { return combined_view(t.mlt->population(), true); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("film_levels", [](PyMlt& t) { return levels_view(t.mlt->population()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("steps_per_level", [](PyMlt& t) { return t.mlt->population().steps_per_level(); })
        .def_prop_ro("bootstrap_image",
                     [](PyMlt& t) {
                         const ChainPopulation& p = t.mlt->population();
                         size_t shape[3] = {size_t(p.film().height()), size_t(p.film().width()), 3};
                         return nb::ndarray<nb::numpy, const double>(p.bootstrap_image().data(), 3, shape,
                                                                     nb::handle());
                     },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("generation_budget", [](PyMlt& t) { return t.mlt->generation_budget(); })
        .def_prop_ro("in_bootstrap", [](PyMlt& t) { return t.mlt->in_bootstrap(); })
        .def_prop_ro("done", [](PyMlt& t) { return t.mlt->done(); })
        .def("stats", [](PyMlt& t) {
            nb::dict d = population_stats(t.mlt->population());
            const WavefrontStats& s = t.wf().stats();
            d["rays"] = s.rays;
            d["shadow_rays"] = s.shadow_rays;
            d["paths"] = s.paths;
            d["rejected"] = t.mlt->population().bootstrap_rejected() +
                            nb::cast<uint64_t>(d["rejected_proposals"]);
            d["generation_budget"] = t.mlt->generation_budget();
            d["bootstrap_done"] = t.mlt->bootstrap_done();
            return d;
        });

    nb::class_<PyToy>(m, "ToyMetropolis")
        .def("__init__",
             [](PyToy* self, nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu> grid,
                int extra_dims, uint64_t seed, In<double> eps, double large_step_prob, double s1, double s2,
                int exchange_interval, const std::string& combine, bool level_images, int chains,
                int64_t bootstrap, int adapt_rounds, int pilot_round, double target_acceptance,
                int extra_independent, double metropolis_weight, bool auto_split, int split_generation) {
                 int rows = int(grid.shape(0)), cols = int(grid.shape(1));
                 ToyTarget target(std::vector<double>(grid.data(), grid.data() + grid.size()), rows, cols,
                                  extra_dims);
                 MltConfig c = make_config(seed, 0, eps, large_step_prob, s1, s2, exchange_interval, combine,
                                           level_images, chains, bootstrap, adapt_rounds, pilot_round,
                                           target_acceptance, extra_independent, metropolis_weight,
                                           auto_split, split_generation);
                 new (self) PyToy{std::make_unique<ToyMetropolis>(target, c)};
             },
             nb::arg("grid"), nb::arg("extra_dims") = 0, nb::arg("seed") = 0, nb::arg("eps"),
             nb::arg("large_step_prob") = 0.3, nb::arg("s1") = 1.0 / 1024, nb::arg("s2") = 1.0 / 64,
             nb::arg("exchange_interval") = 1, nb::arg("combine") = "mis", nb::arg("level_images") = false,
             nb::arg("chains") = 256, nb::arg("bootstrap") = 0, nb::arg("adapt_rounds") = 0,
             nb::arg("pilot_round") = 8, nb::arg("target_acceptance") = 0.0,
             nb::arg("extra_independent") = 0, nb::arg("metropolis_weight") = 1.0,
             nb::arg("auto_split") = false, nb::arg("split_generation") = 32)
        .def("bootstrap", [](PyToy& t) { return t.toy->bootstrap(); }, NoGil())
        .def("start_at",
             [](PyToy& t, In<float> x, double b) {
                 if (int(x.size()) < t.toy->target().dims())
                     throw std::invalid_argument("the start point needs one value per toy dimension");
                 t.toy->start_at(x.data(), b);
             },
             nb::arg("x"), nb::arg("b"))
        .def("run", [](PyToy& t, int64_t generations) { t.toy->run(generations); }, NoGil())
        .def("clear_estimates", [](PyToy& t) { t.toy->population().clear_estimates(); },
             "Drops the film and statistics so far, keeping the chains (a burn-in).")
        .def_prop_ro("film_area", [](PyToy& t) { return t.toy->population().film().sample_area(); })
        .def_prop_ro("film_combined", [](PyToy& t) { return combined_view(t.toy->population()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("film_combined_db", [](PyToy& t) { return combined_view(t.toy->population(), true); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("film_levels", [](PyToy& t) { return levels_view(t.toy->population()); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("steps_per_level", [](PyToy& t) { return t.toy->population().steps_per_level(); })
        .def("stats", [](PyToy& t) { return population_stats(t.toy->population()); });

    m.def("exchange_sweep_states",
          [](nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu> I, In<double> eps,
             int parity, uint64_t seed) {
              int N = int(I.shape(0)), K = int(I.shape(1));
              if (size_t(K) != eps.size()) throw std::invalid_argument("I needs one column per level");
              std::vector<double> e(eps.data(), eps.data() + eps.size());
              std::vector<int32_t> where;
              {
                  nb::gil_scoped_release release;
                  where = exchange_sweep_states(I.data(), N, e, parity, seed);
              }
              return owned(std::move(where), {size_t(N), size_t(K)});
          },
          nb::arg("I"), nb::arg("eps"), nb::arg("parity"), nb::arg("seed"),
          "One exchange sweep over N ladders; returns where[n, k] = the level whose state is now at k.");

    m.attr("MAX_CHAINS") = kMaxChains;

    m.def("level_mixture_density",
          [](In<double> I, double b, In<double> eps, In<double> n) {
              if (eps.size() != n.size()) throw std::invalid_argument("eps and n need one entry per level");
              LevelMixture mix(b, std::vector<double>(eps.data(), eps.data() + eps.size()),
                               std::vector<double>(n.data(), n.data() + n.size()));
              std::vector<double> out(I.size());
              for (size_t i = 0; i < I.size(); ++i) out[i] = mix.mixture_density(I.data()[i]);
              return owned(std::move(out), {I.size()});
          },
          nb::arg("I"), nb::arg("b"), nb::arg("eps"), nb::arg("n"),
          "sum_j n_j p_j(I), the balance heuristic's denominator, as the splatting code computes it.");
}

}  // namespace tempera
