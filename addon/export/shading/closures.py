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
        self.groups = 0        # BSDF nodes compiled so far: each one's lobes are a group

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
        closure = handler(self, node, context)
        if node.type not in ('MIX_SHADER', 'ADD_SHADER'):
            # A BSDF node's layers (coat, sheen) cover its own lobes only.
            self.groups += 1
            closure.lobes = [replace(lobe, group=self.groups) for lobe in closure.lobes]
        return closure

    # Helpers

    def _in(self, node, key, context):
        return self.v.value(node.inputs[key], context)

    def _normal(self, node, context, key='Normal'):
        if key in node.inputs and self.v.linked(node.inputs[key], context):
            self.normals.append((f"{node.bl_label} {where(node, context)}",
                                 self._in(node, key, context)))

    def _emission(self, node, context, color_key, strength_key):
        """Colour times strength; either may vary over the surface (evaluated per hit)."""
        color, strength = self._in(node, color_key, context), self._in(node, strength_key, context)
        if isinstance(color, Reg) or isinstance(strength, Reg):
            return self.v.vmath('MULTIPLY', color, self.v.convert(strength, 'VALUE', 'RGBA'))
        return tuple(c * strength for c in color)

    def _tangent(self, node, context, name, anisotropy):
        """The Tangent input as the material's anisotropy tangent, or, unlinked, the warning
        that anisotropy (input `name`) renders isotropic."""
        if self.v.linked(node.inputs['Tangent'], context):
            self.v.tangent = self._in(node, 'Tangent', context)
        else:
            self._no_tangent(node, context, name, anisotropy)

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

    def scaled(self, closure, w, holdout_w=None):
        """The closure times w, its lobes and its emission; its holdout (a constant) times
        holdout_w if given, else times w when w is a constant."""
        lobes = []
        for lobe in closure.lobes:
            weight = self.v.math('MULTIPLY', lobe.weight, w)
            if not _is_zero(weight):
                lobes.append(replace(lobe, weight=weight))
        ew = w
        emission = closure.emission
        if emission != BLACK:
            emission = (tuple(c * ew for c in emission)
                        if not isinstance(emission, Reg) and not isinstance(ew, Reg)
                        else self.v.vop('SCALE', emission, ew))
        hw = w if holdout_w is None else holdout_w
        holdout = closure.holdout * hw if closure.holdout and not isinstance(hw, Reg) else closure.holdout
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
        self._tangent(node, context, 'Anisotropy', self._in(node, 'Anisotropy', context))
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

    def metallic(self, node, context):
        """The Metallic BSDF: F82-tinted GGX as the Principled BSDF's metal; the physical
        conductor's IOR and extinction become the F82 curve through its exact reflectance
        at 0 and 82 degrees."""
        self._normal(node, context)
        roughness = self._in(node, 'Roughness', context)
        self._tangent(node, context, 'Anisotropy', self._in(node, 'Anisotropy', context))
        if not _is_zero(self._in(node, 'Thin Film Thickness', context)):
            self.warn(f"Metallic BSDF {where(node, context)} input 'Thin Film Thickness' is not "
                      f"supported; rendered without thin film")
        if node.fresnel_type == 'F82':
            color, tint = self._in(node, 'Base Color', context), self._in(node, 'Edge Tint', context)
        else:
            ior, k = self._in(node, 'IOR', context), self._in(node, 'Extinction', context)
            if isinstance(ior, Reg) or isinstance(k, Reg):
                self.warn(f"Metallic BSDF {where(node, context)}: a linked IOR or Extinction is "
                          f"not supported; used the typed-in values")
                ior = tuple(node.inputs['IOR'].default_value)
                k = tuple(node.inputs['Extinction'].default_value)
            self.warn(f"Metallic BSDF {where(node, context)}: the Physical Conductor Fresnel is "
                      f"rendered as the F82 curve through its reflectance at 0 and 82 degrees "
                      f"(within a few percent of the exact curve between them)", harmless=False)
            color, tint = conductor_f82(ior, k)
        return Closure([Lobe('metal', color=color, tint=tint, roughness=roughness,
                             anisotropy=self._in(node, 'Anisotropy', context),
                             rotation=self._in(node, 'Rotation', context),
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

    def sheen(self, node, context):
        self._normal(node, context)
        if node.distribution != 'MICROFIBER':
            self.warn(f"Sheen BSDF {where(node, context)} uses the {node.distribution} "
                      f"distribution; rendered as Microfiber")
        return Closure([Lobe('sheen', color=self._in(node, 'Color', context),
                             roughness=self._in(node, 'Roughness', context))])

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
        if is_varying(fac) and (a.holdout or b.holdout):
            self.warn(f"Mix Shader {where(node, context)} mixes a holdout by a factor that varies "
                      f"over the surface; the holdout uses the socket's typed-in factor")
            hb = min(max(float(node.inputs['Fac'].default_value), 0.0), 1.0)
            return self.added(self.scaled(a, fa, 1.0 - hb), self.scaled(b, fb, hb))
        return self.added(self.scaled(a, fa), self.scaled(b, fb))

    def add_shader(self, node, context):
        return self.added(self.closure(node.inputs[0], context), self.closure(node.inputs[1], context))

    def principled(self, node, context):
        v, get = self.v, (lambda key: self._in(node, key, context))
        self._normal(node, context)
        for key, neutral, instead in (
                ('Subsurface Weight', 0.0, "approximated by the diffuse base (no light travels "
                                          "under the surface)"),
                ('Thin Film Thickness', 0.0, "rendered without thin film")):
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
        self._tangent(node, context, 'Anisotropic', anisotropy)
        dielectric = v.math('SUBTRACT', 1.0, metallic)
        shared = dict(roughness=roughness, anisotropy=anisotropy, rotation=rotation,
                      multiscatter=multiscatter)
        coat = get('Coat Weight')
        coat = max(coat, 0.0) if not isinstance(coat, Reg) else v.math('MAXIMUM', coat, 0.0)
        sheen = get('Sheen Weight')
        sheen = max(sheen, 0.0) if not isinstance(sheen, Reg) else v.math('MAXIMUM', sheen, 0.0)
        coat_normal = sheen_normal = None
        if v.linked(node.inputs['Coat Normal'], context):
            coat_normal = get('Coat Normal')
            # Cycles: the sheen's normal leans from the BSDF's to the coat's by the coat weight.
            normal = get('Normal') if v.linked(node.inputs['Normal'], context) else v.input('NORMAL')
            w = v.clamp01(coat)
            sheen_normal = v.mix_vec(w, normal, coat_normal)
        lobes = [
            # Cycles' order, top to bottom: sheen, coat, then the base.
            Lobe('sheen', color=get('Sheen Tint'), roughness=get('Sheen Roughness'),
                 weight=sheen, normal=sheen_normal),
            Lobe('coat', color=get('Coat Tint'), roughness=get('Coat Roughness'),
                 ior=get('Coat IOR'), weight=coat, normal=coat_normal),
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
        if (not _is_zero(coat) or not _is_zero(sheen)) and closure.emission != BLACK:
            self.warn(f"Principled BSDF {where(node, context)}: emission under a coat or sheen "
                      f"is not attenuated by it (Cycles attenuates it); rendered unattenuated")
        alpha = v.clamp01(get('Alpha'))
        if isinstance(alpha, Reg) or alpha < 1.0:
            # Cycles: a transparent closure of weight 1 - alpha, and alpha times the rest.
            # Cycles' order, top to bottom: alpha's pass-through first.
            closure = self.added(Closure([Lobe('transparent', color=(1.0, 1.0, 1.0),
                                               weight=v.math('SUBTRACT', 1.0, alpha))]),
                                 self.scaled(closure, alpha))
        return closure


def conductor_fresnel(n: float, k: float, cos: float) -> float:
    """Unpolarised reflectance of a conductor of complex IOR n + ik from air."""
    import cmath
    eta = complex(n, k)
    cos_t = cmath.sqrt(1 - (1 - cos * cos) / (eta * eta))
    rs = (cos - eta * cos_t) / (cos + eta * cos_t)
    rp = (eta * cos - cos_t) / (eta * cos + cos_t)
    return 0.5 * (abs(rs) ** 2 + abs(rp) ** 2)


def conductor_f82(ior, extinction):
    """(F0, F82 tint) per channel: the F82 model through the conductor's exact reflectance
    at normal incidence and at cos = 1/7 (82 degrees), where tint = F(1/7) / Schlick(1/7)."""
    mu = 1.0 / 7.0
    f0 = tuple(conductor_fresnel(n, k, 1.0) for n, k in zip(ior, extinction))
    f82 = tuple(conductor_fresnel(n, k, mu) for n, k in zip(ior, extinction))
    tint = tuple(min(f / (f0_ + (1 - f0_) * (1 - mu) ** 5), 1.0) for f, f0_ in zip(f82, f0))
    return f0, tint


HANDLERS = {
    'BSDF_DIFFUSE': ClosureCompiler.diffuse,
    'BSDF_GLOSSY': ClosureCompiler.glossy,
    'BSDF_METALLIC': ClosureCompiler.metallic,
    'BSDF_GLASS': ClosureCompiler.glass,
    'BSDF_REFRACTION': ClosureCompiler.refraction,
    'BSDF_TRANSLUCENT': ClosureCompiler.translucent,
    'BSDF_TRANSPARENT': ClosureCompiler.transparent,
    'SUBSURFACE_SCATTERING': ClosureCompiler.subsurface,
    'HOLDOUT': ClosureCompiler.holdout,
    'BSDF_SHEEN': ClosureCompiler.sheen,
    'BSDF_PRINCIPLED': ClosureCompiler.principled,
    'EMISSION': ClosureCompiler.emission,
    'MIX_SHADER': ClosureCompiler.mix_shader,
    'ADD_SHADER': ClosureCompiler.add_shader,
}
