"""Emitter node trees (a world's, a lamp's) → constant emission.

Only emission counts there: Emission and Background nodes, combined by Mix and Add shaders
(a Mix shader scales each side by (1 - fac) and fac). evaluate() returns (bsdfs, emission):
the BSDF nodes it met, which emit nothing (the caller says so), and the emission.
"""
from . import nodes

BLACK = (0.0, 0.0, 0.0)


def _scaled(closure, w):
    bsdfs, emission = closure
    return bsdfs, tuple(e * w for e in emission)


def _sum(a, b):
    return a[0] + b[0], tuple(x + y for x, y in zip(a[1], b[1]))


class ShaderEvaluator:
    """Evaluates one world's or light's graph; `owner` prefixes its warnings."""

    def __init__(self, owner: str, log, emitter: bool = True):
        self.owner = owner
        self.log = log

    def evaluate(self, socket):
        """The (bsdfs, emission) arriving at a shader input socket; unconnected is black."""
        source = nodes.source_of(socket)
        if source is None:
            return [], BLACK
        node = source[0]
        if node.type.startswith('BSDF_'):
            return [node.name], BLACK
        handler = self.HANDLERS.get(node.type)
        if handler is None:
            self.log.add(f"{self.owner}: node '{node.name}' of type {node.bl_idname} is not "
                         f"supported; it contributes no light")
            return [], BLACK
        nodes.warn_linked_inputs(node, self.owner, self.log)
        return handler(self, node)

    def _emission(self, node):
        strength = nodes.value(node.inputs['Strength'])
        return [], tuple(c * strength for c in nodes.value(node.inputs['Color']))

    def _mix_shader(self, node):
        fac = min(max(nodes.value(node.inputs['Fac']), 0.0), 1.0)
        return _sum(_scaled(self.evaluate(node.inputs[1]), 1.0 - fac),
                    _scaled(self.evaluate(node.inputs[2]), fac))

    def _add_shader(self, node):
        return _sum(self.evaluate(node.inputs[0]), self.evaluate(node.inputs[1]))

    HANDLERS = {
        'EMISSION': _emission,
        'BACKGROUND': _emission,
        'MIX_SHADER': _mix_shader,
        'ADD_SHADER': _add_shader,
    }
