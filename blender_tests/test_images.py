"""Images through load_image and image_texture against Cycles' own reading of them.

Each Cycles render is one 1-spp camera ray through every pixel centre of a plane that
emits an Image Texture (cycles_probe.py), so the EXR holds Cycles' texture lookups at known
(u, v); Tempera's lookups at the same points must agree to float precision where both
read the same way, and within the measured differences where Cycles' conversion differs.
"""
import itertools
import os
import shutil
import time

import bpy
import numpy as np
import pytest

from addon.export import images
from addon.export.warning_log import WarningLog
from cycles_probe import EmissionProbe, pixel_points
from tempera import _core
from tempera.image_io import openimageio, write_exr

N = 24  # pixels a side of the Cycles probe


def write_image(path, array, fmt):
    """Stored as given: OpenImageIO must not premultiply or unpremultiply anything."""
    oiio = openimageio()
    h, w, c = array.shape
    spec = oiio.ImageSpec(w, h, c, fmt)
    spec.attribute("oiio:UnassociatedAlpha", 1)
    out = oiio.ImageOutput.create(path)
    assert out.open(path, spec) and out.write_image(array), oiio.geterror()
    out.close()


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("images")
    rng = np.random.default_rng(4)
    rgba8 = (rng.random((3, 5, 4)) * 255).astype(np.uint8)
    rgba8[..., 3] = rng.choice([0, 64, 127, 200, 255], size=(3, 5))   # straight, partial alpha
    paths = {
        "rgba8": str(folder / "rgba8.png"),
        "rgb8": str(folder / "rgb8.png"),
        "rgb16": str(folder / "rgb16.png"),
        "exr": str(folder / "premul.exr"),
    }
    write_image(paths["rgba8"], rgba8, openimageio().UINT8)
    write_image(paths["rgb8"], (rng.random((3, 5, 3)) * 255).astype(np.uint8), openimageio().UINT8)
    write_image(paths["rgb16"], (rng.random((3, 5, 3)) * 65535).astype(np.uint16), openimageio().UINT16)
    write_exr(paths["exr"], rng.random((3, 5, 4)).astype(np.float32))
    return paths


def cycles_and_tempera(path, interpolation='Linear', extension='REPEAT', colorspace=None,
                       use_alpha=False, pack=False, alpha_mode=None):
    """(Cycles' emitted colour, Tempera's lookup of the same (u, v)), both (N, N, 3)."""
    images.clear_cache()
    probe = EmissionProbe(resolution=N, center=(0.5, 0.5), size=1.7)   # u, v in [-0.35, 1.35]
    node = probe.nodes.new("ShaderNodeTexImage")
    node.image = bpy.data.images.load(path)
    if colorspace:
        node.image.colorspace_settings.name = colorspace
    if pack:
        node.image.pack()
    if alpha_mode:
        node.image.alpha_mode = alpha_mode
    node.interpolation, node.extension = interpolation, extension
    probe.links.new(probe.coordinates.outputs["Object"], node.inputs["Vector"])
    probe.show(node.outputs["Color"])
    if use_alpha:
        # The Alpha output in use: Cycles unassociates the colour, then emits colour x alpha.
        probe.links.new(node.outputs["Alpha"], probe.emission.inputs["Strength"])
    cycles = probe.render()
    log = WarningLog()
    texture = images.image_texture(node.image, "material 'probe'", log)
    uv = probe.points()[..., :2].reshape(-1, 2).astype(np.float32)
    got = texture.lookup(uv[:, 0].copy(), uv[:, 1].copy(),
                         getattr(_core.Interpolation, interpolation),
                         getattr(_core.Extension, extension.capitalize()), unassociate=use_alpha)
    rgb = got[:, :3] * (got[:, 3:4] if use_alpha else 1.0)
    return cycles, rgb.reshape(N, N, 3), log


@pytest.mark.parametrize("interpolation,extension", list(itertools.product(
    ['Closest', 'Linear', 'Cubic', 'Smart'], ['REPEAT', 'EXTEND', 'CLIP', 'MIRROR'])))
def test_srgb_png_with_alpha_matches_cycles(files, interpolation, extension):
    cycles, ours, log = cycles_and_tempera(files["rgba8"], interpolation, extension)
    assert not log.messages
    np.testing.assert_allclose(ours, cycles, atol=2e-6, rtol=2e-5)


def test_alpha_output_unassociates_like_cycles(files):
    cycles, ours, _ = cycles_and_tempera(files["rgba8"], 'Linear', 'REPEAT', use_alpha=True)
    # Dividing by a small filtered alpha and multiplying back costs a few float ulps more.
    np.testing.assert_allclose(ours, cycles, atol=1e-5, rtol=2e-4)


@pytest.mark.parametrize("alpha_mode", ['PREMUL', 'CHANNEL_PACKED', 'NONE'])
@pytest.mark.parametrize("use_alpha", [False, True])
def test_alpha_modes_match_cycles(files, alpha_mode, use_alpha):
    cycles, ours, _ = cycles_and_tempera(files["rgba8"], 'Linear', 'REPEAT', use_alpha=use_alpha,
                                         alpha_mode=alpha_mode)
    np.testing.assert_allclose(ours, cycles, atol=1e-5, rtol=2e-4)


