#include "albedo_tables.h"

#include <vector>

#include "microfacet.h"

namespace tempera::albedo {

namespace {

// A table on a regular grid over [0, 1]^3, x fastest, read with multilinear interpolation
// (the same reading as Cycles' lookup_table_read_2D/3D).
struct Table {
    int nx = 1, ny = 1, nz = 1;
    std::vector<float> data;

    float at(int x, int y, int z) const { return data[(size_t(z) * ny + y) * nx + x]; }
    float read(float x, float y = 0.f, float z = 0.f) const {
        auto split = [](float v, int n, int& i0, int& i1, float& t) {
            v = clamp01(v) * float(n - 1);
            i0 = std::min(int(v), n - 1);
            i1 = std::min(i0 + 1, n - 1);
            t = v - float(i0);
        };
        int x0, x1, y0, y1, z0, z1;
        float tx, ty, tz;
        split(x, nx, x0, x1, tx);
        split(y, ny, y0, y1, ty);
        split(z, nz, z0, z1, tz);
        auto row = [&](int yy, int zz) { return (1.f - tx) * at(x0, yy, zz) + tx * at(x1, yy, zz); };
        auto plane = [&](int zz) { return (1.f - ty) * row(y0, zz) + ty * row(y1, zz); };
        return (1.f - tz) * plane(z0) + tz * plane(z1);
    }
};

// The grid coordinates of Cycles' tables: index i of n, kept away from the singular ends.
float grid(int i, int n, float lo, float hi) {
    return n == 1 ? 0.f : std::min(std::max(float(i) / float(n - 1), lo), hi);
}
float rough_at(int i, int n) { return grid(i, n, 1e-4f, 1.f); }
float mu_at(int i, int n) { return grid(i, n, 1e-4f, 1.f); }
float eta_at(int i, int n) { return ior_from_f0(sqr(sqr(grid(i, n, 1e-4f, 0.99f)))); }
float z_of_eta(float eta) { return std::sqrt(std::fabs((eta - 1.f) / (eta + 1.f))); }

Vec3 outgoing(float mu) { return {safe_sqrt(1.f - mu * mu), 0.f, mu}; }

// The mean of f(h) over the visible normals seen from wo, by stratified quadrature over the
// sampler's unit square. GGX's long tail maps to u1 near 1, where a thin band of normals
// sends the reflection below the horizon (0.7% of the energy at roughness 0.3), so u1 is
// strata-dense there: u1 = 1 - (1 - v)^4 over a regular grid in v.
template <class F>
double visible_normal_mean(const GGX& ggx, const Vec3& wo, F f) {
    constexpr int kRadial = 64, kAngular = 16;
    double sum = 0.0;
    for (int i = 0; i < kRadial; ++i) {
        double v = (i + 0.5) / kRadial, m = 1.0 - v;
        float u1 = float(1.0 - m * m * m * m);
        double jacobian = 4.0 * m * m * m;
        for (int j = 0; j < kAngular; ++j)
            sum += jacobian * f(ggx.sample_visible(wo, u1, (j + 0.5f) / kAngular));
    }
    return sum / (double(kRadial) * kAngular);
}

// Gauss-Legendre nodes and weights on [0, 1], by Newton's method on P_n.
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
    x.assign(n, 0.0);
    w.assign(n, 0.0);
    for (int i = 0; i < n; ++i) {
        double t = std::cos(3.14159265358979323846 * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int iter = 0; iter < 100; ++iter) {
            double p0 = 1.0, p1 = t;
            for (int k = 2; k <= n; ++k) {
                double p2 = ((2.0 * k - 1.0) * t * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (t * p1 - p0) / (t * t - 1.0);
            double step = p1 / dp;
            t -= step;
            if (std::fabs(step) < 1e-15) break;
        }
        x[i] = 0.5 * (1.0 - t);
        w[i] = 1.0 / ((1.0 - t * t) * dp * dp);  // 2 / ((1 - t^2) P'^2), halved for [0, 1]
    }
}

// Single-scattering albedos, the quantities Cycles' tables store. Each returns the sampled
// BSDF's expected weight f cos / pdf for one outgoing direction.
double reflection_albedo(float rough, float mu) {
    GGX ggx(rough * rough);
    Vec3 wo = outgoing(mu);
    float lo = ggx.lambda(wo);
    return visible_normal_mean(ggx, wo, [&](const Vec3& h) {
        Vec3 wi = reflect(wo, h);
        return wi.z > 0.f ? (1.f + lo) / (1.f + lo + ggx.lambda(wi)) : 0.f;
    });
}

double glass_albedo(float rough, float mu, float eta) {
    GGX ggx(rough * rough);
    Vec3 wo = outgoing(mu);
    float lo = ggx.lambda(wo);
    // An interface of index ~1 is treated as smooth, as Cycles' sampler does.
    bool index_matched = std::fabs(eta - 1.f) < 1e-4f;
    return visible_normal_mean(ggx, wo, [&](const Vec3& h) {
        float F = fresnel_dielectric(dot(wo, h), eta);
        float sum = 0.f;
        Vec3 wr = reflect(wo, h), wt;
        if (wr.z > 0.f) sum += F * (1.f + lo) / (1.f + lo + ggx.lambda(wr));
        if (F < 1.f && refract(wo, h, eta, wt) && wt.z < 0.f)
            sum += (1.f - F) * (index_matched ? 1.f : (1.f + lo) / (1.f + lo + ggx.lambda(wt)));
        return sum;
    });
}

double remap_mean(float rough, float mu, float eta) {
    GGX ggx(rough * rough);
    Vec3 wo = outgoing(mu);
    return visible_normal_mean(ggx, wo, [&](const Vec3& h) {
        if (reflect(wo, h).z <= 0.f) return 0.f;
        return dielectric_remap(fresnel_dielectric(dot(wo, h), eta), eta);
    });
}

// Fills a directional table over (rough, mu[, z]) and, if wanted, the cosine-weighted
// average over mu of each (rough[, z]) row.
template <class F>
void fill(Table& directional, Table* average, int nr, int nm, int nz, F albedo) {
    directional = {nr, nm, nz, std::vector<float>(size_t(nr) * nm * nz)};
    for (int z = 0; z < nz; ++z)
        for (int m = 0; m < nm; ++m)
            for (int r = 0; r < nr; ++r)
                directional.data[(size_t(z) * nm + m) * nr + r] =
                    clamp01(float(albedo(rough_at(r, nr), mu_at(m, nm), z)));
    if (!average) return;
    std::vector<double> x, w;
    gauss_legendre(16, x, w);
    *average = {nr, nz, 1, std::vector<float>(size_t(nr) * nz)};
    for (int z = 0; z < nz; ++z)
        for (int r = 0; r < nr; ++r) {
            double sum = 0.0;
            for (size_t k = 0; k < x.size(); ++k) sum += w[k] * 2.0 * x[k] * albedo(rough_at(r, nr), float(x[k]), z);
            average->data[size_t(z) * nr + r] = clamp01(float(sum));
        }
}

struct ReflectionTables {
    Table E, E_average, remap;
    ReflectionTables() {
        fill(E, &E_average, 32, 32, 1, [](float r, float m, int) { return reflection_albedo(r, m); });
        fill(remap, nullptr, 16, 16, 16,
             [](float r, float m, int z) { return remap_mean(r, m, eta_at(z, 16)); });
    }
};
const ReflectionTables& reflection_tables() {
    static const ReflectionTables tables;
    return tables;
}

struct GlassTables {
    Table E, E_average, inv_E, inv_E_average;  // inv: light leaving the denser medium
    GlassTables() {
        fill(E, &E_average, 16, 16, 16,
             [](float r, float m, int z) { return glass_albedo(r, m, eta_at(z, 16)); });
        fill(inv_E, &inv_E_average, 16, 16, 16,
             [](float r, float m, int z) { return glass_albedo(r, m, 1.f / eta_at(z, 16)); });
    }
};
const GlassTables& glass_tables() {
    static const GlassTables tables;
    return tables;
}

}  // namespace

float ggx_E(float rough, float mu) { return reflection_tables().E.read(rough, mu); }
float ggx_E_average(float rough) { return reflection_tables().E_average.read(rough); }

float glass_E(float rough, float mu, float eta) {
    const GlassTables& t = glass_tables();
    if (eta < 1.f) return t.inv_E.read(rough, mu, z_of_eta(1.f / eta));
    return t.E.read(rough, mu, z_of_eta(eta));
}
float glass_E_average(float rough, float eta) {
    const GlassTables& t = glass_tables();
    if (eta < 1.f) return t.inv_E_average.read(rough, z_of_eta(1.f / eta));
    return t.E_average.read(rough, z_of_eta(eta));
}

float dielectric_s(float rough, float mu, float eta) {
    return reflection_tables().remap.read(rough, mu, z_of_eta(eta));
}

void prepare(bool reflection, bool glass) {
    if (reflection) reflection_tables();
    if (glass) glass_tables();
}

}  // namespace tempera::albedo
