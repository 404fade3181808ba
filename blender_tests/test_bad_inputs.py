"""The hostile user's corpus for render.py: bad options, bad paths, bad files, bad scenes.

Every case ends with the right exit status and one line that names the option, path or
object at fault, without a traceback, and whatever is written is finite. Options and
paths are checked before bpy loads anything, so most cases run in-process through
render.py's own checks; a handful run render.py for real.
"""
import importlib.util
import os
import signal
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from tempera.image_io import read_exr

ROOT = Path(__file__).resolve().parents[1]
CORNELL = ROOT / "scenes" / "cornell_area.blend"


@pytest.fixture(scope="module")
def render_py():
    spec = importlib.util.spec_from_file_location("render_cli", ROOT / "render.py")
    module = importlib.util.module_from_spec(spec)
    handler = signal.getsignal(signal.SIGINT)
    spec.loader.exec_module(module)
    signal.signal(signal.SIGINT, handler)  # render.py takes Ctrl-C over; give it back
    return module


def usage_error(render_py, argv):
    """The one-line message render.py exits with (status 2) for argv, before any load."""
    with pytest.raises(render_py.Usage) as error:
        args = render_py.parse_args([str(CORNELL), *map(str, argv)], scene_from_blender=False)
        render_py.check_outputs(args)
    message = str(error.value)
    assert "\n" not in message
    return message


OPTION_CASES = [
    (["--spp", "0"], "--spp"), (["--spp", "-5"], "--spp"), (["--spp", "abc"], "--spp"),
    (["--spp", str(2**63)], "--spp"), (["--spp", "1.5"], "--spp"),
    (["--time", "0"], "--time"), (["--time", "-1"], "--time"), (["--time", "inf"], "--time"),
    (["--time", "nan"], "--time"), (["--time", "1e9"], "--time"), (["--time", "x"], "--time"),
    (["--spp", "4", "--time", "2"], "--time"),
    (["--seed", "-1"], "--seed"), (["--seed", str(2**64)], "--seed"), (["--seed", "x"], "--seed"),
    (["--threads", "-1"], "--threads"), (["--threads", "10000"], "--threads"),
    (["--max-depth", "-1"], "--max-depth"), (["--max-depth", str(2**40)], "--max-depth"),
    (["--levels", "0"], "--levels"), (["--levels", "1000"], "--levels"),
    (["--eps-ratio", "0"], "--eps-ratio"), (["--eps-ratio", "-1"], "--eps-ratio"),
    (["--eps-ratio", "inf"], "--eps-ratio"), (["--eps-ratio", "nan"], "--eps-ratio"),
    (["--eps", "0"], "--eps"), (["--eps", "-1"], "--eps"), (["--eps", "nan"], "--eps"),
    (["--eps", "1", "2", "--levels", "4"], "--eps"),
    (["--eps", "4", "1"], "eps values must not decrease"),
    (["--eps-ratio", "2", "--eps", "1"], "--eps"),
    (["--exchange-interval", "-1"], "--exchange-interval"),
    (["--large-step", "-0.1"], "--large-step"), (["--large-step", "1.5"], "--large-step"),
    (["--large-step", "nan"], "--large-step"),
    (["--s1", "0"], "--s1"), (["--s1", "0.6"], "--s1"), (["--s2", "inf"], "--s2"),
    (["--s1", "0.2", "--s2", "0.1"], "s1=0.2, s2=0.1"),
    (["--chains", "0"], "--chains"), (["--chains", "100000000"], "--chains"),
    (["--combine", "best"], "--combine"), (["--algorithm", "mmlt"], "--algorithm"),
    (["--output", "x.jpg"], "--output x.jpg"), (["--output", "noext"], "--output noext"),
    (["--write-levels", "x.tif"], "--write-levels x.tif"),
    (["--bogus"], "--bogus"), (["--spp"], "--spp"),
]


@pytest.mark.parametrize("argv, named", OPTION_CASES, ids=[" ".join(a) for a, _ in OPTION_CASES])
def test_a_bad_option_is_named_before_anything_loads(render_py, argv, named):
    assert named in usage_error(render_py, argv)


def test_bad_output_paths_are_found_before_the_render(render_py, tmp_path):
    regular = tmp_path / "file.txt"
    regular.write_text("x")
    directory = tmp_path / "dir.exr"
    directory.mkdir()
    cases = {
        str(directory): "is a directory",
        str(regular / "out.exr"): "is a file, not a directory",
        str(regular / "deeper" / "out.exr"): "is a file, not a directory",
        "/proc/tempera.exr": "cannot write in '/proc'",
        "/sys/tempera.png": "cannot write in '/sys'",
    }
    for path, reason in cases.items():
        message = usage_error(render_py, ["--output", path])
        assert message.startswith(f"--output {path}: ") and reason in message, message
    message = usage_error(render_py, ["--write-levels", str(regular / "lv.exr")])
    assert message.startswith("--write-levels ") and "not a directory" in message
    # A missing directory is not an error: it is created, as writing would.
    args = render_py.parse_args([str(CORNELL), "--output", str(tmp_path / "new" / "a.exr")], False)
    render_py.check_outputs(args)
    assert (tmp_path / "new").is_dir() and not list((tmp_path / "new").iterdir())


