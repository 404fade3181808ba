"""Blender lamps → tempera.Light, in Blender's units (tempera.lights converts to radiance)."""
import numpy as np

from tempera import Light

from . import nodes
from .shaders import ShaderEvaluator

KINDS = {'POINT': 'point', 'SPOT': 'spot', 'SUN': 'sun', 'AREA': 'area'}


def export_light(ob, matrix: np.ndarray, log):
    """A Light for an evaluated LIGHT object placed by `matrix`, or None if it emits nothing.

    `matrix` keeps the object's scale: Cycles scales area lights with it.
    """
    lamp = ob.data
    owner = f"light '{ob.name}'"
    color = np.array(lamp.color[:3], np.float64)
    energy = lamp.energy * 2.0 ** getattr(lamp, 'exposure', 0.0)  # Blender 4.2 has no exposure
    if getattr(lamp, 'use_temperature', False):
        color *= lamp.temperature_color[:3]     # Blender's own blackbody colour
    if getattr(lamp, 'use_nodes', False) and lamp.node_tree is not None:
        color *= _node_emission(lamp.node_tree, owner, log)

    if energy == 0.0 or not color.any():
        log.add(f"{owner} has zero power; skipped")
        return None
    light = Light(
        name=ob.name,
        kind=KINDS[lamp.type],
        to_world=matrix,
        color=tuple(float(c) for c in color),
        energy=float(energy),
        normalize=bool(getattr(lamp, 'normalize', True)),
        visible_camera=bool(ob.visible_camera),
        visible_bounces=bool(ob.visible_diffuse or ob.visible_glossy or ob.visible_transmission),
        # Cycles: the lamp's Cast Shadow and the object's Shadow ray visibility.
        cast_shadow=bool(getattr(ob, 'visible_shadow', True) and getattr(lamp, 'use_shadow', True)
                         and getattr(getattr(lamp, 'cycles', None), 'cast_shadow', True)),
    )
    if lamp.type in ('POINT', 'SPOT'):
        light.radius = lamp.shadow_soft_size
        light.soft_falloff = bool(lamp.use_soft_falloff)
    if lamp.type == 'SPOT':
        light.spot_size = lamp.spot_size
        light.spot_blend = lamp.spot_blend
    elif lamp.type == 'SUN':
        light.angle = lamp.angle
    elif lamp.type == 'AREA':
        light.shape = lamp.shape
        light.size = lamp.size
        light.size_y = lamp.size_y
        light.spread = lamp.spread
        two_sizes = lamp.shape in ('RECTANGLE', 'ELLIPSE')
        if lamp.size == 0.0 or (two_sizes and lamp.size_y == 0.0):
            log.add(f"{owner} is an area light of zero size; skipped")
            return None
    return light


def _node_emission(node_tree, owner, log):
    """The factor a light's own node tree applies: the Emission colour times strength."""
    output = nodes.active_output(node_tree)
    if output is None:
        return np.ones(3)
    _, emission = ShaderEvaluator(owner, log, emitter=True).evaluate(output.inputs['Surface'])
    return np.array(emission)
