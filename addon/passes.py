"""Render passes: which ones a view layer asks for, their registration with Blender (so the
compositor's Render Layers node shows them), and filling them after a render, with the
film's alpha and the render's settings and statistics as the result's stamp metadata.

The data passes come from tempera.passes (camera rays of their own); passes Tempera cannot
make yet are warned about by name and left out.
"""
from __future__ import annotations

import numpy as np

from tempera.passes import DATA_PASSES

# view layer property -> the Blender pass it asks for (tempera.passes makes these).
DATA_PASS_FLAGS = {
    "use_pass_z": "Depth",
    "use_pass_normal": "Normal",
    "use_pass_position": "Position",
    "use_pass_uv": "UV",
    "use_pass_object_index": "IndexOB",
    "use_pass_material_index": "IndexMA",
    "use_pass_emit": "Emit",
    "use_pass_environment": "Env",
    "use_pass_diffuse_color": "DiffCol",
    "use_pass_glossy_color": "GlossCol",
    "use_pass_transmission_color": "TransCol",
}
# Cycles' view layer setting for the denoiser's guides.
DENOISING_PASSES = ("Denoising Normal", "Denoising Albedo")

# Passes a view layer may ask for that Tempera does not write (warned, left out).
LIGHT_PASS_FLAGS = {
    "use_pass_mist": "Mist", "use_pass_vector": "Vector",
    "use_pass_ambient_occlusion": "Ambient Occlusion", "use_pass_shadow": "Shadow",
    "use_pass_diffuse_direct": "Diffuse Direct", "use_pass_diffuse_indirect": "Diffuse Indirect",
    "use_pass_glossy_direct": "Glossy Direct",
    "use_pass_glossy_indirect": "Glossy Indirect",
    "use_pass_transmission_direct": "Transmission Direct",
    "use_pass_transmission_indirect": "Transmission Indirect",
    "use_pass_cryptomatte_object": "Cryptomatte Object",
    "use_pass_cryptomatte_material": "Cryptomatte Material",
    "use_pass_cryptomatte_asset": "Cryptomatte Asset",
    "use_pass_shadow_catcher": "Shadow Catcher",
    "use_pass_subsurface_direct": "Subsurface Direct",
    "use_pass_subsurface_indirect": "Subsurface Indirect",
    "use_pass_subsurface_color": "Subsurface Color",
    "use_pass_grease_pencil": "Grease Pencil",
}
CYCLES_LIGHT_PASS_FLAGS = {
    "use_pass_volume_direct": "Volume Direct", "use_pass_volume_indirect": "Volume Indirect",
    "use_pass_volume_scatter": "Volume Scatter", "use_pass_volume_transmit": "Volume Transmit",
    "use_pass_volume_majorant": "Volume Majorant",
    "use_pass_shadow_catcher": "Shadow Catcher", "pass_debug_sample_count": "Sample Count",
    "pass_render_time": "Render Time",
}
PASS_TYPES = {1: 'VALUE', 3: 'VECTOR'}


def requested_passes(view_layer) -> list:
    """The data passes the view layer asks for, in Blender's names."""
    names = [name for flag, name in DATA_PASS_FLAGS.items() if getattr(view_layer, flag, False)]
    cycles = getattr(view_layer, "cycles", None)
    if cycles is not None and getattr(cycles, "denoising_store_passes", False):
        names += DENOISING_PASSES
    return names


def unsupported_passes(view_layer) -> list:
    names = [name for flag, name in LIGHT_PASS_FLAGS.items() if getattr(view_layer, flag, False)]
    cycles = getattr(view_layer, "cycles", None)
    names += [name for flag, name in CYCLES_LIGHT_PASS_FLAGS.items()
              if cycles is not None and getattr(cycles, flag, False) and name not in names]
    return names


def warn_unsupported_passes(view_layer, log) -> None:
    missing = unsupported_passes(view_layer)
    if missing:
        log.add(f"view layer '{view_layer.name}': the {', '.join(missing)} pass"
                f"{'es are' if len(missing) > 1 else ' is'} not supported; not written")


def level_passes(scene) -> list:
    """Metropolis with Level Passes on: 'Level 0' (the sharp target) ... one per level."""
    props = getattr(scene, "tempera", None)
    if props is None or not props.use_level_passes or props.algorithm not in ('PSSMLT', 'REMLT'):
        return []
    from tempera import mlt

    from .settings import render_settings
    return [f"Level {k}" for k in range(len(mlt.ladder(render_settings(props))))]


def register_passes(engine, scene, view_layer) -> None:
    """RenderEngine.update_render_passes: the compositor's sockets for the passes written."""
    engine.register_pass(scene, view_layer, "Combined", 4, "RGBA", 'COLOR')
    for name in requested_passes(view_layer):
        channels, ids = DATA_PASSES[name]
        kind = ('COLOR' if name in ("Denoising Albedo", "Emit", "Env", "DiffCol", "GlossCol",
                                    "TransCol") else PASS_TYPES[channels])
        engine.register_pass(scene, view_layer, name, channels, ids, kind)
    for name in level_passes(scene):
        engine.register_pass(scene, view_layer, name, 3, "RGB", 'COLOR')


