"""The TEMPERA RenderEngine, driven as Blender drives it: bpy.ops.render.render.

Blender resolves RNA functions before Python attributes, so test_break and update_result
cannot be wrapped on the class; the engine calls them through _test_break and _display,
which these tests wrap to simulate Esc and to record every refresh of the image.
"""
import subprocess
import sys
import time
from dataclasses import dataclass, make_dataclass
from pathlib import Path

import bpy
import numpy as np
import pytest

import addon
from addon.engine import TemperaRenderEngine
from addon.settings import render_settings
from addon.status import status_line
from tempera.image_io import openimageio, read_exr

ROOT = Path(__file__).resolve().parents[1]
CORNELL = ROOT / "scenes" / "cornell_area.blend"


@pytest.fixture(scope="module", autouse=True)
def registered():
    addon.register()
    yield
    addon.unregister()


def open_cornell(percentage=100, **tempera):
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    scene = bpy.context.scene
    scene.render.engine = "TEMPERA"
    scene.render.resolution_percentage = percentage
    for key, value in tempera.items():
        setattr(scene.tempera, key, value)
    return scene


def exr_output(scene, path):
    scene.render.filepath = str(path)
    scene.render.use_file_extension = False
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"


@dataclass
class Refresh:
    seconds: float       # since the render was started
    layer: str
    pixels: np.ndarray   # (H, W, 4), as the RenderResult holds it (row 0 at the bottom)


class Refreshes(list):
    """Every image the engine hands Blender, in order; the last one of a render is its final."""

    def __init__(self):
        super().__init__()
        self.start = time.perf_counter()

    def restart(self):
        self.start = time.perf_counter()


def slowdown(cpu: float = 0.05) -> float:
    """How many wall seconds a CPU second of this thread takes now: 1 on an idle machine,
    about the run-queue length on a loaded one. Wall-clock bounds are multiplied by it, so
    that they keep their meaning (and their power) idle and do not fail from load alone."""
    wall, start = time.perf_counter(), time.thread_time()
    while time.thread_time() - start < cpu:
        sum(range(1000))
    return max(1.0, (time.perf_counter() - wall) / (time.thread_time() - start))


@pytest.fixture
def refreshes(monkeypatch):
    records = Refreshes()
    original = TemperaRenderEngine._display

    def record(self, result, pixels):
        h, w = result.resolution_y, result.resolution_x
        records.append(Refresh(time.perf_counter() - records.start, result.layers[0].name,
                               pixels.reshape(h, w, 4).copy()))
        original(self, result, pixels)

    monkeypatch.setattr(TemperaRenderEngine, "_display", record)
    return records


def read_multilayer_exr(path):
    """{'Layer.Pass': (H, W, C) pixels}: Blender writes one EXR part per layer and pass."""
    oiio = openimageio()
    inp = oiio.ImageInput.open(str(path))
    parts, index = {}, 0
    try:
        while inp.seek_subimage(index, 0):
            names = inp.spec().channelnames
            parts[names[0].rsplit(".", 1)[0]] = np.asarray(inp.read_image(oiio.FLOAT))
            index += 1
    finally:
        inp.close()
    return parts


