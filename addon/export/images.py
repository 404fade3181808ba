"""Blender images → float32 RGBA arrays in scene linear, as Cycles sees them.

`load_image(image, owner, log)` returns an (H, W, 4) float32 array: Blender's scene linear
(Linear Rec.709), straight (unassociated) alpha, row 0 the bottom row of the image, which
is Blender's pixel order, so v = 0 samples row 0. The array is shared through a cache and
read-only: an image used by many materials or node trees is read once.

Pixels come from the file through OpenImageIO when there is one (packed images through a
temporary copy of their bytes), so that alpha is read as stored and every source takes
one path; `image.pixels` only for images that exist in Blender alone (generated, or
painted and not saved). Measured at 1024^2 RGBA on a loaded machine (CPU seconds): the
OpenImageIO read 0.09, the OCIO conversion 0.12, `image.pixels.foreach_get` 0.035 (the
raw values; the conversion would still be needed) and `image.pixels[:]` 0.22. The colour
space conversion is PyOpenColorIO with Blender's own OCIO config, so every colour space
Blender offers converts as it does in Blender.

What does not load renders magenta (1, 0, 1, 1), as in Cycles, with a warning that names
the image and its user.
"""
from __future__ import annotations

import os
import tempfile
from collections import OrderedDict
from typing import NamedTuple

import bpy
import numpy as np

from tempera.image_io import opencolorio, openimageio

MISSING_RGBA = (1.0, 0.0, 1.0, 1.0)     # Cycles' TEX_IMAGE_MISSING colour
SCENE_LINEAR = "scene_linear"           # the OCIO role Blender renders in
CACHE_BYTES = 2 << 30                   # least recently used images beyond this are dropped



class _Loaded(NamedTuple):
    signature: tuple        # what the pixels depend on (None: never cached)
    pixels: np.ndarray
    warnings: list
    premultiplied: bool     # the stored colour was premultiplied (and has been divided)


_cache: OrderedDict = OrderedDict()     # image key -> _Loaded
_textures: dict = {}                    # image key -> (the pixels it was built from, texture)
_ocio_config = None


def load_image(image, owner: str, log) -> np.ndarray:
    """(H, W, 4) float32, scene linear, straight alpha, row 0 at the bottom; read-only."""
    key = (image.name_full, image.library.filepath if image.library else "")
    signature = _signature(image)
    entry = _cache.get(key)
    if entry is None or signature is None or entry.signature != signature:
        warnings = []
        pixels, premultiplied = _load(image, warnings)
        pixels.flags.writeable = False
        entry = _Loaded(signature, pixels, warnings, premultiplied)
        if signature is not None:
            _cache[key] = entry
            _evict()
    if key in _cache:
        _cache.move_to_end(key)
    for message in entry.warnings:
        log.add(f"{owner}: {message}")
    return entry.pixels


def image_texture(image, owner: str, log):
    """The image as a native, mipmapped ImageTexture, stored as Cycles stores it.

    Built once per image, like its pixels. Cycles keeps 8-bit sRGB images as bytes: it
    premultiplies the encoded bytes with integer truncation, (value * alpha) // 255,
    interpolates them still encoded, and decodes after the lookup. The texture here holds
    the same values, so its lookups match Cycles' (interpolation in sRGB differs from
    interpolation in linear by up to several percent between contrasting texels). Other
    images are interpolated in scene linear, premultiplied when their alpha associates.
    """
    from tempera import _core
    pixels = load_image(image, owner, log)
    key = (image.name_full, image.library.filepath if image.library else "")
    cached = _textures.get(key)
    if cached is not None and cached[0] is pixels:
        return cached[1]
    associated = associates_alpha(image)
    entry = _cache.get(key)
    premultiplied = entry is not None and entry.pixels is pixels and entry.premultiplied
    if _kept_as_srgb_bytes(image):
        texels = _srgb_bytes(pixels, associated, premultiplied)
        texture = _core.ImageTexture(texels, associated_alpha=associated, srgb_encoded=True)
    else:
        texels = pixels.copy()
        if associated:
            texels[..., :3] *= texels[..., 3:4]
        data_bytes = _data_bytes(image, texels)
        texture = _core.ImageTexture(texels if data_bytes is None else data_bytes,
                                     associated_alpha=associated)
    _textures[key] = (pixels, texture)
    return texture


def _data_bytes(image, texels):
    """An 8-bit Non-Color image (a normal or roughness map) as its bytes, which hold its
    values exactly (as Cycles keeps it); None for any other image."""
    if image.is_float or image.colorspace_settings.name != "Non-Color":
        return None
    data = np.rint(np.clip(texels, 0.0, 1.0) * 255.0).astype(np.uint8)
    if np.abs(data / np.float32(255.0) - texels).max() > 1e-6:
        return None
    return np.ascontiguousarray(data)


