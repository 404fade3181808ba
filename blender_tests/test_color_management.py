"""render.py's PNGs against Blender's own save of the same float pixels (Image.save_render
with the scene's colour management), pixel by pixel: within 1/255 under Standard, AgX and
Filmic, with looks, exposure and gamma (with dithering off both are deterministic, and
they agree exactly)."""
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from addon.view_settings import display_view
from tempera.image_io import openimageio, read_exr

ROOT = Path(__file__).resolve().parents[1]


def blender_save(scene, rgba, path):
    """Blender's PNG of a scene-linear float image (row 0 at the top), as 8-bit RGBA."""
    h, w = rgba.shape[:2]
    image = bpy.data.images.new("tempera_cm_probe", w, h, float_buffer=True, alpha=True)
    image.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], np.float32).ravel())
    settings = scene.render.image_settings
    settings.file_format, settings.color_mode, settings.color_depth = 'PNG', 'RGBA', '8'
    image.save_render(str(path), scene=scene)
    bpy.data.images.remove(image)
    inp = openimageio().ImageInput.open(str(path))
    pixels = inp.read_image(format='uint8')
    inp.close()
    return np.asarray(pixels)


def hdr_test_image(h=24, w=40, seed=0):
    """Linear values from deep shadow to 16x over white, and saturated colours."""
    rng = np.random.default_rng(seed)
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = (rng.random((h, w, 3)) ** 4 * 16).astype(np.float32)
    rgba[0, :, :3] = np.linspace(0, 1, w)[:, None]
    return rgba


@pytest.mark.parametrize("view, look, exposure, gamma", [
    ('Standard', 'None', 0.0, 1.0),
    ('AgX', 'None', 0.0, 1.0),
    ('Filmic', 'None', 0.0, 1.0),
    ('AgX', 'AgX - Punchy', 0.7, 1.2),
    ('Filmic', 'Very High Contrast', -0.5, 0.8),
])
def test_display_transform_equals_blenders_save(scene, tmp_path, view, look, exposure, gamma):
    scene.view_settings.view_transform = view
    scene.view_settings.look = look
    scene.view_settings.exposure, scene.view_settings.gamma = exposure, gamma
    scene.render.dither_intensity = 0.0
    rgba = hdr_test_image()
    ours = display_view(scene, pytest.fail).to_bytes(rgba).astype(int)
    theirs = blender_save(scene, rgba, tmp_path / "blender.png").astype(int)
    assert ours.shape == theirs.shape
    assert np.abs(ours - theirs).max() <= 1
    if view != 'Standard':
        # Negative control: the plain sRGB curve (what render.py wrote before) is far off.
        scene.view_settings.view_transform, scene.view_settings.look = 'Standard', 'None'
        plain = display_view(scene, pytest.fail).to_bytes(rgba).astype(int)
        assert np.abs(plain - theirs).max() > 10


def test_render_py_png_follows_the_scenes_view_transform(tmp_path):
    """End to end, Blender's default AgX: render.py's PNG equals Blender's save of
    render.py's own EXR."""
    bpy.ops.wm.open_mainfile(filepath=str(ROOT / "scenes" / "cornell_area.blend"), load_ui=False)
    scene = bpy.context.scene
    scene.view_settings.view_transform, scene.view_settings.look = 'AgX', 'AgX - Punchy'
    scene.render.dither_intensity = 0.0
    scene.render.resolution_percentage = 50
    blend = tmp_path / "agx.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    exr, png = tmp_path / "out.exr", tmp_path / "out.png"
    p = subprocess.run([sys.executable, str(ROOT / "render.py"), str(blend), "--spp", "4",
                        "--quiet", "--output", str(exr), "--output", str(png)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    pixels, channels, _ = read_exr(str(exr))
    rgba = pixels[..., [channels.index(c) for c in "RGBA"]]
    theirs = blender_save(scene, rgba, tmp_path / "blender.png").astype(int)
    inp = openimageio().ImageInput.open(str(png))
    ours = np.asarray(inp.read_image(format='uint8')).astype(int)
    inp.close()
    assert np.abs(ours - theirs).max() <= 1