def run(*args, timeout=300):
    return subprocess.run([sys.executable, str(ROOT / "render.py"), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def assert_one_line_failure(p, status, *words):
    assert p.returncode == status, (p.returncode, p.stderr[-2000:])
    assert "Traceback" not in p.stderr, p.stderr[-2000:]
    errors = [ln for ln in p.stderr.splitlines() if ln.startswith("render.py: error:")]
    assert len(errors) == 1, p.stderr[-2000:]
    for word in words:
        assert word in errors[0], errors[0]


@pytest.mark.parametrize("argv, status, words", [
    (["--time", "inf"], 2, ["--time"]),
    (["--spp", str(2**63)], 2, ["--spp"]),
    (["--output", "/proc/x.exr"], 2, ["--output", "/proc"]),
    (["--algorithm", "remlt", "--chains", "100000000"], 2, ["--chains"]),
])
def test_real_runs_refuse_bad_options_with_one_line(argv, status, words):
    assert_one_line_failure(run(CORNELL, "--quiet", *argv), status, *words)


@pytest.mark.parametrize("content", [b"", b"BLENDER-v500 not really", b"\x00" * 4096])
def test_a_file_that_is_not_a_blend_is_refused(tmp_path, content):
    bad = tmp_path / "bad.blend"
    bad.write_bytes(content)
    assert_one_line_failure(run(bad, "--spp", 1, "--quiet"), 2, "cannot open")


def test_a_scene_path_that_is_a_directory_is_refused(tmp_path):
    assert_one_line_failure(run(tmp_path, "--spp", 1), 2, "no such file")


def save_cornell_with(tmp_path, change):
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    change(bpy.context.scene)
    path = tmp_path / "changed.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def add_empty_mesh(scene):
    scene.collection.objects.link(bpy.data.objects.new("Hollow", bpy.data.meshes.new("Hollow")))


def make_lamps_negative(scene):
    for ob in scene.objects:
        if ob.type == 'LIGHT':
            ob.data.energy = -50.0
    for mat in bpy.data.materials:  # and no emissive faces: nothing else lights the room
        for node in mat.node_tree.nodes:
            if node.type == 'EMISSION':
                node.inputs["Strength"].default_value = 0.0
            if node.type == 'BSDF_PRINCIPLED':
                node.inputs["Emission Strength"].default_value = 0.0


def test_a_mesh_without_vertices_renders_the_rest(tmp_path):
    blend = save_cornell_with(tmp_path, add_empty_mesh)
    exr = tmp_path / "out.exr"
    p = run(blend, "--spp", 2, "--quiet", "--output", exr)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr[-2000:]
    pixels = read_exr(str(exr))[0]
    assert np.isfinite(pixels).all() and pixels[..., :3].mean() > 0.05


@pytest.mark.parametrize("algorithm", ["pt", "remlt"])
def test_negative_lamps_are_named_and_the_black_image_is_explained(tmp_path, algorithm):
    blend = save_cornell_with(tmp_path, make_lamps_negative)
    exr = tmp_path / "out.exr"
    p = run(blend, "--algorithm", algorithm, "--spp", 2, "--quiet", "--output", exr)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr[-2000:]
    assert "negative power" in p.stderr and "has no lights" in p.stderr, p.stderr
    assert "non-finite" not in p.stdout and "inf" not in p.stdout.split("mean RGB")[-1]
    assert "RuntimeWarning" not in p.stderr
    pixels, channels, _ = read_exr(str(exr))
    assert np.isfinite(pixels).all()


def test_write_levels_png_goes_through_the_display_transform(tmp_path):
    """The same render's level images as EXR and as PNG: each PNG is the EXR through the
    scene's display transform, as the main PNG is (it was the linear values, cast to 8 bits)."""
    import bpy
    from addon.view_settings import display_view
    from tempera.image_io import openimageio
    common = ["--algorithm", "remlt", "--levels", 2, "--spp", 2, "--seed", 4, "--quiet"]
    for ext in ("exr", "png"):
        p = run(CORNELL, *common, "--write-levels", tmp_path / f"lv.{ext}")
        assert p.returncode == 0, p.stderr[-2000:]
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    view = display_view(bpy.context.scene, lambda w: None)
    oiio = openimageio()
    for k in range(2):
        linear = read_exr(str(tmp_path / f"lv_level{k}.exr"))[0]
        inp = oiio.ImageInput.open(str(tmp_path / f"lv_level{k}.png"))
        assert inp.spec().format == oiio.UINT8
        encoded = np.asarray(inp.read_image(oiio.UINT8))[..., :3]
        inp.close()
        assert np.array_equal(encoded, view.to_bytes(linear)[..., :3])
        # Negative control: the linear values cast to 8 bits are far from it.
        assert np.abs(encoded.astype(int) - (np.clip(linear[..., :3], 0, 1) * 255).astype(int)).max() > 20
