"""Evaluated meshes → world-space triangle arrays.

Two phases keep memory flat and the work vectorised:
1. `add()` reads each distinct mesh once into local-space arrays (foreach_get into
   preallocated float32/int32 buffers) and records every instance as a matrix.
2. `bake()` allocates the final arrays once and writes every instance into its slice,
   transforming all instances of one mesh together.
"""
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from tempera import _core

# Instances of one mesh are transformed in batches of about this many triangles,
# which bounds the float64 temporaries.
BATCH_TRIANGLES = 1 << 20


@dataclass
class MeshArrays:
    """One evaluated mesh in its own space, split into triangles."""
    positions: np.ndarray     # (V, 3) float32
    triangles: np.ndarray     # (T, 3) int32 into positions
    normals: np.ndarray       # (T, 3, 3) float32, Blender's corner normals
    uvs: np.ndarray | None    # (T, 3, 2) float32
    slots: np.ndarray         # (T,) int32 material slot per triangle
    used_slots: np.ndarray    # the distinct values of slots
    # Blender's texture space (texspace_location, texspace_size): the box Generated
    # coordinates map to [0, 1]; auto texture space makes it the mesh's bounds.
    texspace: tuple = ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    colors: np.ndarray | None = None   # (T, 3, 4) float32: the render colour attribute
    # (V, 3): the undeformed positions Generated reads (Cycles' orco), when a deforming
    # modifier or shape key moved the vertices; None: the positions themselves.
    orco: np.ndarray | None = None
    # (T, 3, 4) float32: Blender's MikkTSpace tangent and bitangent sign per corner.
    tangents: np.ndarray | None = None

    @property
    def num_triangles(self) -> int:
        return len(self.triangles)


def read_mesh(mesh, colors: bool = False, tangents: bool = False) -> MeshArrays:
    """Copy a mesh's triangles out of Blender through the foreach_get fast paths; with
    `colors`, also its render colour attribute per corner, with `tangents` its MikkTSpace
    tangents (when it has UVs and Blender can compute them)."""
    if len(mesh.vertices) == 0:  # a mesh without vertices has no 'position' attribute either
        return MeshArrays(positions=np.zeros((0, 3), np.float32),
                          triangles=np.zeros((0, 3), np.int32),
                          normals=np.zeros((0, 3, 3), np.float32), uvs=None,
                          slots=np.zeros(0, np.int32), used_slots=np.zeros(0, np.int32))
    positions = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.attributes['position'].data.foreach_get('vector', positions)

    tris = mesh.loop_triangles
    corners = np.empty(len(tris) * 3, np.int32)        # corner (loop) ids, 3 per triangle
    tris.foreach_get('loops', corners)

    corner_vert = np.empty(len(mesh.loops), np.int32)
    attribute = mesh.attributes.get('.corner_vert')
    if attribute is not None:
        attribute.data.foreach_get('value', corner_vert)   # 100x faster than mesh.loops
    else:
        mesh.loops.foreach_get('vertex_index', corner_vert)
    # Corner normals already encode flat faces, smooth faces, sharp edges and custom normals.
    corner_normals = np.empty(len(mesh.loops) * 3, np.float32)
    mesh.corner_normals.foreach_get('vector', corner_normals)

    polygon = np.empty(len(tris), np.int32)
    mesh.loop_triangle_polygons.foreach_get('value', polygon)
    material_index = mesh.attributes.get('material_index')
    if material_index is not None and material_index.domain == 'FACE':
        per_face = np.empty(len(mesh.polygons), np.int32)
        material_index.data.foreach_get('value', per_face)
        slots = np.maximum(np.take(per_face, polygon), 0)
        used_slots = np.flatnonzero(np.bincount(slots)).astype(np.int32)
    else:
        slots = np.zeros(len(tris), np.int32)
        used_slots = np.zeros(min(len(tris), 1), np.int32)

    uvs = None
    layer = _render_uv_layer(mesh)
    if layer is not None:
        corner_uvs = np.empty(len(mesh.loops) * 2, np.float32)
        layer.uv.foreach_get('vector', corner_uvs)
        uvs = _rows(corner_uvs.reshape(-1, 2), corners).reshape(-1, 3, 2)

    return MeshArrays(
        positions=positions.reshape(-1, 3),
        triangles=np.take(corner_vert, corners).reshape(-1, 3),
        normals=_rows(corner_normals.reshape(-1, 3), corners).reshape(-1, 3, 3),
        uvs=uvs,
        slots=slots,
        used_slots=used_slots,
        texspace=(tuple(mesh.texspace_location), tuple(mesh.texspace_size)),
        colors=_corner_colors(mesh, corners, corner_vert) if colors else None,
        tangents=_corner_tangents(mesh, layer, corners) if tangents and layer is not None else None,
    )


