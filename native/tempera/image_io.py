"""Image files through OpenImageIO: float32 RGBA EXR with metadata, and sRGB PNG.

Arrays here are (H, W, C) with row 0 at the top of the image, OpenImageIO's orientation.
OpenImageIO and PyOpenColorIO ship inside the bpy wheel without being on sys.path;
`openimageio()` and `opencolorio()` find them.
"""
from __future__ import annotations

import glob
import importlib.util
import json
import os
import sys
import tempfile

import numpy as np


def openimageio():
    """Import OpenImageIO: a standalone install, or the copy bundled inside bpy."""
    return _standalone_or_bundled("OpenImageIO")


def opencolorio():
    """Import PyOpenColorIO: a standalone install, or the copy bundled inside bpy."""
    return _standalone_or_bundled("PyOpenColorIO")


def _standalone_or_bundled(name: str):
    # Blender ships OpenImageIO and PyOpenColorIO in its own site-packages, which the pip
    # bpy module does not put on sys.path (inside a real Blender they import directly).
    try:
        return importlib.import_module(name)
    except ImportError:
        pass
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(f"{name} is not installed, and no bpy package bundles it")
    for root in spec.submodule_search_locations:
        pattern = os.path.join(root, "*", "python", "lib", "python3*", "site-packages")
        for path in sorted(glob.glob(pattern)):
            if os.path.isdir(os.path.join(path, name)):
                if path not in sys.path:
                    sys.path.append(path)
                return importlib.import_module(name)
    raise ImportError(f"bpy is installed but its bundled {name} was not found")


def check_writable(path: str) -> None:
    """OSError, saying why, unless a file can be written at `path`: the check render.py
    makes before a render, so that the render is not lost at the end. Missing directories
    are created (as writing would); a probe file is made there and removed."""
    path = os.path.abspath(path)
    if os.path.isdir(path):
        raise OSError("is a directory")
    directory = os.path.dirname(path)
    ancestor = directory
    while not os.path.exists(ancestor):
        ancestor = os.path.dirname(ancestor)
    if not os.path.isdir(ancestor):
        raise OSError(f"'{ancestor}' is a file, not a directory")
    try:
        os.makedirs(directory, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=directory, prefix=".tempera-probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        raise OSError(f"cannot write in '{directory}': {e.strerror or e}") from None


def _write(path: str, pixels: np.ndarray, fmt, channel_names=None, metadata=None) -> None:
    """Writes to a temporary file in the same directory, then renames it into place: a
    reader never sees a half-written file, and of two writers one wins whole."""
    oiio = openimageio()
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, fmt)
    if channel_names:
        spec.channelnames = tuple(channel_names)
    for key, value in (metadata or {}).items():
        if isinstance(value, bool):
            value = int(value)
        if isinstance(value, (int, np.integer)) and abs(int(value)) < 2**31:
            spec.attribute(key, int(value))
        elif isinstance(value, (float, np.floating)):
            spec.attribute(key, float(value))
        elif isinstance(value, str):
            spec.attribute(key, value)
        else:
            spec.attribute(key, json.dumps(value))
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    # OpenImageIO picks the format from the extension: the temporary name keeps it.
    fd, temporary = tempfile.mkstemp(dir=directory, prefix=f".{os.path.basename(path)}.",
                                     suffix=os.path.splitext(path)[1])
    os.close(fd)
    try:
        out = oiio.ImageOutput.create(temporary)
        if out is None:
            raise OSError(f"cannot write '{path}': {oiio.geterror()}")
        try:
            if not out.open(temporary, spec) or not out.write_image(pixels):
                raise OSError(f"cannot write '{path}': {out.geterror()}")
        finally:
            out.close()
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes it 0600
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_exr(path: str, rgba: np.ndarray, metadata=None, extra=None) -> None:
    """Float32 RGBA EXR. extra: {name: (H, W, k) array} written as further channels."""
    channels = [np.asarray(rgba, np.float32)]
    names = ["R", "G", "B", "A"]
    for name, arr in (extra or {}).items():
        arr = finite_float32(arr)  # finite like the RGBA
        arr = arr[..., None] if arr.ndim == 2 else arr
        channels.append(arr)
        names += [f"{name}.{c}" for c in "RGBA"[:arr.shape[2]]]
    pixels = np.ascontiguousarray(np.concatenate(channels, axis=2))
    _write(path, pixels, openimageio().FLOAT, names, metadata)


def read_exr(path: str):
    """(pixels (H, W, C) float32, channel names, metadata dict)."""
    oiio = openimageio()
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise OSError(f"cannot read '{path}': {oiio.geterror()}")
    try:
        spec = inp.spec()
        pixels = inp.read_image(oiio.FLOAT)
        if pixels is None or np.ndim(pixels) != 3:  # OpenImageIO's failure value
            raise OSError(f"cannot read '{path}': {inp.geterror() or 'unreadable pixels'}")
        meta = {a.name: a.value for a in spec.extra_attribs}
        return np.asarray(pixels, np.float32), list(spec.channelnames), meta
    finally:
        inp.close()


def finite_float32(values) -> np.ndarray:
    """float32 with what float32 cannot hold clamped to its largest value and NaN as 0: a
    variance above float32's range (radiance past ~1.8e19) is stored as FLT_MAX, not Inf."""
    big = float(np.finfo(np.float32).max)
    return np.nan_to_num(np.clip(np.asarray(values, np.float64), -big, big), nan=0.0).astype(np.float32)


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    x = np.clip(np.nan_to_num(x, nan=0.0, posinf=1.0), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def write_png(path: str, rgba: np.ndarray) -> None:
    """8-bit sRGB PNG with Blender's 'Standard' view transform (a plain sRGB curve)."""
    rgb = linear_to_srgb(np.asarray(rgba, np.float64)[..., :3])
    alpha = np.clip(np.asarray(rgba, np.float64)[..., 3:4], 0.0, 1.0)
    pixels = np.concatenate([rgb, alpha], axis=2)
    _write(path, np.ascontiguousarray((pixels * 255.0 + 0.5).astype(np.uint8)),
           openimageio().UINT8)
