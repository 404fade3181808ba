"""Depsgraph changes → edits of the viewport's scene, read from Blender on its own thread.

Blender's data may be read only on its main thread, so everything bpy is read here, into
plain records; viewport_scene.py applies them later on the render thread. What an edit
cannot do in place (a new object, a material first used by an edit, a mirroring move, an
instancer moved...) becomes a full re-export, which is always correct.

The Catalog is the main thread's own summary of what the last export holds (object names,
material names, lamp names), so that no decision here reads the render thread's data.
"""
from dataclasses import dataclass, field

import numpy as np

from tempera import _core

from .export import export_scene
from .export.geometry import GeometryCollector, _det3
from .export.lights import export_light
from .export.materials import DEFAULT_NAME, MaterialTable
from .export.shading import OBJECT_INFO, TEXTURE_COORDS, reads_inputs, translate_material
from .export.warning_log import WarningLog
from .export.world import export_world


@dataclass
class Catalog:
    objects: dict                  # single-object name -> its objects index
    instanced: set                 # names that appear only as instances (or more than once)
    materials: dict                # material name -> id
    lights: set                    # lamp names
    texture_coords: bool
    instance_info: bool
    colors: bool
    uvs: bool
    tangents: bool = False         # MikkTSpace corner tangents (a tangent-space normal map)
    flags: bool = False            # per-triangle ray visibility / holdout flags
    dets: dict = field(default_factory=dict)   # object name -> sign of its matrix's det


class FullExport(Exception):
    """An edit that only a full re-export can make; the message says why."""


def full_export(depsgraph):
    """(SceneData, its Catalog, matrices) of the whole view layer; the camera comes later."""
    data = export_scene(depsgraph)
    matrices, counts = {}, {}
    for inst in depsgraph.object_instances:
        if inst.show_self and inst.object.type in ('MESH',) and not inst.is_instance:
            matrices[inst.object.name] = np.array(inst.matrix_world, np.float64)
    for name, _, _ in data.objects:
        counts[name] = counts.get(name, 0) + 1
    # An object whose name prefixes instances ("Instancer/Icosphere") makes instances too:
    # moving it moves them, which only a re-export follows.
    instancers = {name.split("/")[0] for name in counts if "/" in name}
    objects = {name: i for i, (name, _, _) in enumerate(data.objects)
               if counts[name] == 1 and name in matrices and name not in instancers}
    catalog = Catalog(
        objects=objects, instanced={n for n in counts if n not in objects},
        materials={m.name: i for i, m in enumerate(data.materials)},
        lights={light.name for light in data.lights},
        texture_coords=data.texture_coords is not None,
        instance_info=data.instance_info is not None,
        colors=data.corner_colors is not None, uvs=data.uvs is not None,
        tangents=data.corner_tangents is not None, flags=data.triangle_flags is not None,
        dets={name: np.sign(_det3(m)) for name, m in matrices.items()})
    return data, catalog, {n: matrices[n] for n in objects}


def read_edits(changes, depsgraph, catalog):
    """The edits (method name of ViewportScene, arguments) for `changes`; FullExport when
    one of them cannot be made in place."""
    if changes.full:
        raise FullExport("; ".join(changes.reasons))
    log = WarningLog()
    edits = []
    for name in sorted(changes.moved - changes.reshaped):
        edits.append(("move", name, _matrix(depsgraph, name, catalog)))
    for name in sorted(changes.reshaped):
        matrix = _matrix(depsgraph, name, catalog)
        edits.append(("reshape", name, _object_arrays(depsgraph, name, matrix, catalog, log),
                      matrix))
    if changes.materials:
        edits.append(("set_materials", _materials(depsgraph, changes.materials, catalog, log)))
    if changes.lights:
        edits.append(("set_lights", set(changes.lights),
                      _lights(depsgraph, changes.lights, catalog, log)))
    if changes.world:
        edits.append(("set_world", export_world(depsgraph.scene_eval.world, log)))
    return edits, log.messages


def _matrix(depsgraph, name, catalog):
    if name not in catalog.objects:
        raise FullExport(f"object '{name}' is new, instanced or was not rendered")
    ob = depsgraph.objects.get(name)
    if ob is None:
        raise FullExport(f"object '{name}' is gone from the view layer")
    matrix = np.array(ob.matrix_world, np.float64)
    if np.sign(_det3(matrix)) != catalog.dets.get(name, 0.0) or _det3(matrix) == 0.0:
        raise FullExport(f"object '{name}' was mirrored or scaled to or from nothing")
    return matrix


def _object_arrays(depsgraph, name, matrix, catalog, log):
    """bake()'s arrays of the one object, with the scene's material ids."""
    ob = depsgraph.objects[name]
    table = MaterialTable(getattr(depsgraph.view_layer, 'material_override', None))
    collector = GeometryCollector(table, log, colors=catalog.colors, tangents=catalog.tangents)
    random_id = _core.object_random_id(ob.name)
    collector.add(ob, matrix, name, random_id)
    arrays = collector.bake(texture_coords=catalog.texture_coords,
                            instance_info=catalog.instance_info)
    if len(arrays["triangles"]) == 0:
        raise FullExport(f"object '{name}' has no triangles now")
    if arrays["uvs"] is not None and not catalog.uvs:
        raise FullExport(f"object '{name}' brings the scene's first UV map")
    if arrays["corner_colors"] is not None and not catalog.colors:
        raise FullExport(f"object '{name}' brings the scene's first colour attribute")
    if arrays["triangle_flags"] is not None and not catalog.flags:
        raise FullExport(f"object '{name}' brings the scene's first ray visibility or holdout")
    names = [DEFAULT_NAME if mat is None else mat.name for mat in table._materials]
    if any(n not in catalog.materials for n in names):
        raise FullExport(f"object '{name}' uses a material the scene did not have")
    lut = np.array([catalog.materials[n] for n in names], np.int32)
    arrays["material_ids"] = lut[arrays["material_ids"]]
    return arrays


def _materials(depsgraph, names, catalog, log):
    import bpy

    materials = {}
    for name in names:
        if name not in catalog.materials or name not in bpy.data.materials:
            continue    # not used by any rendered triangle: nothing to do
        mat = bpy.data.materials[name].evaluated_get(depsgraph)
        material = translate_material(mat, log)
        program = material.program
        if program is not None and (
                (reads_inputs(program, TEXTURE_COORDS) and not catalog.texture_coords)
                or (reads_inputs(program, OBJECT_INFO) and not catalog.instance_info)):
            raise FullExport(f"material '{name}' now reads coordinates the scene lacks")
        if not catalog.colors and mat.node_tree is not None and any(
                node.type in ('VERTEX_COLOR', 'ATTRIBUTE') for node in mat.node_tree.nodes):
            raise FullExport(f"material '{name}' now reads a colour attribute")
        materials[catalog.materials[name]] = material
    return materials


def _lights(depsgraph, names, catalog, log):
    """The lamps called `names` as they are now (catalog.lights follows)."""
    lights = []
    for name in names:
        ob = depsgraph.objects.get(name)
        if ob is None:
            raise FullExport(f"light '{name}' is gone from the view layer")
        light = export_light(ob, np.array(ob.matrix_world, np.float64), log)
        if light is not None:
            lights.append(light)
    catalog.lights = (catalog.lights - set(names)) | {light.name for light in lights}
    return lights
