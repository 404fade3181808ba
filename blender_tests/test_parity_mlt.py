"""PSSMLT and REMLT against Cycles: the image mean, on every scene with a reference.

A Metropolis render has no per-pixel variance of its own (its samples are correlated), so
the tolerance comes from the spread of the image mean across independent seeds, plus the
reference's own standard error; both are estimated, none is a magic number.
"""
from pathlib import Path

import bpy
import numpy as np
import pytest

from addon.export.render_depsgraph import export_for_render
from tempera.renderer import Renderer, RenderSettings
from test_parity_cycles import REFERENCES, SCENES, load_reference

SEEDS = tuple(range(1, 9))
SPP = 32
# (mean - reference) / se, with se from the seeds' own spread, is Student's t with
# len(SEEDS) - 1 degrees of freedom, not a normal: with 4 seeds a 4.5 se tolerance failed
# 2% of unbiased channels (t3's tails), about one false failure per run of this file. With 8
# seeds, 6.48 is t7's two-sided 1e-3 / 3 point (three channels per case): the same
# tolerance in absolute terms (6.48 / sqrt(2) = 4.6 times the 4-seed se), far fewer false
# failures.
K_SIGMA = 6.48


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
              f"ratio {np.round(mean / ref_mean, 4)}, tolerance {np.round(K_SIGMA * se / ref_mean, 4)}")
    print(report)
    assert np.all(np.abs(mean - ref_mean) < K_SIGMA * se), report
