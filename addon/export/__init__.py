"""The exporter: an evaluated Blender depsgraph → tempera.SceneData.

This package is the only place that knows Blender's data model; nothing past
export_scene() holds a bpy object.

What is exported is what the given depsgraph says is visible. A render depsgraph (the one
RenderEngine.render receives) already leaves out objects and collections that are disabled
for rendering or excluded from the view layer, and marks hidden instancers with show_self.
Object.visible_get() is not used: it answers for the viewport, not for the render.
"""
import numpy as np

from tempera import SceneData, _core

from .camera import export_camera
from .geometry import GeometryCollector
from .lights import export_light
from .materials import MaterialTable
from .motion import collect_motion
from .render_settings import light_path_settings, warn_unsupported_settings
from .shading import OBJECT_INFO, TEXTURE_COORDS, reads_inputs
from .warning_log import WarningLog
from .world import export_world

__all__ = ["export_scene", "ExportCancelled"]

# Object types Cycles renders that Tempera cannot yet; everything else that is not a mesh or
# a light (cameras, empties, armatures...) renders nothing anyway.
UNSUPPORTED_TYPES = {'CURVES', 'POINTCLOUD', 'VOLUME', 'GREASEPENCIL'}


class ExportCancelled(Exception):
    """test_break() asked to stop during the export."""


def export_scene(depsgraph, *, test_break=None, frame_set=None) -> SceneData:
    """frame_set: the RenderEngine's, which motion blur needs to evaluate other subframes."""
    scene = depsgraph.scene
    log = WarningLog()
    camera = export_camera(scene, depsgraph, log)     # first: it may refuse the scene
    motion = collect_motion(depsgraph, frame_set, log)
    if motion is not None:
        camera.shutter, camera.motion = motion.shutter, motion.camera_steps
    view_layer = depsgraph.view_layer
    materials = MaterialTable(getattr(view_layer, 'material_override', None))
    geometry = GeometryCollector(materials, log, colors=_uses_color_attributes(),
                                 tangents=_uses_tangent_normal_maps())
    lights = []
    objects = {}    # name -> object, for the flags render_settings warns about
    pass_index = {}  # instance name -> the object's Pass Index (the IndexOB pass)

    for inst in depsgraph.object_instances:
        if test_break is not None and test_break():
            raise ExportCancelled("export cancelled")
        if not inst.show_self:
            continue
        ob = inst.object
        objects[ob.name] = ob
        if ob.type == 'MESH':
            # Copy now: the iterator reuses this memory for the next instance.
            # Cycles' Random: an instance's own id, else one hashed from the object's name.
            random_id = inst.random_id if inst.is_instance else _core.object_random_id(ob.name)
            name = _instance_name(inst)
            geometry.add(ob, np.array(inst.matrix_world, np.float64), name, random_id)
            if ob.pass_index:
                pass_index[name] = int(ob.pass_index)
        elif ob.type == 'LIGHT':
            light = export_light(ob, np.array(inst.matrix_world, np.float64), log)
            if light is not None:
                lights.append(light)
        elif ob.type in UNSUPPORTED_TYPES:
            log.add(f"object '{ob.name}': {ob.type.lower()} objects are not supported; skipped")
        # Curve, surface, text and metaball objects need nothing here: since Blender 3.0 the
        # depsgraph also yields their evaluated mesh as a MESH instance parented to them.

    warn_unsupported_settings(scene, view_layer, objects.values(), log)
    translated = materials.translate(log)
    programs = [m.program for m in translated if m.program is not None]
    arrays = geometry.bake(texture_coords=any(reads_inputs(p, TEXTURE_COORDS) for p in programs),
                           instance_info=any(reads_inputs(p, OBJECT_INFO) for p in programs))
    return SceneData(
        positions=arrays['positions'],
        triangles=arrays['triangles'],
        normals=arrays['normals'],
        material_ids=arrays['material_ids'],
        uvs=arrays['uvs'],
        texture_coords=arrays['texture_coords'],
        corner_colors=arrays['corner_colors'],
        corner_tangents=arrays['corner_tangents'],
        triangle_instance=arrays['triangle_instance'],
        instance_info=arrays['instance_info'],
        triangle_flags=arrays['triangle_flags'],
        object_pass_index=pass_index,
        objects=arrays['objects'],
        object_motion=[] if motion is None else motion.objects,
        materials=translated,
        camera=camera,
        lights=lights,
        world=export_world(_world(depsgraph), log),
        max_bounces=_max_bounces(scene),
        filter_width=_filter_width(scene, log),
        light_paths=light_path_settings(scene),
        warnings=log.messages,
    )


def _world(depsgraph):
    """The scene's world, or the view layer's World Override (as Cycles renders it)."""
    override = getattr(depsgraph.view_layer, 'world_override', None)
    return override.evaluated_get(depsgraph) if override is not None else depsgraph.scene_eval.world


def _uses_color_attributes() -> bool:
    """Whether some material or node group has a Color Attribute or Attribute node: then the
    meshes' render colour attributes are read (a cheap scan, before the meshes are)."""
    import bpy
    trees = [m.node_tree for m in bpy.data.materials if m.node_tree is not None]
    trees += list(bpy.data.node_groups)
    return any(node.type in ('VERTEX_COLOR', 'ATTRIBUTE') for tree in trees for node in tree.nodes)


def _uses_tangent_normal_maps() -> bool:
    """Whether some material or node group has a tangent-space Normal Map node: then the
    meshes' MikkTSpace tangents are computed and read."""
    import bpy
    trees = [m.node_tree for m in bpy.data.materials if m.node_tree is not None]
    trees += list(bpy.data.node_groups)
    return any(node.type == 'NORMAL_MAP' and node.space == 'TANGENT'
               for tree in trees for node in tree.nodes)


def _instance_name(inst) -> str:
    """The object's name, with its instancer's when it comes from a collection or particles."""
    ob, parent = inst.object, inst.parent
    if inst.is_instance and parent is not None and parent.name != ob.name:
        return f"{parent.name}/{ob.name}"
    return ob.name


def _filter_width(scene, log) -> float:
    """Cycles' Film > Pixel Filter: Blackman-Harris of filter_width pixels is Tempera's."""
    cycles = getattr(scene, 'cycles', None)
    if cycles is None:
        return 1.5
    kind = getattr(cycles, 'pixel_filter_type', 'BLACKMAN_HARRIS')
    if kind != 'BLACKMAN_HARRIS':
        log.add(f"scene '{scene.name}': the {kind.replace('_', '-').title()} pixel filter is not "
                f"supported; Blackman-Harris of the same filter size is used instead")
    return float(cycles.filter_width)


def _max_bounces(scene) -> int:
    cycles = getattr(scene, 'cycles', None)
    return int(cycles.max_bounces) if cycles is not None else 8
