#include "texture_bindings.h"

#include <nanobind/ndarray.h>

#include <new>
#include <stdexcept>

#include "image_texture.h"

namespace nb = nanobind;

namespace tempera {

namespace {

template <typename T>
using In = nb::ndarray<const T, nb::c_contig, nb::device::cpu>;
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

}  // namespace

void bind_textures(nb::module_& m) {
    bind_image_texture(m);
}

}  // namespace tempera
