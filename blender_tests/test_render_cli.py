"""render.py, the headless entry point, run as a user runs it: a subprocess."""
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from tempera.image_io import read_exr

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SCENE = ROOT / "scenes" / "cornell_area.blend"


def run(*args):
    return subprocess.run([sys.executable, str(ROOT / "render.py"), *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def last_line(text):
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else ""


def test_renders_exr_and_png_with_metadata(tmp_path):
    exr, png = tmp_path / "out.exr", tmp_path / "out.png"
    p = run(DEFAULT_SCENE, "--spp", 4, "--seed", 3, "--output", exr, "--output", png)
    assert p.returncode == 0, p.stderr
    assert "%" in p.stderr  # the progress bar
    pixels, channels, meta = read_exr(str(exr))
    assert channels[:4] == ["R", "G", "B", "A"] and pixels.shape[:2] == (128, 128)
    assert np.isfinite(pixels).all() and pixels[..., :3].mean() > 0
    assert meta["tempera:algorithm"] == "pt"
    assert meta["tempera:spp"] == pytest.approx(4.0)
    assert meta["tempera:seed"] == 3
    for key in ("tempera:elapsed", "tempera:samples", "tempera:rays", "tempera:max_bounces",
                "tempera:threads"):
        assert key in meta, key
    assert meta["tempera:rays"] > meta["tempera:samples"] > 0
    assert png.stat().st_size > 1000


def test_same_seed_gives_a_bit_identical_exr(tmp_path):
    a, b = tmp_path / "a.exr", tmp_path / "b.exr"
    for path in (a, b):
        assert run(DEFAULT_SCENE, "--spp", 2, "--seed", 11, "--quiet", "--output", path).returncode == 0
    assert np.array_equal(read_exr(str(a))[0], read_exr(str(b))[0])


def test_missing_file():
    p = run("no/such/scene.blend")
    assert p.returncode == 2
    assert "no such file" in last_line(p.stderr)


@pytest.mark.parametrize("args, status, message", [
    (["--spp", "0"], 2, "argument --spp: 0 is outside"),
    (["--spp", "4", "--time", "2"], 2, "not allowed with"),
    (["--threads", "-1"], 2, "argument --threads: -1 is outside"),
    (["--algorithm", "mmlt"], 2, "invalid choice"),
    (["--output", "x.jpg"], 2, ".exr or .png"),
])
def test_bad_options(args, status, message):
    p = run(DEFAULT_SCENE, *args)
    assert p.returncode == status, p.stderr
    assert message in last_line(p.stderr)


def test_scene_without_camera(tmp_path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    path = tmp_path / "nocam.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    p = run(path, "--spp", 1)
    assert p.returncode == 1
    assert "no active camera" in last_line(p.stderr)


def test_remlt_with_its_settings_writes_levels_and_statistics(tmp_path):
    exr, levels = tmp_path / "r.exr", tmp_path / "lv.exr"
    p = run(DEFAULT_SCENE, "--algorithm", "remlt", "--spp", 8, "--levels", 3, "--eps-ratio", 8,
            "--large-step", 0.2, "--quiet", "--output", exr, "--write-levels", levels)
    assert p.returncode == 0, p.stderr
    assert "acceptance per level" in p.stdout and "swap acceptance per pair" in p.stdout
    _, _, meta = read_exr(str(exr))
    assert meta["tempera:algorithm"] == "remlt" and meta["tempera:levels"] == 3
    for key in ("tempera:acceptance", "tempera:swap_acceptance", "tempera:b",
                "tempera:b_stderr", "tempera:mutations_per_second", "tempera:effective_samples"):
        assert key in meta, key
    for k in range(3):
        pixels, _, level_meta = read_exr(str(tmp_path / f"lv_level{k}.exr"))
        assert np.isfinite(pixels).all() and level_meta["tempera:level"] == k


def test_bad_metropolis_setting_names_it():
    p = run(DEFAULT_SCENE, "--algorithm", "remlt", "--levels", 0)
    assert p.returncode == 2
    assert "--levels" in last_line(p.stderr)
