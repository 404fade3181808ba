"""Small in-test Cycles references: the scene as built, rendered by Cycles a few times with
different seeds (the spread gives each pixel's variance of the mean), and by Tempera's path
tracer (whose snapshot carries its own variance), compared by the image mean with a
tolerance that the noise must leave room for, and pixel by pixel (tempera.metrics)."""
from __future__ import annotations

import os
import sys
import tempfile

import bpy
import numpy as np

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.append(os.path.join(_ROOT, "scenes"))

from addon.export.render_depsgraph import export_for_render  # noqa: E402
from render_references import mean_and_variance_of_mean, render_with_seed  # noqa: E402
from tempera.metrics import compare  # noqa: E402
from tempera.renderer import Renderer, RenderSettings  # noqa: E402
from unbiased_cycles import make_cycles_unbiased  # noqa: E402

Z_LIMIT = 5.0


def prepare(scene, width, height, max_bounces=3):
    """Cycles settings shared by the reference and Tempera (which reads the same scene)."""
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = 'FIXED'
    scene.render.threads = 2
    image = scene.render.image_settings
    image.file_format, image.color_mode, image.color_depth = 'OPEN_EXR', 'RGBA', '32'
    cycles = scene.cycles
    cycles.max_bounces = max_bounces
    # Tempera follows max_bounces alone: no per-type limit may cut paths shorter.
    for name in ("diffuse_bounces", "glossy_bounces", "transmission_bounces",
                 "transparent_max_bounces", "volume_bounces"):
        setattr(cycles, name, max(getattr(cycles, name), max_bounces))
    cycles.use_animated_seed = False


def cycles_reference(scene, spp, renders=4):
    """(mean RGBA, variance of the mean RGB) of `renders` Cycles renders, top row first."""
    engine = scene.render.engine
    make_cycles_unbiased(scene, spp)
    with tempfile.TemporaryDirectory() as directory:
        images = [render_with_seed(scene, seed, directory) for seed in range(renders)]
    scene.render.engine = engine
    return mean_and_variance_of_mean(images)


def tempera_render(scene, spp, seed=11):
    data = export_for_render(scene)
    return Renderer(data, RenderSettings(spp=spp, seed=seed)).run(), data


def assert_matches(label, snap, ref, ref_var, mean_tolerance=0.01):
    """Image mean within mean_tolerance (which must exceed 2 standard errors) and the
    per-pixel excess error within Z_LIMIT of what the noise predicts."""
    img = snap.image[..., :3]
    pixels = img.shape[0] * img.shape[1]
    ref_mean = ref[..., :3].mean(axis=(0, 1))
    mean_se = np.sqrt(snap.variance.sum(axis=(0, 1)) + ref_var.sum(axis=(0, 1))) / pixels
    assert np.all(mean_se < mean_tolerance / 2 * ref_mean), (label, mean_se / ref_mean)
    c = compare(img, snap.variance, ref[..., :3], ref_var)
    report = (f"{label}: mean ratio {np.round(c.mean_ratio, 4)} (2 s.e. "
              f"{np.round(2 * mean_se / ref_mean, 4)}), excess-error z {c.excess_error_z:.2f}")
    print(report)
    assert np.all(np.abs(c.mean_ratio - 1) < mean_tolerance), report
    assert abs(c.excess_error_z) < Z_LIMIT, report
    return c


def luminance(img):
    return img[..., :3] @ np.array([0.2126, 0.7152, 0.0722])


def bright_centroid(img, threshold):
    """Luminance-weighted centroid (x, y in pixels) and RMS radius of the pixels above
    threshold: where a small bright emitter lands, and how wide it is spread."""
    y = luminance(img)
    w = np.where(y > threshold, y, 0.0)
    rows, cols = np.indices(w.shape)
    total = w.sum()
    cx, cy = (w * (cols + 0.5)).sum() / total, (w * (rows + 0.5)).sum() / total
    radius = np.sqrt((w * ((cols + 0.5 - cx) ** 2 + (rows + 0.5 - cy) ** 2)).sum() / total)
    return np.array([cx, cy]), radius
