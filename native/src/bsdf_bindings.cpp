#include "binding_types.h"
#include "bsdf_bindings.h"

#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <optional>
#include <string>
#include <stdexcept>
#include <vector>

#include "albedo_tables.h"
#include "bsdf.h"
#include "scene.h"

namespace nb = nanobind;

namespace tempera {

namespace {


Vec3 vec3_of(const In<float>& a, const char* what) {
    if (a.size() != 3) throw std::invalid_argument(std::string(what) + " must have 3 components");
    return load3(a.data());
}

template <typename T>
nb::ndarray<nb::numpy, T> owned(std::vector<T>&& v, std::initializer_list<size_t> shape) {
    auto* heap = new std::vector<T>(std::move(v));
    nb::capsule owner(heap, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
    return nb::ndarray<nb::numpy, T>(heap->data(), shape.size(), shape.begin(), owner);
}

// One constant material (a MaterialDesc), seen from wo on a surface whose geometric and
// shading normals are +z.
struct BsdfProbe {
    Scene scene;
    Vec3 wo, tangent;
    bool has_tangent;
    std::vector<Lobe> lobes;

    // layer_normal: the own normal of the material's coat and sheen lobes (Coat Normal).
    BsdfProbe(MaterialDesc material, In<float> wo_, std::optional<In<float>> tangent_,
              std::optional<In<float>> layer_normal)
        : wo(normalize(vec3_of(wo_, "wo"))), has_tangent(tangent_.has_value()) {
        if (has_tangent) tangent = vec3_of(*tangent_, "tangent");
        std::vector<MaterialDesc> materials;
        materials.push_back(std::move(material));
        scene.build(std::move(materials), nullptr, 0, nullptr);
        const Material& m = scene.materials[0];
        if (m.per_hit) throw std::invalid_argument("the probe takes a constant material");
        lobes.assign(scene.lobes.begin() + m.first_lobe, scene.lobes.begin() + m.first_lobe + m.num_lobes);
        if (layer_normal) {
            Vec3 n = normalize(vec3_of(*layer_normal, "layer_normal"));
            for (Lobe& l : lobes)
                if (l.kind == LobeKind::Coat || l.kind == LobeKind::Sheen) {
                    l.own_normal = true;
                    l.normal = n;
                }
        }
    }
    Bsdf bsdf() const {
        Vec3 z(0.f, 0.f, 1.f);
        return Bsdf(lobes.data(), int(lobes.size()), z, z, wo, has_tangent ? &tangent : nullptr);
    }
};

}  // namespace

void bind_bsdf_probe(nb::module_& m) {
    m.def("albedo_lookup",
          [](const std::string& table, float rough, float mu, float eta) {
              if (table == "ggx_E") return albedo::ggx_E(rough, mu);
              if (table == "ggx_E_average") return albedo::ggx_E_average(rough);
              if (table == "glass_E") return albedo::glass_E(rough, mu, eta);
              if (table == "glass_E_average") return albedo::glass_E_average(rough, eta);
              if (table == "dielectric_s") return albedo::dielectric_s(rough, mu, eta);
              throw std::invalid_argument("unknown albedo table '" + table + "'");
          },
          nb::arg("table"), nb::arg("rough"), nb::arg("mu") = 1.f, nb::arg("eta") = 1.5f,
          "A lookup in the multiple-scattering albedo tables (tests compare them with Monte Carlo).");
    nb::class_<BsdfProbe>(m, "BsdfProbe")
        .def(nb::init<MaterialDesc, In<float>, std::optional<In<float>>, std::optional<In<float>>>(),
             nb::arg("material"), nb::arg("wo"), nb::arg("tangent") = nb::none(),
             nb::arg("layer_normal") = nb::none())
        .def("eval",
             [](const BsdfProbe& p, In<float> wi) {
                 size_t n = wi.size() / 3;
                 std::vector<float> f(3 * n), pdf(n);
                 Bsdf b = p.bsdf();
                 for (size_t i = 0; i < n; ++i) {
                     Vec3 d = load3(wi.data() + 3 * i);
                     Vec3 v = b.eval(d, pdf[i]);
                     f[3 * i] = v.x; f[3 * i + 1] = v.y; f[3 * i + 2] = v.z;
                 }
                 return nb::make_tuple(owned(std::move(f), {n, 3}), owned(std::move(pdf), {n}));
             },
             nb::arg("wi"), "f (without the cosine) and the mixture pdf for each row of wi.")
        .def("sample",
             [](const BsdfProbe& p, In<float> u) {
                 size_t n = u.size() / 3;
                 std::vector<float> wi(3 * n), weight(3 * n), pdf(n);
                 std::vector<uint8_t> ok(n), delta(n);
                 Bsdf b = p.bsdf();
                 for (size_t i = 0; i < n; ++i) {
                     BsdfSample s;
                     const float* r = u.data() + 3 * i;
                     ok[i] = b.sample(r[0], r[1], r[2], s);
                     if (!ok[i]) continue;
                     delta[i] = s.delta;
                     pdf[i] = s.pdf;
                     for (int k = 0; k < 3; ++k) { wi[3 * i + k] = s.wi[k]; weight[3 * i + k] = s.weight[k]; }
                 }
                 return nb::make_tuple(owned(std::move(wi), {n, 3}), owned(std::move(weight), {n, 3}),
                                       owned(std::move(pdf), {n}), owned(std::move(ok), {n}),
                                       owned(std::move(delta), {n}));
             },
             nb::arg("u"),
             "Samples with each row of u (lobe choice, u1, u2): wi, weight = f cos / pdf, pdf, "
             "ok, delta.");
}

}  // namespace tempera
