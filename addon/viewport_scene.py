"""The viewport's SceneData, changed in place by edits, and the native scene built from it.

Geometry stays baked in world space, as the final render has it. An edit touches only its
part of the arrays and says what the native scene must rebuild:
- moving an object re-transforms that object's vertices and normals in place by
  new @ old^-1 (float64, rounded once to float32: the drift after n moves is about
  sqrt(n) float32 roundings, 6e-6 relative after 10^4 moves); embree's scene splits into
  the rest and one part per moved object (viewport_bvh.py), so that after an object's
  first move no BVH is rebuilt at all: its rays are carried to where its BVH was built
  (in scenes of SPLIT_MIN_TRIANGLES or more; smaller ones rebuild, and a finished
  accumulation merges the parts again);
- a geometry edit splices the object's new triangles in place of its old ones;
- a material, lamp or world edit replaces those records; embree's scene and the other
  materials' compiled records are kept, and only the core scene (its tables and light
  distribution) is rebuilt.
Edits run on the viewport's render thread, with the workers stopped, never on Blender's.
"""
import numpy as np

from tempera.native_scene import NativeScene, embree_scene, material_desc

from .viewport_bvh import Part, SplitScene, embree_of, part_of

# Arrays of SceneData with one row per vertex, and with one per triangle.
VERTEX_ARRAYS = ("positions", "texture_coords")
TRIANGLE_ARRAYS = ("triangles", "normals", "material_ids", "uvs", "corner_colors",
                   "corner_tangents", "triangle_instance", "triangle_flags")


