"""scene.tempera → tempera.renderer.RenderSettings, for the engine and for render.py alike.

Settings go through only where RenderSettings has a field of that name, so properties for
parts of the core still being built (the Metropolis ones) take effect as their fields land.
"""
from dataclasses import fields

# Properties whose name is also a RenderSettings field, passed through as they are.
SAME_NAME = ("seed", "threads", "max_bounces", "levels", "eps_ratio", "exchange_interval",
             "large_step_prob", "s1", "s2", "independent_level", "independent_share", "adapt_rounds",
             "target_acceptance", "metropolis_weight", "auto_split")


def scene_settings(props, frame: int = 0) -> dict:
    """The RenderSettings values that scene.tempera (`props`) asks for, as a plain dict."""
    values = {name: _plain(getattr(props, name)) for name in SAME_NAME}
    values["algorithm"] = props.algorithm.lower()
    values["combine"] = props.combine.lower()
    values["spp"] = props.samples if props.halt in {'SAMPLES', 'BOTH'} else None
    values["time"] = _plain(props.time_limit) if props.halt in {'TIME', 'BOTH'} else None
    if props.use_cycles_bounces:
        values["max_bounces"] = None  # the exporter reads Cycles' max_bounces
    values["pixel_filter"] = props.pixel_filter.lower()
    values["level_images"] = bool(getattr(props, "use_level_passes", False))
    if props.use_animated_seed:
        values["seed"] += frame
    return values


def render_settings(props, frame: int = 0, **overrides):
    """RenderSettings from scene.tempera, with `overrides` (e.g. render.py's options) on top."""
    from tempera.renderer import RenderSettings

    values = {**scene_settings(props, frame), **overrides}
    known = {f.name for f in fields(RenderSettings)}
    return RenderSettings(**{k: v for k, v in values.items() if k in known})


def _plain(value):
    # Blender stores FloatProperty as float32: 0.3 would reach the core as 0.30000001.
    return float(f"{value:.7g}") if isinstance(value, float) else value
