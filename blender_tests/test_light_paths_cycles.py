"""Light Paths settings, Tempera against Cycles on the Cornell box: a Diffuse limit well
below Max Bounces, an object hidden from the camera or casting no shadow, a lamp with Cast
Shadow off, an object Holdout. Each has a negative control: the render without it differs
from Cycles' by more than the tolerance."""
from pathlib import Path

import bpy
import pytest
from tempera.renderer import Renderer, RenderSettings

from cycles_reference import assert_matches, cycles_reference, prepare, tempera_render

CORNELL = Path(__file__).resolve().parents[1] / "scenes" / "cornell_area.blend"


def test_diffuse_bounce_limit_matches_cycles():
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    scene = bpy.context.scene
    prepare(scene, 40, 40, max_bounces=12)
    scene.cycles.diffuse_bounces = 1
    ref, ref_var = cycles_reference(scene, spp=128)
    snap, data = tempera_render(scene, spp=512)
    assert data.light_paths["diffuse_bounces"] == 1
    assert_matches("diffuse bounces 1", snap, ref, ref_var)
    # Negative control: Max Bounces alone.
    data.light_paths.pop("diffuse_bounces")
    unlimited = Renderer(data, RenderSettings(spp=64, seed=3)).run().image[..., :3].mean()
    assert unlimited > 1.05 * ref[..., :3].mean()


def open_cornell(width=40):
    bpy.ops.wm.open_mainfile(filepath=str(CORNELL), load_ui=False)
    scene = bpy.context.scene
    prepare(scene, width, width, max_bounces=4)
    return scene


def hide_tall_box_from_camera(scene):
    bpy.data.objects["TallBox"].visible_camera = False


def tall_box_casts_no_shadow(scene):
    bpy.data.objects["TallBox"].visible_shadow = False


def lamp_casts_no_shadow(scene):
    bpy.data.objects["AreaLamp"].data.use_shadow = False


def tall_box_held_out(scene):
    bpy.data.objects["TallBox"].is_holdout = True


@pytest.mark.parametrize("change", [hide_tall_box_from_camera, tall_box_casts_no_shadow,
                                    lamp_casts_no_shadow, tall_box_held_out],
                         ids=lambda f: f.__name__)
def test_visibility_and_shadow_settings_match_cycles(change):
    """Each setting against Cycles; the unchanged box is the negative control (its mean
    differs from the changed one's by more than the tolerance)."""
    scene = open_cornell()
    plain = tempera_render(scene, spp=64)[0].image[..., :3].mean()
    change(scene)
    ref, ref_var = cycles_reference(scene, spp=128)
    snap, data = tempera_render(scene, spp=512)
    assert data.warnings == [] or all("Filter Glossy" not in w for w in data.warnings), data.warnings
    assert_matches(change.__name__, snap, ref, ref_var)
    assert abs(plain / ref[..., :3].mean() - 1) > 0.01
