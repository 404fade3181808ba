"""SceneData: the whole scene as plain arrays, the contract between the exporter and the core.

The Blender exporter (addon/export) fills it from a depsgraph; tests build it by hand.
Everything is in world space and in Blender's units: conversions to radiance happen in
tempera.lights and tempera.materials, so this file only describes and validates.

Conventions:
- Geometry is flattened: every instance is baked into world-space triangles.
- Cameras and lights look along their local -Z axis, with +Y up (Blender's convention).
- Colours are linear RGB (scene-referred), already multiplied by any constant factors.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np


class SceneError(ValueError):
    """Bad scene input. The message names the object, material or setting at fault."""


@dataclass
class Camera:
    to_world: np.ndarray          # (4, 4) float64; looks along local -Z, +Y up
    width: int                    # resolution in pixels, after the percentage scale
    height: int
    # The image plane at distance 1 in front of the camera spans
    # x in [-half_width, half_width] + shift_x, y in [-half_height, half_height] + shift_y.
    half_width: float
    half_height: float
    shift_x: float = 0.0
    shift_y: float = 0.0
    clip_start: float = 1e-4
    clip_end: float = 1e30
    name: str = "Camera"
    # 'PERSPECTIVE' | 'ORTHOGRAPHIC' (half_width/half_height then in scene units) |
    # 'EQUIRECTANGULAR' | 'FISHEYE_EQUIDISTANT' | 'FISHEYE_EQUISOLID' | 'MIRRORBALL'
    # (the image maps to [0, 1]^2 plus the shift; see native/src/camera.h).
    projection: str = "PERSPECTIVE"
    # Depth of field, as Cycles defines it: aperture radius in scene units (0: pinhole),
    # focus distance along the view axis, polygonal aperture (blades < 3: a disk).
    aperture_radius: float = 0.0
    focus_distance: float = 10.0
    aperture_ratio: float = 1.0
    blades: int = 0
    blade_rotation: float = 0.0
    # Panoramic cameras (radians; the fisheye lens and the fitted sensor in millimetres).
    longitude_min: float = -np.pi
    longitude_max: float = np.pi
    latitude_min: float = -np.pi / 2
    latitude_max: float = np.pi / 2
    fisheye_fov: float = np.pi
    fisheye_lens: float = 10.5
    sensor_width: float = 36.0
    sensor_height: float = 24.0
    # Motion blur (native/src/shutter_motion.h): the shutter's inverse CDF over normalised
    # time (empty: no motion blur), and the camera's rigid steps over the shutter, 7 floats
    # each (position, quaternion x y z w; empty: it does not move).
    shutter: list = field(default_factory=list)
    motion: list = field(default_factory=list)


@dataclass
class Light:
    """A Blender lamp, in Blender's own units (see tempera.lights for the conversion)."""
    name: str
    kind: str                     # 'point' | 'spot' | 'sun' | 'area'
    to_world: np.ndarray          # (4, 4) float64; emits along local -Z
    color: tuple                  # linear RGB
    energy: float                 # watts (point, spot, area) or W/m^2 (sun), exposure folded in
    radius: float = 0.0           # point/spot: shadow_soft_size
    soft_falloff: bool = True     # point/spot: use_soft_falloff
    spot_size: float = 0.0        # spot: full cone angle, radians
    spot_blend: float = 0.0
    angle: float = 0.0            # sun: angular diameter, radians
    shape: str = "SQUARE"         # area: 'SQUARE' | 'RECTANGLE' | 'DISK' | 'ELLIPSE'
    size: float = 0.0             # area: size along local X
    size_y: float = 0.0           # area: size along local Y (RECTANGLE, ELLIPSE)
    normalize: bool = True        # area: power independent of size (Blender 4.x+)
    spread: float = np.pi         # area: spread angle, radians
    visible_camera: bool = False  # Cycles' ray visibility flags
    visible_bounces: bool = True  # seen by diffuse/glossy/transmission rays
    cast_shadow: bool = True      # Cast Shadow / Shadow ray visibility: off, never occluded