def _corner_tangents(mesh, layer, corners):
    """Blender's own MikkTSpace tangents of the render UV map (those Cycles uses), with the
    bitangent sign, per triangle corner; None when Blender cannot compute them (n-gons)."""
    try:
        mesh.calc_tangents(uvmap=layer.name)
    except RuntimeError:
        return None
    n = len(mesh.loops)
    tangent = np.empty(n * 3, np.float32)
    sign = np.empty(n, np.float32)
    mesh.loops.foreach_get('tangent', tangent)
    mesh.loops.foreach_get('bitangent_sign', sign)
    mesh.free_tangents()
    values = np.concatenate([tangent.reshape(-1, 3), sign[:, None]], axis=1)
    return values[corners].reshape(-1, 3, 4)


def _corner_colors(mesh, corners, corner_vert):
    """The render colour attribute (scene linear RGBA) at each triangle corner, or None."""
    attributes = mesh.color_attributes
    index = attributes.render_color_index
    if not (0 <= index < len(attributes)):
        return None
    layer = attributes[index]
    values = np.empty(len(layer.data) * 4, np.float32)
    layer.data.foreach_get('color', values)        # linear, for byte colours too
    values = values.reshape(-1, 4)
    if layer.domain == 'POINT':
        values = _rows(values, corner_vert)
    elif layer.domain != 'CORNER':
        return None
    return _rows(values, corners).reshape(-1, 3, 4)


def _rows(table: np.ndarray, index: np.ndarray) -> np.ndarray:
    """table[index] for a C-contiguous 2-D table, gathering each row as one opaque item:
    2x faster than fancy indexing over rows (3M corners of a 1M-triangle mesh: 25 ms
    against 47 ms). np.take(axis=0) is faster still, but converts the whole index to intp
    at once, which raised the 1M-triangle export's peak memory by 50 MB."""
    table = np.ascontiguousarray(table)
    rows = table.view(np.dtype((np.void, table.dtype.itemsize * table.shape[1]))).reshape(-1)
    return rows[index].view(table.dtype).reshape(len(index), table.shape[1])


def generated_coords(positions: np.ndarray, texspace) -> np.ndarray:
    """Cycles' Generated coordinates: the texture space box (location +- size) onto [0, 1];
    a zero size maps its axis to 0.5, as in Cycles."""
    loc, size = (np.asarray(v, np.float64) for v in texspace)
    inv = np.divide(0.5, size, out=np.zeros(3), where=size != 0)
    return (positions - loc) * inv + 0.5


def _undeformed(ob, arrays: MeshArrays) -> None:
    """Cycles' Generated coordinates come from the mesh before its modifiers and shape keys
    (and its texture space from that mesh): when those only moved the vertices, the
    original mesh's vertices are the ones Generated reads. Modifiers that change the vertex
    count (subdivision, say) keep the evaluated positions, as they already subdivide the
    undeformed cage."""
    original = getattr(ob, 'original', None)
    if original is None or original is ob or original.type != 'MESH':
        return
    base = original.data
    if not (len(original.modifiers) or base.shape_keys) or len(base.vertices) != len(arrays.positions):
        return
    orco = np.empty(len(base.vertices) * 3, np.float32)
    base.vertices.foreach_get('co', orco)
    orco = orco.reshape(-1, 3)
    if not np.array_equal(orco, arrays.positions):
        arrays.orco = orco
        arrays.texspace = (tuple(base.texspace_location), tuple(base.texspace_size))


def _render_uv_layer(mesh):
    # Rendering uses the layer flagged for render, which need not be the one being edited.
    for layer in mesh.uv_layers:
        if layer.active_render:
            return layer
    return mesh.uv_layers.active


