"""Shader node graphs → a sum of weighted BSDF lobes plus emission.

The same evaluator reads world and light node trees (`emitter=True`), where only emission
counts. A closure is (lobes, emission): Mix and Add shaders combine closures linearly, so a Mix
shader scales each side's lobe weights and emission by (1 - fac) and fac.
Colours stay unscaled: the mix weight lives in Lobe.weight.
"""
from dataclasses import replace

from tempera import Lobe

from . import nodes

GREY = (0.8, 0.8, 0.8)
BLACK = (0.0, 0.0, 0.0)

# Principled BSDF inputs Tempera ignores, with the value at which ignoring them is exact.
PRINCIPLED_IGNORED = {
    'Coat Weight': 0.0,
    'Sheen Weight': 0.0,
    'Subsurface Weight': 0.0,
    'Alpha': 1.0,
    'Anisotropic': 0.0,
    'Diffuse Roughness': 0.0,
    'Thin Film Thickness': 0.0,
}


def _scaled(closure, w):
    lobes, emission = closure
    return ([replace(lobe, weight=lobe.weight * w) for lobe in lobes if lobe.weight * w != 0.0],
            tuple(e * w for e in emission))


def _sum(a, b):
    return a[0] + b[0], tuple(x + y for x, y in zip(a[1], b[1]))


class ShaderEvaluator:
    """Evaluates one material's, world's or light's graph; `owner` prefixes its warnings."""

    def __init__(self, owner: str, log, emitter: bool = False):
        self.owner = owner
        self.log = log
        self.emitter = emitter

    def evaluate(self, socket):
        """The closure arriving at a shader input socket; an unconnected one is black."""
        source = nodes.source_of(socket)
        if source is None:
            return [], BLACK
        node = source[0]
        handler = self.HANDLERS.get(node.type)
        if handler is None:
            return self._unsupported(node)
        nodes.warn_linked_inputs(node, self.owner, self.log)
        return handler(self, node)

    def _unsupported(self, node):
        if self.emitter:
            self.log.add(f"{self.owner}: node '{node.name}' of type {node.bl_idname} is not "
                         f"supported; it contributes no light")
            return [], BLACK
        self.log.add(f"{self.owner}: node '{node.name}' of type {node.bl_idname} is not "
                     f"supported; rendered as grey diffuse")
        return [Lobe('diffuse', color=GREY)], BLACK

    def _distribution(self, node, roughness):
        # At roughness 0 every microfacet distribution is the same perfect mirror.
        if node.distribution != 'GGX' and roughness > 0.0:
            self.log.add(f"{self.owner}: node '{node.name}' uses the {node.distribution} "
                         f"distribution; rendered as GGX")

    def _input(self, node, name):
        return nodes.value(node.inputs[name])

    # Node handlers, one per supported node.type (see HANDLERS).

    def _bsdf_diffuse(self, node):
        roughness = self._input(node, 'Roughness')
        if roughness > 0.0:
            self.log.add(f"{self.owner}: Diffuse BSDF '{node.name}' has roughness "
                         f"{roughness:g} (Oren-Nayar); rendered as Lambert")
        return [Lobe('diffuse', color=self._input(node, 'Color'))], BLACK

    def _bsdf_glossy(self, node):
        roughness = self._input(node, 'Roughness')
        self._distribution(node, roughness)
        if self._input(node, 'Anisotropy') != 0.0:
            self.log.add(f"{self.owner}: Glossy BSDF '{node.name}' input 'Anisotropy' is "
                         f"not supported; ignored")
        return [Lobe('glossy', color=self._input(node, 'Color'), roughness=roughness)], BLACK

    def _bsdf_glass(self, node):
        roughness = self._input(node, 'Roughness')
        self._distribution(node, roughness)
        if self._input(node, 'Thin Film Thickness') != 0.0:
            self.log.add(f"{self.owner}: Glass BSDF '{node.name}' input 'Thin Film Thickness' "
                         f"is not supported; ignored")
        return [Lobe('glass', color=self._input(node, 'Color'), roughness=roughness,
                     ior=self._input(node, 'IOR'))], BLACK

    def _emission(self, node):
        strength = self._input(node, 'Strength')
        return [], tuple(c * strength for c in self._input(node, 'Color'))

    def _background(self, node):
        if not self.emitter:
            return self._unsupported(node)
        return self._emission(node)

    def _mix_shader(self, node):
        fac = min(max(self._input(node, 'Fac'), 0.0), 1.0)
        return _sum(_scaled(self.evaluate(node.inputs[1]), 1.0 - fac),
                    _scaled(self.evaluate(node.inputs[2]), fac))

    def _add_shader(self, node):
        return _sum(self.evaluate(node.inputs[0]), self.evaluate(node.inputs[1]))

    def _bsdf_principled(self, node):
        for name, neutral in PRINCIPLED_IGNORED.items():
            if name in node.inputs and self._input(node, name) != neutral:
                self.log.add(f"{self.owner}: Principled BSDF '{node.name}' input '{name}' = "
                             f"{self._input(node, name):g} is not supported; ignored")
        base = self._input(node, 'Base Color')
        metallic = min(max(self._input(node, 'Metallic'), 0.0), 1.0)
        transmission = min(max(self._input(node, 'Transmission Weight'), 0.0), 1.0)
        roughness = self._input(node, 'Roughness')
        ior = self._input(node, 'IOR')
        self._distribution(node, roughness)
        lobes = [
            Lobe('metal', color=base, roughness=roughness,
                 tint=self._input(node, 'Specular Tint'), weight=metallic),
            Lobe('glass', color=base, roughness=roughness, ior=ior,
                 weight=(1.0 - metallic) * transmission),
            Lobe('plastic', color=base, roughness=roughness, ior=ior,
                 specular=2.0 * self._input(node, 'Specular IOR Level'),
                 weight=(1.0 - metallic) * (1.0 - transmission)),
        ]
        strength = self._input(node, 'Emission Strength')
        emission = tuple(c * strength for c in self._input(node, 'Emission Color'))
        return [lobe for lobe in lobes if lobe.weight > 0.0], emission

    HANDLERS = {
        'BSDF_DIFFUSE': _bsdf_diffuse,
        'BSDF_GLOSSY': _bsdf_glossy,
        'BSDF_GLASS': _bsdf_glass,
        'BSDF_PRINCIPLED': _bsdf_principled,
        'EMISSION': _emission,
        'BACKGROUND': _background,
        'MIX_SHADER': _mix_shader,
        'ADD_SHADER': _add_shader,
    }
