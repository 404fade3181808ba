"""PSSMLT and REMLT against Cycles: the image mean, on every scene with a reference.

A Metropolis render has no per-pixel variance of its own (its samples are correlated), so
the tolerance comes from the spread of the image mean across independent seeds, plus the
reference's own standard error; both are estimated, none is a magic number. A standard
error estimated from n seeds has n - 1 degrees of freedom, so the bound is Student's t
quantile at the two-sided tail probability of K_SIGMA normal standard errors (with 4 seeds,
"4.5 sigma" was a t_3 bound with a 2% false-alarm rate per channel).
"""
import math
from pathlib import Path

import bpy
import numpy as np
import pytest

from addon.export.render_depsgraph import export_for_render
from tempera.renderer import Renderer, RenderSettings
from test_parity_cycles import REFERENCES, SCENES, load_reference

# 16 seeds x 16 spp: twice the work of the 4 x 32 it replaced, for a spread estimated with
# 15 degrees of freedom: the bound is then 6.7 standard errors of a 16-seed mean, about the
# power the old 4.5 had (1.7 against 1.6 single-render standard errors at 16 spp).
SEEDS = tuple(range(1, 17))
SPP = 16
K_SIGMA = 4.5


def t_quantile(tail: float, dof: int) -> float:
    """x with P(T > x) = tail for Student's t with dof degrees of freedom (bisection on
    the survival function, integrated numerically: no scipy here)."""
    c = math.exp(math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2)) / math.sqrt(dof * math.pi)

    def survival(x):
        t = np.linspace(x, x + 4000.0, 400001)
        f = c * (1 + t * t / dof) ** (-(dof + 1) / 2)
        return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))

    lo, hi = 0.0, 1000.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if survival(mid) > tail else (lo, mid)
    return lo


K_T = t_quantile(0.5 * math.erfc(K_SIGMA / math.sqrt(2)), len(SEEDS) - 1)  # 6.7 for 15


def export(name):
    bpy.ops.wm.open_mainfile(filepath=str(SCENES / f"{name}.blend"), load_ui=False)
    return export_for_render(bpy.context.scene)


@pytest.mark.parametrize("algorithm", ["pssmlt", "remlt"])
@pytest.mark.parametrize("name", REFERENCES)
def test_metropolis_mean_matches_cycles(name, algorithm):
    ref, ref_var = load_reference(name)
    ref_mean = ref.mean(axis=(0, 1))
    ref_se = np.sqrt(ref_var.sum(axis=(0, 1))) / (ref.shape[0] * ref.shape[1])
    data = export(name)
    means = []
    for seed in SEEDS:
        snap = Renderer(data, RenderSettings(algorithm=algorithm, spp=SPP, seed=seed)).run()
        assert np.isfinite(snap.image).all()
        means.append(snap.image[..., :3].mean(axis=(0, 1)))
    means = np.array(means)
    mean = means.mean(axis=0)
    se = np.sqrt(means.var(axis=0, ddof=1) / len(SEEDS) + ref_se ** 2)
    report = (f"{name} {algorithm}: mean {np.round(mean, 4)} vs Cycles {np.round(ref_mean, 4)}, "
              f"ratio {np.round(mean / ref_mean, 4)}, tolerance {np.round(K_T * se / ref_mean, 4)}")
    print(report)
    assert np.all(np.abs(mean - ref_mean) < K_T * se), report
