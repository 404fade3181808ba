"""Which part of the viewport's scene a depsgraph update changes.

What Blender 5.0 reports (depsgraph.updates after scripted edits, blender_tests/
test_viewport_updates.py): moving an object gives its Object with is_updated_transform; a
mesh edit or a modifier its Object with is_updated_geometry; a material edit the Material
(and the objects using it, shading only); a lamp edit the lamp's data and its Object with
is_updated_geometry; the world its World; adding, deleting or hiding objects the Collections.
A bare Scene update comes with many edits, so the settings it might carry are compared by
value (viewport_session.py) instead of restarting on every one.
"""
from dataclasses import dataclass, field

import bpy

# Object types that render nothing themselves; moving one matters only through its
# children (which get their own updates) or the instances it makes.
NON_RENDERING = {'EMPTY', 'ARMATURE', 'LATTICE', 'SPEAKER', 'LIGHT_PROBE', 'CAMERA'}
GEOMETRY_TYPES = {'MESH', 'CURVE', 'SURFACE', 'FONT', 'META'}


@dataclass
class Changes:
    full: bool = False                              # re-export everything
    moved: set = field(default_factory=set)         # mesh objects whose transform changed
    reshaped: set = field(default_factory=set)      # mesh objects whose geometry changed
    materials: set = field(default_factory=set)     # material names
    lights: set = field(default_factory=set)        # lamp object names
    world: bool = False
    camera: bool = False                            # the scene camera (or its data)
    scene: bool = False                             # a Scene update: compare the settings
    reasons: list = field(default_factory=list)     # why a full re-export, for the log

    @property
    def empty(self) -> bool:
        return not (self.full or self.moved or self.reshaped or self.materials or self.lights
                    or self.world or self.camera or self.scene)

    def merge(self, other: "Changes") -> None:
        self.full |= other.full
        self.world |= other.world
        self.camera |= other.camera
        self.scene |= other.scene
        for name in ("moved", "reshaped", "materials", "lights"):
            getattr(self, name).update(getattr(other, name))
        self.reasons += other.reasons


def classify(depsgraph) -> Changes:
    changes = Changes()
    scene_camera = depsgraph.scene.camera
    for update in depsgraph.updates:
        item = update.id
        if isinstance(item, bpy.types.Object):
            _object_update(changes, item, update, scene_camera)
        elif isinstance(item, bpy.types.Material):
            changes.materials.add(item.name)
        elif isinstance(item, bpy.types.Light):
            changes.lights.update(ob.name for ob in depsgraph.objects
                                  if ob.type == 'LIGHT' and ob.data.original == item.original)
        elif isinstance(item, bpy.types.World):
            changes.world = True
        elif isinstance(item, bpy.types.Camera):
            changes.camera = True
        elif isinstance(item, bpy.types.Collection):
            _full(changes, f"collection '{item.name}' changed (objects added, removed or hidden)")
        elif isinstance(item, (bpy.types.Image, bpy.types.NodeTree)):
            if isinstance(item, bpy.types.ShaderNodeTree) and _is_embedded(item):
                continue    # a material's or world's own tree: its owner is reported too
            # An image or a node group can feed any material and the world.
            _full(changes, f"{type(item).__name__} '{item.name}' changed")
        elif isinstance(item, bpy.types.Scene):
            changes.scene = True
    return changes


def _object_update(changes, ob, update, scene_camera):
    if ob.type == 'LIGHT':
        if update.is_updated_transform or update.is_updated_geometry:
            changes.lights.add(ob.name)
    elif ob.type == 'CAMERA':
        if scene_camera is not None and ob.original == scene_camera.original and (
                update.is_updated_transform or update.is_updated_geometry):
            changes.camera = True
    elif ob.is_instancer and (update.is_updated_transform or update.is_updated_geometry):
        _full(changes, f"instancer '{ob.name}' changed")
    elif ob.type in GEOMETRY_TYPES:
        if update.is_updated_geometry:
            changes.reshaped.add(ob.name)
        elif update.is_updated_transform:
            changes.moved.add(ob.name)
    elif ob.type not in NON_RENDERING and (update.is_updated_transform
                                           or update.is_updated_geometry):
        _full(changes, f"object '{ob.name}' ({ob.type.lower()}) changed")


def _is_embedded(tree) -> bool:
    return tree.is_embedded_data


def _full(changes, reason):
    changes.full = True
    changes.reasons.append(reason)
