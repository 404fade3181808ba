"""Tempera's path tracer against Cycles, on every scene that has a Cycles reference.

Each reference (scenes/references/NAME.exr) holds Cycles' mean image and the variance of
that mean; Tempera's snapshot carries its own per-pixel variance. Two criteria:
- the per-channel image mean agrees within 1.5%;
- the excess squared error, normalised by its own standard error (tempera.metrics), is
  within 5 standard errors: the per-pixel errors are what the two renders' noise predicts.
Tempera renders with its default splatting film, whose neighbouring pixels share samples:
both standard errors include the correlation that adds (Snapshot.correlation), so the
tolerances still follow from the noise.
"""
from pathlib import Path

import bpy
import numpy as np
import pytest

from addon.export.render_depsgraph import export_for_render
from tempera.image_io import read_exr
from tempera.metrics import compare, sum_variance
from tempera.renderer import Renderer, RenderSettings

SCENES = Path(__file__).resolve().parents[1] / "scenes"
REFERENCES = sorted(p.stem for p in (SCENES / "references").glob("*.exr"))
SPP = 128
# Scenes whose image mean is too noisy at SPP for the 1.5% criterion to mean anything
# (the caustic's mean has ~2% standard error at 128 spp) get more samples.
SPP_FOR = {"caustic": 2048}
MEAN_TOLERANCE = 0.015
Z_LIMIT = 5.0


def load_reference(name):
    pixels, channels, _ = read_exr(str(SCENES / "references" / f"{name}.exr"))
    index = {c: i for i, c in enumerate(channels)}
    mean = pixels[..., [index[c] for c in "RGB"]]
    var = pixels[..., [index[f"var.{c}"] for c in "RGB"]]
    return mean, var


def render_tempera(name, spp=SPP, seed=7, algorithm="pt"):
    bpy.ops.wm.open_mainfile(filepath=str(SCENES / f"{name}.blend"), load_ui=False)
    data = export_for_render(bpy.context.scene)
    snap = Renderer(data, RenderSettings(spp=spp, seed=seed, algorithm=algorithm)).run()
    return snap


def test_every_scene_has_a_reference():
    blends = sorted(p.stem for p in SCENES.glob("*.blend"))
    assert blends and blends == REFERENCES


# Bidirectional path tracing: fewer samples, each worth more (light tracing finds the
# caustic and the door's light at once).
BDPT_SPP = 48
BDPT_SPP_FOR = {"caustic": 256}


@pytest.mark.parametrize("algorithm", ["pt", "bdpt"])
@pytest.mark.parametrize("name", REFERENCES)
def test_matches_cycles(name, algorithm):
    ref, ref_var = load_reference(name)
    spp = (SPP_FOR.get(name, SPP) if algorithm == "pt" else BDPT_SPP_FOR.get(name, BDPT_SPP))
    snap = render_tempera(name, spp=spp, algorithm=algorithm)
    assert snap.image.shape[:2] == ref.shape[:2]
    # The mean criterion must have power: the tolerance at least two standard errors.
    pixels = ref.shape[0] * ref.shape[1]
    mean_se = np.sqrt(sum_variance(snap.variance, snap.correlation) + ref_var.sum(axis=(0, 1))) / pixels
    assert np.all(mean_se < MEAN_TOLERANCE / 2 * ref.mean(axis=(0, 1))), (name, mean_se)
    assert np.isfinite(snap.image).all()
    c = compare(snap.image, snap.variance, ref, ref_var, snap.correlation)
    report = (f"{name} ({algorithm}): mean ratio {np.round(c.mean_ratio, 4)}, excess-error z {c.excess_error_z:.2f}, "
              f"MSE/expected {c.mse_over_expected:.3f}")
    print(report)
    assert np.all(np.abs(c.mean_ratio - 1.0) < MEAN_TOLERANCE), report
    assert abs(c.excess_error_z) < Z_LIMIT, report


def test_criteria_detect_real_differences():
    """The two criteria must fail on renders that are wrong in the ways bugs make them wrong."""
    ref, ref_var = load_reference("cornell_area")
    snap = render_tempera("cornell_area", spp=64)
    good = compare(snap.image, snap.variance, ref, ref_var, snap.correlation)
    assert abs(good.excess_error_z) < Z_LIMIT
    # 3% too bright everywhere: the mean criterion fails.
    brighter = compare(snap.image * 1.03, snap.variance, ref, ref_var, snap.correlation)
    assert np.all(brighter.mean_ratio > 1 + MEAN_TOLERANCE)
    # A one-pixel shift (a camera or filter convention error): the mean barely moves,
    # the excess-error criterion fails.
    shifted = np.roll(snap.image, 1, axis=1)
    moved = compare(shifted, snap.variance, ref, ref_var, snap.correlation)
    assert np.all(np.abs(moved.mean_ratio - 1) < MEAN_TOLERANCE)
    assert moved.excess_error_z > Z_LIMIT
    # A wrong lobe in one region (10% darker on a quarter of the image).
    local = snap.image.copy()
    local[: local.shape[0] // 2, : local.shape[1] // 2] *= 0.9
    assert compare(local, snap.variance, ref, ref_var, snap.correlation).excess_error_z > Z_LIMIT
