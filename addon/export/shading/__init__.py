"""Blender materials → tempera.Material: node graphs compiled to a shading program.

graph.py walks the node tree (groups flattened), values.py compiles value nodes into the
program's instructions, closures.py turns shader nodes into lobes whose parameters are
those values. Constant parts fold away in the core: a material whose inputs are all typed
in renders as constant lobes, at no cost per hit.
"""
from tempera import Lobe, Material
from tempera.shading import Program

from .closures import GREY, ClosureCompiler
from .graph import active_output, source
from .values import ValueCompiler

__all__ = ["translate_material", "reads_inputs", "TEXTURE_COORDS", "OBJECT_INFO", "GREY"]

# Inputs whose data the geometry exports only for scenes that read them.
TEXTURE_COORDS = ('GENERATED', 'OBJECT')
OBJECT_INFO = ('OBJECT_LOCATION', 'OBJECT_COLOR', 'OBJECT_ALPHA', 'OBJECT_RANDOM')


def reads_inputs(program, names) -> bool:
    """Whether a program reads any of these shading-point inputs."""
    from tempera import _core
    kinds = {getattr(_core.InputKind, n).value for n in names}
    return any(i[0] == _core.Op.Input and i[1] in kinds for i in program.code)


def translate_material(mat, log) -> Material:
    owner = f"material '{mat.name}'"
    output = active_output(mat.node_tree)
    if output is None:
        # No node tree or no output for Cycles: Blender falls back to the viewport colour.
        return Material(mat.name, [Lobe('diffuse', color=tuple(mat.diffuse_color[:3]))])
    if source(output.inputs['Volume']).node is not None:
        log.add(f"{owner}: volume shaders are not supported; ignored")
    program = Program()
    values = ValueCompiler(program, owner, log)
    values.render_uv = _render_uv_names(mat)
    values.render_colors = _render_color_names(mat)
    closures = ClosureCompiler(values)
    closure = closures.closure(output.inputs['Surface'])
    normal = _material_normal(closures, values)
    displacement = output.inputs['Displacement']
    if values.linked(displacement):
        normal = _displacement_as_bump(mat, values, displacement, normal)
    return Material(mat.name, closure.lobes, closure.emission,
                    program=program if program.registers else None, normal=normal,
                    tangent=values.tangent, holdout=float(min(max(closure.holdout, 0.0), 1.0)))


def _render_uv_names(mat):
    import bpy

    return {layer.name for mesh in bpy.data.meshes if mesh.materials.get(mat.name) is not None
            for layer in mesh.uv_layers if layer.active_render}


def _render_color_names(mat):
    import bpy

    names = set()
    for mesh in bpy.data.meshes:
        if mesh.materials.get(mat.name) is not None:
            attributes = mesh.color_attributes
            if 0 <= attributes.render_color_index < len(attributes):
                names.add(attributes[attributes.render_color_index].name)
    return names


def _material_normal(closures, values):
    """The one shading normal the core takes per material: the first BSDF's linked Normal."""
    if not closures.normals:
        return None
    (first, normal), rest = closures.normals[0], closures.normals[1:]
    for name, other in rest:
        if other != normal:
            values.warn(f"the Normal of {name} differs from that of {first}; one normal per "
                        f"material is supported, used that of {first}")
    return normal


def _displacement_as_bump(mat, values, displacement, normal):
    """Cycles' bump from displacement: the height is the displacement along the normal."""
    method = mat.displacement_method
    if method == 'DISPLACEMENT':
        values.warn("displacement method 'Displacement Only' moves the surface, which is not "
                    "supported; rendered as bump")
    if normal is not None:
        values.warn("a BSDF sets its own Normal, which replaces the displacement's bump")
        return normal
    n = values.input('NORMAL')
    heights = [values.vop('DOT_PRODUCT', values.value(displacement, (), k, want='VECTOR'), n)
               for k in range(3)]
    return values.bump(values.combine(*heights), 1.0, 1.0, n)