class ViewportScene:
    # Below this many triangles a move rebuilds the whole BVH: embree builds about 1 us of
    # CPU per triangle (500k: 0.5 s), so 20k cost ~20 ms, while querying a split scene
    # renders 25-30% fewer samples per second (bench_viewport.py --split-cost: 0.68-0.76).
    SPLIT_MIN_TRIANGLES = 20000

    def __init__(self, data, matrices: dict):
        self.data = data
        self.export_warnings = list(data.warnings)   # validate() appends to data.warnings
        self.matrices = matrices     # object name -> (4, 4) float64 of its baked vertices
        self.embree = None           # embree's scene of data's triangles, while it holds
        self.moving = set()          # objects moved since the export: their own BVH
        self.static_part = None      # Part of all other triangles
        self.parts = {}              # moved object -> (its Part, its matrix when built)
        self.splits = 0              # native scenes built on a SplitScene
        self.descs = [None] * len(data.materials)   # material_desc() cache, by material id
        self.geometry_changed = True

    # -- edits -----------------------------------------------------------------------
    def move(self, name: str, matrix: np.ndarray) -> None:
        """The object `name` (one objects entry, not an instance) placed by `matrix` now."""
        index = self.entry(name)
        old = self.matrices[name]
        relative = matrix @ np.linalg.inv(old)
        data = self.data
        _, t0, nt = data.objects[index]
        v0, v1 = self.vertex_range(t0, nt)
        linear, offset = relative[:3, :3], relative[:3, 3]
        positions = data.positions[v0:v1]
        positions[:] = positions.astype(np.float64) @ linear.T + offset
        normals = data.normals[t0:t0 + nt].reshape(-1, 3)
        # The inverse transpose's direction is the cofactor matrix (det > 0, checked by the
        # caller: a mirroring move needs the winding swapped, which a re-export does).
        c0, c1, c2 = linear[:, 0], linear[:, 1], linear[:, 2]
        cofactor = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=1)
        # Float32 is plenty for a direction (as the bake has it); a rotation with uniform
        # scale keeps unit normals unit once the scale is divided out, sparing the
        # renormalisation (500k triangles' 1.5M corner normals, translated: 28 ms of CPU
        # for the whole move, against 103 ms in float64).
        gram = cofactor @ cofactor.T
        if np.abs(gram / gram[0, 0] - np.eye(3)).max() <= 1e-6:
            np.matmul(normals, (cofactor / np.sqrt(gram[0, 0])).T.astype(np.float32), out=normals)
        else:
            moved = normals @ cofactor.T.astype(np.float32)
            length = np.sqrt(np.einsum('ni,ni->n', moved, moved))[:, None]
            normals[:] = moved / np.where(length > 0, length, 1.0)
        if data.instance_info is not None:
            from tempera import _core
            location = _core.InstanceInfo.LOCATION.value
            data.instance_info[index, location:location + 3] = matrix[:3, 3]
        self.matrices[name] = matrix
        if name not in self.moving and data.num_triangles >= self.SPLIT_MIN_TRIANGLES:
            self.moving.add(name)
            self.static_part = None     # rebuilt once without it
        self.embree, self.geometry_changed = None, True

    def reshape(self, name: str, arrays: dict, matrix: np.ndarray) -> None:
        """The object `name`'s triangles replaced by `arrays` (bake()'s, of it alone, with
        material ids already the scene's)."""
        data = self.data
        index = self.entry(name)
        _, t0, nt = data.objects[index]
        v0, v1 = self.vertex_range(t0, nt)
        new_nv, new_nt = len(arrays["positions"]), len(arrays["triangles"])
        for key in VERTEX_ARRAYS:
            _splice(data, key, v0, v1, arrays.get(key), new_nv)
        shift = new_nv - (v1 - v0)
        old_triangles = data.triangles
        new_triangles = arrays["triangles"] + v0
        for key in TRIANGLE_ARRAYS:
            part = new_triangles if key == "triangles" else arrays.get(key)
            if key == "triangle_instance" and data.triangle_instance is not None:
                part = np.full(new_nt, index, np.int32)
            _splice(data, key, t0, t0 + nt, part, new_nt)
        after = slice(t0 + new_nt, None)
        data.triangles[after][old_triangles[t0 + nt:] >= v1] += shift
        data.objects[index] = (name, t0, new_nt)
        for i in range(index + 1, len(data.objects)):
            other, start, count = data.objects[i]
            if start >= t0 + nt:
                data.objects[i] = (other, start + new_nt - nt, count)
        self.matrices[name] = matrix
        # Triangle ids moved: every BVH is rebuilt, whole again.
        self.moving, self.static_part, self.parts = set(), None, {}
        self.embree, self.geometry_changed = None, True

    def set_materials(self, materials: dict) -> None:
        """Material id -> its new tempera.Material."""
        for i, material in materials.items():
            self.data.materials[i] = material
            self.descs[i] = None

    def set_lights(self, names: set, lights: list) -> None:
        """The lamps called `names` replaced by `lights` (those of them that emit)."""
        self.data.lights = [light for light in self.data.lights if light.name not in names]
        self.data.lights += lights

    def set_world(self, world) -> None:
        self.data.world = world

    # -- reading ---------------------------------------------------------------------
    def entry(self, name: str) -> int:
        return next(i for i, entry in enumerate(self.data.objects) if entry[0] == name)

    def merge_bvh(self) -> None:
        """One BVH of all triangles again (when the view is idle: the build holds the GIL),
        so that the next accumulation renders at full speed."""
        if self.moving:
            self.moving, self.static_part, self.parts = set(), None, {}
            self.data.validate()
            self.embree = embree_scene(self.data)

    def vertex_range(self, t0: int, nt: int):
        """The vertices of triangles [t0, t0 + nt): the bake gives every object its own
        contiguous block (unreferenced vertices at its ends stay where they are, unused)."""
        if nt == 0:
            return 0, 0
        tris = self.data.triangles[t0:t0 + nt]
        return int(tris.min()), int(tris.max()) + 1

    def native(self, camera, splat_filter: bool) -> NativeScene:
        """The native scene of the data with `camera`, reusing what the edits left valid."""
        self.data.camera = camera
        self.data.warnings = list(self.export_warnings)
        for i, desc in enumerate(self.descs):
            if desc is None:
                self.descs[i] = material_desc(self.data.materials[i])
        if self.embree is None:
            self.data.validate()    # first: it may drop degenerate triangles
            self.embree = self._embree()
        scene = NativeScene(self.data, splat_filter=splat_filter, embree=self.embree,
                            material_descs=self.descs)
        # The core borrows these arrays; a later edit may replace them in data while this
        # scene's workers still wind down (viewport_session.py), so the scene keeps them.
        scene.borrowed = ([getattr(self.data, key) for key in VERTEX_ARRAYS + TRIANGLE_ARRAYS]
                          + [self.data.instance_info, self.data.world])
        self.geometry_changed = False
        return scene


    def _embree(self):
        data = self.data
        if not self.moving:
            return embree_scene(data)
        moving = np.zeros(data.num_triangles, bool)
        ranges = {}
        for name in self.moving:
            _, t0, nt = data.objects[self.entry(name)]
            moving[t0:t0 + nt] = True
            ranges[name] = np.arange(t0, t0 + nt)
        if self.static_part is None:
            self.static_part = Part(*part_of(data.positions, data.triangles,
                                             np.flatnonzero(~moving)))
        moved = []
        for name, ids in sorted(ranges.items()):
            if name not in self.parts:
                part = Part(*part_of(data.positions, data.triangles, ids))
                self.parts[name] = (part, self.matrices[name])
            part, built = self.parts[name]
            moved.append(Part(part.scene, part.ids, built @ np.linalg.inv(self.matrices[name])))
        self.splits += 1
        return SplitScene(self.static_part, moved)


def _splice(data, key, start, stop, part, rows):
    """data.key[start:stop] replaced by part (`rows` rows), when the scene has that array."""
    array = getattr(data, key)
    if array is None:
        return
    if part is None and key == "triangle_flags":  # seen by every ray, as the bake has it
        from tempera import _core
        part = np.full(rows, _core.TRI_DEFAULT, array.dtype)
    elif part is None:  # the new object lacks it (no UV map, no colours): zeros, as the bake does
        part = np.zeros((rows,) + array.shape[1:], array.dtype)
    # Always a new array: workers still winding down read the old one (never in place,
    # or their triangles could index vertices their positions do not have).
    part = np.asarray(part, array.dtype)
    setattr(data, key, np.concatenate([array[:start], part, array[stop:]]))
