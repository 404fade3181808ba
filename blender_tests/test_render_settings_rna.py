"""Every property of Cycles' render, film, light-path and view-layer panels (enumerated
through bpy's RNA: scene.cycles, scene.render, view_layer, view_layer.cycles), set away from
its default one at a time: Tempera must honour it (what it exports or the passes it writes
change) or warn about it. The rest are listed in NO_EFFECT, each with the reason it cannot
change Tempera's image; a property Blender adds later fails the test until it is sorted.
"""
import dataclasses

import bpy
import numpy as np
import pytest

from addon.export import export_scene
from addon.frame import border_region
from addon.passes import requested_passes

PANELS = {
    "cycles": lambda scene: scene.cycles,
    "render": lambda scene: scene.render,
    "view_layer": lambda scene: scene.view_layers[0],
    "view_layer.cycles": lambda scene: scene.view_layers[0].cycles,
}

NOISE = "changes the noise (sample pattern, sample count or variance reduction), not the expected image"
VIEWPORT = "viewport or preview only; the final render does not read it"
OUTPUT = "how Blender saves, stamps or post-processes the result, for every engine"
DEVICE = "device, memory or BVH choice: the same image"
TEMPERA_OWN = "Tempera's own panel sets this (scene.tempera: samples, time, seed, threads, denoising)"
NO_VOLUMES = "Tempera renders no volumes (a volume shader is warned about)"
NO_HAIR = "Tempera renders no hair or grease pencil (the objects are warned about)"
WITH_MOTION_BLUR = ("only read with Motion Blur on, for moving objects or camera (honoured: "
                    "blender_tests/test_motion_blur_cycles.py); nothing moves in this scene")
NOT_A_SETTING = "a name, a nested struct or a UI selection, not a render setting"

