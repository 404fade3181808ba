"""Blender materials → tempera.Material, numbered in order of first use by a triangle."""
from tempera import Lobe, Material

from .shading import GREY, translate_material

DEFAULT_NAME = "Tempera default"


def default_material() -> Material:
    """What a triangle without a material renders with, as in Cycles: grey diffuse."""
    return Material(DEFAULT_NAME, [Lobe('diffuse', color=GREY)])


class MaterialTable:
    """Assigns SceneData material ids; only materials some exported triangle uses get one."""

    def __init__(self, override=None):
        self._ids = {}          # key -> id
        self._materials = []    # bpy Material or None (default), by id
        self.override = override  # the view layer's Material Override: every slot uses it

    def id_of(self, mat) -> int:
        """The id for an evaluated bpy Material, or for None: the default material."""
        if self.override is not None:
            mat = self.override
        # Slots may hold the original or its evaluated copy: key both by the original.
        key = None if mat is None else mat.original.name_full
        if key not in self._ids:
            self._ids[key] = len(self._materials)
            self._materials.append(mat)     # evaluated: it holds animated values
        return self._ids[key]

    def translate(self, log) -> list:
        out = []
        for mat in self._materials:
            material = default_material() if mat is None else translate_material(mat, log)
            material.pass_index = int(getattr(mat, 'pass_index', 0) or 0)
            out.append(material)
        return out
