#include "binding_types.h"
#include "texture_bindings.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <new>
#include <stdexcept>
#include <tuple>

#include "image_texture.h"
#include "procedural/checker_texture.h"
#include "procedural/gradient_texture.h"
#include "procedural/noise_texture.h"
#include "procedural/voronoi_texture.h"
#include "procedural/wave_texture.h"

namespace nb = nanobind;

namespace tempera {

namespace {

using Rows = nb::ndarray<nb::numpy, float>;

// A new (n, k) float32 numpy array that owns its memory.
Rows new_rows(size_t n, size_t k, float** data) {
    float* p = new float[n * k];
    nb::capsule owner(p, [](void* q) noexcept { delete[] static_cast<float*>(q); });
    *data = p;
    size_t shape[2] = {n, k};
    return Rows(p, 2, shape, owner);
}

// Test-only: a texture lookup at every (u, v) of two arrays, as (n, 4).
template <typename Lookup>
Rows lookup_many(In<float> u, In<float> v, Lookup&& lookup) {
    if (u.size() != v.size()) throw std::invalid_argument("u and v differ in length");
    float* out;
    Rows rows = new_rows(u.size(), 4, &out);
    {
        nb::gil_scoped_release release;
        for (size_t i = 0; i < u.size(); ++i) {
            Rgba c = lookup(u.data()[i], v.data()[i]);
            out[4 * i] = c.r, out[4 * i + 1] = c.g, out[4 * i + 2] = c.b, out[4 * i + 3] = c.a;
        }
    }
    return rows;
}

void bind_image_texture(nb::module_& m) {
    nb::enum_<Interpolation>(m, "Interpolation")
        .value("Linear", Interpolation::Linear)
        .value("Closest", Interpolation::Closest)
        .value("Cubic", Interpolation::Cubic)
        .value("Smart", Interpolation::Smart);
    nb::enum_<Extension>(m, "Extension")
        .value("Repeat", Extension::Repeat)
        .value("Extend", Extension::Extend)
        .value("Clip", Extension::Clip)
        .value("Mirror", Extension::Mirror);

    nb::class_<ImageTexture>(m, "ImageTexture",
                             "Float RGBA texels sampled with Cycles' conventions (see image_texture.h).")
        .def("__init__",
             [](ImageTexture* self, In<float> texels, bool associated_alpha, bool srgb_encoded,
                bool mipmaps) {
                 if (texels.ndim() != 3 || texels.shape(2) != 4)
                     throw std::invalid_argument("an image texture takes an (H, W, 4) float32 array");
                 nb::gil_scoped_release release;
                 new (self) ImageTexture(texels.data(), int(texels.shape(1)), int(texels.shape(0)),
                                         associated_alpha, srgb_encoded, mipmaps);
             },
             nb::arg("texels"), nb::arg("associated_alpha") = false, nb::arg("srgb_encoded") = false,
             nb::arg("mipmaps") = true,
             "texels: (H, W, 4) float32, row 0 the bottom row, stored as given: colour "
             "premultiplied if associated_alpha, sRGB-encoded if srgb_encoded, else scene linear.")
        .def("__init__",
             [](ImageTexture* self, nb::ndarray<const uint8_t, nb::c_contig, nb::device::cpu> texels,
                bool associated_alpha, bool srgb_encoded, bool mipmaps) {
                 if (texels.ndim() != 3 || texels.shape(2) != 4)
                     throw std::invalid_argument("an image texture takes an (H, W, 4) uint8 array");
                 nb::gil_scoped_release release;
                 new (self) ImageTexture(texels.data(), int(texels.shape(1)), int(texels.shape(0)),
                                         associated_alpha, srgb_encoded, mipmaps);
             },
             nb::arg("texels"), nb::arg("associated_alpha") = false, nb::arg("srgb_encoded") = false,
             nb::arg("mipmaps") = true,
             "texels: (H, W, 4) uint8 (an 8-bit image, value = byte / 255), kept as bytes.")
        .def_prop_ro("stores_bytes", &ImageTexture::stores_bytes)
        // Pickling (a cluster's workers receive the scene as arrays): the image as given
        // (floats, or the bytes of an 8-bit image; the other array empty) and its flags; the
        // mip levels are rebuilt from it, exactly as the first time.
        .def("__getstate__",
             [](const ImageTexture& t) {
                 size_t h = t.stores_bytes() ? 0 : size_t(t.height()), w = t.stores_bytes() ? 0 : size_t(t.width());
                 size_t hb = t.stores_bytes() ? size_t(t.height()) : 0, wb = t.stores_bytes() ? size_t(t.width()) : 0;
                 float* p = new float[t.texels().size() + 1];
                 std::copy(t.texels().begin(), t.texels().end(), p);
                 nb::capsule owner(p, [](void* q) noexcept { delete[] static_cast<float*>(q); });
                 uint8_t* b = new uint8_t[t.bytes().size() + 1];
                 std::copy(t.bytes().begin(), t.bytes().end(), b);
                 nb::capsule owner_b(b, [](void* q) noexcept { delete[] static_cast<uint8_t*>(q); });
                 size_t shape[3] = {h, w, 4}, shape_b[3] = {hb, wb, 4};
                 return nb::make_tuple(nb::ndarray<nb::numpy, float>(p, 3, shape, owner),
                                       nb::ndarray<nb::numpy, uint8_t>(b, 3, shape_b, owner_b),
                                       t.associated_alpha(), t.srgb_encoded(), t.num_levels() > 1);
             })
        .def("__setstate__",
             [](ImageTexture* self,
                const std::tuple<In<float>, In<uint8_t>,
                                 bool, bool, bool>& state) {
                 const In<float>& texels = std::get<0>(state);
                 const auto& bytes = std::get<1>(state);
                 if (texels.ndim() != 3 || texels.shape(2) != 4 || bytes.ndim() != 3 || bytes.shape(2) != 4)
                     throw std::invalid_argument("an image texture's state takes (H, W, 4) arrays");
                 if (bytes.shape(0) > 0)
                     new (self) ImageTexture(bytes.data(), int(bytes.shape(1)), int(bytes.shape(0)),
                                             std::get<2>(state), std::get<3>(state), std::get<4>(state));
                 else
                     new (self) ImageTexture(texels.data(), int(texels.shape(1)), int(texels.shape(0)),
                                             std::get<2>(state), std::get<3>(state), std::get<4>(state));
             })
        .def_prop_ro("width", &ImageTexture::width)
        .def_prop_ro("height", &ImageTexture::height)
        .def_prop_ro("num_levels", &ImageTexture::num_levels)
        .def_prop_ro("associated_alpha", &ImageTexture::associated_alpha)
        .def_prop_ro("srgb_encoded", &ImageTexture::srgb_encoded)
        .def_prop_ro("memory_bytes", &ImageTexture::memory_bytes)
        .def("lookup",
             [](const ImageTexture& t, In<float> u, In<float> v, Interpolation interpolation,
                Extension extension, bool unassociate) {
                 return lookup_many(u, v, [&](float x, float y) {
                     return t.lookup(x, y, interpolation, extension, unassociate);
                 });
             },
             nb::arg("u"), nb::arg("v"), nb::arg("interpolation"), nb::arg("extension"),
             nb::arg("unassociate") = false,
             "Test only: (n, 4) lookups at arrays of (u, v).")
        .def("lookup_filtered",
             [](const ImageTexture& t, In<float> u, In<float> v, float width,
                Interpolation interpolation, Extension extension, bool unassociate) {
                 return lookup_many(u, v, [&](float x, float y) {
                     return t.lookup_filtered(x, y, width, interpolation, extension, unassociate);
                 });
             },
             nb::arg("u"), nb::arg("v"), nb::arg("width"), nb::arg("interpolation"),
             nb::arg("extension"), nb::arg("unassociate") = false, "Test only: (n, 4) filtered lookups, footprint `width` in uv.");
}

// Test-only: f(vector, w) at every row (x, y, z, w) of an (n, 4) array, k floats a row.
template <typename F>
Rows evaluate_many(In<float> points, size_t k, F&& f) {
    if (points.ndim() != 2 || points.shape(1) != 4)
        throw std::invalid_argument("points must be an (n, 4) float32 array of (x, y, z, w)");
    size_t n = points.shape(0);
    float* out;
    Rows rows = new_rows(n, k, &out);
    {
        nb::gil_scoped_release release;
        for (size_t i = 0; i < n; ++i) {
            const float* p = points.data() + 4 * i;
            f(Vec3(p[0], p[1], p[2]), p[3], out + k * i);
        }
    }
    return rows;
}

void bind_procedural(nb::module_& m) {
    using namespace procedural;
    nb::module_ p = m.def_submodule("procedural", "Test-only, vectorised evaluators of the "
                                                  "procedural textures (native/src/procedural).");
    nb::enum_<NoiseType>(p, "NoiseType")
        .value("MULTIFRACTAL", NoiseType::Multifractal)
        .value("RIDGED_MULTIFRACTAL", NoiseType::RidgedMultifractal)
        .value("HYBRID_MULTIFRACTAL", NoiseType::HybridMultifractal)
        .value("FBM", NoiseType::FBM)
        .value("HETERO_TERRAIN", NoiseType::HeteroTerrain);
    nb::enum_<VoronoiFeature>(p, "VoronoiFeature")
        .value("F1", VoronoiFeature::F1)
        .value("F2", VoronoiFeature::F2)
        .value("SMOOTH_F1", VoronoiFeature::SmoothF1)
        .value("DISTANCE_TO_EDGE", VoronoiFeature::DistanceToEdge)
        .value("N_SPHERE_RADIUS", VoronoiFeature::NSphereRadius);
    nb::enum_<VoronoiMetric>(p, "VoronoiMetric")
        .value("EUCLIDEAN", VoronoiMetric::Euclidean)
        .value("MANHATTAN", VoronoiMetric::Manhattan)
        .value("CHEBYCHEV", VoronoiMetric::Chebychev)
        .value("MINKOWSKI", VoronoiMetric::Minkowski);
    nb::enum_<GradientType>(p, "GradientType")
        .value("LINEAR", GradientType::Linear)
        .value("QUADRATIC", GradientType::Quadratic)
        .value("EASING", GradientType::Easing)
        .value("DIAGONAL", GradientType::Diagonal)
        .value("SPHERICAL", GradientType::Spherical)
        .value("QUADRATIC_SPHERE", GradientType::QuadraticSphere)
        .value("RADIAL", GradientType::Radial);
    nb::enum_<WaveType>(p, "WaveType").value("BANDS", WaveType::Bands).value("RINGS", WaveType::Rings);
    nb::enum_<WaveBandsDirection>(p, "WaveBandsDirection")
        .value("X", WaveBandsDirection::X)
        .value("Y", WaveBandsDirection::Y)
        .value("Z", WaveBandsDirection::Z)
        .value("DIAGONAL", WaveBandsDirection::Diagonal);
    nb::enum_<WaveRingsDirection>(p, "WaveRingsDirection")
        .value("X", WaveRingsDirection::X)
        .value("Y", WaveRingsDirection::Y)
        .value("Z", WaveRingsDirection::Z)
        .value("SPHERICAL", WaveRingsDirection::Spherical);
    nb::enum_<WaveProfile>(p, "WaveProfile")
        .value("SIN", WaveProfile::Sin)
        .value("SAW", WaveProfile::Saw)
        .value("TRI", WaveProfile::Tri);

    p.def("noise",
          [](In<float> points, int dimensions, NoiseType type, bool normalize, float scale,
             float detail, float roughness, float lacunarity, float offset, float gain,
             float distortion) {
              NoiseParams q{dimensions, type, normalize, scale, detail, roughness, lacunarity,
                            offset, gain, distortion};
              return evaluate_many(points, 4, [&](const Vec3& v, float w, float* out) {
                  NoiseResult r = noise_texture(v, w, q);
                  out[0] = r.fac, out[1] = r.color.x, out[2] = r.color.y, out[3] = r.color.z;
              });
          },
          nb::arg("points"), nb::arg("dimensions"), nb::arg("type"), nb::arg("normalize"),
          nb::arg("scale"), nb::arg("detail"), nb::arg("roughness"), nb::arg("lacunarity"),
          nb::arg("offset"), nb::arg("gain"), nb::arg("distortion"),
          "(n, 4): Fac, Color at each (x, y, z, w).");
    p.def("voronoi",
          [](In<float> points, int dimensions, VoronoiFeature feature, VoronoiMetric metric,
             bool normalize, float scale, float detail, float roughness, float lacunarity,
             float smoothness, float exponent, float randomness) {
              VoronoiParams q{dimensions, feature, metric, normalize, scale, detail, roughness,
                              lacunarity, smoothness, exponent, randomness};
              return evaluate_many(points, 9, [&](const Vec3& v, float w, float* out) {
                  VoronoiResult r = voronoi_texture(v, w, q);
                  float row[9] = {r.distance, r.color.x, r.color.y, r.color.z, r.position.x,
                                  r.position.y, r.position.z, r.w, r.radius};
                  std::copy(row, row + 9, out);
              });
          },
          nb::arg("points"), nb::arg("dimensions"), nb::arg("feature"), nb::arg("metric"),
          nb::arg("normalize"), nb::arg("scale"), nb::arg("detail"), nb::arg("roughness"),
          nb::arg("lacunarity"), nb::arg("smoothness"), nb::arg("exponent"), nb::arg("randomness"),
          "(n, 9): Distance, Color, Position, W, Radius at each (x, y, z, w).");
    p.def("gradient",
          [](In<float> points, GradientType type) {
              return evaluate_many(points, 1, [&](const Vec3& v, float, float* out) {
                  out[0] = gradient_texture(v, type);
              });
          },
          nb::arg("points"), nb::arg("type"), "(n, 1): Fac.");
    p.def("checker",
          [](In<float> points, float scale) {
              return evaluate_many(points, 1, [&](const Vec3& v, float, float* out) {
                  out[0] = checker_texture(v, scale);
              });
          },
          nb::arg("points"), nb::arg("scale"), "(n, 1): Fac (1: Color1, 0: Color2).");
    p.def("wave",
          [](In<float> points, WaveType type, WaveBandsDirection bands, WaveRingsDirection rings,
             WaveProfile profile, float scale, float distortion, float detail, float detail_scale,
             float detail_roughness, float phase) {
              WaveParams q{type, bands, rings, profile, scale, distortion, detail, detail_scale,
                           detail_roughness, phase};
              return evaluate_many(points, 1, [&](const Vec3& v, float, float* out) {
                  out[0] = wave_texture(v, q);
              });
          },
          nb::arg("points"), nb::arg("type"), nb::arg("bands_direction"),
          nb::arg("rings_direction"), nb::arg("profile"), nb::arg("scale"), nb::arg("distortion"),
          nb::arg("detail"), nb::arg("detail_scale"), nb::arg("detail_roughness"), nb::arg("phase"),
          "(n, 1): Fac.");
}

}  // namespace

void bind_textures(nb::module_& m) {
    bind_image_texture(m);
    bind_procedural(m);
}

}  // namespace tempera
