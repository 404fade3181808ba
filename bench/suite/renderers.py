"""One render at a wall-time budget: Tempera through tempera.renderer, Cycles through bpy.

Both exclude their set-up from the budget: Tempera's time limit starts when its workers
start (after export and the BVH build), Cycles' `time_limit` excludes its scene
synchronisation. Both render with the same number of threads. Every render reports its
wall time and the process's CPU time over the render, so a loaded machine shows up.
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import bpy  # noqa: E402

from addon.export.render_depsgraph import export_for_render  # noqa: E402
from tempera.image_io import read_exr  # noqa: E402
from tempera.renderer import Renderer, RenderSettings  # noqa: E402

sys.path.insert(0, str(ROOT / "scenes"))
from unbiased_cycles import make_cycles_unbiased  # noqa: E402

SCENES_DIR = ROOT / "scenes"
CYCLES_SAMPLES = 1 << 24   # far more than any budget reaches: time_limit ends the render

# Statistics of a Tempera render worth keeping (the rest is large or redundant).
KEPT_STATS = ("elapsed", "spp", "samples_per_second", "rays_per_second", "mutations_per_second",
              "acceptance", "swap_acceptance", "b", "b_stderr", "levels", "eps_over_b")


@dataclass
class RenderOutput:
    image: np.ndarray      # (H, W, 3) float32, row 0 at the top
    wall: float            # seconds: the render itself (Tempera: workers; Cycles: the operator)
    render_time: float     # seconds of rendering proper (Cycles: without synchronisation)
    cpu: float             # process CPU seconds over the render, all threads
    stats: dict


def load_reference(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The Cycles reference of a scene: mean (H, W, 3) and the variance of that mean."""
    pixels, channels, _ = read_exr(str(SCENES_DIR / "references" / f"{name}.exr"))
    index = {c: i for i, c in enumerate(channels)}
    mean = pixels[..., [index[c] for c in "RGB"]]
    var = pixels[..., [index[f"var.{c}"] for c in "RGB"]]
    return np.ascontiguousarray(mean), np.ascontiguousarray(var)


def open_scene(name: str):
    """Open scenes/NAME.blend; returns (bpy scene, Tempera SceneData)."""
    bpy.ops.wm.open_mainfile(filepath=str(SCENES_DIR / f"{name}.blend"), load_ui=False)
    scene = bpy.context.scene
    return scene, export_for_render(scene)


def render_tempera(data, algorithm: str, seconds: float, seed: int, threads: int,
                   overrides: dict | None = None) -> RenderOutput:
    settings = RenderSettings(algorithm=algorithm, time=seconds, seed=seed, threads=threads,
                              **(overrides or {}))
    renderer = Renderer(data, settings)
    cpu0 = time.process_time()
    snap = renderer.run(interval=0.05)
    cpu = time.process_time() - cpu0
    stats = renderer.stats()
    kept = {k: stats[k] for k in KEPT_STATS if k in stats}
    return RenderOutput(snap.image[..., :3].copy(), renderer.elapsed, renderer.elapsed, cpu, kept)


def _seconds(text) -> float:
    """Blender's stamp time 'MM:SS.ss' or 'HH:MM:SS.ss' in seconds."""
    parts = [float(p) for p in str(text).split(":")]
    total = 0.0
    for p in parts:
        total = total * 60.0 + p
    return total


MITSUBA = ROOT / "bench" / "mitsuba"


def render_mitsuba(data, seconds: float, seed: int, threads: int) -> RenderOutput:
    """Mitsuba 3's path tracer (llvm_ad_rgb) on Tempera's own SceneData, translated by
    bench/mitsuba/translate.py, in its own venv; its kernels compile before the clock
    starts (bench/mitsuba/render.py)."""
    import json
    import subprocess

    sys.path.insert(0, str(MITSUBA))
    from export import scene_arrays

    python = MITSUBA / ".venv" / "bin" / "python"
    if not python.exists():
        raise RuntimeError("Mitsuba 3 is not installed: run bench/mitsuba/setup.sh")
    with tempfile.TemporaryDirectory() as directory:
        npz, out = Path(directory) / "scene.npz", Path(directory) / "image.npy"
        np.savez(npz, **scene_arrays(data))
        command = (f'. "{MITSUBA}/env.sh" && exec "{python}" "{MITSUBA}/render.py" "{npz}" '
                   f'"{out}" --seconds {seconds} --seed {seed} --threads {threads}')
        r = subprocess.run(["bash", "-c", command], capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"Mitsuba failed:\n{r.stderr}")
        info = json.loads(r.stdout.strip().splitlines()[-1])
        image = np.load(out)
    stats = {"spp": info["spp"], "samples_per_second": info["samples_per_second"],
             "elapsed": info["wall"]}
    return RenderOutput(image, info["wall"], info["wall"], info["cpu"], stats)


def prepare_cycles(scene, threads: int) -> None:
    """The unbiased settings every comparison uses (scenes/unbiased_cycles.py), a sample
    count that the time limit always cuts short, and a fixed thread count."""
    make_cycles_unbiased(scene, CYCLES_SAMPLES)
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.cycles.use_animated_seed = False
    image = scene.render.image_settings
    image.file_format = "OPEN_EXR"
    image.color_mode = "RGBA"
    image.color_depth = "32"


def render_cycles(scene, seconds: float, seed: int, threads: int) -> RenderOutput:
    """Cycles with time_limit = seconds and a sample count it never reaches."""
    prepare_cycles(scene, threads)
    scene.cycles.time_limit = seconds
    scene.cycles.seed = seed
    with tempfile.TemporaryDirectory() as directory:
        path = os.path.join(directory, "cycles.exr")
        scene.render.filepath = path
        cpu0, t0 = time.process_time(), time.perf_counter()
        bpy.ops.render.render(write_still=True)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        pixels, channels, meta = read_exr(path)
    index = {c: i for i, c in enumerate(channels)}
    image = np.ascontiguousarray(pixels[..., [index[c] for c in "RGB"]], dtype=np.float32)
    layer = scene.view_layers[0].name.replace(" ", "")
    render_time = _seconds(meta.get(f"cycles.{layer}.render_time", wall))
    sync = _seconds(meta.get(f"cycles.{layer}.synchronization_time", 0.0))
    return RenderOutput(image, wall, render_time, cpu, {"synchronization_time": sync})
