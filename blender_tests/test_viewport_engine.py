"""The engine's viewport glue without a window: view_update and view_draw as the engine
calls them, with the gpu texture replaced by a recorder (bpy in background mode has no GPU
context, so the texture upload and draw themselves are not run here)."""
import time
from types import SimpleNamespace

import bpy
import pytest
from mathutils import Matrix

from addon import viewport_engine
from addon.engine import TemperaRenderEngine
from addon.viewport_properties import preview_settings


@pytest.fixture(scope="module", autouse=True)
def registered():
    import addon
    addon.register()
    yield
    addon.unregister()


class TextureRecorder:
    def __init__(self):
        self.images, self.draws = [], 0

    def update(self, image):
        self.images.append(image)

    def draw(self):
        self.draws += 1


def view_context(width=40, height=30):
    region = SimpleNamespace(width=width, height=height)
    rv3d = SimpleNamespace(view_perspective='PERSP', is_perspective=True, view_distance=8.0,
                           view_matrix=Matrix.Translation((0.0, 0.0, -8.0)))
    space = SimpleNamespace(lens=50.0, clip_start=0.01, clip_end=100.0, use_render_border=False)
    return SimpleNamespace(region=region, region_data=rv3d, space_data=space)


def test_the_engine_declares_its_viewport_and_previews():
    assert TemperaRenderEngine.bl_use_preview
    assert TemperaRenderEngine.bl_use_eevee_viewport    # Material Preview stays EEVEE
    for name in ("view_update", "view_draw", "__del__"):
        assert name in TemperaRenderEngine.__dict__


def test_view_update_and_view_draw_drive_a_session_to_the_texture():
    bpy.ops.wm.read_factory_settings(use_empty=False)
    scene = bpy.context.scene
    scene.tempera_viewport.samples, scene.tempera_viewport.start_divider = 2, 2
    engine = SimpleNamespace(update_stats=lambda *a: setattr(engine, "stats", a[1]))
    depsgraph = bpy.context.evaluated_depsgraph_get()
    context = view_context()
    viewport_engine.view_update(engine, context, depsgraph)
    engine._viewport_texture = texture = TextureRecorder()
    session = engine._viewport
    try:
        end = time.time() + 60
        while not (texture.images and texture.images[-1].final):
            assert time.time() < end, session.status
            viewport_engine.view_draw(engine, context, depsgraph)
            time.sleep(0.01)
        first, last = texture.images[0], texture.images[-1]
        assert (first.width, first.height) == (20, 15)       # the divided first pass
        assert (last.width, last.height) == (40, 30) and last.samples == pytest.approx(2.0)
        assert "2 samples" in engine.stats and texture.draws >= len(texture.images)
        # A settings change reaches the session through view_update and restarts it.
        scene.tempera_viewport.samples = 3
        viewport_engine.view_update(engine, context, bpy.context.evaluated_depsgraph_get())
        end = time.time() + 60
        while not (texture.images[-1].final and texture.images[-1].samples == 3.0):
            assert time.time() < end, session.status
            viewport_engine.view_draw(engine, context, depsgraph)
            time.sleep(0.01)
        assert session.latencies[-1][0] == ["settings"]
    finally:
        viewport_engine.free(engine)
    assert session.closed and session.join(10.0)


def test_the_status_shows_the_error_or_the_first_warning():
    session = SimpleNamespace(error=None, status="Tempera | PT | 3 samples", warnings=[])
    assert viewport_engine.status_text(session) == "Tempera | PT | 3 samples"
    session.warnings = ["material 'A': node X is not supported", "light 'L' has zero power"]
    assert viewport_engine.status_text(session).endswith(
        "| material 'A': node X is not supported (+1 more in the console)")
    session.error = "the scene camera 'Empty' is a empty object, not a camera"
    assert viewport_engine.status_text(session) == f"Tempera: {session.error}"


def test_previews_render_with_a_small_path_traced_budget():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.tempera.algorithm, scene.tempera.samples = 'REMLT', 512
    settings = preview_settings(scene)
    assert (settings.algorithm, settings.spp, settings.time) == ("pt", 16, None)
    scene.tempera_viewport.preview_samples = 4
    assert preview_settings(scene).spp == 4


def test_the_viewport_panel_draws_every_viewport_setting():
    from addon import ui
    from test_engine_ui import draw
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    drawn = set()
    for halt in ('SAMPLES', 'TIME', 'BOTH'):
        scene.tempera_viewport.halt = halt
        drawn.update(draw(ui.TEMPERA_RENDER_PT_viewport, SimpleNamespace(scene=scene)))
    settings = {p.identifier for p in scene.tempera_viewport.bl_rna.properties} - {"rna_type",
                                                                                 "name"}
    assert settings <= drawn, settings - drawn


def test_the_preview_panels_are_shown_now_that_tempera_renders_previews():
    from bl_ui import properties_data_light, properties_material
    from addon import ui
    assert "TEMPERA" in properties_material.MATERIAL_PT_preview.COMPAT_ENGINES
    assert "TEMPERA" in properties_data_light.DATA_PT_preview.COMPAT_ENGINES
    world = bpy.data.worlds.new("W")
    assert ui.TEMPERA_WORLD_PT_preview.poll(SimpleNamespace(world=world, engine='TEMPERA'))
    assert not ui.TEMPERA_WORLD_PT_preview.poll(SimpleNamespace(world=world, engine='CYCLES'))