def test_negative_control_linear_interpolation_differs(files):
    # Interpolating in linear instead of in sRGB, as a naive texture would, is visibly off:
    # the comparison above has the power to see it.
    cycles, _, _ = cycles_and_tempera(files["rgb8"], 'Linear', 'REPEAT')
    linear = _core.ImageTexture(images.load_image(bpy.data.images[0], "x", WarningLog()).copy())
    uv = pixel_points(N, (0.5, 0.5), 1.7)[..., :2].reshape(-1, 2).astype(np.float32)
    naive = linear.lookup(uv[:, 0].copy(), uv[:, 1].copy(), _core.Interpolation.Linear,
                          _core.Extension.Repeat)[:, :3].reshape(N, N, 3)
    assert np.abs(naive - cycles).max() > 0.02


# Cycles converts 8- and 16-bit images in other colour spaces through its own path
# (measured: up to 0.4% for Rec.2020 and ACEScg, 6% for AgX Log's steep decoding), float
# images through the same OCIO transform as here.
@pytest.mark.parametrize("name,colorspace,rtol", [
    ("rgb8", "sRGB", 3e-5), ("rgb8", "Non-Color", 1e-6), ("rgb8", "Linear Rec.709", 1e-6),
    ("rgb8", "Linear Rec.2020", 5e-3), ("rgb8", "ACEScg", 5e-3), ("rgb8", "AgX Log", 8e-2),
    ("rgb8", "Filmic Log", 5e-3),
    ("rgb16", "sRGB", 3e-5), ("rgb16", "Non-Color", 1e-6), ("rgb16", "ACEScg", 5e-3),
    ("exr", "Linear Rec.709", 1e-5), ("exr", "sRGB", 5e-4), ("exr", "Non-Color", 1e-6),
    ("exr", "ACEScg", 1e-5), ("exr", "Linear Rec.2020", 1e-5),
])
def test_colour_spaces_match_cycles(files, name, colorspace, rtol):
    cycles, ours, log = cycles_and_tempera(files[name], 'Closest', 'REPEAT', colorspace)
    assert not log.messages
    np.testing.assert_allclose(ours, cycles, rtol=rtol, atol=1e-2 * rtol)


def test_packed_image_loads_like_its_file(files, tmp_path):
    path = str(tmp_path / "packed.png")
    shutil.copy(files["rgba8"], path)
    cycles, ours, log = cycles_and_tempera(path, 'Closest', 'REPEAT', pack=True)
    image = bpy.data.images["packed.png"]
    assert image.packed_file is not None
    os.remove(path)                         # the packed bytes must be all it needs
    images.clear_cache()
    pixels = images.load_image(image, "material 'probe'", log)
    assert not log.messages
    images.clear_cache()
    np.testing.assert_array_equal(pixels, images.load_image(bpy.data.images.load(files["rgba8"]), "x", log))
    np.testing.assert_allclose(ours, cycles, atol=2e-6, rtol=2e-5)


def test_missing_image_is_magenta_as_in_cycles(files, tmp_path):
    path = str(tmp_path / "gone.png")
    shutil.copy(files["rgb8"], path)
    images.clear_cache()
    probe = EmissionProbe(resolution=8)
    node = probe.nodes.new("ShaderNodeTexImage")
    node.image = bpy.data.images.load(path)
    probe.show(node.outputs["Color"])
    os.remove(path)
    node.image.reload()
    cycles = probe.render()
    np.testing.assert_allclose(cycles, np.broadcast_to([1.0, 0.0, 1.0], cycles.shape))
    log = WarningLog()
    pixels = images.load_image(node.image, "material 'probe', node 'Image Texture'", log)
    np.testing.assert_array_equal(pixels, [[[1.0, 0.0, 1.0, 1.0]]])
    assert len(log.messages) == 1
    message = log.messages[0]
    assert "material 'probe'" in message and "image 'gone.png'" in message
    assert "not found" in message and "magenta" in message


def test_cache_reads_once_and_sees_changes(files, tmp_path):
    images.clear_cache()
    path = str(tmp_path / "changing.png")
    shutil.copy(files["rgb8"], path)
    image = bpy.data.images.load(path)
    log = WarningLog()
    first = images.load_image(image, "material 'A'", log)
    assert images.load_image(image, "material 'B'", log) is first
    assert images.image_texture(image, "material 'A'", log) is images.image_texture(image, "material 'B'", log)
    assert not first.flags.writeable
    shutil.copy(files["rgb16"], path)       # a new file, a new mtime
    os.utime(path, ns=(time.time_ns() + 10**9,) * 2)
    image.reload()
    assert not np.array_equal(images.load_image(image, "material 'A'", log), first)


def test_generated_image_matches_cycles():
    images.clear_cache()
    probe = EmissionProbe(resolution=8)
    node = probe.nodes.new("ShaderNodeTexImage")
    node.image = bpy.data.images.new("generated", 4, 2)
    node.image.generated_color = (0.5, 0.25, 1.0, 1.0)
    probe.show(node.outputs["Color"])
    cycles = probe.render()
    log = WarningLog()
    pixels = images.load_image(node.image, "material 'G'", log)
    assert pixels.shape == (2, 4, 4) and not log.messages
    np.testing.assert_allclose(np.broadcast_to(pixels[0, 0, :3], cycles.shape), cycles, rtol=1e-4)


def test_sequences_warn(files):
    log = WarningLog()
    sequence = bpy.data.images.load(files["rgb8"], check_existing=False)
    sequence.source = 'SEQUENCE'
    images.load_image(sequence, "material 'S'", log)
    assert any("first frame" in m and "material 'S'" in m for m in log.messages)
