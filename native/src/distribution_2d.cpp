#include "distribution_2d.h"

#include <algorithm>
#include <cmath>

namespace tempera {

namespace {

// The cell of a CDF that contains u, and u's position within it, in [0, 1).
int invert(const double* cdf, int n, double u, double& frac) {
    int i = int(std::upper_bound(cdf, cdf + n + 1, u) - cdf) - 1;
    i = std::min(std::max(i, 0), n - 1);
    while (i > 0 && !(cdf[i + 1] > cdf[i])) --i;   // never land in an empty cell
    while (i < n - 1 && !(cdf[i + 1] > cdf[i])) ++i;
    double width = cdf[i + 1] - cdf[i];
    frac = width > 0 ? std::min(std::max((u - cdf[i]) / width, 0.0), 0x1.fffffep-1) : 0.5;
    return i;
}

}  // namespace

Distribution2D::Distribution2D(const std::vector<float>& values, int nu, int nv)
    : nu_(nu), nv_(nv), values_(values) {
    if (nu <= 0 || nv <= 0 || values_.size() != size_t(nu) * size_t(nv)) {
        nu_ = nv_ = 0;
        values_.clear();
        return;
    }
    for (float& f : values_)
        if (!(f > 0.f) || !std::isfinite(f)) f = 0.f;
    row_cdf_.assign(size_t(nv) * (nu + 1), 0.0);
    marginal_cdf_.assign(size_t(nv) + 1, 0.0);
    std::vector<double> row_sum(nv, 0.0);
    for (int r = 0; r < nv; ++r) {
        double* cdf = &row_cdf_[size_t(r) * (nu + 1)];
        const float* f = &values_[size_t(r) * nu];
        for (int c = 0; c < nu; ++c) cdf[c + 1] = cdf[c] + double(f[c]);
        row_sum[r] = cdf[nu];
        for (int c = 1; c <= nu; ++c) cdf[c] = row_sum[r] > 0 ? cdf[c] / row_sum[r] : double(c) / nu;
        marginal_cdf_[r + 1] = marginal_cdf_[r] + row_sum[r];
    }
    double total = marginal_cdf_[nv];
    integral_ = total / (double(nu) * double(nv));
    for (int r = 1; r <= nv; ++r) marginal_cdf_[r] = total > 0 ? marginal_cdf_[r] / total : 0.0;
}

bool Distribution2D::sample(float u1, float u2, float& u, float& v, float& pdf) const {
    if (empty()) return false;
    double fv, fu;
    int r = invert(marginal_cdf_.data(), nv_, double(u2), fv);
    int c = invert(&row_cdf_[size_t(r) * (nu_ + 1)], nu_, double(u1), fu);
    u = float((double(c) + fu) / nu_);
    v = float((double(r) + fv) / nv_);
    u = std::min(u, 0x1.fffffep-1f);
    v = std::min(v, 0x1.fffffep-1f);
    pdf = float(double(values_[size_t(r) * nu_ + c]) / integral_);
    return pdf > 0.f;
}

float Distribution2D::pdf(float u, float v) const {
    if (empty()) return 0.f;
    int c = std::min(std::max(int(u * nu_), 0), nu_ - 1);
    int r = std::min(std::max(int(v * nv_), 0), nv_ - 1);
    return float(double(values_[size_t(r) * nu_ + c]) / integral_);
}

}  // namespace tempera