def add_passes(engine, view_layer) -> None:
    """Before begin_result: the passes the result must have beside Combined."""
    for name in requested_passes(view_layer):
        channels, ids = DATA_PASSES[name]
        engine.add_pass(name, channels, ids, layer=view_layer.name)
    for name in level_passes(view_layer.id_data):
        engine.add_pass(name, 3, "RGB", layer=view_layer.name)


def needs_alpha(data) -> bool:
    """Whether the film's alpha can differ from 1: a transparent film or some holdout."""
    flags = data.triangle_flags
    from tempera import _core
    return bool(data.light_paths.get("film_transparent")
                or any(getattr(m, "holdout", 0.0) > 0 for m in data.materials)
                or (flags is not None and (flags & _core.TRI_HOLDOUT).any())
                or (flags is not None and not (flags & _core.TRI_VISIBLE_CAMERA).all()))


def compute_passes(native_scene, view_layer, seed: int = 0, guides: bool = False) -> dict:
    """The requested data passes and 'Alpha' (when it can differ from 1), top row first,
    with the denoiser's guides if asked; {} when none is needed. native_scene: the render's
    NativeScene, or its SceneData (a cluster render keeps none here: one is built only when
    a pass needs it)."""
    from tempera.native_scene import NativeScene
    from tempera.passes import trace_passes

    data = getattr(native_scene, "data", native_scene)
    names = requested_passes(view_layer) if view_layer is not None else []
    if guides:
        names = list(dict.fromkeys(names + list(DENOISING_PASSES)))
    if not names and not needs_alpha(data):
        return {}
    if not isinstance(native_scene, NativeScene):
        native_scene = NativeScene(data)
    out = trace_passes(native_scene, seed=seed)
    keep = set(names) | ({"Alpha"} if needs_alpha(data) else set())
    return {k: v for k, v in out.items() if k in keep}


def fill_result(result, passes: dict, region=None) -> None:
    """Write the passes into a RenderResult (rows bottom to top; a border render's region
    (x0, y0, x1, y1) alone) and Alpha into Combined."""
    layer = result.layers[0]
    for name, image in passes.items():
        image = image[::-1]
        if region is not None:
            x0, y0, x1, y1 = region
            image = image[y0:y1, x0:x1]
        if name == "Alpha":
            combined = layer.passes["Combined"]
            h, w = image.shape[:2]
            pixels = np.empty(h * w * 4, np.float32)
            combined.rect.foreach_get(pixels)
            pixels = pixels.reshape(h, w, 4)
            pixels[..., 3] = image[..., 0]
            combined.rect.foreach_set(pixels.reshape(-1))
            continue
        target = layer.passes.get(name)
        if target is not None:
            target.rect.foreach_set(np.ascontiguousarray(image).reshape(-1))


def stamp_metadata(engine, renderer, scene_name: str, export_seconds: float) -> None:
    """The render's settings and statistics (render.py's EXR metadata) into the final
    result's stamp data, which Blender writes into the EXR that F12 or `-f` saves. Only the
    final result's stamp reaches the file (measured in bpy 5.0: a field added to the
    begin_result one is dropped), so this runs after end_result, on engine.get_result()."""
    from tempera.metadata import render_metadata

    result = engine.get_result()
    metadata = render_metadata(renderer, renderer.stats(), scene_name, export_seconds)
    for key, value in metadata.items():
        if key != "Software":  # Blender's own field names the program that saved the file
            result.stamp_data_add_field(str(key), str(value))


def finish_result(result, renderer, view_layer, region=None, trace: bool = True) -> list:
    """After the render, before end_result: passes and alpha (unless `trace` is off: a
    cancelled render stops at once). Returns warnings for the user (a missing denoiser)."""
    warnings = []
    if not trace:
        return warnings
    scene = view_layer.id_data
    denoising = bool(getattr(getattr(scene, "tempera", None), "use_denoising", False))
    passes = compute_passes(renderer.scene, view_layer, seed=renderer.settings.seed,
                            guides=denoising)
    if denoising:
        from tempera.denoise import DenoiserMissing
        try:
            _denoise_combined(result, passes, region)
        except DenoiserMissing as error:
            warnings.append(f"{error}; the image is not denoised")
    passes = {k: v for k, v in passes.items() if k == "Alpha" or k in requested_passes(view_layer)}
    levels = renderer.level_images() if level_passes(scene) else None
    if levels is not None:
        passes.update({f"Level {k}": image for k, image in enumerate(levels)})
    fill_result(result, passes, region)
    return warnings


def _denoise_combined(result, passes: dict, region) -> None:
    """The Combined pass through Open Image Denoise, guided by the (full-frame) passes."""
    from tempera.denoise import denoise

    combined = result.layers[0].passes["Combined"]
    h, w = result.resolution_y, result.resolution_x
    pixels = np.empty(h * w * 4, np.float32)
    combined.rect.foreach_get(pixels)
    pixels = pixels.reshape(h, w, 4)
    albedo, normal = passes["Denoising Albedo"][::-1], passes["Denoising Normal"][::-1]
    if region is not None:
        x0, y0, x1, y1 = region
        albedo, normal = albedo[y0:y1, x0:x1], normal[y0:y1, x0:x1]
    pixels[..., :3] = denoise(pixels, albedo, normal)
    combined.rect.foreach_set(pixels.reshape(-1))
