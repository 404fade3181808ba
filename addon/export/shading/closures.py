"""Shader nodes → a sum of weighted BSDF lobes plus emission, each parameter a value.

A closure is (lobes, emission). Mix and Add shaders combine closures linearly: a Mix shader
scales each side's lobe weights and emission by (1 - fac) and fac, per hit when fac varies.
Colours stay unscaled: the weight lives in Lobe.weight. Lobes are listed top to bottom, so
the Principled BSDF's coat and sheen layers come before the lobes they cover.
"""
from dataclasses import dataclass, field, replace

from tempera import Lobe
from tempera.shading import Reg, is_varying

from .graph import source, where

GREY = (0.8, 0.8, 0.8)
BLACK = (0.0, 0.0, 0.0)


@dataclass
class Closure:
    lobes: list = field(default_factory=list)
    emission: object = BLACK
    holdout: float = 0.0    # the Holdout shader's weight (a constant; the film's alpha loses it)


def _is_zero(v):
    return not isinstance(v, Reg) and v == 0.0


class ClosureCompiler:
    """Compiles the shader nodes of one material; value inputs go through `values`."""

    def __init__(self, values):
        self.v = values
        self.normals = []      # (node description, normal value) of BSDFs with a linked Normal

    def warn(self, message, harmless=False):
        self.v.warn(message, harmless)

    def closure(self, socket, context=()):
        """The closure arriving at a shader input socket; an unconnected one is black."""
        src = source(socket, context)
        if src.node is None:
            return Closure()
        node, context = src.node, src.context
        handler = HANDLERS.get(node.type)
        if handler is None:
            self.warn(f"node {where(node, context)} of type {node.bl_idname} is not supported; "
                      f"rendered as grey diffuse")
            return Closure([Lobe('diffuse', color=GREY)])
        return handler(self, node, context)

    # Helpers

    def _in(self, node, key, context):
        return self.v.value(node.inputs[key], context)

    def _normal(self, node, context, key='Normal'):
        if key in node.inputs and self.v.linked(node.inputs[key], context):
            self.normals.append((f"{node.bl_label} {where(node, context)}",
                                 self._in(node, key, context)))

    def _emission(self, node, context, color_key, strength_key):
        color, strength = self._in(node, color_key, context), self._in(node, strength_key, context)
        for key, value in ((color_key, color), (strength_key, strength)):
            if is_varying(value):
                self.warn(f"input '{key}' of {node.bl_label} {where(node, context)} varies over "
                          f"the surface, which emission does not support yet; used the "
                          f"socket's typed-in value")
        if is_varying(color):
            color = tuple(float(c) for c in node.inputs[color_key].default_value[:3])
        if is_varying(strength):
            strength = float(node.inputs[strength_key].default_value)
        if isinstance(color, Reg) or isinstance(strength, Reg):
            return self.v.vmath('MULTIPLY', color, self.v.convert(strength, 'VALUE', 'RGBA'))
        return tuple(c * strength for c in color)

    def _no_tangent(self, node, context, name, value):
        if isinstance(value, Reg) or value != 0.0:
            self.warn(f"{node.bl_label} {where(node, context)} input '{name}' needs a tangent "
                      f"(link the Tangent input); rendered isotropic, as Cycles does without one")

    def _distribution(self, node, context, roughness):
        """Multiscatter GGX as the lobe's flag; other distributions render as GGX."""
        distribution = node.distribution
        if distribution not in ('GGX', 'MULTI_GGX') and not _is_zero(roughness):
            self.warn(f"{node.bl_label} {where(node, context)} uses the {distribution} "
                      f"distribution; rendered as GGX")
        return distribution == 'MULTI_GGX'

    def scaled(self, closure, w, emission_w=None):
        """The closure times w (its emission times emission_w, if given)."""
        lobes = []
        for lobe in closure.lobes:
            weight = self.v.math('MULTIPLY', lobe.weight, w)
            if not _is_zero(weight):
                lobes.append(replace(lobe, weight=weight))
        ew = w if emission_w is None else emission_w
        emission = closure.emission
        if emission != BLACK:
            emission = (tuple(c * ew for c in emission)
                        if not isinstance(emission, Reg) and not isinstance(ew, Reg)
                        else self.v.vop('SCALE', emission, ew))
        holdout = closure.holdout * ew if closure.holdout and not isinstance(ew, Reg) else closure.holdout
        return Closure(lobes, emission, holdout)

    def added(self, a, b):
        if a.emission == BLACK:
            emission = b.emission
        elif b.emission == BLACK:
            emission = a.emission
        elif isinstance(a.emission, Reg) or isinstance(b.emission, Reg):
            emission = self.v.vmath('ADD', a.emission, b.emission)
        else:
            emission = tuple(x + y for x, y in zip(a.emission, b.emission))
        return Closure(a.lobes + b.lobes, emission, a.holdout + b.holdout)

    # Node handlers, one per supported node.type (see HANDLERS)

    def diffuse(self, node, context):
        self._normal(node, context)
        return Closure([Lobe('diffuse', color=self._in(node, 'Color', context),
                             roughness=self._in(node, 'Roughness', context))])

    def glossy(self, node, context):
        self._normal(node, context)
        roughness = self._in(node, 'Roughness', context)
        if self.v.linked(node.inputs['Tangent'], context):
            self.v.tangent = self._in(node, 'Tangent', context)
        else:
            self._no_tangent(node, context, 'Anisotropy', self._in(node, 'Anisotropy', context))
        return Closure([Lobe('glossy', color=self._in(node, 'Color', context), roughness=roughness,
                             anisotropy=self._in(node, 'Anisotropy', context),
                             rotation=self._in(node, 'Rotation', context),
                             multiscatter=self._distribution(node, context, roughness))])

    def glass(self, node, context):
        self._normal(node, context)
        roughness = self._in(node, 'Roughness', context)
        if 'Thin Film Thickness' in node.inputs and not _is_zero(self._in(node, 'Thin Film Thickness', context)):
            self.warn(f"Glass BSDF {where(node, context)} input 'Thin Film Thickness' is not "
                      f"supported; rendered without thin film")
        # The glass lobe's tint is its reflection's: the Glass BSDF tints both by Color.
        color = self._in(node, 'Color', context)
        return Closure([Lobe('glass', color=color, tint=color, roughness=roughness,
                             ior=self._in(node, 'IOR', context),
                             multiscatter=self._distribution(node, context, roughness))])

    def refraction(self, node, context):
        self.warn(f"Refraction BSDF {where(node, context)} is rendered as a Glass BSDF "
                  f"(it adds the Fresnel reflection)")
        self._normal(node, context)
        roughness = self._in(node, 'Roughness', context)
        return Closure([Lobe('glass', color=self._in(node, 'Color', context), roughness=roughness,
                             ior=self._in(node, 'IOR', context),
                             multiscatter=self._distribution(node, context, roughness))])

    @staticmethod
    def _sqrt_color(v, color):
        if isinstance(color, Reg):
            return v.vmath('SQRT', v.clamp01_vec(color))
        return tuple(min(max(c, 0.0), 1.0) ** 0.5 for c in color)

    def translucent(self, node, context):
        self._normal(node, context)
        return Closure([Lobe('translucent', color=self._in(node, 'Color', context))])

    def transparent(self, node, context):
        return Closure([Lobe('transparent', color=self._in(node, 'Color', context))])

    def subsurface(self, node, context):
        self.warn(f"Subsurface Scattering {where(node, context)} is approximated by a diffuse "
                  f"BSDF of its colour (no light travels under the surface)")
        self._normal(node, context)
        return Closure([Lobe('diffuse', color=self._in(node, 'Color', context))])

    def holdout(self, node, context):
        # Black, and seen from the camera it cuts its weight out of the film's alpha.
        return Closure(holdout=1.0)

    def emission(self, node, context):
        return Closure([], self._emission(node, context, 'Color', 'Strength'))

    def mix_shader(self, node, context):
        fac = self.v.clamp01(self._in(node, 'Fac', context))
        a = self.closure(node.inputs[1], context)
        b = self.closure(node.inputs[2], context)
        fa, fb = self.v.math('SUBTRACT', 1.0, fac), fac
        ea, eb = fa, fb
        if is_varying(fac) and (a.emission != BLACK or b.emission != BLACK
                                or a.holdout or b.holdout):
            self.warn(f"Mix Shader {where(node, context)} mixes emission or holdout by a factor "
                      f"that varies over the surface; they use the socket's typed-in factor")
            eb = min(max(float(node.inputs['Fac'].default_value), 0.0), 1.0)
            ea = 1.0 - eb
        return self.added(self.scaled(a, fa, ea), self.scaled(b, fb, eb))

    def add_shader(self, node, context):
        return self.added(self.closure(node.inputs[0], context), self.closure(node.inputs[1], context))

    def principled(self, node, context):
        v, get = self.v, (lambda key: self._in(node, key, context))
        self._normal(node, context)
        if v.linked(node.inputs['Coat Normal'], context):
            self.warn(f"Principled BSDF {where(node, context)} input 'Coat Normal' is not "
                      f"supported; the coat uses the BSDF's normal")
        for key, neutral, instead in (
                ('Subsurface Weight', 0.0, "approximated by the diffuse base (no light travels "
                                          "under the surface)"),
                ('Thin Film Thickness', 0.0, "rendered without thin film"),
                ('Sheen Weight', 0.0, "rendered without sheen")):
            value = get(key)
            if isinstance(value, Reg) or value != neutral:
                shown = "linked" if isinstance(value, Reg) else f"= {value:g}"
                self.warn(f"Principled BSDF {where(node, context)} input '{key}' {shown} is "
                          f"not supported; {instead}")
        base = get('Base Color')
        metallic = v.clamp01(get('Metallic'))
        transmission = v.clamp01(get('Transmission Weight'))
        roughness = get('Roughness')
        ior = get('IOR')
        multiscatter = self._distribution(node, context, roughness)
        tint = get('Specular Tint')
        anisotropy, rotation = get('Anisotropic'), get('Anisotropic Rotation')
        if v.linked(node.inputs['Tangent'], context):
            v.tangent = get('Tangent')
        else:
            self._no_tangent(node, context, 'Anisotropic', anisotropy)
        dielectric = v.math('SUBTRACT', 1.0, metallic)
        shared = dict(roughness=roughness, anisotropy=anisotropy, rotation=rotation,
                      multiscatter=multiscatter)
        coat = get('Coat Weight')
        coat = max(coat, 0.0) if not isinstance(coat, Reg) else v.math('MAXIMUM', coat, 0.0)
        lobes = [
            Lobe('coat', color=get('Coat Tint'), roughness=get('Coat Roughness'),
                 ior=get('Coat IOR'), weight=coat),
            Lobe('metal', color=base, tint=tint, weight=metallic, **shared),
            # Cycles tints each crossing by sqrt(base), so in and out come to base once; the
            # reflection is untinted.
            Lobe('glass', color=self._sqrt_color(v, base), tint=(1.0, 1.0, 1.0), ior=ior,
                 weight=v.math('MULTIPLY', dielectric, transmission), **shared),
            Lobe('plastic', color=base, ior=ior, tint=tint,
                 specular=v.math('MULTIPLY', 2.0, get('Specular IOR Level')),
                 diffuse_roughness=get('Diffuse Roughness'),
                 weight=v.math('MULTIPLY', dielectric, v.math('SUBTRACT', 1.0, transmission)),
                 **shared),
        ]
        closure = Closure([lobe for lobe in lobes if not _is_zero(lobe.weight)],
                          self._emission(node, context, 'Emission Color', 'Emission Strength'))
        if not _is_zero(coat) and closure.emission != BLACK:
            self.warn(f"Principled BSDF {where(node, context)}: emission under a coat is not "
                      f"attenuated by it (Cycles attenuates it); rendered unattenuated")
        alpha = v.clamp01(get('Alpha'))
        if isinstance(alpha, Reg) or alpha < 1.0:
            # Cycles: a transparent closure of weight 1 - alpha, and alpha times the rest.
            emission_alpha = alpha
            if is_varying(alpha) and closure.emission != BLACK:
                self.warn(f"Principled BSDF {where(node, context)}: its emission is scaled by "
                          f"an Alpha that varies over the surface; used the typed-in Alpha")
                emission_alpha = min(max(float(node.inputs['Alpha'].default_value), 0.0), 1.0)
            # Cycles' order, top to bottom: alpha's pass-through first.
            closure = self.added(Closure([Lobe('transparent', color=(1.0, 1.0, 1.0),
                                               weight=v.math('SUBTRACT', 1.0, alpha))]),
                                 self.scaled(closure, alpha, emission_alpha))
        return closure


HANDLERS = {
    'BSDF_DIFFUSE': ClosureCompiler.diffuse,
    'BSDF_GLOSSY': ClosureCompiler.glossy,
    'BSDF_GLASS': ClosureCompiler.glass,
    'BSDF_REFRACTION': ClosureCompiler.refraction,
    'BSDF_TRANSLUCENT': ClosureCompiler.translucent,
    'BSDF_TRANSPARENT': ClosureCompiler.transparent,
    'SUBSURFACE_SCATTERING': ClosureCompiler.subsurface,
    'HOLDOUT': ClosureCompiler.holdout,
    'BSDF_PRINCIPLED': ClosureCompiler.principled,
    'EMISSION': ClosureCompiler.emission,
    'MIX_SHADER': ClosureCompiler.mix_shader,
    'ADD_SHADER': ClosureCompiler.add_shader,
}