def _kept_as_srgb_bytes(image) -> bool:
    return not image.is_float and image.colorspace_settings.name == "sRGB"


def _srgb_bytes(pixels: np.ndarray, associated: bool, premultiplied: bool) -> np.ndarray:
    """The 8-bit file's bytes again (the linear values round-trip exactly), premultiplied
    the way Cycles premultiplies them: (H, W, 4) uint8, which the texture keeps as bytes."""
    alpha = np.rint(np.clip(pixels[..., 3:4], 0.0, 1.0) * 255.0).astype(np.int32)
    stored = pixels[..., :3]
    if premultiplied:                      # load_image divided by alpha where it could
        a = pixels[..., 3:4]
        stored = np.where(a > 0, stored * a, stored)
    rgb = np.rint(np.clip(linear_to_srgb(stored), 0.0, 1.0) * 255.0).astype(np.int32)
    if associated and not premultiplied:
        rgb = rgb * alpha // 255          # integer truncation, as Cycles' byte images
    return np.ascontiguousarray(np.concatenate([rgb, alpha], axis=-1).astype(np.uint8))


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    """The exact sRGB encoding (the inverse of Cycles' color_srgb_to_linear)."""
    x = np.asarray(x, np.float32)
    return np.where(x <= 0.0031308, x * 12.92,
                    1.055 * np.maximum(x, 0.0031308) ** (1 / 2.4) - 0.055).astype(np.float32)


def associates_alpha(image) -> bool:
    """Whether colour is premultiplied by alpha for filtering, as Cycles does.

    Cycles filters images with associated alpha unless the alpha is data of its own
    (channel packed), ignored (alpha mode None) or the image is Non-Color data.
    """
    return image.alpha_mode not in {'CHANNEL_PACKED', 'NONE'} and not _is_data(image)


def clear_cache() -> None:
    _cache.clear()
    _textures.clear()


def ocio_config():
    """Blender's own OpenColorIO config (the one its colour management uses)."""
    global _ocio_config
    if _ocio_config is None:
        ocio = opencolorio()
        env = os.environ.get("OCIO")        # Blender honours $OCIO too
        path = env if env and os.path.isfile(env) else os.path.join(
            bpy.utils.resource_path('LOCAL'), "datafiles", "colormanagement", "config.ocio")
        _ocio_config = ocio.Config.CreateFromFile(path)
    return _ocio_config


# -- loading -------------------------------------------------------------------------------

def _load(image, warnings):
    """(pixels, whether the stored colour was premultiplied)."""
    name = f"image '{image.name}'"
    if image.source in {'SEQUENCE', 'MOVIE'}:
        warnings.append(f"{name} is an image {image.source.lower()}; only its first frame "
                        "is used")
    if image.source == 'TILED':
        warnings.append(f"{name} has UDIM tiles; only tile 1001 is used, on UVs 0-1")
    try:
        if image.source == 'GENERATED' or image.is_dirty:
            (pixels, encoded), straight_file = _from_blender(image), not image.is_float
        elif image.packed_file is not None:
            (pixels, straight_file), encoded = _from_packed(image), True
        else:
            (pixels, straight_file), encoded = _from_file(image, _file_path(image)), True
    except (OSError, RuntimeError, ValueError) as error:
        warnings.append(f"{name} cannot be loaded ({error}); rendered magenta, as in Cycles")
        return np.array(MISSING_RGBA, np.float32).reshape(1, 1, 4), False
    # Cycles premultiplies files that store straight alpha (PNG, TGA...) whatever the alpha
    # mode says, so 'Premultiplied' applies only where the format can hold it (EXR...).
    premultiplied = image.alpha_mode == 'PREMUL' and not straight_file and not _is_data(image)
    return _to_scene_linear(image, pixels, encoded, premultiplied, warnings), premultiplied


def _file_path(image) -> str:
    path = bpy.path.abspath(image.filepath_raw or image.filepath, library=image.library)
    if image.source == 'TILED':
        path = path.replace("<UDIM>", "1001").replace("<UVTILE>", "u1_v1")
    path = os.path.normpath(path)
    if not os.path.isfile(path):
        raise OSError(f"file '{path}' not found")
    return path


