"""Cycles' render, film, light-path and view-layer settings: each one set away from what
Tempera renders must be honoured or warned about, never ignored in silence. The baseline
scene (conftest.follow_tempera) exports without a warning; each case changes one setting."""
import bpy
import pytest


def add_camera():
    ob = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(ob)
    bpy.context.scene.camera = ob


def add_light():
    ob = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", 'POINT'))
    bpy.context.scene.collection.objects.link(ob)
    return ob


CASES = {
    # Motion blur itself is honoured (blender_tests/test_motion_blur_cycles.py); its rolling
    # shutter is not.
    "rolling shutter": (lambda s: (setattr(s.render, "use_motion_blur", True),
                                   setattr(s.cycles, "rolling_shutter_type", 'TOP')), "rolling shutter"),
    "film transparent": (lambda s: setattr(s.render, "film_transparent", True), "Transparent"),
    "film exposure": (lambda s: setattr(s.cycles, "film_exposure", 2.0), "Film > Exposure"),
    "diffuse bounces": (lambda s: setattr(s.cycles, "diffuse_bounces", 1), "Diffuse 1"),
    "glossy bounces": (lambda s: setattr(s.cycles, "glossy_bounces", 2), "Glossy 2"),
    "transmission bounces": (lambda s: setattr(s.cycles, "transmission_bounces", 3), "Transmission 3"),
    "transparent bounces": (lambda s: setattr(s.cycles, "transparent_max_bounces", 1), "Transparent 1"),
    "clamp direct": (lambda s: setattr(s.cycles, "sample_clamp_direct", 5.0), "Clamp Direct"),
    "clamp indirect": (lambda s: setattr(s.cycles, "sample_clamp_indirect", 5.0), "Clamp Indirect"),
    "filter glossy": (lambda s: setattr(s.cycles, "blur_glossy", 1.0), "Filter Glossy"),
    "reflective caustics": (lambda s: setattr(s.cycles, "caustics_reflective", False), "Reflective"),
    "refractive caustics": (lambda s: setattr(s.cycles, "caustics_refractive", False), "Refractive"),
    "material override": (lambda s: setattr(s.view_layers[0], "material_override",
                                            bpy.data.materials.new("Clay")), "Material Override"),
    "view layer samples": (lambda s: setattr(s.view_layers[0], "samples", 16), "Samples override"),
    "lamp cast shadow": (lambda s: setattr(add_light().data, "use_shadow", False), "Cast Shadow"),
    "lamp shadow rays": (lambda s: setattr(add_light(), "visible_shadow", False), "Cast Shadow"),
}


def test_baseline_has_no_warnings(scene, export):
    add_camera()
    add_light()
    assert export().warnings == []


@pytest.mark.parametrize("name", list(CASES))
def test_setting_is_warned(scene, export, name):
    add_camera()
    change, expected = CASES[name]
    change(scene)
    warnings = export().warnings
    assert any(expected in w for w in warnings), (name, warnings)
