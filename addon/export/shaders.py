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
    'Sheen Weight': 0.0,
    'Subsurface Weight': 0.0,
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
        """True for Multiscatter GGX; other distributions than GGX warn."""
        # At roughness 0 every microfacet distribution is the same perfect mirror.
        if node.distribution not in ('GGX', 'MULTI_GGX') and roughness > 0.0:
            self.log.add(f"{self.owner}: node '{node.name}' uses the {node.distribution} "
                         f"distribution; rendered as GGX")
        return node.distribution == 'MULTI_GGX'

    def _no_tangent(self, node, name, value):
        # The exporter has no tangents yet; Cycles too is isotropic without one.
        if value != 0.0:
            self.log.add(f"{self.owner}: node '{node.name}' input '{name}' = {value:g} needs "
                         f"surface tangents, which are not exported yet; rendered isotropic")

    def _input(self, node, name):
        return nodes.value(node.inputs[name])

    # Node handlers, one per supported node.type (see HANDLERS).

    def _bsdf_diffuse(self, node):
        # Roughness > 0 is Cycles' energy-preserving Oren-Nayar.
        return [Lobe('diffuse', color=self._input(node, 'Color'),
                     roughness=self._input(node, 'Roughness'))], BLACK

    def _bsdf_translucent(self, node):
        return [Lobe('translucent', color=self._input(node, 'Color'))], BLACK

    def _bsdf_transparent(self, node):
        return [Lobe('transparent', color=self._input(node, 'Color'))], BLACK

    def _bsdf_glossy(self, node):
        roughness = self._input(node, 'Roughness')
        multiscatter = self._distribution(node, roughness)
        self._no_tangent(node, 'Anisotropy', self._input(node, 'Anisotropy'))
        return [Lobe('glossy', color=self._input(node, 'Color'), roughness=roughness,
                     multiscatter=multiscatter)], BLACK

    def _bsdf_glass(self, node):
        roughness = self._input(node, 'Roughness')
        multiscatter = self._distribution(node, roughness)
        if self._input(node, 'Thin Film Thickness') != 0.0:
            self.log.add(f"{self.owner}: Glass BSDF '{node.name}' input 'Thin Film Thickness' "
                         f"is not supported; ignored")
        color = self._input(node, 'Color')
        return [Lobe('glass', color=color, tint=color, roughness=roughness,
                     ior=self._input(node, 'IOR'), multiscatter=multiscatter)], BLACK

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
        alpha = min(max(self._input(node, 'Alpha'), 0.0), 1.0)
        coat = max(self._input(node, 'Coat Weight'), 0.0)
        multiscatter = self._distribution(node, roughness)
        self._no_tangent(node, 'Anisotropic', self._input(node, 'Anisotropic'))
        tint = self._input(node, 'Specular Tint')
        # Cycles' order, top to bottom: alpha's pass-through, the coat, then the base, whose
        # lobes the coat scales by the light it leaves.
        lobes = [
            Lobe('transparent', color=(1.0, 1.0, 1.0), weight=1.0 - alpha),
            Lobe('coat', color=self._input(node, 'Coat Tint'), ior=self._input(node, 'Coat IOR'),
                 roughness=self._input(node, 'Coat Roughness'), weight=alpha * coat),
            Lobe('metal', color=base, roughness=roughness, tint=tint, weight=alpha * metallic,
                 multiscatter=multiscatter),
            # Cycles tints each crossing by sqrt(base), so in and out comes to base once; the
            # reflection is untinted.
            Lobe('glass', color=tuple(min(max(c, 0.0), 1.0) ** 0.5 for c in base),
                 tint=(1.0, 1.0, 1.0), roughness=roughness, ior=ior, multiscatter=multiscatter,
                 weight=alpha * (1.0 - metallic) * transmission),
            Lobe('plastic', color=base, roughness=roughness, ior=ior, tint=tint,
                 specular=2.0 * self._input(node, 'Specular IOR Level'),
                 diffuse_roughness=self._input(node, 'Diffuse Roughness'),
                 multiscatter=multiscatter,
                 weight=alpha * (1.0 - metallic) * (1.0 - transmission)),
        ]
        strength = self._input(node, 'Emission Strength')
        emission = tuple(c * strength * alpha for c in self._input(node, 'Emission Color'))
        if coat > 0.0 and strength > 0.0 and any(emission):
            self.log.add(f"{self.owner}: Principled BSDF '{node.name}': emission under a coat "
                         f"is not attenuated by it (Cycles attenuates it); rendered unattenuated")
        return [lobe for lobe in lobes if lobe.weight > 0.0], emission

    HANDLERS = {
        'BSDF_DIFFUSE': _bsdf_diffuse,
        'BSDF_GLOSSY': _bsdf_glossy,
        'BSDF_GLASS': _bsdf_glass,
        'BSDF_TRANSLUCENT': _bsdf_translucent,
        'BSDF_TRANSPARENT': _bsdf_transparent,
        'BSDF_PRINCIPLED': _bsdf_principled,
        'EMISSION': _emission,
        'BACKGROUND': _background,
        'MIX_SHADER': _mix_shader,
        'ADD_SHADER': _add_shader,
    }