@pytest.mark.parametrize("algorithm", ["PT", "REMLT"])
def test_engine_writes_what_render_py_writes(algorithm, tmp_path, capfd):
    scene = open_cornell(samples=8, seed=3, algorithm=algorithm, levels=3)
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    exr_output(scene, tmp_path / "engine.exr")
    bpy.ops.render.render(write_still=True)
    engine = read_exr(str(tmp_path / "engine.exr"))[0]
    if algorithm == "REMLT":  # the status line has the Metropolis rates
        line = capfd.readouterr().out
        assert "mutations/s" in line and "Acceptance" in line and "Swaps" in line, line

    # No options: render.py takes the saved scene's Tempera settings.
    cli = subprocess.run([sys.executable, str(ROOT / "render.py"), str(blend), "--quiet",
                          "--output", str(tmp_path / "cli.exr")], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    pixels, _, meta = read_exr(str(tmp_path / "cli.exr"))
    assert meta["tempera:seed"] == 3 and meta["tempera:algorithm"] == algorithm.lower()
    if algorithm == "REMLT":
        assert meta["tempera:levels"] == 3
    assert np.array_equal(engine, pixels[..., :4])

    if algorithm != "PT":
        return
    # Options override the scene's settings.
    cli = subprocess.run([sys.executable, str(ROOT / "render.py"), str(blend), "--quiet",
                          "--spp", "2", "--seed", "4", "--output", str(tmp_path / "over.exr")],
                         capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    meta = read_exr(str(tmp_path / "over.exr"))[2]
    assert meta["tempera:seed"] == 4 and meta["tempera:spp"] == pytest.approx(2)


def test_image_is_refreshed_and_converges_while_rendering(refreshes):
    open_cornell(halt='TIME', time_limit=3.0)
    refreshes.restart()
    bpy.ops.render.render()
    load = slowdown()
    *during, final = refreshes
    assert len(during) >= 3, [r.seconds for r in refreshes]
    # The first comes after about 0.5 s: not before (a refresh timer, not every join), and
    # not much later, in CPU-scaled seconds.
    assert 0.4 < during[0].seconds < 1.2 * load, (during[0].seconds, load)
    errors = []
    for r in refreshes:
        assert np.isfinite(r.pixels).all()
        assert r.pixels[..., :3].mean() == pytest.approx(final.pixels[..., :3].mean(), rel=0.05)
        errors.append(np.sqrt(np.mean((r.pixels[..., :3] - final.pixels[..., :3]) ** 2)))
    assert all(a > b for a, b in zip(errors, errors[1:])), errors  # ever less noisy


@pytest.mark.parametrize("merge_seconds", [0.0, 0.6])
def test_esc_stops_within_half_a_second_and_keeps_the_partial_image(merge_seconds, tmp_path,
                                                                   monkeypatch, refreshes):
    """Esc at 1.5 s; with 0.6 s merges (a large Metropolis frame) one is in flight then."""
    import tempera.renderer
    scene = open_cornell(halt='TIME', time_limit=30.0)
    exr_output(scene, tmp_path / "partial.exr")
    image = tempera.renderer.Renderer.image

    def slow_image(self, out=None):
        time.sleep(merge_seconds)
        return image(self, out)

    pressed = []

    def test_break(self):
        if time.perf_counter() - refreshes.start > 1.5:
            pressed.append(pressed[0] if pressed else time.perf_counter())
            return True
        return False

    monkeypatch.setattr(tempera.renderer.Renderer, "image", slow_image)
    monkeypatch.setattr(TemperaRenderEngine, "_test_break", test_break)
    refreshes.restart()
    bpy.ops.render.render(write_still=True)
    stopped = time.perf_counter() - pressed[0]
    assert stopped < 0.5 * slowdown(), stopped
    assert TemperaRenderEngine.last_timings.cancelled
    partial = read_exr(str(tmp_path / "partial.exr"))[0]
    assert np.isfinite(partial).all() and partial[..., :3].mean() > 0.1
    assert np.array_equal(partial[::-1], refreshes[-1].pixels)  # the last refresh, kept


def test_every_view_layer_renders(tmp_path, refreshes):
    scene = open_cornell(percentage=50, samples=4)
    # A bright panel that only the first view layer includes.
    panel = bpy.data.collections.new("Panel")
    scene.collection.children.link(panel)
    bpy.ops.mesh.primitive_plane_add(size=0.8, location=(0, 0.5, 1.0), rotation=(1.5708, 0, 0))
    ob = bpy.context.active_object
    for c in ob.users_collection:
        c.objects.unlink(ob)
    panel.objects.link(ob)
    second = scene.view_layers.new("Second")
    second.layer_collection.children["Panel"].exclude = True
    scene.render.filepath = str(tmp_path / "layers.exr")
    scene.render.use_file_extension = False
    scene.render.image_settings.media_type = "MULTI_LAYER_IMAGE"
    bpy.ops.render.render(write_still=True)

    finals = {r.layer: r.pixels for r in refreshes}  # the last refresh per layer
    assert set(finals) == {scene.view_layers[0].name, "Second"}
    first, other = finals[scene.view_layers[0].name], finals["Second"]
    assert np.isfinite(first).all() and np.isfinite(other).all()
    assert not np.allclose(first, other)             # the panel is in one layer only
    saved = read_multilayer_exr(tmp_path / "layers.exr")
    for layer, expected in finals.items():
        assert np.array_equal(saved[f"{layer}.Combined"][::-1], expected)


def test_animation_renders_every_frame(tmp_path, refreshes):
    scene = open_cornell(percentage=25, samples=2, use_animated_seed=True)
    scene.frame_start, scene.frame_end = 1, 3
    exr_output(scene, tmp_path / "frame_####")
    scene.render.use_file_extension = True
    bpy.ops.render.render(animation=True)
    frames = [read_exr(str(tmp_path / f"frame_{i:04d}.exr"))[0] for i in (1, 2, 3)]
    assert all(np.isfinite(f).all() and f[..., :3].mean() > 0.1 for f in frames)
    # The animated seed changes the noise from frame to frame.
    assert not np.array_equal(frames[0], frames[1])
    assert not np.array_equal(frames[1], frames[2])


def test_border_render_keeps_its_region(tmp_path):
    scene = open_cornell(percentage=50, samples=4, seed=1)
    exr_output(scene, tmp_path / "full.exr")
    bpy.ops.render.render(write_still=True)
    full = read_exr(str(tmp_path / "full.exr"))[0]
    r = scene.render
    r.use_border, r.use_crop_to_border = True, True
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.25, 0.7, 0.5, 1.0
    exr_output(scene, tmp_path / "border.exr")
    bpy.ops.render.render(write_still=True)
    border = read_exr(str(tmp_path / "border.exr"))[0]
    h, w = full.shape[:2]
    x0, x1, y0, y1 = int(0.25 * w), int(0.7 * w), int(0.5 * h), h  # y counts from the bottom
    assert border.shape[:2] == (y1 - y0, x1 - x0)
    assert np.array_equal(border, full[h - y1:h - y0, x0:x1])


def test_export_warnings_reach_the_user(capfd):
    scene = open_cornell(percentage=25, samples=1)
    tree = bpy.data.materials["White"].node_tree
    toon = tree.nodes.new("ShaderNodeBsdfToon")
    tree.links.new(toon.outputs[0], tree.get_output_node('CYCLES').inputs["Surface"])
    capfd.readouterr()
    bpy.ops.render.render()
    out = capfd.readouterr()
    assert "Warning: material 'White': node 'Toon BSDF' of type ShaderNodeBsdfToon is not " \
           "supported" in out.out + out.err
    assert scene.render.engine == "TEMPERA"


def test_a_scene_that_cannot_render_fails_with_the_reason():
    scene = open_cornell(percentage=25, samples=1)
    mesh = bpy.data.meshes.new("Broken")
    mesh.from_pydata([(0, 0, 0), (1, 0, float("nan")), (0, 1, 0)], [], [(0, 1, 2)])
    scene.collection.objects.link(bpy.data.objects.new("Broken", mesh))
    with pytest.raises(RuntimeError, match="object 'Broken' has vertices that are NaN or infinite"):
        bpy.ops.render.render()


def test_a_failure_mid_render_is_reported_and_keeps_the_partial_image(monkeypatch, refreshes):
    import tempera.renderer
    open_cornell(halt='TIME', time_limit=30.0)
    original = tempera.renderer.Renderer.progress

    def failing(self):
        if self.elapsed > 0.7:
            raise RuntimeError("simulated core failure")
        return original(self)

    monkeypatch.setattr(tempera.renderer.Renderer, "progress", failing)
    refreshes.restart()
    with pytest.raises(RuntimeError, match="simulated core failure"):
        bpy.ops.render.render()
    assert time.perf_counter() - refreshes.start < 2.0 * slowdown()  # the workers stopped too
    final = refreshes[-1].pixels
    assert np.isfinite(final).all() and final[..., :3].mean() > 0.1


def test_bad_metropolis_settings_fail_with_the_reason():
    open_cornell(percentage=25, samples=1, algorithm='PSSMLT', s1=0.1, s2=0.01)
    with pytest.raises(RuntimeError, match="mutation sizes need 0 < s1 <= s2"):
        bpy.ops.render.render()


def test_register_and_unregister_twice_leaves_no_errors(capfd):
    from bl_ui.properties_output import RENDER_PT_format
    capfd.readouterr()
    addon.unregister()      # the module fixture registered it
    for _ in range(2):
        assert not hasattr(bpy.types.Scene, "tempera")
        assert "TEMPERA" not in RENDER_PT_format.COMPAT_ENGINES
        addon.register()
        assert hasattr(bpy.types.Scene, "tempera") and TemperaRenderEngine.is_registered
        assert "TEMPERA" in RENDER_PT_format.COMPAT_ENGINES
        assert "TEMPERA" in bpy.types.TEMPERA_RENDER_PT_sampling.COMPAT_ENGINES
        addon.unregister()
    assert not TemperaRenderEngine.is_registered
    addon.register()        # for the module fixture to unregister
    out = capfd.readouterr()
    assert "Error" not in out.out + out.err and "Traceback" not in out.err


def test_settings_reach_only_the_fields_render_settings_has(monkeypatch):
    scene = open_cornell(levels=6, eps_ratio=3.0, large_step_prob=0.3, halt='BOTH',
                         samples=16, time_limit=5.0, seed=2, use_animated_seed=True)
    settings = render_settings(scene.tempera, frame=5)
    assert (settings.spp, settings.time, settings.seed) == (16, 5.0, 7)
    # Metropolis settings arrive, with Blender's float32 tidied (0.3, not 0.30000001).
    assert (settings.levels, settings.eps_ratio, settings.large_step_prob) == (6, 3.0, 0.3)
    # A core without some fields (as before Metropolis landed) gets the others only.
    import tempera.renderer
    older = make_dataclass("Older", [("algorithm", str, "pt"), ("spp", object, None),
                                     ("time", object, None), ("seed", int, 0)])
    monkeypatch.setattr(tempera.renderer, "RenderSettings", older)
    assert render_settings(scene.tempera, frame=5) == older("pt", 16, 5.0, 7)


def test_status_line_shows_the_metropolis_rates_once_they_exist():
    pt = status_line({"algorithm": "pt", "elapsed": 12.0, "spp": 10.0,
                      "samples_per_second": 1.5e6}, 0.25, 40)
    assert pt == ("Path Tracing | Elapsed 00:12.0 | Remaining 00:36.0 | 10.0/40 samples | "
                  "1.50 M samples/s")
    mlt = status_line({"algorithm": "remlt", "elapsed": 3.0, "mutations_per_second": 2.5e5,
                       "acceptance": [0.45, 0.61], "swap_acceptance": [0.3], "barrier": 0.7,
                       "round_trips_per_second": 12.5, "tempered_restarts": 41,
                       "independent_level": True}, 0.5)
    assert "250.0 k mutations/s" in mlt and "Acceptance 45/61%" in mlt and "Swaps 30%" in mlt
    assert "Barrier 0.70" in mlt and "12.5 round trips/s" in mlt and "41 restarts" in mlt
    assert "Independent share" not in mlt  # no automatic split: nothing to show
    split = status_line({"algorithm": "remlt", "independent_level": True, "tempered_restarts": 3,
                         "independent_share": 0.9}, 0.5)
    assert "Independent share 90%" in split
    # A real REMLT render's statistics carry every key the line reads.
    import sys
    sys.path.append(str(Path(__file__).resolve().parents[1] / "native" / "tests"))
    import mlt_scenes as S
    from tempera.renderer import Renderer, RenderSettings
    r = Renderer(S.lit_plane(size=8), RenderSettings(algorithm="remlt", spp=8, threads=1, seed=1))
    r.run()
    line = status_line(r.stats(), 1.0)
    assert "Barrier" in line and "round trips/s" in line and "restarts" in line, line