def _from_file(image, path: str):
    """(the file's own values (H, W, 4), row 0 at the bottom, alpha as stored; whether the
    format stores straight alpha)."""
    oiio = openimageio()
    config = oiio.ImageSpec()
    # OpenImageIO premultiplies formats that store straight alpha (PNG, TGA...) unless told
    # not to; the image's alpha mode says what the file holds, so read it as stored.
    config.attribute("oiio:UnassociatedAlpha", 1)
    inp = oiio.ImageInput.open(path, config)
    if inp is None:
        raise OSError(f"'{path}': {oiio.geterror()}")
    try:
        spec = inp.spec()
        data = inp.read_image(0, 0, 0, min(spec.nchannels, 4), oiio.FLOAT)
        if data is None:
            raise OSError(f"'{path}': {inp.geterror()}")
        alpha = spec.alpha_channel
        straight = spec.get_int_attribute("oiio:UnassociatedAlpha", 0) == 1
    finally:
        inp.close()
    data = np.asarray(data, np.float32).reshape(spec.height, spec.width, -1)
    return _rgba(data[::-1], alpha), straight


def _from_packed(image):
    suffix = os.path.splitext(image.filepath_raw or image.filepath)[1] or ".img"
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "packed" + suffix)
        with open(path, "wb") as f:
            f.write(image.packed_file.data)
        return _from_file(image, path)


def _from_blender(image):
    """image.pixels: byte buffers hold the file's encoded values, float buffers linear."""
    w, h = image.size
    if w == 0 or h == 0:
        raise ValueError("it has no pixels")
    c = image.channels
    flat = np.empty(w * h * c, np.float32)
    image.pixels.foreach_get(flat)
    return _rgba(flat.reshape(h, w, c), -1), not image.is_float


def _rgba(data: np.ndarray, alpha_channel: int) -> np.ndarray:
    """Grey, grey+alpha, RGB or RGBA → RGBA; without an alpha channel alpha is 1."""
    h, w, c = data.shape
    out = np.ones((h, w, 4), np.float32)
    out[..., :3] = data[..., :3] if c >= 3 else data[..., :1]
    if not 0 <= alpha_channel < c:
        alpha_channel = {2: 1, 4: 3}.get(c, -1)
    if alpha_channel >= 0:
        out[..., 3] = data[..., alpha_channel]
    return out


def _to_scene_linear(image, rgba: np.ndarray, encoded: bool, premultiplied: bool,
                     warnings) -> np.ndarray:
    if image.alpha_mode == 'NONE':
        rgba[..., 3] = 1.0
    if encoded and not _is_data(image):
        _convert(image, rgba, warnings)
    if premultiplied:
        # Converted as stored, then unpremultiplied, which is how Cycles reads such files.
        alpha = rgba[..., 3:4]
        np.divide(rgba[..., :3], alpha, out=rgba[..., :3], where=alpha > 0)
    if not np.isfinite(rgba).all():
        warnings.append(f"image '{image.name}' has NaN or infinite pixels; they are set to 0")
        np.nan_to_num(rgba, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
    return np.ascontiguousarray(rgba)


def _is_data(image) -> bool:
    settings = image.colorspace_settings
    return bool(getattr(settings, "is_data", False)) or settings.name in {"Non-Color", "Raw"}


def _convert(image, rgba: np.ndarray, warnings) -> None:
    """In place: the image's colour space → scene linear, through Blender's OCIO config."""
    config = ocio_config()
    source = image.colorspace_settings.name
    if config.getColorSpace(source) is None:
        warnings.append(f"image '{image.name}': colour space '{source}' is not in Blender's "
                        "OCIO config; sRGB is used")
        source = "sRGB"
    target = config.getColorSpace(SCENE_LINEAR).getName()
    if source == target:
        return
    processor = config.getProcessor(source, target).getDefaultCPUProcessor()
    rgb = np.ascontiguousarray(rgba[..., :3])
    processor.applyRGB(rgb)
    rgba[..., :3] = rgb


# -- the cache -----------------------------------------------------------------------------

def _signature(image):
    """What the pixels depend on; None for images that can change without a trace."""
    if image.source == 'GENERATED' or image.is_dirty:
        return None
    common = (image.source, image.colorspace_settings.name, image.alpha_mode,
              image.filepath_raw, image.frame_duration if image.source != 'FILE' else 0)
    if image.packed_file is not None:
        return common + ("packed", image.packed_file.size, hash(image.packed_file.data))
    try:
        stat = os.stat(_file_path(image))
        return common + ("file", stat.st_mtime_ns, stat.st_size)
    except OSError:
        return common + ("missing",)


def _evict() -> None:
    total = sum(entry.pixels.nbytes for entry in _cache.values())
    while total > CACHE_BYTES and len(_cache) > 1:
        key, entry = _cache.popitem(last=False)
        _textures.pop(key, None)
        total -= entry.pixels.nbytes