# Properties that cannot change Tempera's image, each with its reason.
NO_EFFECT = {
    "cycles": {
        **dict.fromkeys(("name", "dicing_camera"), NOT_A_SETTING),
        **dict.fromkeys(("device", "shading_system", "debug_bvh_type", "debug_use_spatial_splits",
                         "debug_use_hair_bvh", "debug_use_compact_bvh", "debug_bvh_time_steps",
                         "use_auto_tile", "tile_size", "debug_use_cpu_avx2", "debug_use_cpu_sse42",
                         "debug_bvh_layout", "debug_use_cuda_adaptive_compile",
                         "debug_use_optix_debug", "debug_use_hip_adaptive_compile",
                         "debug_use_metal_adaptive_compile", "denoising_use_gpu"), DEVICE),
        **dict.fromkeys(("preview_pause", "use_preview_denoising", "preview_denoiser",
                         "preview_denoising_prefilter", "preview_denoising_quality",
                         "preview_denoising_input_passes", "preview_denoising_start_sample",
                         "preview_denoising_use_gpu", "preview_samples",
                         "preview_scrambling_distance", "use_preview_adaptive_sampling",
                         "preview_adaptive_threshold", "preview_adaptive_min_samples",
                         "volume_preview_step_rate", "preview_dicing_rate", "texture_limit"),
                        VIEWPORT),
        **dict.fromkeys(("samples", "time_limit", "seed", "use_animated_seed", "use_denoising",
                         "denoiser", "denoising_prefilter", "denoising_quality",
                         "denoising_input_passes"), TEMPERA_OWN),
        **dict.fromkeys(("use_sample_subset", "sample_offset", "sample_subset_length",
                         "sampling_pattern", "scrambling_distance", "auto_scrambling_distance",
                         "light_sampling_threshold", "use_adaptive_sampling", "adaptive_threshold",
                         "adaptive_min_samples", "direct_light_sampling_type", "use_light_tree",
                         "min_light_bounces", "min_transparent_bounces", "use_guiding",
                         "use_deterministic_guiding", "guiding_distribution_type",
                         "guiding_directional_sampling_type", "use_surface_guiding",
                         "surface_guiding_probability", "use_volume_guiding",
                         "guiding_training_samples", "volume_guiding_probability",
                         "use_guiding_direct_light", "use_guiding_mis_weights",
                         "guiding_roughness_threshold"), NOISE),
        **dict.fromkeys(("volume_bounces", "volume_step_rate", "volume_max_steps",
                         "volume_biased"), NO_VOLUMES),
        **dict.fromkeys(("dicing_rate", "max_subdivisions", "offscreen_dicing_scale"),
                        "adaptive subdivision (Cycles' experimental feature set): Tempera renders "
                        "the modifier's mesh"),
        "use_layer_samples": "only decides how a view layer's Samples override is used; the "
                             "override itself is warned about",
        "film_transparent_glass": "only read with Film > Transparent on; warned then",
        "film_transparent_roughness": "only read with Transparent Glass on, which is warned about",
        "bake_type": "baking, not rendering",
        **dict.fromkeys(("use_camera_cull", "camera_cull_margin", "use_distance_cull",
                         "distance_cull_margin"),
                        "only culls objects whose own Camera/Distance Cull is on"),
        "rolling_shutter_duration": "only read with a rolling shutter, which is warned about",
        **dict.fromkeys(("fast_gi_method", "ao_bounces", "ao_bounces_render"),
                        "only read with Fast GI on, which is warned about"),
    },
    "render": {
        **dict.fromkeys(("image_settings", "ffmpeg", "bake", "motion_blur_shutter_curve",
                         "engine"), NOT_A_SETTING),
        **dict.fromkeys(("ppm_factor", "ppm_base", "fps", "fps_base", "frame_map_old",
                         "frame_map_new", "use_crop_to_border", "use_placeholder", "use_overwrite",
                         "use_compositing", "use_sequencer", "use_file_extension", "filepath",
                         "use_stamp_time", "use_stamp_date", "use_stamp_frame",
                         "use_stamp_frame_range", "use_stamp_camera", "use_stamp_lens",
                         "use_stamp_scene", "use_stamp_note", "use_stamp_marker",
                         "use_stamp_filename", "use_stamp_sequencer_strip",
                         "use_stamp_render_time", "stamp_note_text", "use_stamp",
                         "use_stamp_labels", "metadata_input", "use_stamp_memory",
                         "use_stamp_hostname", "stamp_font_size", "stamp_foreground",
                         "stamp_background", "sequencer_gl_preview",
                         "use_sequencer_override_scene_strip", "use_single_layer",
                         "compositor_device", "compositor_precision", "compositor_denoise_device",
                         "compositor_denoise_preview_quality", "compositor_denoise_final_quality",
                         "use_lock_interface", "use_render_cache", "use_persistent_data"), OUTPUT),
        "dither_intensity": "honoured when a PNG is written (tempera.color_management), not in "
                            "the scene export",
        **dict.fromkeys(("preview_pixel_size", "use_high_quality_normals", "simplify_subdivision",
                         "simplify_child_particles", "simplify_gpencil_onplay"), VIEWPORT),
        "filter_size": "EEVEE's and Workbench's filter; Cycles (and Tempera) use Film > Pixel "
                       "Filter width, which is honoured",
        **dict.fromkeys(("threads", "threads_mode"), TEMPERA_OWN),
        **dict.fromkeys(("motion_blur_shutter", "motion_blur_position"), WITH_MOTION_BLUR),
        **dict.fromkeys(("hair_type", "hair_subdiv", "simplify_child_particles_render",
                         "simplify_gpencil", "simplify_gpencil_antialiasing",
                         "simplify_gpencil_view_fill", "simplify_gpencil_modifier",
                         "simplify_gpencil_shader_fx", "simplify_gpencil_tint",
                         "line_thickness_mode", "line_thickness"), NO_HAIR + "; lines: Freestyle, warned"),
        **dict.fromkeys(("use_simplify", "simplify_subdivision_render", "use_simplify_normals"),
                        "Blender applies Simplify to the render depsgraph that Tempera exports"),
        "simplify_volumes": NO_VOLUMES,
        "views_format": "only read with multiview on, which is warned about",
    },
    "view_layer": {
        **dict.fromkeys(("name", "eevee", "active_aov", "active_aov_index", "active_lightgroup",
                         "active_lightgroup_index", "layer_collection", "active_layer_collection",
                         "freestyle_settings", "depsgraph", "cycles"), NOT_A_SETTING),
        "pass_alpha_threshold": "EEVEE's; Tempera's data passes take the first opaque share of a "
                                "surface (docs/SUPPORTED.md)",
        **dict.fromkeys(("pass_cryptomatte_depth", "use_pass_cryptomatte_accurate"),
                        "only read with a Cryptomatte pass, which is warned about"),
        "use_ao": "EEVEE's filter; Cycles' panels do not have it",
        **dict.fromkeys(("use_strand", "use_grease_pencil"), NO_HAIR),
        "use_volumes": NO_VOLUMES,
        "use_motion_blur": "only read with the scene's Motion Blur on; nothing moves in this scene",
        "use_pass_combined": "Combined is always written",
        "use": "whether Blender renders this view layer at all (it calls the engine per layer)",
        "use_freestyle": "only read with the scene's Freestyle on, which is warned about",
    },
    "view_layer.cycles": {
        "name": NOT_A_SETTING,
        "use_denoising": TEMPERA_OWN,
    },
}


# Properties read only together with another: that one is set first, in the baseline too.
PREREQUISITES = {
    ("render", "use_border"): {("render", "border_max_x"): 0.5},
    **{("render", name): {("render", "use_border"): True} for name in
       ("border_min_x", "border_min_y", "border_max_x", "border_max_y")},
    # Read with Motion Blur on (addon/export/motion.py), which warns that it has no rolling
    # shutter.
    ("cycles", "rolling_shutter_type"): {("render", "use_motion_blur"): True},
}