@dataclass
class Lobe:
    """One BSDF lobe of a material; a material's BSDF is the sum of its lobes.

    'coat' and 'sheen' are layers: they scale every lobe listed after them in the same
    material by the light they leave (Cycles' closure layering), so list them first.
    Each parameter is a number (or RGB tuple), or a tempera.shading.Reg of the material's
    program when the exporter compiled a node graph that computes it.
    """
    kind: str  # diffuse | glossy | glass | metal | plastic | sheen | coat | translucent | transparent
    # albedo / specular colour / coat tint / glass: transmission tint (the mix weight is separate)
    color: tuple = (0.8, 0.8, 0.8)
    roughness: float = 0.0        # Blender roughness; alpha = roughness^2 (diffuse: Oren-Nayar sigma)
    ior: float = 1.5              # glass, plastic, coat
    # metal: F82 tint; plastic: specular tint (Principled 'Specular Tint'); glass: reflection tint
    # (the Glass BSDF's Color; the Principled BSDF's glass reflects untinted)
    tint: tuple = (1.0, 1.0, 1.0)
    specular: float = 1.0         # plastic: Fresnel scale (2 x Principled 'Specular IOR Level')
    weight: float = 1.0           # mixing weight, for the scalar part of a Mix shader; coat: its weight
    multiscatter: bool = False    # glossy, metal, glass, plastic: Multiscatter GGX energy compensation
    anisotropy: float = 0.0       # Glossy BSDF convention, in [-0.99, 0.99]; needs a tangent
    rotation: float = 0.0         # of the anisotropy tangent, in turns
    diffuse_roughness: float = 0.0  # plastic: Oren-Nayar sigma of the diffuse base
    normal: object = None         # coat, sheen: a Reg of the lobe's own normal, or None
    group: int = 0                # its BSDF node: coat and sheen layer only their own group


@dataclass
class Material:
    name: str
    lobes: list = field(default_factory=list)   # empty: a pure emitter or black; top to bottom
    emission: tuple = (0.0, 0.0, 0.0)           # radiance, two-sided (strength x colour)
    program: object = None        # tempera.shading.Program whose registers the lobes read
    normal: object = None         # Reg of the shading normal (bump, normal map), or None
    tangent: object = None        # Reg of the anisotropy tangent, or None
    holdout: float = 0.0          # the Holdout shader's weight: the share the film's alpha loses
    pass_index: int = 0           # Blender's material Pass Index (the IndexMA pass)


@dataclass
class World:
    """The background: a constant radiance, or an environment map (Cycles' Environment
    Texture), whose radiance in direction d is texel(project(to_texture @ (d, 1))) x strength."""
    color: tuple = (0.0, 0.0, 0.0)        # constant radiance, used when texture is None
    texture: object = None                # the map: a tempera._core.ImageTexture, or None
    strength: tuple = (1.0, 1.0, 1.0)     # multiplies the map's texels
    projection: str = "EQUIRECTANGULAR"   # | 'MIRRORBALL'
    interpolation: str = "Linear"         # Blender's: 'Linear' | 'Closest' | 'Cubic' | 'Smart'
    to_texture: np.ndarray = field(default_factory=lambda: np.eye(3, 4))  # (3, 4) affine
    sun: object = None                    # a Sky Texture's sun disc: a tempera._core.SunDisc
    # Cycles' ray visibility of the world.
    visible_camera: bool = True
    visible_diffuse: bool = True
    visible_glossy: bool = True
    visible_transmission: bool = True
    name: str = "World"

    def is_black(self) -> bool:
        return self.texture is None and not any(c > 0 for c in self.color)


