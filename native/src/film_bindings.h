// The path tracer's film and ray buffers as numpy views, shared by every integrator that
// records into a Film (the path tracer, bidirectional path tracing): one definition of
// their names and shapes for tempera/renderer.py.
#pragma once
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <vector>

#include "film.h"

namespace tempera {

inline nanobind::ndarray<nanobind::numpy, float> rows3(float* p, int n) {
    size_t shape[2] = {size_t(n), 3};
    return nanobind::ndarray<nanobind::numpy, float>(p, 2, shape, nanobind::handle());
}

// A view of one of the film's arrays: (groups,)? (H, W) or the sample grid's (grid),
// then (3,) for colour sums.
inline nanobind::ndarray<nanobind::numpy, const double> film_view(
        const std::vector<double>& v, const Film& f, bool grouped, bool colour, bool grid = false) {
    size_t shape[4];
    size_t nd = 0;
    if (grouped) shape[nd++] = Film::kGroups;
    shape[nd++] = size_t(grid ? f.grid_height() : f.height());
    shape[nd++] = size_t(grid ? f.grid_width() : f.width());
    if (colour) shape[nd++] = 3;
    return nanobind::ndarray<nanobind::numpy, const double>(v.data(), nd, shape, nanobind::handle());
}

// The film's interleaved sums as (groups, H, W, 3) for X or (groups, H, W) for w: strided
// views of its (groups, H, W, 4) records.
inline nanobind::ndarray<nanobind::numpy, const double> film_sums_view(const Film& f, bool colour) {
    size_t shape[4] = {Film::kGroups, size_t(f.height()), size_t(f.width()), 3};
    int64_t r = Film::kRecord;
    int64_t strides[4] = {int64_t(f.pixels()) * r, int64_t(f.width()) * r, r, 1};
    const double* base = f.sums().data() + (colour ? 0 : 3);
    return nanobind::ndarray<nanobind::numpy, const double>(base, colour ? 4 : 3, shape,
                                                            nanobind::handle(), strides);
}

// The film's sums (film.h) as views into the live film: per group, sum of w L and of w;
// samples per grid cell and group; the one-pixel filter's sum of L^2; each pixel's
// expected sum of weights (computed, owned); whether it splats. film(w) reaches the film.
template <class W, class FilmOf>
void bind_film_views(nanobind::class_<W>& c, FilmOf film) {
    namespace nb = nanobind;
    c.def_prop_ro("film_sum", [film](W& w) { return film_sums_view(film(w), true); },
                  nb::rv_policy::reference_internal)
        .def_prop_ro("film_weight_sum", [film](W& w) { return film_sums_view(film(w), false); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("film_sum_sq", [film](W& w) -> nb::object {
                         Film& f = film(w);
                         if (f.splats()) return nb::none();
                         return nb::cast(film_view(f.sum_sq(), f, false, true), nb::rv_policy::reference_internal, nb::find(&w));
                     })
        .def_prop_ro("film_count", [film](W& w) { Film& f = film(w); return film_view(f.count(), f, true, false, true); },
                     nb::rv_policy::reference_internal)
        .def_prop_ro("film_expected_weight", [film](W& w) {
                         const Film& f = film(w);
                         std::vector<double> d;
                         {
                             nb::gil_scoped_release release;
                             d = f.expected_weight();
                         }
                         auto* owned = new std::vector<double>(std::move(d));
                         nb::capsule del(owned, [](void* p) noexcept { delete static_cast<std::vector<double>*>(p); });
                         size_t shape[3] = {Film::kGroups, size_t(f.height()), size_t(f.width())};
                         return nb::ndarray<nb::numpy, double>(owned->data(), 3, shape, del);
                     }, nb::rv_policy::move)
        .def_prop_ro("film_splats", [film](W& w) { return film(w).splats(); });
}

}  // namespace tempera
