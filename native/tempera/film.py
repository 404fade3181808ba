"""The film's estimates from its sums (native/src/film.h), and the correlation splatting adds.

The native film only sums; pooling over workers and the estimates happen here, because
every sum is linear in samples and the workers' films are merged first.
docs/ALGORITHM.md, "The film", derives all three functions.
"""
from __future__ import annotations

import numpy as np


def film_mean(s, w, d) -> np.ndarray:
    """Each pixel's estimate (H, W, 3) from the film's per-group sums (src/film.h).

    s: (G, H, W, 3) sums of w L; w: (G, H, W) sums of weights; d: (G, H, W) their
    expectations given the samples per cell. sum(w L) / D is unbiased (D is not random) but
    carries the noise of the random weight sums (a flat image would come out noisy). Each
    group's weight-sum error w_g - d_g is a control variate of mean 0, and its coefficient,
    the other groups' ratio estimate, is independent of it, so subtracting the product
    keeps the estimate unbiased while cancelling that noise to first order (exactly, on a
    flat image). With the one-pixel filter w = d: the plain mean.
    """
    s, w, d = (np.asarray(x, np.float64) for x in (s, w, d))
    s_all, w_all = s.sum(axis=0), w.sum(axis=0)
    total = d.sum(axis=0)[..., None]
    estimate = s_all.copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        for g in range(s.shape[0]):
            w_rest = (w_all - w[g])[..., None]
            coefficient = np.where(w_rest > 0, (s_all - s[g]) / w_rest, 0.0)
            estimate -= coefficient * (w[g] - d[g])[..., None]
        return np.where(total > 0, estimate / total, 0.0)


def film_variance(s, w, d, sum_sq=None) -> np.ndarray:
    """The variance of film_mean's estimate, (H, W, 3).

    Splatting (sum_sq None): batch means over the independent groups. Each group's own
    ratio estimate r_g = s_g / w_g has a variance inversely proportional to its expected
    weight d_g, so sum_g d_g (r_g - r)^2 / (G' - 1), r their d-weighted mean, estimates
    the variance per unit of expected weight, and the estimate's variance is that over D
    (G' groups with samples; at least 2 are needed). Unbiased per pixel with G' - 1
    degrees of freedom: average it over regions. Sums of squared weighted contributions
    would need the image flat across each footprint, and overstate the variance at every
    edge by the image's own variation (measured: 1.8x on cornell_emissive's lamp).
    One-pixel filter: the plain sample variance of the mean, from sum_sq (sum of L^2).
    """
    s, w, d = (np.asarray(x, np.float64) for x in (s, w, d))
    total = d.sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        if sum_sq is not None:
            n = total[..., None]
            mean = np.where(n > 0, s.sum(axis=0) / n, 0.0)
            var = np.maximum(np.asarray(sum_sq) / n - mean * mean, 0.0) / (n - 1.0)
            return np.where(n >= 2, var, 0.0)
        has = d > 0
        groups = has.sum(axis=0)
        r = np.where(has[..., None], s / w[..., None], 0.0)
        r = np.where(np.isfinite(r), r, 0.0)
        mean = (d[..., None] * r).sum(axis=0) / total[..., None]
        spread = (d[..., None] * (r - mean) ** 2 * has[..., None]).sum(axis=0)
        var = spread / ((groups - 1.0) * total)[..., None]
        return np.where((groups >= 2)[..., None] & (total > 0)[..., None], var, 0.0)


def blackman_harris(x):
    """Cycles' window on [0, 1]."""
    x = np.asarray(x, np.float64)
    return (0.35875 - 0.48829 * np.cos(2 * np.pi * x) + 0.14128 * np.cos(4 * np.pi * x)
            - 0.01168 * np.cos(6 * np.pi * x))


def pixel_correlation(filter_width: float, splat: bool) -> np.ndarray:
    """The correlation between two pixels' estimates at each integer offset, (2L+1, 2L+1),
    offset (0, 0) in the middle: 1 there, and 0 elsewhere for the one-pixel filter.

    When splatting, one sample enters every pixel of its footprint, so neighbours share
    noise: with noise per sample locally constant, Cov(I_i, I_j) is proportional to
    E[w_i w_j] = A(j - i), the filter's autocorrelation, so rho(l) = A(l) / A(0). The
    filter is separable, and so is A. Pixels further apart than 2 x filter_width share no
    samples.
    """
    if not splat:
        return np.ones((1, 1))
    reach = int(np.ceil(2 * filter_width)) - 1  # offsets with overlapping footprints
    t = np.linspace(-filter_width, filter_width, 4001)
    w = blackman_harris((t + filter_width) / (2 * filter_width))
    step = t[1] - t[0]
    a = np.array([np.sum(w * np.interp(t - lag, t, w, left=0.0, right=0.0)) * step
                  for lag in range(-reach, reach + 1)])
    a /= a[reach]
    return np.outer(a, a)
