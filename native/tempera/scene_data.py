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

from dataclasses import dataclass, field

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


@dataclass
class Lobe:
    """One BSDF lobe of a material; a material's BSDF is the sum of its lobes.

    Each parameter is a number (or RGB tuple), or a tempera.shading.Reg of the material's
    program when the exporter compiled a node graph that computes it.
    """
    # 'diffuse' | 'glossy' | 'glass' | 'metal' | 'plastic' (Principled dielectric base), and
    # the layers 'coat' | 'sheen', which scale every lobe listed after them; 'translucent' |
    # 'transparent'.
    kind: str
    color: tuple = (0.8, 0.8, 0.8)  # albedo / specular colour (the mix weight is separate)
    roughness: float = 0.0        # Blender roughness; alpha = roughness^2
    ior: float = 1.5              # glass, plastic, coat
    tint: tuple = (1.0, 1.0, 1.0)  # metal: F82 tint; plastic: specular tint
    specular: float = 1.0         # plastic: Fresnel scale (2 x Principled 'Specular IOR Level')
    weight: float = 1.0           # mixing weight, for the scalar part of a Mix shader
    anisotropy: float = 0.0       # glossy, metal, glass, plastic
    rotation: float = 0.0
    multiscatter: bool = False    # Multiscatter GGX energy compensation


@dataclass
class Material:
    name: str
    lobes: list = field(default_factory=list)   # empty: a pure emitter or black; top to bottom
    emission: tuple = (0.0, 0.0, 0.0)           # radiance, two-sided (strength x colour)
    program: object = None        # tempera.shading.Program whose registers the lobes read
    normal: object = None         # Reg of the shading normal (bump, normal map), or None
    tangent: object = None        # Reg of the anisotropy tangent, or None


@dataclass
class SceneData:
    positions: np.ndarray                     # (V, 3) float32, world space
    triangles: np.ndarray                     # (T, 3) int32 into positions
    normals: np.ndarray                       # (T, 3, 3) float32 shading normal per corner
    material_ids: np.ndarray                  # (T,) int32 into materials
    materials: list                           # [Material]
    camera: Camera | None
    lights: list = field(default_factory=list)  # [Light]
    world: tuple = (0.0, 0.0, 0.0)            # constant background radiance
    uvs: np.ndarray | None = None             # (T, 3, 2) float32, optional
    # (object name, first triangle, triangle count), so that errors can name objects.
    objects: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    max_bounces: int = 8                      # Cycles' max_bounces meaning
    filter_width: float = 1.5                 # Cycles' Blackman-Harris filter_width, pixels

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
        self.positions = np.ascontiguousarray(self.positions, np.float32).reshape(-1, 3)
        self.triangles = np.ascontiguousarray(self.triangles, np.int32).reshape(-1, 3)
        self.normals = np.ascontiguousarray(self.normals, np.float32).reshape(-1, 3, 3)
        self.material_ids = np.ascontiguousarray(self.material_ids, np.int32).reshape(-1)
        T = self.num_triangles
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
        for light in self.lights:
            if not (np.isfinite(light.to_world).all() and np.isfinite(light.energy)
                    and np.isfinite(light.color).all()):
                raise SceneError(f"light '{light.name}' has a value that is NaN or infinite")
        if not np.isfinite(self.world).all():
            raise SceneError("the world colour or strength is NaN or infinite")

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
