"""Tempera's panels: which stock panels it joins, and that its own draw real properties.

Headless bpy has no UI to draw into, so the panels draw into a stand-in layout that checks
every property they name exists on the data they name it for.
"""
from types import SimpleNamespace

import bpy
import pytest

import addon
from addon import ui


@pytest.fixture(scope="module", autouse=True)
def registered():
    addon.register()
    yield
    addon.unregister()


class CheckingLayout:
    """Accepts what a panel's draw() calls; prop() fails on a property that does not exist."""

    def __init__(self, drawn):
        self.drawn = drawn

    def _nested(self, *args, **kwargs):
        return CheckingLayout(self.drawn)

    row = column = split = box = _nested

    def prop(self, data, name, **kwargs):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no '{name}'"
        self.drawn.append(name)

    def label(self, **kwargs):
        pass

    def separator(self, **kwargs):
        pass

    def template_node_view(self, tree, node, socket):
        assert socket.name == "Surface"
        self.drawn.append("node view")


def draw(panel, context):
    """The names of the properties panel.draw() shows, drawn with a stand-in `self`."""
    drawn = []
    panel.draw(SimpleNamespace(layout=CheckingLayout(drawn)), context)
    return drawn


def test_stock_panels_join_and_skip_what_tempera_ignores():
    from bl_ui import properties_data_camera, properties_data_light, properties_output
    from bl_ui import properties_material, properties_render, properties_world
    joined = [properties_output.RENDER_PT_format, properties_output.RENDER_PT_output,
              properties_output.RENDER_PT_frame_range, properties_render.RENDER_PT_color_management,
              properties_data_camera.DATA_PT_lens, properties_data_camera.DATA_PT_camera,
              properties_data_light.DATA_PT_context_light, properties_world.WORLD_PT_context_world,
              properties_material.EEVEE_MATERIAL_PT_context_material]
    skipped = [properties_data_light.DATA_PT_light, properties_data_camera.DATA_PT_camera_dof,
               properties_output.RENDER_PT_stereoscopy]
    assert all("TEMPERA" in p.COMPAT_ENGINES for p in joined)
    assert not any("TEMPERA" in p.COMPAT_ENGINES for p in skipped)


def test_render_panels_draw_every_setting():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    drawn = set()
    for algorithm in ('PT', 'BDPT', 'PSSMLT', 'REMLT'):
        for halt in ('SAMPLES', 'TIME', 'BOTH'):
            scene.tempera.algorithm, scene.tempera.halt = algorithm, halt
            context = SimpleNamespace(scene=scene, engine='TEMPERA')
            for panel in (ui.TEMPERA_RENDER_PT_sampling, ui.TEMPERA_RENDER_PT_light_paths,
                          ui.TEMPERA_RENDER_PT_performance, ui.TEMPERA_RENDER_PT_metropolis):
                if panel.poll(context):
                    drawn.update(draw(panel, context))
    settings = {p.identifier for p in scene.tempera.bl_rna.properties} - {"rna_type", "name"}
    assert settings <= drawn, settings - drawn


@pytest.mark.parametrize("kind", ['POINT', 'SPOT', 'SUN', 'AREA'])
def test_light_panel_shows_only_what_the_exporter_reads(kind):
    light = bpy.data.lights.new("L", kind)
    ob = bpy.data.objects.new("L", light)
    context = SimpleNamespace(light=light, object=ob, engine='TEMPERA')
    shapes = ('SQUARE', 'RECTANGLE', 'DISK', 'ELLIPSE') if kind == 'AREA' else (None,)
    for shape in shapes:
        if shape:
            light.shape = shape
        drawn = draw(ui.TEMPERA_LIGHT_PT_light, context)
        assert {"type", "color", "energy", "exposure"} <= set(drawn)
        # Settings only Cycles or EEVEE use are not shown.
        assert not {"use_shadow", "cutoff_distance", "specular_factor"} & set(drawn)
    assert "visible_camera" in draw(ui.TEMPERA_OBJECT_PT_visibility, context)


def test_material_and_world_surface_panels_show_the_cycles_output():
    mat = bpy.data.materials.new("M")
    world = bpy.data.worlds.new("W")
    for data in (mat, world):
        if data.node_tree is None:      # Blender before 5.0 creates trees on demand
            data.use_nodes = True
    context = SimpleNamespace(material=mat, world=world, engine='TEMPERA')
    assert draw(ui.TEMPERA_MATERIAL_PT_surface, context) == ["node view"]
    assert draw(ui.TEMPERA_WORLD_PT_surface, context) == ["node view"]
