"""Scene, film, light-path and view-layer settings that Tempera does not follow: each one set
away from what Tempera renders gets a warning that names it and says what is used instead.

(The settings Tempera honours are read where they are used: the camera, world, resolution,
max_bounces and the pixel filter.)
"""

# Cycles' per-type bounce limits; Tempera stops every path at max_bounces alone.
BOUNCE_LIMITS = (("diffuse_bounces", "Diffuse"), ("glossy_bounces", "Glossy"),
                 ("transmission_bounces", "Transmission"),
                 ("transparent_max_bounces", "Transparent"))

def warn_unsupported_settings(scene, view_layer, objects, log) -> None:
    """Warn for every render setting of `scene` and `view_layer`, and every lamp flag of
    `objects` (evaluated objects), that Tempera would otherwise ignore in silence."""
    render = scene.render
    # Motion blur is read by addon/export/motion.py (which warns about what it leaves out).
    if render.film_transparent:
        log.add("Film > Transparent is not supported; the background is rendered, alpha is 1")
    if view_layer is not None:
        if view_layer.material_override is not None:
            log.add(f"view layer '{view_layer.name}': Material Override "
                    f"'{view_layer.material_override.name}' is not supported; objects keep "
                    f"their own materials")
        if getattr(view_layer, "samples", 0):
            log.add(f"view layer '{view_layer.name}': its Samples override is not supported; "
                    f"Tempera's sample count is used")
    cycles = getattr(scene, "cycles", None)
    if cycles is not None:
        _warn_light_paths(cycles, log)
    for ob in objects:
        _warn_object_flags(ob, log)


def _warn_light_paths(cycles, log) -> None:
    limited = [f"{label} {getattr(cycles, name)}" for name, label in BOUNCE_LIMITS
               if getattr(cycles, name) < cycles.max_bounces]
    if limited:
        log.add(f"Light Paths: per-type bounce limits ({', '.join(limited)}) are not supported; "
                f"every path stops at Max Bounces ({cycles.max_bounces}) only")
    for name, label in (("sample_clamp_direct", "Clamp Direct"),
                        ("sample_clamp_indirect", "Clamp Indirect")):
        if getattr(cycles, name) > 0:
            log.add(f"Light Paths: {label} ({getattr(cycles, name):g}) is not supported; "
                    f"Tempera renders unclamped (unbiased)")
    if cycles.blur_glossy > 0:
        log.add(f"Light Paths: Filter Glossy ({cycles.blur_glossy:g}) is not supported; "
                f"glossy paths are not blurred (unbiased)")
    for name, label in (("caustics_reflective", "Reflective"), ("caustics_refractive", "Refractive")):
        if not getattr(cycles, name):
            log.add(f"Light Paths: turning {label} Caustics off is not supported; "
                    f"caustics are rendered")
    if getattr(cycles, "film_exposure", 1.0) != 1.0:
        log.add(f"Film > Exposure ({cycles.film_exposure:g}) is not supported; exposure 1 is used")


def _warn_object_flags(ob, log) -> None:
    # Meshes' ray visibility is warned about by geometry.py, lamps' camera and bounce
    # visibility are honoured by lights.py; a lamp's shadows are not.
    if ob.type != 'LIGHT':
        return
    lamp_cycles = getattr(ob.data, "cycles", None)
    if (not getattr(ob, "visible_shadow", True) or not getattr(ob.data, "use_shadow", True)
            or not getattr(lamp_cycles, "cast_shadow", True)):
        log.add(f"light '{ob.name}': Cast Shadow / Shadow ray visibility off is not supported; "
                f"it casts shadows")
