"""Value nodes (converters, inputs, Bump and Normal Map) → a material's shading program.

ValueCompiler.value(socket, context, variant) is the value arriving at an input socket: a
number or RGB/vector tuple when it is a constant known here, or a tempera.shading.Reg. A
`variant` (0 centre, 1 and 2 the bump offsets) re-evaluates a height at the two offset
points: the graph under a Bump node's Height is compiled three times, as Cycles' SVM does.
"""
import math

from tempera import _core
from tempera.shading import Op, Reg

from .graph import source, where

WIDTH = {'VALUE': 1, 'INT': 1, 'BOOLEAN': 1, 'RGBA': 3, 'VECTOR': 3}
LUMINANCE = (0.2126, 0.7152, 0.0722)
TABLE_SIZE = 256         # Cycles' RAMP_TABLE_SIZE: ramps and curves are baked like this


def socket(sockets, key):
    """A socket by index, identifier or name (identifiers tell apart the Mix node's A/B)."""
    if isinstance(key, int):
        return sockets[key]
    for s in sockets:
        if s.identifier == key:
            return s
    return sockets[key]


def _m(name):
    return getattr(_core.MathOp, name)


def _default(socket):
    v = socket.default_value
    if socket.type in ('RGBA', 'VECTOR'):
        return tuple(float(c) for c in v[:3])
    if socket.type in ('VALUE', 'INT', 'BOOLEAN'):
        return float(v)
    return None


