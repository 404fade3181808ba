"""The viewport's GPU-free core with real depsgraph updates from scripted edits.

bpy runs in background mode here (no window, no GPU context), so view_update and view_draw
themselves cannot run; these tests drive the session they delegate to exactly as they do:
sync() with the viewport depsgraph that depsgraph_update_post hands over after each edit,
set_view() with a camera. Every in-place edit is checked against a full re-export of the
edited scene, so an edit that keeps stale data fails.
"""
import time

import bpy
import numpy as np
import pytest

from addon.export import export_scene
from addon.export.camera import export_camera
from addon.export.warning_log import WarningLog
from addon.viewport_image import display_pixels
from addon.viewport_properties import viewport_settings
from addon.viewport_session import ViewportSession
from addon.viewport_updates import classify
from addon.viewport_view import Placement

WAIT = 60.0     # seconds an image may take on a loaded machine


@pytest.fixture(scope="module", autouse=True)
def registered():
    import addon
    addon.register()
    yield
    addon.unregister()


@pytest.fixture
def startup():
    """Blender's startup scene (cube, lamp, camera), small."""
    bpy.ops.wm.read_factory_settings(use_empty=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    scene.tempera_viewport.samples = 4
    scene.tempera_viewport.start_divider = 4
    return scene


class Recorder:
    """Collects depsgraph.updates' verdicts after each edit, as view_update would see them."""

    def __init__(self, on_update):
        self.on_update = on_update
        bpy.app.handlers.depsgraph_update_post.append(self)

    def __call__(self, scene, depsgraph):
        self.on_update(depsgraph)

    def remove(self):
        bpy.app.handlers.depsgraph_update_post.remove(self)


def edit(change):
    change()
    bpy.context.view_layer.update()


@pytest.fixture
def session(startup):
    settings, divider = viewport_settings(startup)
    session = ViewportSession(settings, divider)
    recorder = Recorder(session.sync)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    session.sync(depsgraph)
    camera = export_camera(startup, depsgraph, WarningLog())
    session.set_view(camera, Placement(0, 0, camera.width, camera.height))
    yield session
    recorder.remove()
    session.close()
    assert session.join(10.0)


def final_image(session):
    """Every image up to the finished one of the current accumulation."""
    images, end = [], time.time() + WAIT
    while time.time() < end:
        image = session.take_image()
        if image is not None:
            images.append(image)
            if image.final:
                return images
        assert session.error is None, session.error
        time.sleep(0.002)
    raise AssertionError(f"no final image within {WAIT} s: {session.status}")


def fresh_export():
    """A full export of the scene as it is now, from the viewport depsgraph."""
    return export_scene(bpy.context.evaluated_depsgraph_get())


def assert_same_geometry(data, reference):
    """The same triangles (as world-space corner positions), normals and materials, in
    any order of objects."""
    def by_object(d):
        out = {}
        for name, t0, nt in d.objects:
            corners = d.positions[d.triangles[t0:t0 + nt]]
            key = (name, sum(1 for k in out if k[0] == name))   # instances share a name
            out[key] = (corners, d.normals[t0:t0 + nt],
                         [d.materials[i].name for i in d.material_ids[t0:t0 + nt]])
        return out
    got, want = by_object(data), by_object(reference)
    assert got.keys() == want.keys()
    for name in want:
        np.testing.assert_allclose(got[name][0], want[name][0], atol=2e-5, err_msg=name)
        np.testing.assert_allclose(got[name][1], want[name][1], atol=2e-5, err_msg=name)
        assert got[name][2] == want[name][2]


def reference_pixels(session):
    """What a fresh export of the scene renders with the session's camera and settings."""
    from tempera.renderer import Renderer
    data = fresh_export()
    data.camera = session.camera
    return display_pixels(Renderer(data, session.settings).run().image)


def test_updates_classify_each_kind_of_edit(startup):
    seen = []
    recorder = Recorder(lambda depsgraph: seen.append(classify(depsgraph)))
    try:
        cube, lamp = bpy.data.objects['Cube'], bpy.data.objects['Light']
        material = bpy.data.materials['Material']
        edit(lambda: setattr(cube, 'location', (1.0, 0.0, 0.0)))
        edit(lambda: material.node_tree.nodes['Principled BSDF'].inputs['Roughness']
             .__setattr__('default_value', 0.1))
        edit(lambda: setattr(lamp.data, 'energy', 10.0))
        edit(lambda: setattr(lamp, 'location', (0.0, 0.0, 5.0)))
        edit(lambda: cube.modifiers.new("Subdivision", 'SUBSURF'))
        edit(lambda: setattr(startup.world, 'color', (0.2, 0.3, 0.4)))
        edit(lambda: bpy.ops.mesh.primitive_uv_sphere_add())
    finally:
        recorder.remove()
    move, shade, lamp_data, lamp_move, reshape, world, add = seen
    assert (move.moved, move.reshaped, move.full) == ({'Cube'}, set(), False)
    assert shade.materials == {'Material'} and not (shade.moved or shade.reshaped or shade.full)
    assert lamp_data.lights == {'Light'} and not (lamp_data.reshaped or lamp_data.full)
    assert lamp_move.lights == {'Light'} and not lamp_move.moved
    assert reshape.reshaped == {'Cube'} and not reshape.full
    assert world.world and not (world.full or world.materials)
    assert add.full and any("collection" in r for r in add.reasons)   # negative control


def test_a_move_restarts_without_a_reexport_and_matches_one(session, monkeypatch):
    from addon.viewport_scene import ViewportScene
    monkeypatch.setattr(ViewportScene, "SPLIT_MIN_TRIANGLES", 0)   # split even this cube
    first = final_image(session)
    assert first[0].width == 64 // 4 and first[0].samples == pytest.approx(1.0)  # divided pass
    assert first[-1].width == 64 and first[-1].samples == pytest.approx(4.0)
    widths = [image.width for image in first]
    assert widths == sorted(widths) and set(widths) <= {16, 32, 64}   # 1/4, 1/2, then full
    cube = bpy.data.objects['Cube']
    edit(lambda: (setattr(cube, 'location', (0.7, -0.3, 0.2)),
                  setattr(cube, 'rotation_euler', (0.3, 0.5, 0.1)),
                  setattr(cube, 'scale', (1.2, 0.8, 1.0))))
    moved = final_image(session)
    assert moved[0].generation > first[-1].generation
    kinds, _ = session.latencies[-1]
    assert kinds == ["move"]
    assert_same_geometry(session._scene.data, fresh_export())
    assert not np.array_equal(moved[-1].pixels, first[-1].pixels)
    # Rendered through the split BVH, the pixels are a fresh export's; and again after a
    # second move, which rebuilds only the moved object's part.
    splits = session._scene.splits
    assert splits > 0 and not session._scene.moving    # split, then merged when finished
    np.testing.assert_allclose(moved[-1].pixels, reference_pixels(session), atol=1e-5)
    edit(lambda: setattr(cube, 'location', (-0.4, 0.3, 0.0)))
    again = final_image(session)[-1]
    assert session._scene.splits > splits
    np.testing.assert_allclose(again.pixels, reference_pixels(session), atol=1e-5)


def test_moving_a_parent_moves_its_child_in_place(session):
    final_image(session)
    parent = bpy.data.objects.new("Handle", None)
    bpy.context.scene.collection.objects.link(parent)
    edit(lambda: setattr(bpy.data.objects['Cube'], 'parent', parent))
    final_image(session)
    edit(lambda: setattr(parent, 'location', (0.0, 0.5, 0.3)))
    final_image(session)
    assert session.latencies[-1][0] == ["move"]
    assert_same_geometry(session._scene.data, fresh_export())


def test_a_geometry_edit_splices_the_object_and_matches_a_reexport(session):
    final_image(session)
    cube = bpy.data.objects['Cube']
    edit(lambda: cube.modifiers.new("Subdivision", 'SUBSURF'))   # 12 → 48 triangles
    final_image(session)
    assert session.latencies[-1][0] == ["reshape"]
    data = session._scene.data
    assert data.num_triangles == 48
    assert_same_geometry(data, fresh_export())


def test_material_and_lamp_edits_replace_only_their_records(session):
    before = final_image(session)[-1]
    scene = session._scene
    embree = scene.embree
    material = bpy.data.materials['Material']
    edit(lambda: material.node_tree.nodes['Principled BSDF'].inputs['Base Color']
         .__setattr__('default_value', (1.0, 0.0, 0.0, 1.0)))
    red = final_image(session)[-1]
    assert session.latencies[-1][0] == ["set_materials"]
    assert scene.embree is embree       # the BVH was kept
    mean_before = before.pixels.reshape(-1, 4)[:, :3].mean(0)
    mean_red = red.pixels.reshape(-1, 4)[:, :3].mean(0)
    assert mean_red[0] - mean_red[1] > mean_before[0] - mean_before[1]   # redder
    lamp = bpy.data.lights['Light']
    edit(lambda: setattr(lamp, 'energy', 4.0 * lamp.energy))
    bright = final_image(session)[-1]
    assert session.latencies[-1][0] == ["set_lights"]
    assert scene.embree is embree
    assert bright.pixels.reshape(-1, 4)[:, :3].mean() > red.pixels.reshape(-1, 4)[:, :3].mean()
    reference = fresh_export()
    assert [m.name for m in scene.data.materials] == [m.name for m in reference.materials]
    assert scene.data.lights[0].energy == pytest.approx(reference.lights[0].energy)


def test_a_new_object_reexports_everything(session):
    final_image(session)
    edit(lambda: bpy.ops.mesh.primitive_uv_sphere_add(location=(0.0, 0.0, 2.0)))
    final_image(session)
    assert session.latencies[-1][0] == ["export"]
    assert_same_geometry(session._scene.data, fresh_export())


def test_instancers_reexport_and_plain_objects_move_in_place(startup):
    from pathlib import Path
    scenes = Path(__file__).resolve().parents[1] / "scenes"
    bpy.ops.wm.open_mainfile(filepath=str(scenes / "instances.blend"), load_ui=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = 32, 32
    scene.tempera_viewport.samples, scene.tempera_viewport.start_divider = 1, 1
    session = ViewportSession(*viewport_settings(scene))
    recorder = Recorder(session.sync)
    try:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        session.sync(depsgraph)
        camera = export_camera(scene, depsgraph, WarningLog())
        session.set_view(camera, Placement(0, 0, camera.width, camera.height))
        final_image(session)
        for name, kind in (("BoxInstance0", "export"), ("PointsInstancer", "export"),
                           ("SubdividedCube", "move"), ("SmoothSphere", "move")):
            ob = bpy.data.objects[name]
            edit(lambda: setattr(ob, 'location', ob.location + ob.location.__class__((0.05, 0, 0))))
            final_image(session)
            assert session.latencies[-1][0] == [kind], name
            assert_same_geometry(session._scene.data, fresh_export())
    finally:
        recorder.remove()
        session.close()
        assert session.join(10.0)


def test_a_view_change_restarts_and_closing_stops_at_once(session, startup):
    first = final_image(session)[-1]
    camera = session.camera
    turned = camera.to_world.copy()
    turned[:3, 3] += turned[:3, 0] * 0.5        # half a unit to the right
    from dataclasses import replace
    session.set_view(replace(camera, to_world=turned), session.placement)
    moved = final_image(session)[-1]
    assert session.latencies[-1][0] == ["view"]
    assert moved.generation > first.generation
    # The same view again is no change: nothing restarts.
    generations = session._generation
    session.set_view(replace(camera, to_world=turned), session.placement)
    time.sleep(0.05)
    assert session._generation == generations
    # Close while a long accumulation runs: the workers stop and the thread ends.
    startup.tempera_viewport.samples = 100000
    session.set_settings(*viewport_settings(startup))
    deadline = time.time() + WAIT
    while session._renderer is None or session._renderer.stats()["samples"] == 0:
        assert time.time() < deadline
        time.sleep(0.002)
    renderer = session._renderer
    start = time.perf_counter()
    session.close()
    assert time.perf_counter() - start < 0.02 * 50   # returns without joining anything
    assert session.join(10.0)
    assert renderer.wait(0.0) and renderer.stats()["cancelled"]


def test_display_pixels_flip_and_clean():
    image = np.zeros((2, 3, 4), np.float32)
    image[0, :, 0] = 1.0            # top row red
    image[1, 2, 1] = np.nan         # a NaN bottom right
    image[1, 0, 2] = np.inf
    flat = display_pixels(image).reshape(2, 3, 4)
    assert (flat[1, :, 0] == 1.0).all() and (flat[0, :, 0] == 0.0).all()   # bottom row first
    assert np.isfinite(flat).all() and (flat[..., 3] == 1.0).all()
    with pytest.raises(ValueError):
        display_pixels(np.zeros((2, 3, 3), np.float32))
