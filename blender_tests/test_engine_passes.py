"""The engine's render passes, film alpha and stamp metadata, as F12 / `-f` writes them:
registered passes land in the EXR beside Combined, Film > Transparent gives alpha 0 where
the world shows, and the EXR carries the same settings and statistics as render.py's."""
import subprocess
import sys

import bpy
import numpy as np
import pytest

import addon
from tempera.image_io import openimageio, read_exr

from test_engine import CORNELL, ROOT, exr_output, read_multilayer_exr


@pytest.fixture(scope="module", autouse=True)
def registered():
    addon.register()
    yield
    addon.unregister()


def open_small_cornell(**tempera):
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    scene = bpy.context.scene
    scene.render.engine = "TEMPERA"
    scene.render.resolution_percentage = 25
    for key, value in {"samples": 4, "seed": 5, **tempera}.items():
        setattr(scene.tempera, key, value)
    return scene


def exr_metadata(path):
    inp = openimageio().ImageInput.open(str(path))
    try:
        return {a.name: a.value for a in inp.spec().extra_attribs}
    finally:
        inp.close()


def test_f12_exr_has_the_passes_and_the_render_metadata(tmp_path):
    scene = open_small_cornell()
    layer = scene.view_layers[0]
    layer.use_pass_z = layer.use_pass_normal = layer.use_pass_position = True
    layer.use_pass_diffuse_direct = True   # not supported: warned, not written
    exr_output(scene, tmp_path / "f12.exr")
    scene.render.image_settings.media_type = "MULTI_LAYER_IMAGE"
    bpy.ops.render.render(write_still=True)
    parts = read_multilayer_exr(tmp_path / "f12.exr")
    names = {key.split(".", 1)[1] for key in parts}
    assert {"Combined", "Depth", "Normal", "Position"} <= names, names
    assert "DiffDir" not in names and "Diffuse Direct" not in names
    depth = next(v for k, v in parts.items() if k.endswith("Depth"))
    # The Cornell box fills the frame: every pixel sees a wall a few metres away.
    assert np.all((depth > 0.1) & (depth < 100))
    normal = next(v for k, v in parts.items() if k.endswith("Normal"))
    np.testing.assert_allclose(np.linalg.norm(normal, axis=-1), 1.0, atol=1e-3)
    meta = exr_metadata(tmp_path / "f12.exr")
    keys = {k.rsplit("tempera:", 1)[-1] for k in meta if "tempera:" in k}
    assert {"seed", "algorithm", "samples", "spp", "elapsed"} <= keys, sorted(meta)


def test_render_py_and_f12_record_the_same_settings(tmp_path):
    scene = open_small_cornell()
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    exr_output(scene, tmp_path / "f12.exr")
    bpy.ops.render.render(write_still=True)
    f12 = {k.rsplit("tempera:", 1)[-1]: v for k, v in exr_metadata(tmp_path / "f12.exr").items()
           if "tempera:" in k}
    cli = subprocess.run([sys.executable, str(ROOT / "render.py"), str(blend), "--quiet",
                          "--output", str(tmp_path / "cli.exr")], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    meta = read_exr(str(tmp_path / "cli.exr"))[2]
    cli_meta = {k.split("tempera:", 1)[1]: v for k, v in meta.items() if k.startswith("tempera:")}
    for key in ("seed", "algorithm", "spp", "max_bounces", "pixel_filter", "samples"):
        assert str(cli_meta[key]) == str(f12[key]), (key, cli_meta[key], f12[key])


def test_transparent_film_alpha_in_the_engine_and_render_py(tmp_path):
    """The Cornell box's open front shows the world: with Film > Transparent it is held out
    (alpha 0, colour 0 there) and the box stays opaque; off, alpha is 1 everywhere."""
    scene = open_small_cornell()
    scene.render.film_transparent = True
    scene.world.color = (0.2, 0.2, 0.2)
    bpy.context.scene.camera.data.angle *= 2.0 if scene.camera.data.type == 'PERSP' else 1.0
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    exr_output(scene, tmp_path / "f12.exr")
    bpy.ops.render.render(write_still=True)
    image = read_exr(str(tmp_path / "f12.exr"))[0]
    alpha = image[..., 3]
    assert alpha.min() == 0.0 and alpha.max() == 1.0
    # Away from the box's edge (the pixel filter reaches 2 pixels) the world is held out.
    background = alpha == 0.0
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            background &= np.roll(alpha, (dy, dx), axis=(0, 1)) == 0.0
    assert background.sum() > 10
    assert np.all(image[background][:, :3] == 0.0)
    cli = subprocess.run([sys.executable, str(ROOT / "render.py"), str(blend), "--quiet",
                          "--output", str(tmp_path / "cli.exr")], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    cli_alpha = read_exr(str(tmp_path / "cli.exr"))[0][..., 3]
    assert np.array_equal(cli_alpha, alpha)


def test_metropolis_level_passes(tmp_path):
    """Level Passes: each REMLT level's image is a pass of the F12 EXR, and level 0 is the
    sharp target's estimate (close to Combined, which combines all levels)."""
    scene = open_small_cornell(algorithm='REMLT', levels=3, use_level_passes=True, samples=8)
    exr_output(scene, tmp_path / "levels.exr")
    scene.render.image_settings.media_type = "MULTI_LAYER_IMAGE"
    bpy.ops.render.render(write_still=True)
    parts = read_multilayer_exr(tmp_path / "levels.exr")
    names = {key.split(".", 1)[1] for key in parts}
    assert {"Level 0", "Level 1", "Level 2"} <= names, names
    combined = next(v for k, v in parts.items() if k.endswith("Combined"))[..., :3].mean()
    level0 = next(v for k, v in parts.items() if k.endswith("Level 0")).mean()
    assert level0 == pytest.approx(combined, rel=0.2)


def test_engine_denoise_setting(tmp_path):
    """Denoise on: F12's Combined is the denoised image (smoother: lower pixel-to-pixel
    variation than the same render without it), finite, alpha kept."""
    pytest.importorskip("pyoidn")
    images = {}
    for denoise in (False, True):
        scene = open_small_cornell(use_denoising=denoise)
        exr_output(scene, tmp_path / f"d{denoise}.exr")
        bpy.ops.render.render(write_still=True)
        images[denoise] = read_exr(str(tmp_path / f"d{denoise}.exr"))[0]
    rough = {k: np.abs(np.diff(v[..., :3], axis=1)).mean() for k, v in images.items()}
    assert np.isfinite(images[True]).all() and np.all(images[True][..., 3] == 1.0)
    assert rough[True] < 0.8 * rough[False], rough