class ValueCompiler:
    """Compiles the value nodes of one material into `program`; warnings go to `log`."""

    def __init__(self, program, owner, log):
        self.p = program
        self.owner = owner
        self.log = log
        self._cache = {}
        self.tangent = None      # the anisotropy tangent, when a BSDF links one
        self.render_uv = set()   # names of the render UV maps of the meshes using it
        self.render_colors = set()  # names of their render colour attributes

    # Values and conversions

    def value(self, socket, context=(), variant=0, want=None):
        """The value at an input socket, converted to the socket's type (or `want`)."""
        want = want or socket.type
        src = source(socket, context)
        if src.node is None:
            v = _default(src.default)
            if v is None:
                return 0.0 if WIDTH.get(want, 1) == 1 else (0.0, 0.0, 0.0)
            return self.convert(v, src.default.type, want)
        outputs = self.outputs(src.node, src.context, variant)
        v = None if outputs is None else outputs.get(src.output.identifier)
        if v is None and outputs is not None:
            self.warn(f"output '{src.output.name}' of node {where(src.node, src.context)} "
                      f"({src.node.bl_label}) is not supported; used 0")
        if v is None:
            v = 0.0 if WIDTH.get(src.output.type, 1) == 1 else (0.0, 0.0, 0.0)
        return self.convert(v, src.output.type, want)

    def linked(self, socket, context=()):
        return source(socket, context).node is not None

    def convert(self, v, have, want):
        """Blender's implicit socket conversions (colour → float is luminance)."""
        hw, ww = WIDTH.get(have, 1), WIDTH.get(want, 1)
        if hw == ww:
            return v
        if ww == 3:
            return (v,) * 3 if not isinstance(v, Reg) else self.p.emit(Op.Splat, 3, v, widths=(1,))
        if have == 'RGBA':
            return self.luminance(v)
        # vector → float: the average of the components
        if not isinstance(v, Reg):
            return sum(v) / 3.0
        s = self.math('ADD', self.math('ADD', v.lane(0), v.lane(1)), v.lane(2))
        return self.math('MULTIPLY', s, 1.0 / 3.0)

    def luminance(self, c):
        if not isinstance(c, Reg):
            return sum(w * x for w, x in zip(LUMINANCE, c))
        return self.p.emit(Op.Luminance, 1, c, widths=(3,))

    def warn(self, message, harmless=False):
        self.log.add(f"{self.owner}: {message}", harmless=harmless)

    # Arithmetic helpers (constants are folded by the core; these only build instructions)

    def math(self, op, a, b=0.0, c=0.0):
        if not any(isinstance(x, Reg) for x in (a, b, c)):
            if op == 'MULTIPLY':
                return a * b
            if op == 'ADD':
                return a + b
            if op == 'SUBTRACT':
                return a - b
        return self.p.emit(Op.Math, 1, a, b, c, mode=_m(op))

    def vmath(self, op, a, b=(0.0,) * 3, c=(0.0,) * 3):
        return self.p.emit(Op.MathVec, 3, a, b, c, mode=_m(op), widths=(3, 3, 3))

    def vop(self, op, a, b=None, c=None):
        mode = getattr(_core.VectorOp, op)
        widths = {'REFRACT': (3, 3, 1), 'FACEFORWARD': (3, 3, 3), 'NORMALIZE': (3, 0, 0),
                  'SCALE': (3, 1, 0), 'LENGTH': (3, 0, 0)}.get(op, (3, 3, 0))
        width = 1 if op in ('DOT_PRODUCT', 'DISTANCE', 'LENGTH') else 3
        return self.p.emit(Op.Vector, width, a, b, c, mode=mode, widths=widths)

    def clamp01(self, x):
        if not isinstance(x, Reg):
            return min(max(x, 0.0), 1.0)
        return self.math('MINIMUM', self.math('MAXIMUM', x, 0.0), 1.0)

    def clamp01_vec(self, x):
        if not isinstance(x, Reg):
            return tuple(min(max(c, 0.0), 1.0) for c in x)
        return self.vmath('MINIMUM', self.vmath('MAXIMUM', x, (0.0,) * 3), (1.0,) * 3)

    def combine(self, x, y, z):
        if not any(isinstance(v, Reg) for v in (x, y, z)):
            return (x, y, z)
        return self.p.emit(Op.Combine, 3, x, y, z)

    def lanes(self, v):
        return tuple(v.lane(k) for k in range(3)) if isinstance(v, Reg) else tuple(v)

    def mix_vec(self, fac, a, b):
        return self.p.emit(Op.MixVec, 3, fac, a, b, widths=(1, 3, 3))

    def input(self, kind, variant=0):
        kind = getattr(_core.InputKind, kind)
        width = 1 if kind.name in ('BACKFACING', 'IS_CAMERA_RAY', 'RAY_DEPTH', 'RAY_LENGTH',
                                   'OBJECT_ALPHA', 'OBJECT_RANDOM', 'COLOR_ATTRIBUTE_ALPHA') else 3
        return self.p.emit(Op.Input, width, mode=kind, widths=(0, 0, 0), reads_point=True,
                           literal_a=variant if kind.name in self.OFFSET_INPUTS else 0)

    OFFSET_INPUTS = ('POSITION', 'UV', 'GENERATED', 'OBJECT')   # move with the bump offsets

    def pack(self, values):
        """Scalars as one block of consecutive registers (a texture's inputs)."""
        if not any(isinstance(v, Reg) for v in values):
            return self.p.const(tuple(values), len(values))
        values = list(values) + [0.0] * (-len(values) % 3)
        for v in values:
            self.p.reg(v, 1)       # store the constants first: the Combines below are then adjacent
        first = None
        for i in range(0, len(values), 3):
            r = self.p.emit(Op.Combine, 3, *values[i:i + 3])
            first = r.index if first is None else first
            assert r.index == first + i
        return Reg(first, len(values), True)

    # Nodes

    def outputs(self, node, context, variant):
        key = (tuple(g.name for g in context), node.name, variant)
        if key not in self._cache:
            handler = HANDLERS.get(node.type)
            if handler is None:
                self.warn(f"node {where(node, context)} of type {node.bl_idname} is not "
                          f"supported; its outputs are used as 0")
                self._cache[key] = None
            else:
                self._cache[key] = handler(self, node, context, variant)
        return self._cache[key]

    def _in(self, node, key, context, variant, want=None):
        return self.value(socket(node.inputs, key), context, variant, want)

    def node_value(self, node, context, variant):
        return {node.outputs[0].identifier: float(node.outputs[0].default_value)}

    def node_rgb(self, node, context, variant):
        return {node.outputs[0].identifier: tuple(float(c) for c in node.outputs[0].default_value[:3])}

    def node_math(self, node, context, variant):
        a, b, c = (self._in(node, i, context, variant) for i in range(3))
        r = self.p.emit(Op.Math, 1, a, b, c, mode=_m(node.operation))
        if node.use_clamp:
            r = self.clamp01(r)
        return {'Value': r}

    LANEWISE = {'ADD', 'SUBTRACT', 'MULTIPLY', 'DIVIDE', 'MULTIPLY_ADD', 'ABSOLUTE', 'MINIMUM',
                'MAXIMUM', 'FLOOR', 'CEIL', 'MODULO', 'WRAP', 'SNAP', 'SINE', 'COSINE',
                'TANGENT', 'POWER', 'SIGN'}

    def node_vector_math(self, node, context, variant):
        op = node.operation
        a, b, c = (self._in(node, i, context, variant) for i in range(3))
        if op in self.LANEWISE:
            return {'Vector': self.vmath(op, a, b, c)}
        if op == 'FRACTION':
            return {'Vector': self.vmath('FRACT', a)}
        if op == 'SCALE':
            return {'Vector': self.vop('SCALE', a, self._in(node, 'Scale', context, variant))}
        if op == 'REFRACT':
            return {'Vector': self.vop('REFRACT', a, b, self._in(node, 'Scale', context, variant))}
        r = self.vop(op, a, b, c)
        return {'Value': r} if r.width == 1 else {'Vector': r}

    def node_mix(self, node, context, variant):
        kind = node.data_type
        if kind == 'ROTATION':
            self.warn(f"node {where(node, context)}: rotation mixing is not supported; used A")
            return {}
        per_lane = kind == 'VECTOR' and node.factor_mode == 'NON_UNIFORM'
        fac = self._in(node, 'Factor_Vector' if per_lane else 'Factor_Float', context, variant)
        if node.clamp_factor:
            fac = self.clamp01_vec(fac) if per_lane else self.clamp01(fac)
        if kind == 'FLOAT':
            a, b = self._in(node, 'A_Float', context, variant), self._in(node, 'B_Float', context, variant)
            return {'Result_Float': self.p.emit(Op.Mix, 1, fac, a, b)}
        if kind == 'VECTOR':
            a, b = self._in(node, 'A_Vector', context, variant), self._in(node, 'B_Vector', context, variant)
            op = Op.MixVecPerLane if per_lane else Op.MixVec
            return {'Result_Vector': self.p.emit(op, 3, fac, a, b, widths=(3 if per_lane else 1, 3, 3))}
        a, b = self._in(node, 'A_Color', context, variant), self._in(node, 'B_Color', context, variant)
        r = self.blend(node.blend_type, fac, a, b)
        if node.clamp_result:
            r = self.clamp01_vec(r)
        return {'Result_Color': r}

    def blend(self, mode, fac, a, b):
        return self.p.emit(Op.Blend, 3, fac, a, b, mode=getattr(_core.BlendMode, mode), widths=(1, 3, 3))

    def node_mix_rgb(self, node, context, variant):
        fac = self.clamp01(self._in(node, 'Fac', context, variant))
        r = self.blend(node.blend_type, fac, self._in(node, 'Color1', context, variant),
                       self._in(node, 'Color2', context, variant))
        return {'Color': self.clamp01_vec(r) if node.use_clamp else r}

    def node_map_range(self, node, context, variant):
        vector = node.data_type == 'FLOAT_VECTOR'
        keys = (['Vector', 'From_Min_FLOAT3', 'From_Max_FLOAT3', 'To_Min_FLOAT3', 'To_Max_FLOAT3',
                 'Steps_FLOAT3'] if vector else
                ['Value', 'From Min', 'From Max', 'To Min', 'To Max', 'Steps'])
        ins = [self._in(node, k, context, variant) for k in keys]
        lanes = list(zip(*(self.lanes(v) for v in ins))) if vector else [ins]
        out = [self._map_range_lane(node, *lane) for lane in lanes]
        if vector:
            return {'Vector': self.combine(*out)}
        return {'Result': out[0]}

    def _map_range_lane(self, node, x, fmin, fmax, tmin, tmax, steps):
        mode = node.interpolation_type
        if mode in ('SMOOTHSTEP', 'SMOOTHERSTEP'):
            # Cycles: an inverted range smooths from the other end.
            lo, hi = self.math('MINIMUM', fmin, fmax), self.math('MAXIMUM', fmin, fmax)
            t = self.p.emit(Op.Smoothstep, 1, lo, hi, x, mode=0 if mode == 'SMOOTHSTEP' else 1)
            flipped = self.math('GREATER_THAN', fmin, fmax)
            t = self.p.emit(Op.Mix, 1, flipped, t, self.math('SUBTRACT', 1.0, t))
        else:
            t = self.math('DIVIDE', self.math('SUBTRACT', x, fmin), self.math('SUBTRACT', fmax, fmin))
            if mode == 'STEPPED':
                stepped = self.math('DIVIDE', self.math('FLOOR', self.math('MULTIPLY', t, self.math('ADD', steps, 1.0))), steps)
                t = self.math('MULTIPLY', stepped, self.math('GREATER_THAN', steps, 0.0))
        r = self.math('ADD', tmin, self.math('MULTIPLY', t, self.math('SUBTRACT', tmax, tmin)))
        if node.clamp and mode in ('LINEAR', 'STEPPED'):
            lo, hi = self.math('MINIMUM', tmin, tmax), self.math('MAXIMUM', tmin, tmax)
            r = self.math('MINIMUM', self.math('MAXIMUM', r, lo), hi)
        return r

    def node_clamp(self, node, context, variant):
        x, lo, hi = (self._in(node, k, context, variant) for k in ('Value', 'Min', 'Max'))
        if node.clamp_type == 'RANGE':
            lo, hi = self.math('MINIMUM', lo, hi), self.math('MAXIMUM', lo, hi)
        return {'Result': self.math('MINIMUM', self.math('MAXIMUM', x, lo), hi)}

    def node_color_ramp(self, node, context, variant):
        ramp = node.color_ramp
        rows = []
        for i in range(TABLE_SIZE):
            rows.extend(ramp.evaluate(i / (TABLE_SIZE - 1)))
        table = self.p.table([TABLE_SIZE, 0.0 if ramp.interpolation == 'CONSTANT' else 1.0] + rows)
        fac = self._in(node, 'Fac', context, variant)
        r = self.p.emit(Op.Ramp, 4, fac, widths=(1, 0, 0), table=table)
        return {'Color': Reg(r.index, 3, r.varying), 'Alpha': r.lane(3)}

    def node_rgb_curves(self, node, context, variant):
        mapping = node.mapping
        mapping.initialize()
        xs = [p.location[0] for curve in mapping.curves for p in curve.points]
        lo, hi = min(xs + [0.0]), max(xs + [1.0])
        rows = []
        for i in range(TABLE_SIZE):
            x = lo + (hi - lo) * i / (TABLE_SIZE - 1)
            rows.extend([mapping.evaluate(mapping.curves[k], mapping.evaluate(mapping.curves[3], x))
                         for k in range(3)] + [0.0])
        table = self.p.table([TABLE_SIZE, lo, 1.0 / (hi - lo)] + rows)
        color = self._in(node, 'Color', context, variant)
        curved = self.p.emit(Op.Curves, 3, color, widths=(3, 0, 0), table=table)
        fac = self._in(node, 'Fac', context, variant)
        return {'Color': self.mix_vec(fac, color, curved)}

    def node_separate_xyz(self, node, context, variant):
        v = self.lanes(self._in(node, 0, context, variant))
        return dict(zip(('X', 'Y', 'Z'), v))

    def node_combine_xyz(self, node, context, variant):
        return {'Vector': self.combine(*(self._in(node, k, context, variant) for k in range(3)))}

    def _color_mode(self, node):
        return getattr(node, 'mode', 'RGB')

    def node_separate_color(self, node, context, variant):
        c = self._in(node, 'Color', context, variant)
        mode = self._color_mode(node)
        if mode != 'RGB':
            c = self.p.emit(Op.ColorConvert, 3, c, widths=(3,),
                            mode=getattr(_core.ColorConvert, f"RGB_TO_{mode}"))
        names = [o.identifier for o in node.outputs][:3]
        return dict(zip(names, self.lanes(c)))

    def node_combine_color(self, node, context, variant):
        c = self.combine(*(self._in(node, k, context, variant) for k in range(3)))
        mode = self._color_mode(node)
        if mode != 'RGB':
            c = self.p.emit(Op.ColorConvert, 3, c, widths=(3,),
                            mode=getattr(_core.ColorConvert, f"{mode}_TO_RGB"))
        return {node.outputs[0].identifier: c}

    def node_invert(self, node, context, variant):
        c = self._in(node, 'Color', context, variant)
        inverted = self.vmath('SUBTRACT', (1.0,) * 3, c)
        return {'Color': self.mix_vec(self._in(node, 'Fac', context, variant), c, inverted)}

    def node_hue_sat(self, node, context, variant):
        hsv = self.combine(*(self._in(node, k, context, variant) for k in ('Hue', 'Saturation', 'Value')))
        return {'Color': self.p.emit(Op.HueSatVal, 3, hsv, self._in(node, 'Fac', context, variant),
                                     self._in(node, 'Color', context, variant), widths=(3, 1, 3))}

    def node_gamma(self, node, context, variant):
        return {'Color': self.p.emit(Op.Gamma, 3, self._in(node, 'Color', context, variant),
                                     self._in(node, 'Gamma', context, variant), widths=(3, 1))}

    def node_bright_contrast(self, node, context, variant):
        return {'Color': self.p.emit(Op.BrightContrast, 3, self._in(node, 'Color', context, variant),
                                     self._in(node, 'Bright', context, variant),
                                     self._in(node, 'Contrast', context, variant), widths=(3, 1, 1))}

    def node_rgb_to_bw(self, node, context, variant):
        return {'Val': self.luminance(self._in(node, 'Color', context, variant))}

    # Inputs

    def node_tex_coord(self, node, context, variant):
        # Unlisted outputs (Normal, Camera, Window) warn in value().
        if node.object is not None and node.outputs['Object'].is_linked:
            self.warn(f"Texture Coordinate {where(node, context)}: the Object output relative to "
                      f"object '{node.object.name}' is not supported; used the shaded object's own")
        out = {'UV': self.input('UV', variant), 'Reflection': self.input('REFLECTION')}
        # Only when linked: reading them makes the scene export them (reads_texture_coords).
        for name in ('Generated', 'Object'):
            if node.outputs[name].is_linked:
                out[name] = self.input(name.upper(), variant)
        return out

    # Procedural textures (native/src/procedural; the opcodes take the vector and one block
    # of the node's scalar inputs, the settings packed by the core's *_mode functions)

    def _texture_vector(self, node, context, variant):
        """The Vector input; unlinked, Cycles' default: the Generated coordinates."""
        self._check_texture_mapping(node, context)
        vector = socket(node.inputs, 'Vector')
        if not vector.enabled:
            return (0.0, 0.0, 0.0)             # 1D noise and Voronoi read only W
        if self.linked(vector, context):
            return self._in(node, 'Vector', context, variant)
        return self.input('GENERATED', variant)

    def _check_texture_mapping(self, node, context):
        m = getattr(node, 'texture_mapping', None)
        if m is None:
            return
        identity = (tuple(m.translation) == (0, 0, 0) and tuple(m.rotation) == (0, 0, 0)
                    and tuple(m.scale) == (1, 1, 1) and not m.use_min and not m.use_max
                    and (m.mapping_x, m.mapping_y, m.mapping_z) == ('X', 'Y', 'Z'))
        if not identity:
            self.warn(f"{node.bl_label} {where(node, context)}: its Texture Mapping panel is not "
                      f"supported; used the identity mapping (a Mapping node is)")

    def _scalars(self, node, names, context, variant):
        return self.pack([self._in(node, k, context, variant) for k in names])

    def node_tex_checker(self, node, context, variant):
        v = self._texture_vector(node, context, variant)
        fac = self.p.emit(Op.Checker, 1, v, self._in(node, 'Scale', context, variant), widths=(3, 1))
        color = self.mix_vec(fac, self._in(node, 'Color2', context, variant),
                             self._in(node, 'Color1', context, variant))
        return {'Fac': fac, 'Color': color}

    def node_tex_gradient(self, node, context, variant):
        v = self._texture_vector(node, context, variant)
        mode = getattr(_core.procedural.GradientType, node.gradient_type).value
        fac = self.p.emit(Op.Gradient, 1, v, mode=mode, widths=(3, 0, 0))
        return {'Fac': fac, 'Color': self.p.emit(Op.Splat, 3, fac, widths=(1,))}

    def node_tex_noise(self, node, context, variant):
        v = self._texture_vector(node, context, variant)
        block = self._scalars(node, ('W', 'Scale', 'Detail', 'Roughness', 'Lacunarity', 'Offset',
                                     'Gain', 'Distortion'), context, variant)
        mode = _core.noise_mode(int(node.noise_dimensions[0]),
                                getattr(_core.procedural.NoiseType, node.noise_type),
                                bool(node.normalize), node.outputs['Color'].is_linked)
        r = self.p.emit(Op.Noise, 4, v, Reg(block.index, 8, block.varying), mode=mode,
                        widths=(3, 8, 0))
        return {'Fac': r.lane(0), 'Color': Reg(r.index + 1, 3, r.varying)}

    def node_tex_voronoi(self, node, context, variant):
        v = self._texture_vector(node, context, variant)
        block = self._scalars(node, ('W', 'Scale', 'Detail', 'Roughness', 'Lacunarity',
                                     'Smoothness', 'Exponent', 'Randomness'), context, variant)
        mode = _core.voronoi_mode(int(node.voronoi_dimensions[0]),
                                  getattr(_core.procedural.VoronoiFeature, node.feature),
                                  getattr(_core.procedural.VoronoiMetric, node.distance),
                                  bool(node.normalize))
        r = self.p.emit(Op.Voronoi, 9, v, Reg(block.index, 8, block.varying), mode=mode,
                        widths=(3, 8, 0))
        return {'Distance': r.lane(0), 'Color': Reg(r.index + 1, 3, r.varying),
                'Position': Reg(r.index + 4, 3, r.varying), 'W': r.lane(7), 'Radius': r.lane(8)}

    def node_tex_wave(self, node, context, variant):
        v = self._texture_vector(node, context, variant)
        block = self._scalars(node, ('Scale', 'Distortion', 'Detail', 'Detail Scale',
                                     'Detail Roughness', 'Phase Offset'), context, variant)
        p = _core.procedural
        mode = _core.wave_mode(getattr(p.WaveType, node.wave_type),
                               getattr(p.WaveBandsDirection, node.bands_direction),
                               getattr(p.WaveRingsDirection, node.rings_direction),
                               getattr(p.WaveProfile, node.wave_profile))
        fac = self.p.emit(Op.Wave, 1, v, Reg(block.index, 6, block.varying), mode=mode,
                          widths=(3, 6, 0))
        return {'Fac': fac, 'Color': self.p.emit(Op.Splat, 3, fac, widths=(1,))}

    def node_object_info(self, node, context, variant):
        # Material Index, Pass Index and Object Index are not exported: they warn in value().
        names = {'Location': 'OBJECT_LOCATION', 'Color': 'OBJECT_COLOR', 'Alpha': 'OBJECT_ALPHA',
                 'Random': 'OBJECT_RANDOM'}
        # Only the linked outputs: reading them makes the scene export Object Info.
        return {k: self.input(v) for k, v in names.items() if node.outputs[k].is_linked}

    def node_color_attribute(self, node, context, variant):
        if node.layer_name and node.layer_name not in self.render_colors:
            self.warn(f"Color Attribute {where(node, context)} names colour attribute "
                      f"'{node.layer_name}'; only the render colour attribute is exported, used that")
        return {'Color': self.input('COLOR_ATTRIBUTE'), 'Alpha': self.input('COLOR_ATTRIBUTE_ALPHA')}

    def node_attribute(self, node, context, variant):
        """The Attribute node, for what the exporter has: the render colour attribute and the
        render UV map, by name (Cycles' Fac is the average of the colour)."""
        name = node.attribute_name
        if node.attribute_type == 'GEOMETRY' and name in self.render_colors:
            color, alpha = self.input('COLOR_ATTRIBUTE'), self.input('COLOR_ATTRIBUTE_ALPHA')
        elif node.attribute_type == 'GEOMETRY' and name in self.render_uv:
            color, alpha = self.input('UV', variant), 1.0
        else:
            self.warn(f"Attribute {where(node, context)}: {node.attribute_type.lower()} attribute "
                      f"'{name}' is not exported (only the render colour attribute and UV map "
                      f"are); used 0")
            return {'Color': (0.0,) * 3, 'Vector': (0.0,) * 3, 'Fac': 0.0, 'Alpha': 0.0}
        fac = self.math('MULTIPLY', self.math('ADD', self.math('ADD', color.lane(0), color.lane(1)),
                                              color.lane(2)), 1.0 / 3.0)
        return {'Color': color, 'Vector': color, 'Fac': fac, 'Alpha': alpha}

    def node_uv_map(self, node, context, variant):
        if node.uv_map and node.uv_map not in self.render_uv:
            self.warn(f"UV Map {where(node, context)} names UV map '{node.uv_map}'; only the "
                      f"render UV map is exported, used that")
        return {'UV': self.input('UV', variant)}

    def node_geometry(self, node, context, variant):
        out = {'Position': self.input('POSITION', variant), 'Normal': self.input('NORMAL'),
               'True Normal': self.input('TRUE_NORMAL'), 'Incoming': self.input('INCOMING'),
               'Backfacing': self.input('BACKFACING'), 'Tangent': self.input('TANGENT')}
        return out

    def node_light_path(self, node, context, variant):
        out = {'Is Camera Ray': self.input('IS_CAMERA_RAY'), 'Ray Depth': self.input('RAY_DEPTH'),
               'Ray Length': self.input('RAY_LENGTH'), 'Is Shadow Ray': 0.0,
               'Is Volume Scatter Ray': 0.0, 'Portal Depth': 0.0, 'Transparent Depth': 0.0}
        return out

    def _normal(self, node, context, variant, key='Normal'):
        if key in node.inputs and self.linked(node.inputs[key], context):
            return self._in(node, key, context, variant)
        return self.input('NORMAL')

    def node_fresnel(self, node, context, variant):
        return {'Fac': self.p.emit(Op.Fresnel, 1, self._in(node, 'IOR', context, variant),
                                   self._normal(node, context, variant), widths=(1, 3),
                                   reads_point=True)}

    def node_layer_weight(self, node, context, variant):
        r = self.p.emit(Op.LayerWeight, 2, self._in(node, 'Blend', context, variant),
                        self._normal(node, context, variant), widths=(1, 3), reads_point=True)
        return {'Fresnel': r.lane(0), 'Facing': r.lane(1)}

    INTERPOLATION = {'Linear': 0, 'Closest': 1, 'Cubic': 2, 'Smart': 3}
    EXTENSION = {'REPEAT': 0, 'EXTEND': 1, 'CLIP': 2, 'MIRROR': 3}

    def node_image_texture(self, node, context, variant):
        image = node.image
        if image is None:
            self.warn(f"Image Texture {where(node, context)} has no image; used black")
            return {'Color': (0.0, 0.0, 0.0), 'Alpha': 0.0}
        if node.projection != 'FLAT':
            self.warn(f"Image Texture {where(node, context)}: projection {node.projection} is "
                      f"not supported; used FLAT")
        from ..images import image_texture    # bpy and OpenImageIO: only when a node needs it
        texture = self.p.texture(image_texture(image, self.owner, self.log))
        if self.linked(node.inputs['Vector'], context):
            uv = self._in(node, 'Vector', context, variant)
        else:
            uv = self.input('UV', variant)
        mode = (self.INTERPOLATION[node.interpolation] | self.EXTENSION[node.extension] << 4
                | (256 if node.outputs['Alpha'].is_linked else 0))
        r = self.p.emit(Op.ImageTexture, 4, uv, mode=mode, widths=(3, 0, 0), reads_point=True,
                        table=texture)
        return {'Color': Reg(r.index, 3, True), 'Alpha': r.lane(3)}

    def node_mapping(self, node, context, variant):
        kind = node.vector_type
        v = self._in(node, 'Vector', context, variant)
        loc = self._in(node, 'Location', context, variant) if kind in ('POINT', 'TEXTURE') else (0.0,) * 3
        scale = self._in(node, 'Scale', context, variant)
        rot = self._in(node, 'Rotation', context, variant)
        if isinstance(rot, Reg):
            self.warn(f"Mapping {where(node, context)}: a linked Rotation is not supported; "
                      f"used its typed-in value")
            rot = tuple(float(c) for c in node.inputs['Rotation'].default_value)
        m = _euler_xyz(rot)
        if kind == 'TEXTURE':
            m = [list(col) for col in zip(*m)]          # the inverse of a rotation
            v = self.vmath('SUBTRACT', v, loc)
            v = self._rotate(m, v)
            return {'Vector': self.vmath('DIVIDE', v, scale)}
        if kind == 'NORMAL':
            v = self._rotate(m, self.vmath('DIVIDE', v, scale))
            return {'Vector': self.vop('NORMALIZE', v)}
        v = self._rotate(m, self.vmath('MULTIPLY', v, scale))
        return {'Vector': self.vmath('ADD', v, loc) if kind == 'POINT' else v}

    def _rotate(self, m, v):
        rows = [self.vop('DOT_PRODUCT', tuple(row), v) for row in m]
        return self.combine(*rows)

    def node_bump(self, node, context, variant):
        normal = self._normal(node, context, variant)
        height = node.inputs['Height']
        if not self.linked(height, context):
            return {'Normal': normal}
        h = self.combine(*(self.value(height, context, k) for k in range(3)))
        return {'Normal': self.bump(h, self._in(node, 'Strength', context, variant),
                                    self._in(node, 'Distance', context, variant), normal,
                                    node.invert)}

    def bump(self, heights, strength, distance, normal, invert=False):
        sd = self.p.reg(self.combine(strength, distance, 0.0), 3)
        return self.p.emit(Op.Bump, 3, heights, Reg(sd.index, 2, sd.varying), normal,
                           mode=1 if invert else 0, widths=(3, 2, 3), reads_point=True)

    def node_normal_map(self, node, context, variant):
        space = node.space
        if space in ('OBJECT', 'BLENDER_OBJECT', 'BLENDER_WORLD'):
            self.warn(f"Normal Map {where(node, context)}: space {space} is not supported; "
                      f"used {'WORLD' if space != 'OBJECT' else 'WORLD (the object transform is ignored)'}")
            space = 'WORLD'
        if space == 'TANGENT' and node.uv_map and node.uv_map not in self.render_uv:
            self.warn(f"Normal Map {where(node, context)} names UV map '{node.uv_map}'; used the "
                      f"render UV map")
        r = self.p.emit(Op.NormalMap, 3, self._in(node, 'Strength', context, variant),
                        self._in(node, 'Color', context, variant), widths=(1, 3),
                        mode=getattr(_core.NormalSpace, space), reads_point=True)
        return {'Normal': r}


