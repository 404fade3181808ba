"""Image comparisons whose thresholds come from the images' own noise estimates.

Each estimate carries the variance of every pixel's mean (Tempera's EXR 'variance.*'
channels, the references' 'var.*' channels). If two independent estimates are unbiased,
E[(a - r)^2] = var_a + var_r pixel by pixel, so the excess squared error summed over all
pixels is zero-mean, and dividing it by its own estimated standard error gives a statistic
that is close to a standard normal when the renders agree and grows with any systematic
difference.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Comparison:
    mean_ratio: np.ndarray      # per channel: mean(a) / mean(r)
    relative_mse: float         # mean((a - r)^2) / mean(r^2 ... ) see relative_mse()
    excess_error_z: float       # the normalised excess squared error described above
    mse_over_expected: float    # sum (a - r)^2 / sum (var_a + var_r); 1 when unbiased


def excess_error_z(a, var_a, r, var_r) -> tuple[float, float]:
    d2 = (np.asarray(a, np.float64) - r) ** 2
    expected = np.asarray(var_a, np.float64) + var_r
    t = (d2 - expected).ravel()
    scale = np.sqrt(np.sum(t * t))
    z = float(t.sum() / scale) if scale > 0 else 0.0
    ratio = float(d2.sum() / expected.sum()) if expected.sum() > 0 else float("inf") * (d2.sum() > 0)
    return z, ratio


def relative_mse(a, r, eps: float = 1e-2) -> float:
    """mean((a - r)^2 / (r^2 + eps)): the usual rendering metric, eps keeps black pixels sane."""
    a = np.asarray(a, np.float64)
    r = np.asarray(r, np.float64)
    return float(np.mean((a - r) ** 2 / (r * r + eps)))


def compare(a, var_a, r, var_r) -> Comparison:
    a, r = np.asarray(a, np.float64)[..., :3], np.asarray(r, np.float64)[..., :3]
    ref_mean = r.mean(axis=(0, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ref_mean > 0, a.mean(axis=(0, 1)) / ref_mean, np.nan)
    z, over = excess_error_z(a, var_a[..., :3], r, var_r[..., :3])
    return Comparison(ratio, relative_mse(a, r), z, over)
