"""Scene, film, light-path and view-layer settings: the ones Tempera follows become
SceneData.light_paths (native/src/light_paths.h); each one it does not follow, set away from
what Tempera renders, gets a warning that names it and says what is used instead.

(Other settings Tempera honours are read where they are used: the camera, world,
resolution, max_bounces, the pixel filter, the view layer's Material Override in
materials.py, and per-object ray visibility and holdout in geometry.py; a lamp's Cast
Shadow in lights.py. blender_tests/test_render_settings_rna.py enumerates every property of
these panels and checks that each one is honoured, warned about, or listed as harmless.)
"""

# Cycles' per-type bounce limits and the LightPaths field each one fills.
BOUNCE_LIMITS = (("diffuse_bounces", "diffuse_bounces"), ("glossy_bounces", "glossy_bounces"),
                 ("transmission_bounces", "transmission_bounces"),
                 ("transparent_max_bounces", "transparent_bounces"))


def light_path_settings(scene) -> dict:
    """The _core.LightPaths fields, by name, that `scene`'s settings ask for."""
    out = {"film_transparent": bool(scene.render.film_transparent)}
    cycles = getattr(scene, "cycles", None)
    if cycles is None:
        return out
    for blender_name, field in BOUNCE_LIMITS:
        out[field] = int(getattr(cycles, blender_name))
    # Cycles clamps only positive limits; 0 is off. Clamping biases, so Tempera's default
    # (and Cycles') is off; a scene that sets it renders clamped, as Cycles would.
    out["clamp_direct"] = max(float(cycles.sample_clamp_direct), 0.0)
    out["clamp_indirect"] = max(float(cycles.sample_clamp_indirect), 0.0)
    out["exposure"] = max(float(getattr(cycles, "film_exposure", 1.0)), 0.0)
    return out


def warn_unsupported_settings(scene, view_layer, objects, log) -> None:
    """Warn for every render setting of `scene` and `view_layer`, and every lamp flag of
    `objects` (evaluated objects), that Tempera would otherwise ignore in silence."""
    render = scene.render
    # Motion blur is read by addon/export/motion.py (which warns about what it leaves out).
    if render.use_freestyle:
        log.add("Freestyle is not supported by Tempera; no lines are drawn")
    if view_layer is not None:
        _warn_view_layer(view_layer, log)
    cycles = getattr(scene, "cycles", None)
    if cycles is not None:
        _warn_light_paths(cycles, log)
    for ob in objects:
        if getattr(ob, "lightgroup", ""):
            log.add(f"object '{ob.name}': light group '{ob.lightgroup}' is not supported; "
                    f"its light goes into the combined image only")
    world = scene.world
    if world is not None and getattr(world, "lightgroup", ""):
        log.add(f"world '{world.name}': light group '{world.lightgroup}' is not supported; "
                f"its light goes into the combined image only")


def _warn_view_layer(view_layer, log) -> None:
    from ..passes import warn_unsupported_passes

    warn_unsupported_passes(view_layer, log)
    name = view_layer.name
    if getattr(view_layer, "samples", 0):
        log.add(f"view layer '{name}': its Samples override is not supported; "
                f"Tempera's sample count is used")
    if len(getattr(view_layer, "lightgroups", ())):
        log.add(f"view layer '{name}': light group passes are not supported; not written")
    if len(getattr(view_layer, "aovs", ())):
        log.add(f"view layer '{name}': shader AOV passes are not supported; not written")
    for flag, label in (("use_sky", "Environment"), ("use_solid", "Surfaces")):
        if not getattr(view_layer, flag, True):
            log.add(f"view layer '{name}': turning the {label} filter off is not supported; "
                    f"it is rendered")
    layer_collection = getattr(view_layer, "layer_collection", None)
    if layer_collection is not None:
        _warn_collections(layer_collection, name, log)


def _warn_collections(layer_collection, view_layer_name, log) -> None:
    """Holdout and Indirect Only of the view layer's collections."""
    stack = list(layer_collection.children)
    while stack:
        lc = stack.pop()
        stack.extend(lc.children)
        if lc.exclude:
            continue
        if lc.holdout:
            log.add(f"view layer '{view_layer_name}': collection '{lc.name}' Holdout is not "
                    f"supported; its objects render normally (use the objects' own Holdout)")
        if lc.indirect_only:
            log.add(f"view layer '{view_layer_name}': collection '{lc.name}' Indirect Only is "
                    f"not supported; its objects render normally")


def render_transparent(cycles) -> bool:
    return bool(cycles.id_data.render.film_transparent)


def _warn_light_paths(cycles, log) -> None:
    if cycles.blur_glossy > 0:
        log.add(f"Light Paths: Filter Glossy ({cycles.blur_glossy:g}) is not supported; "
                f"glossy paths are not blurred (unbiased)")
    for name, label in (("caustics_reflective", "Reflective"), ("caustics_refractive", "Refractive")):
        if not getattr(cycles, name):
            log.add(f"Light Paths: turning {label} Caustics off is not supported; "
                    f"caustics are rendered")
    if getattr(cycles, "film_transparent_glass", False) and render_transparent(cycles):
        log.add("Film > Transparent Glass is not supported; glass is opaque in the alpha")
    if getattr(cycles, "texture_limit_render", "OFF") != "OFF":
        log.add(f"Simplify > Texture Limit ({cycles.texture_limit_render}) is not supported; "
                f"textures render at full size")
    if getattr(cycles, "use_fast_gi", False):
        log.add("Fast GI Approximation is not supported; full global illumination is rendered")
