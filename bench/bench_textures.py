"""Texture memory: an 8-bit sRGB PNG, an 8-bit Non-Color PNG and a float EXR of the same
size as image textures of one material, through the exporter, with the bytes per texel each
takes in the core (mipmaps included). 8-bit images are kept as bytes, as Cycles keeps them.

    .venv/bin/python bench/bench_textures.py [--size 2048]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.append(os.path.join(ROOT, "native"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=2048)
    args = ap.parse_args()
    import bpy
    from addon.export.images import image_texture
    from addon.export.warning_log import WarningLog
    bpy.ops.wm.read_factory_settings(use_empty=True)
    n = args.size
    rows = []
    with tempfile.TemporaryDirectory() as directory:
        for name, fmt, depth, space in (("srgb8", 'PNG', '8', 'sRGB'),
                                        ("noncolor8", 'PNG', '8', 'Non-Color'),
                                        ("float", 'OPEN_EXR', '32', 'Linear Rec.709')):
            source = bpy.data.images.new(name, n, n, float_buffer=fmt == 'OPEN_EXR')
            source.generated_type = 'COLOR_GRID'
            path = os.path.join(directory, name + (".png" if fmt == 'PNG' else ".exr"))
            source.filepath_raw = path
            source.file_format = fmt
            source.save()
            image = bpy.data.images.load(path)
            image.colorspace_settings.name = space
            log = WarningLog()
            texture = image_texture(image, f"image '{name}'", log)
            rows.append({"image": name, "size": n, "kept_as_bytes": texture.stores_bytes,
                         "bytes": texture.memory_bytes,
                         "bytes_per_texel": round(texture.memory_bytes / (n * n), 2)})
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
