"""render.py --denoise: Open Image Denoise with the albedo and normal guides lowers a noisy
path-traced image's error against a converged one."""
import subprocess
import sys

import bpy
import numpy as np
import pytest

from tempera.image_io import read_exr
from tempera.metrics import relative_mse

from test_engine import CORNELL, ROOT

pytest.importorskip("pyoidn")


def render_py(tmp_path, name, *options):
    out = tmp_path / f"{name}.exr"
    cli = subprocess.run([sys.executable, str(ROOT / "render.py"), str(tmp_path / "scene.blend"),
                          "--quiet", "--seed", "3", *options, "--output", str(out)],
                         capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    return read_exr(str(out))


def test_denoise_lowers_the_error_of_a_noisy_render(tmp_path):
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    bpy.context.scene.render.resolution_percentage = 50
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "scene.blend"))
    reference = render_py(tmp_path, "reference", "--spp", "256")[0][..., :3]
    noisy = render_py(tmp_path, "noisy", "--spp", "4")[0][..., :3]
    pixels, _, meta = render_py(tmp_path, "denoised", "--spp", "4", "--denoise")
    assert meta["tempera:denoised"] == "oidn"
    before, after = relative_mse(noisy, reference), relative_mse(pixels[..., :3], reference)
    assert after < 0.7 * before, (before, after)
    assert np.isfinite(pixels).all()