class Instance(NamedTuple):
    matrix: np.ndarray        # (4, 4) float64 object to world
    material_lut: np.ndarray  # (max slot + 1,) int32: slot -> SceneData material id
    name: str
    info: np.ndarray | None = None   # the Object Info row (_core.InstanceInfo columns)
    flags: int = _core.TRI_DEFAULT   # ray visibility and holdout (_core.TRI_*)


# Cycles' per-object ray visibility, and the triangle flag bit each one keeps set.
RAY_VISIBILITY = (('visible_camera', _core.TRI_VISIBLE_CAMERA),
                  ('visible_diffuse', _core.TRI_VISIBLE_DIFFUSE),
                  ('visible_glossy', _core.TRI_VISIBLE_GLOSSY),
                  ('visible_transmission', _core.TRI_VISIBLE_TRANSMISSION),
                  ('visible_shadow', _core.TRI_VISIBLE_SHADOW))


def object_flags(ob) -> int:
    """The triangle flags of an object's faces: which rays see it, and whether it is held out."""
    flags = 0
    for name, bit in RAY_VISIBILITY:
        if getattr(ob, name, True):
            flags |= bit
    if getattr(ob, 'is_holdout', False):
        flags |= _core.TRI_HOLDOUT
    return flags


class GeometryCollector:
    def __init__(self, materials, log, colors=False, tangents=False):
        self.materials = materials    # MaterialTable
        self.log = log
        self.colors = colors          # read the render colour attributes (a material uses them)
        self.tangents = tangents      # read MikkTSpace tangents (a tangent-space normal map)
        self._meshes = {}             # mesh pointer -> MeshArrays
        self._instances = {}          # mesh pointer -> [Instance]
        self._luts = {}               # (object pointer, mesh pointer) -> material lut
        self._flags = {}              # object pointer -> its triangle flags

    def add(self, ob, matrix: np.ndarray, name: str, random_id: int = 0) -> None:
        """Record one evaluated mesh object (or instance of one) placed by `matrix`;
        `random_id` is the depsgraph instance's, which Object Info's Random derives from."""
        if _det3(matrix) == 0.0:
            return      # scaled to nothing: it cannot be seen (a common way to hide objects)
        mesh = ob.data
        key = mesh.as_pointer()
        arrays = self._meshes.get(key)
        if arrays is None:
            arrays = self._meshes[key] = read_mesh(mesh, self.colors, self.tangents)
            if self.tangents and arrays.uvs is not None and arrays.tangents is None:
                self.log.add(f"object '{ob.name}': Blender cannot compute MikkTSpace tangents for "
                             f"its n-gons; tangent-space normal maps use a per-triangle UV tangent")
            _undeformed(ob, arrays)
            self._instances[key] = []
        if arrays.num_triangles == 0:
            return
        # Instances of one object share its slots; object-linked slots differ per object.
        lut_key = (ob.as_pointer(), key)
        lut = self._luts.get(lut_key)
        if lut is None:
            lut = self._luts[lut_key] = self._material_lut(ob, arrays)
            self._check_object(ob)
        flags = self._flags.get(ob.as_pointer())
        if flags is None:
            flags = self._flags[ob.as_pointer()] = object_flags(ob)
        self._instances[key].append(Instance(matrix, lut, name,
                                             _instance_info(ob, matrix, random_id), flags))

    def _check_object(self, ob):
        if getattr(ob, 'is_shadow_catcher', False):
            self.log.add(f"object '{ob.name}': shadow catcher is not supported; "
                         f"rendered as an ordinary object")

    def _material_lut(self, ob, arrays):
        slots = [slot.material for slot in ob.material_slots]
        lut = np.full(int(arrays.used_slots[-1]) + 1, -1, np.int32)
        for s in arrays.used_slots:
            # Like Blender, an index past the last slot uses the last slot.
            mat = slots[min(s, len(slots) - 1)] if slots else None
            lut[s] = self.materials.id_of(mat)
        return lut

    def bake(self, texture_coords: bool = False, instance_info: bool = False) -> dict:
        """World-space arrays for SceneData: positions, triangles, normals, material_ids, uvs,
        objects, and with `texture_coords` the per-vertex Object and Generated coordinates.

        Each mesh's local arrays are released once its instances are written.
        """
        groups = deque((self._meshes.pop(k), v) for k, v in self._instances.items() if v)
        self._meshes.clear()
        self._instances.clear()
        num_v = sum(m.positions.shape[0] * len(inst) for m, inst in groups)
        num_t = sum(m.num_triangles * len(inst) for m, inst in groups)
        has_uvs = any(m.uvs is not None for m, _ in groups)
        out = {
            'positions': np.empty((num_v, 3), np.float32),
            'triangles': np.empty((num_t, 3), np.int32),
            'normals': np.empty((num_t, 3, 3), np.float32),
            'material_ids': np.empty(num_t, np.int32),
            'uvs': np.zeros((num_t, 3, 2), np.float32) if has_uvs else None,
            'texture_coords': np.empty((num_v, 6), np.float32) if texture_coords else None,
            'corner_colors': (np.zeros((num_t, 3, 4), np.float32)
                              if any(m.colors is not None for m, _ in groups) else None),
            'corner_tangents': (np.zeros((num_t, 3, 4), np.float32)
                                if any(m.tangents is not None for m, _ in groups) else None),
            'objects': [],
            'triangle_instance': np.empty(num_t, np.int32) if instance_info else None,
            'instance_info': [] if instance_info else None,
            'triangle_flags': (np.empty(num_t, np.uint8) if any(
                inst.flags != _core.TRI_DEFAULT for _, insts in groups for inst in insts) else None),
        }
        v0 = t0 = 0
        while groups:
            mesh, instances = groups.popleft()
            nv, nt = mesh.positions.shape[0], mesh.num_triangles
            per_batch = max(1, BATCH_TRIANGLES // nt)
            for i in range(0, len(instances), per_batch):
                batch = instances[i:i + per_batch]
                _bake_batch(mesh, batch, out, v0, t0)
                out['objects'].extend((inst.name, t0 + j * nt, nt) for j, inst in enumerate(batch))
                if instance_info:
                    first = len(out['instance_info'])
                    out['instance_info'].extend(inst.info for inst in batch)
                    out['triangle_instance'][t0:t0 + len(batch) * nt] = np.repeat(
                        np.arange(first, first + len(batch), dtype=np.int32), nt)
                if out['triangle_flags'] is not None:
                    out['triangle_flags'][t0:t0 + len(batch) * nt] = np.repeat(
                        np.array([inst.flags for inst in batch], np.uint8), nt)
                v0 += len(batch) * nv
                t0 += len(batch) * nt
        if instance_info:
            out['instance_info'] = np.array(out['instance_info'], np.float32).reshape(
                -1, _core.InstanceInfo.WIDTH.value)
        return out


def _instance_info(ob, matrix, random_id):
    """Object Info's values for one instance; Random is Cycles': the instance's 32-bit id
    over 2^32 - 1."""
    c = _core.InstanceInfo
    row = np.zeros(c.WIDTH.value, np.float32)
    row[c.LOCATION.value:c.LOCATION.value + 3] = matrix[:3, 3]
    row[c.COLOR.value:c.COLOR.value + 4] = tuple(ob.color)
    row[c.RANDOM.value] = (random_id & 0xFFFFFFFF) / float(0xFFFFFFFF)
    return row


def _det3(m: np.ndarray) -> float:
    (a, b, c), (d, e, f), (g, h, i) = m[:3, :3].tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def _bake_batch(mesh: MeshArrays, batch: list, out: dict, v0: int, t0: int) -> None:
    """Write k instances of one mesh into the output slices starting at vertex v0, triangle t0."""
    k, nv, nt = len(batch), mesh.positions.shape[0], mesh.num_triangles
    m = np.stack([inst.matrix for inst in batch])              # (k, 4, 4)
    linear, offset = m[:, :3, :3], m[:, None, :3, 3]
    # Views of this batch's output, written in place.
    positions = out['positions'][v0:v0 + k * nv].reshape(k, nv, 3)
    triangles = out['triangles'][t0:t0 + k * nt].reshape(k, nt, 3)
    normals = out['normals'][t0:t0 + k * nt].reshape(k, nt * 3, 3)
    uvs = None if out['uvs'] is None else out['uvs'][t0:t0 + k * nt].reshape(k, nt, 3, 2)

    # Positions in float64 so that large offsets keep their precision until the final rounding.
    positions[:] = np.matmul(mesh.positions.astype(np.float64), linear.transpose(0, 2, 1)) + offset

    # Normals go by the inverse transpose; its direction is the cofactor matrix times sign(det),
    # which needs no inversion. Float32 is plenty for a direction.
    c0, c1, c2 = linear[:, :, 0], linear[:, :, 1], linear[:, :, 2]
    cofactor = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=2)
    det = np.einsum('ki,ki->k', c0, np.cross(c1, c2))
    normal_matrix = cofactor * np.sign(det)[:, None, None]
    # Rotations with uniform scale keep unit normals unit once the scale is divided out,
    # which spares the renormalisation in the common case.
    gram = np.matmul(normal_matrix, normal_matrix.transpose(0, 2, 1))
    scale2 = gram[:, 0, 0]
    conformal = np.abs(gram / scale2[:, None, None] - np.eye(3)).max() <= 1e-6
    if conformal:
        normal_matrix = normal_matrix / np.sqrt(scale2)[:, None, None]
    np.matmul(mesh.normals.reshape(-1, 3), normal_matrix.astype(np.float32).transpose(0, 2, 1),
              out=normals)
    if not conformal:
        length = np.sqrt(np.einsum('kni,kni->kn', normals, normals))[:, :, None]
        normals /= np.where(length > 0, length, 1)
    normals = normals.reshape(k, nt, 3, 3)

    np.add(mesh.triangles, (v0 + nv * np.arange(k, dtype=np.int32))[:, None, None], out=triangles)
    if out['texture_coords'] is not None:
        # Object and Generated coordinates are the mesh's, the same for every instance.
        coords = out['texture_coords'][v0:v0 + k * nv].reshape(k, nv, 6)
        coords[:, :, :3] = mesh.positions
        coords[:, :, 3:] = generated_coords(mesh.positions if mesh.orco is None else mesh.orco,
                                            mesh.texspace)
    if uvs is not None and mesh.uvs is not None:
        uvs[:] = mesh.uvs
    colors = None if out['corner_colors'] is None else out['corner_colors'][t0:t0 + k * nt].reshape(k, nt, 3, 4)
    if colors is not None and mesh.colors is not None:
        colors[:] = mesh.colors
    tangents = (None if out['corner_tangents'] is None
                else out['corner_tangents'][t0:t0 + k * nt].reshape(k, nt, 3, 4))
    if tangents is not None and mesh.tangents is not None:
        # A tangent is a direction on the surface: it goes by the matrix itself. A mirror
        # turns the bitangent's handedness around.
        t = np.matmul(mesh.tangents[..., :3].reshape(-1, 3), linear.astype(np.float32).transpose(0, 2, 1))
        t /= np.maximum(np.sqrt(np.einsum('kni,kni->kn', t, t)), 1e-30)[:, :, None]
        tangents[..., :3] = t.reshape(k, nt, 3, 3)
        tangents[..., 3] = mesh.tangents[None, ..., 3] * np.sign(det)[:, None, None]

    # A mirroring matrix turns the winding around; swapping two corners restores it, so the
    # geometric normal (v1 - v0) x (v2 - v0) keeps pointing to the same side as in Blender.
    mirrored = det < 0
    if mirrored.any():
        swap = [0, 2, 1]
        triangles[mirrored] = triangles[mirrored][:, :, swap]
        normals[mirrored] = normals[mirrored][:, :, swap]
        if uvs is not None:
            uvs[mirrored] = uvs[mirrored][:, :, swap]
        if colors is not None:
            colors[mirrored] = colors[mirrored][:, :, swap]
        if tangents is not None:
            tangents[mirrored] = tangents[mirrored][:, :, swap]

    luts = np.stack([inst.material_lut for inst in batch])     # same length: same mesh
    out['material_ids'][t0:t0 + k * nt] = luts[:, mesh.slots].reshape(-1)