def _euler_xyz(rot):
    """Blender's XYZ Euler rotation matrix (rows), R = Rz Ry Rx."""
    x, y, z = rot
    cx, sx, cy, sy, cz, sz = math.cos(x), math.sin(x), math.cos(y), math.sin(y), math.cos(z), math.sin(z)
    return [[cy * cz, sx * sy * cz - cx * sz, cx * sy * cz + sx * sz],
            [cy * sz, sx * sy * sz + cx * cz, cx * sy * sz - sx * cz],
            [-sy, sx * cy, cx * cy]]


HANDLERS = {
    'VALUE': ValueCompiler.node_value,
    'RGB': ValueCompiler.node_rgb,
    'MATH': ValueCompiler.node_math,
    'VECT_MATH': ValueCompiler.node_vector_math,
    'MIX': ValueCompiler.node_mix,
    'MIX_RGB': ValueCompiler.node_mix_rgb,
    'MAP_RANGE': ValueCompiler.node_map_range,
    'CLAMP': ValueCompiler.node_clamp,
    'VALTORGB': ValueCompiler.node_color_ramp,
    'CURVE_RGB': ValueCompiler.node_rgb_curves,
    'SEPXYZ': ValueCompiler.node_separate_xyz,
    'COMBXYZ': ValueCompiler.node_combine_xyz,
    'SEPARATE_COLOR': ValueCompiler.node_separate_color,
    'COMBINE_COLOR': ValueCompiler.node_combine_color,
    'SEPRGB': ValueCompiler.node_separate_color,
    'COMBRGB': ValueCompiler.node_combine_color,
    'INVERT': ValueCompiler.node_invert,
    'HUE_SAT': ValueCompiler.node_hue_sat,
    'GAMMA': ValueCompiler.node_gamma,
    'BRIGHTCONTRAST': ValueCompiler.node_bright_contrast,
    'RGBTOBW': ValueCompiler.node_rgb_to_bw,
    'TEX_COORD': ValueCompiler.node_tex_coord,
    'OBJECT_INFO': ValueCompiler.node_object_info,
    'VERTEX_COLOR': ValueCompiler.node_color_attribute,
    'ATTRIBUTE': ValueCompiler.node_attribute,
    'UVMAP': ValueCompiler.node_uv_map,
    'NEW_GEOMETRY': ValueCompiler.node_geometry,
    'LIGHT_PATH': ValueCompiler.node_light_path,
    'FRESNEL': ValueCompiler.node_fresnel,
    'LAYER_WEIGHT': ValueCompiler.node_layer_weight,
    'MAPPING': ValueCompiler.node_mapping,
    'BUMP': ValueCompiler.node_bump,
    'NORMAL_MAP': ValueCompiler.node_normal_map,
    'TEX_IMAGE': ValueCompiler.node_image_texture,
    'TEX_CHECKER': ValueCompiler.node_tex_checker,
    'TEX_GRADIENT': ValueCompiler.node_tex_gradient,
    'TEX_NOISE': ValueCompiler.node_tex_noise,
    'TEX_VORONOI': ValueCompiler.node_tex_voronoi,
    'TEX_WAVE': ValueCompiler.node_tex_wave,
}
