"""The scene world → a constant background radiance (Background colour × strength)."""
from . import nodes
from .shaders import BLACK, ShaderEvaluator


def export_world(world, log) -> tuple:
    if world is None:
        return BLACK
    output = nodes.active_output(world.node_tree)
    if output is None:
        # Without nodes Blender shows the world's flat colour.
        return tuple(float(c) for c in world.color[:3])
    owner = f"world '{world.name}'"
    lobes, emission = ShaderEvaluator(owner, log, emitter=True).evaluate(output.inputs['Surface'])
    if lobes:
        log.add(f"{owner}: BSDF nodes have no effect in a world; ignored")
    if nodes.source_of(output.inputs['Volume']) is not None:
        log.add(f"{owner}: volume shaders are not supported; ignored")
    return tuple(float(c) for c in emission)