def make_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", 'POINT'))
    scene.collection.objects.link(lamp)
    mesh = bpy.data.meshes.new("Plane")
    mesh.from_pydata([(-1, -1, -3), (1, -1, -3), (1, 1, -3)], [], [(0, 1, 2)])
    scene.collection.objects.link(bpy.data.objects.new("Plane", mesh))
    world = bpy.data.worlds.new("World")
    scene.world = world
    return scene


def fingerprint(scene):
    """What a property could change: the export's settings and the passes to be written."""
    data = export_scene(bpy.context.evaluated_depsgraph_get())
    cam = {f.name: np.asarray(getattr(data.camera, f.name)).tolist()
           for f in dataclasses.fields(data.camera)}
    world = data.world
    world = {f.name: repr(getattr(world, f.name)) for f in dataclasses.fields(world)}
    flags = None if data.triangle_flags is None else data.triangle_flags.tolist()
    view_layer = scene.view_layers[0]
    motion = [(name, np.asarray(current).tolist(), np.asarray(steps).tolist())
              for name, current, steps in data.object_motion]
    state = (cam, world, sorted(data.light_paths.items()), data.max_bounces, data.filter_width,
             [m.name for m in data.materials], flags, [repr(light) for light in data.lights], motion,
             requested_passes(view_layer),
             border_region(scene.render, data.camera.width, data.camera.height))
    return repr(state), list(data.warnings)


def other_value(owner, prop):
    """A value of `prop` away from its current one, or None if there is none to set."""
    current = getattr(owner, prop.identifier)
    if prop.type == 'BOOLEAN':
        return None if getattr(prop, "is_array", False) else not current
    if prop.type == 'ENUM':
        if prop.is_enum_flag:
            return None
        for item in prop.enum_items:
            if item.identifier != current:
                return item.identifier
        return None
    if prop.type in ('INT', 'FLOAT'):
        if getattr(prop, "array_length", 0):
            return None
        lo, hi = prop.hard_min, prop.hard_max
        step = 1 if prop.type == 'INT' else max(0.5 * abs(current), 0.5)
        for value in (current + step, current - step):
            if lo <= value <= hi:
                return value
        return None
    return None


def changed_value(scene, prop):
    if prop.type == 'POINTER' and prop.identifier == "material_override":
        return bpy.data.materials.new("Override")
    if prop.type == 'POINTER' and prop.identifier == "world_override":
        world = bpy.data.worlds.new("Override")
        world.color = (0.9, 0.1, 0.1)
        return world
    return None


def test_every_panel_setting_is_honoured_or_warned():
    scene = make_scene()
    baseline, base_warnings = fingerprint(scene)
    unsorted, silent, stale = [], [], []
    for panel, get in PANELS.items():
        owner = get(scene)
        listed = NO_EFFECT[panel]
        names = {p.identifier for p in owner.bl_rna.properties}
        stale += [f"{panel}.{name}" for name in listed if name not in names]
        for prop in owner.bl_rna.properties:
            name = prop.identifier
            if name == "rna_type" or (prop.is_readonly and prop.type != 'POINTER'):
                continue
            if name in listed:
                continue
            if prop.type == 'POINTER':
                value = changed_value(scene, prop)
            else:
                value = other_value(owner, prop)
            if value is None:
                unsorted.append(f"{panel}.{name} ({prop.type})")
                continue
            prerequisites = PREREQUISITES.get((panel, name), {})
            saved = {key: getattr(PANELS[key[0]](scene), key[1])
                     for key in (*prerequisites, (panel, name))}
            try:
                for (other, key), v in prerequisites.items():
                    setattr(PANELS[other](scene), key, v)
                reference = fingerprint(scene) if prerequisites else (baseline, base_warnings)
                if prerequisites and name == "border_max_x":
                    value = 0.75  # away from the prerequisite's own value
                setattr(owner, name, value)
                state, warnings = fingerprint(scene)
            finally:
                for (other, key), v in saved.items():
                    setattr(PANELS[other](scene), key, v)
            if state == reference[0] and set(warnings) <= set(reference[1]):
                silent.append(f"{panel}.{name} = {value!r}")
    assert not stale, f"NO_EFFECT lists properties bpy no longer has: {stale}"
    assert not unsorted, f"properties with no value to try; sort them into NO_EFFECT: {unsorted}"
    assert not silent, f"set away from the default, neither honoured nor warned: {silent}"


def test_the_check_catches_a_silent_setting(monkeypatch):
    """Negative control: with the Light Paths warnings gone, turning Reflective Caustics off
    would pass silently, and the test above would report it."""
    import addon.export.render_settings as rs

    scene = make_scene()
    baseline, base_warnings = fingerprint(scene)
    scene.cycles.caustics_reflective = False
    assert fingerprint(scene)[1] != base_warnings
    monkeypatch.setattr(rs, "_warn_light_paths", lambda cycles, log: None)
    state, warnings = fingerprint(scene)
    assert state == baseline and set(warnings) <= set(base_warnings)


@pytest.mark.parametrize("panel", list(PANELS))
def test_every_listed_reason_is_given(panel):
    assert all(isinstance(r, str) and len(r) > 10 for r in NO_EFFECT[panel].values())