@dataclass
class SceneData:
    positions: np.ndarray                     # (V, 3) float32, world space
    triangles: np.ndarray                     # (T, 3) int32 into positions
    normals: np.ndarray                       # (T, 3, 3) float32 shading normal per corner
    material_ids: np.ndarray                  # (T,) int32 into materials
    materials: list                           # [Material]
    camera: Camera | None
    lights: list = field(default_factory=list)  # [Light]
    world: World | tuple = (0.0, 0.0, 0.0)    # a World, or a constant background radiance
    uvs: np.ndarray | None = None             # (T, 3, 2) float32, optional
    # (V, 6) float32 per vertex: object-space xyz, then Generated xyz; only when a material
    # reads the Object or Generated texture coordinates (else those read 0).
    texture_coords: np.ndarray | None = None
    # Object Info, only when a material reads it: per triangle its instance (T,) int32, and
    # per instance a row of _core.InstanceInfo columns (N, InstanceInfo.WIDTH) float32.
    triangle_instance: np.ndarray | None = None
    instance_info: np.ndarray | None = None
    # (T, 3, 4) float32: the render colour attribute per corner, only when a material has a
    # Color Attribute node.
    corner_colors: np.ndarray | None = None
    # Motion blur: per moving object (name, (4, 4) matrix where it is baked, (M, 4, 4) world
    # matrices at the motion steps over the shutter); tempera/motion_slices.py turns them
    # into per-slice triangle copies, listed per slice in motion_slices (K, N) int32.
    object_motion: list = field(default_factory=list)
    motion_slices: np.ndarray | None = None
    # (T, 3, 4) float32: Blender's MikkTSpace tangent (world space xyz) and bitangent sign
    # per corner, only when a material has a tangent-space Normal Map and the meshes allow.
    corner_tangents: np.ndarray | None = None
    # (object name, first triangle, triangle count), so that errors can name objects.
    objects: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    max_bounces: int = 8                      # Cycles' max_bounces meaning
    filter_width: float = 1.5                 # Cycles' Blackman-Harris filter_width, pixels
    # Fields of _core.LightPaths by name (per-type bounce limits, clamping, transparent
    # film); what is left out keeps the core's default (no limit, no clamp, opaque film).
    light_paths: dict = field(default_factory=dict)
    # (T,) uint8 _core.TRI_* flags (ray visibility, holdout) per triangle, or None: every
    # triangle visible to every ray.
    triangle_flags: np.ndarray | None = None
    # Object name (as in `objects`) -> its Pass Index, for the IndexOB pass; absent: 0.
    object_pass_index: dict = field(default_factory=dict)

    @property
    def num_triangles(self) -> int:
        return int(self.triangles.shape[0])

    def object_of_triangle(self, tri: int) -> str:
        for name, first, count in self.objects:
            if first <= tri < first + count:
                return name
        return f"triangle {tri}"

    def validate(self) -> None:
        """Raise SceneError on input that cannot render; warn about and drop what is harmless."""
        if self.camera is None:
            raise SceneError("the scene has no active camera")
        cam = self.camera
        if cam.width <= 0 or cam.height <= 0:
            raise SceneError(f"camera '{cam.name}': resolution {cam.width}x{cam.height} is empty")
        if not (np.isfinite(cam.to_world).all() and cam.half_width > 0 and cam.half_height > 0):
            raise SceneError(f"camera '{cam.name}': transform or field of view is not finite")
        if not (0.0 < self.filter_width <= 10.0):
            raise SceneError(f"the pixel filter width must lie in (0, 10] pixels "
                             f"(Cycles' Film > Pixel Filter), got {self.filter_width}")
        if not (0 <= cam.clip_start < cam.clip_end):
            raise SceneError(f"camera '{cam.name}': clip end ({cam.clip_end}) must lie beyond "
                             f"clip start ({cam.clip_start})")
        if cam.aperture_radius > 0 and not (cam.focus_distance > 0 and cam.aperture_ratio > 0):
            raise SceneError(f"camera '{cam.name}': depth of field needs a positive focus "
                             f"distance and aperture ratio")
        self.positions = np.ascontiguousarray(self.positions, np.float32).reshape(-1, 3)
        self.triangles = np.ascontiguousarray(self.triangles, np.int32).reshape(-1, 3)
        self.normals = np.ascontiguousarray(self.normals, np.float32).reshape(-1, 3, 3)
        self.material_ids = np.ascontiguousarray(self.material_ids, np.int32).reshape(-1)
        T = self.num_triangles
        if self.texture_coords is not None:
            self.texture_coords = np.ascontiguousarray(self.texture_coords, np.float32).reshape(-1, 6)
            if len(self.texture_coords) != len(self.positions):
                raise SceneError("texture_coords need one row per vertex")
            if not np.isfinite(self.texture_coords).all():
                raise SceneError("an Object or Generated texture coordinate is NaN or infinite")
        if self.corner_colors is not None:
            self.corner_colors = np.ascontiguousarray(self.corner_colors, np.float32).reshape(-1, 3, 4)
            if len(self.corner_colors) != T or not np.isfinite(self.corner_colors).all():
                raise SceneError("corner_colors need one finite (3, 4) entry per triangle")
        if self.corner_tangents is not None:
            self.corner_tangents = np.ascontiguousarray(self.corner_tangents, np.float32).reshape(-1, 3, 4)
            if len(self.corner_tangents) != T or not np.isfinite(self.corner_tangents).all():
                raise SceneError("corner_tangents need one finite (3, 4) entry per triangle")
        if self.triangle_flags is not None:
            self.triangle_flags = np.ascontiguousarray(self.triangle_flags, np.uint8).reshape(-1)
            if len(self.triangle_flags) != T:
                raise SceneError("triangle_flags need one entry per triangle")
        if (self.instance_info is None) != (self.triangle_instance is None):
            raise SceneError("instance_info and triangle_instance go together")
        if self.instance_info is not None:
            self.instance_info = np.ascontiguousarray(self.instance_info, np.float32)
            self.triangle_instance = np.ascontiguousarray(self.triangle_instance, np.int32).reshape(-1)
            if len(self.triangle_instance) != T or not np.isfinite(self.instance_info).all():
                raise SceneError("Object Info needs one instance per triangle and finite values")
        if self.normals.shape[0] != T or self.material_ids.shape[0] != T:
            raise SceneError("normals and material ids need one entry per triangle")
        if T and (self.triangles.min() < 0 or self.triangles.max() >= len(self.positions)):
            raise SceneError("a triangle indexes a vertex that does not exist")
        if T and (self.material_ids.min() < 0 or self.material_ids.max() >= len(self.materials)):
            raise SceneError("a triangle indexes a material that does not exist")
        if T:
            from . import _core  # the one-pass check; this module is otherwise pure Python

            degenerate = np.zeros(T, np.uint8)
            bad, dropped, repaired = _core.check_geometry(self.positions, self.triangles,
                                                          self.normals, degenerate)
            if bad >= 0:
                name = self.object_of_triangle(int(bad))
                raise SceneError(f"object '{name}' has vertices that are NaN or infinite")
            if dropped:
                self._drop_triangles(degenerate.astype(bool))
            if repaired:
                self.warnings.append(f"{repaired} corner normals were not finite or zero; "
                                     "used the face normal there")
        for m in self.materials:
            params = [m.emission] + [p for lobe in m.lobes
                                     for p in (lobe.color, lobe.roughness, lobe.ior, lobe.weight)]
            # Numbers and colours; a program's registers are checked as one list.
            values = [v for p in params if not hasattr(p, 'index')
                      for v in (p if isinstance(p, (tuple, list)) else (p,))]
            if m.program is not None:
                values += m.program.registers
            if not np.isfinite(values).all():
                raise SceneError(f"material '{m.name}' has a value that is NaN or infinite")
        for m in self.materials:
            # (An emission computed per hit is clamped to 0 there.)
            if isinstance(m.emission, (tuple, list)) and any(c < 0 for c in m.emission):
                self.warnings.append(f"material '{m.name}': negative emission is not supported; "
                                     "used 0 there")
            for lobe in m.lobes:
                if lobe.kind in ("glass", "plastic") and not lobe.ior > 0:
                    self.warnings.append(f"material '{m.name}': IOR {lobe.ior:g} is not physical; "
                                         "used 1.0 (an interface that does not bend light)")
        self.lights = list(self.lights)  # negative lamps are replaced below, not the caller's
        for i, light in enumerate(self.lights):
            if not (np.isfinite(light.to_world).all() and np.isfinite(light.energy)
                    and np.isfinite(light.color).all()):
                raise SceneError(f"light '{light.name}' has a value that is NaN or infinite")
            if light.energy < 0 or any(c < 0 for c in light.color):
                # Cycles subtracts such light; paths carrying negative radiance are rejected here.
                self.warnings.append(f"light '{light.name}': negative power ({light.energy:g} W, "
                                     "or a negative colour) is not supported; it emits nothing")
                self.lights[i] = replace(light, energy=0.0)
        if not isinstance(self.world, World):
            self.world = World(color=tuple(float(c) for c in self.world))
        w = self.world
        if not (np.isfinite(w.color).all() and np.isfinite(w.strength).all()
                and np.isfinite(w.to_texture).all()):
            raise SceneError(f"world '{w.name}': a colour, strength or mapping value is NaN or infinite")
        if w.texture is not None and not hasattr(w.texture, "lookup"):
            raise SceneError(f"world '{w.name}': the environment map is not an ImageTexture")

    def _drop_triangles(self, drop: np.ndarray) -> None:
        keep = ~drop
        new_objects = []
        for name, first, count in self.objects:
            dropped = int(drop[first:first + count].sum())
            if dropped:
                self.warnings.append(f"object '{name}': dropped {dropped} degenerate "
                                     f"(zero-area) triangle{'s' if dropped > 1 else ''}")
            new_first = int(keep[:first].sum())
            new_objects.append((name, new_first, count - dropped))
        if not self.objects:
            self.warnings.append(f"dropped {int(drop.sum())} degenerate triangles")
        self.objects = new_objects
        self.triangles = np.ascontiguousarray(self.triangles[keep])
        self.normals = np.ascontiguousarray(self.normals[keep])
        self.material_ids = np.ascontiguousarray(self.material_ids[keep])
        if self.uvs is not None:
            self.uvs = np.ascontiguousarray(self.uvs[keep])
        if self.triangle_instance is not None:
            self.triangle_instance = np.ascontiguousarray(self.triangle_instance[keep])
        if self.corner_colors is not None:
            self.corner_colors = np.ascontiguousarray(self.corner_colors[keep])
        if self.corner_tangents is not None:
            self.corner_tangents = np.ascontiguousarray(self.corner_tangents[keep])
        if self.triangle_flags is not None:
            self.triangle_flags = np.ascontiguousarray(self.triangle_flags[keep])
