"""A material's shading program, built from Python: registers, values and instructions.

The core defines the instruction set (native/src/shading_program.h) and binds it as
_core.Op, _core.MathOp, ...; this module only allocates registers and records
instructions. A value is a Python number (float) or 3-tuple while it is known here, and a
Reg once an instruction computes it. The core folds every instruction that does not depend
on the shading point, so a program that reads no input costs nothing per hit.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import _core

Op = _core.Op


@dataclass(frozen=True)
class Reg:
    """A register range of a program: one float or `width` consecutive ones."""
    index: int
    width: int
    varying: bool          # depends on the shading point (else the core folds it)

    def lane(self, k: int) -> "Reg":
        return Reg(self.index + k, 1, self.varying)


def is_varying(value) -> bool:
    return isinstance(value, Reg) and value.varying


class Program:
    """Registers (constants first come, first served), instructions and tables."""

    def __init__(self):
        self.registers: list[float] = []
        self.code: list = []              # (op, mode, dst, a, b, c) per instruction
        self.tables: list[float] = []
        self.textures: list = []          # _core.ImageTexture objects Op.ImageTexture indexes
        self._constants: dict = {}

    def _alloc(self, values) -> int:
        index = len(self.registers)
        self.registers.extend(float(v) for v in values)
        return index

    def const(self, value, width: int) -> Reg:
        values = (float(value),) * width if not isinstance(value, (tuple, list)) else tuple(
            float(v) for v in value)
        if len(values) != width:
            raise ValueError(f"a constant of width {len(values)} where {width} is needed")
        if values not in self._constants:
            self._constants[values] = self._alloc(values)
        return Reg(self._constants[values], width, False)

    def reg(self, value, width: int) -> Reg:
        """The value as a register of `width`: constants are stored, registers checked."""
        if isinstance(value, Reg):
            if value.width != width:
                raise ValueError(f"a register of width {value.width} where {width} is needed")
            return value
        return self.const(value, width)

    def emit(self, op, width: int, a=None, b=None, c=None, *, mode=0, widths=(1, 1, 1),
             reads_point=False, literal_a=None, table=None) -> Reg:
        """Appends one instruction; a, b, c are values of the given operand widths."""
        operands = []
        varying = reads_point
        for value, w in zip((a, b, c), widths):
            if w == 0:
                operands.append(0)
                continue
            if value is None:
                value = 0.0 if w == 1 else (0.0,) * w     # an unused operand reads a zero
            r = self.reg(value, w)
            varying |= r.varying
            operands.append(r.index)
        if literal_a is not None:
            operands[0] = literal_a
        if table is not None:
            operands[2] = table
        dst = self._alloc([0.0] * width)
        mode = getattr(mode, 'value', mode)
        # Plain tuples here; to_core() makes the bound records (the core copies them).
        self.code.append((op, int(mode), dst, *operands))
        return Reg(dst, width, varying)

    def forget_constants_from(self, index: int) -> None:
        """Drops the constant cache entries at or past `index` (their registers are gone)."""
        self._constants = {k: v for k, v in self._constants.items() if v < index}

    def table(self, values) -> int:
        offset = len(self.tables)
        self.tables.extend(float(v) for v in values)
        return offset

    def texture(self, texture) -> int:
        """The index of an image texture in this program's list."""
        for i, t in enumerate(self.textures):
            if t is texture:
                return i
        self.textures.append(texture)
        return len(self.textures) - 1

    def to_core(self) -> "_core.ShadingProgram":
        p = _core.ShadingProgram()
        p.registers = list(self.registers)
        p.code = [_core.Instruction(*i) if isinstance(i, tuple) else i for i in self.code]
        p.tables = list(self.tables)
        p.textures = list(self.textures)
        return p


def texture_memory(data) -> dict:
    """The image textures a scene holds (material programs and the world map), each counted
    once: {'textures', 'bytes', 'byte_textures'} (byte_textures: those kept as 8-bit)."""
    seen = {}
    for m in data.materials:
        if m.program is not None:
            for t in m.program.textures:
                seen[id(t)] = t
    world = getattr(data, 'world', None)
    if getattr(world, 'texture', None) is not None:
        seen[id(world.texture)] = world.texture
    textures = list(seen.values())
    return {'textures': len(textures), 'bytes': sum(t.memory_bytes for t in textures),
            'byte_textures': sum(1 for t in textures if t.stores_bytes)}
