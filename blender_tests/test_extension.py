"""The extension zip (`make extension`) installs, enables and renders in a clean Blender.

Each test runs a fresh Python with its own empty Blender user directory
(BLENDER_USER_RESOURCES), installs the zip through Blender's own extension install call,
and renders a scene with the TEMPERA engine. The venv's own tempera and embreex are hidden
from that Python, so only the wheels inside the zip can serve them.

The bpy 5.3 variant (Python 3.13, the cp313 wheels) needs `.venv313`, which `make
venv313` creates, and the bpy 4.2 LTS variant (the oldest Blender the manifest accepts)
needs `.venv42` (`make venv42`); without them those tests are skipped, which keeps `make
test` lean. The scene is Blender's default cube, built in the child, so that every version
can read it.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tempera.image_io import read_exr

ROOT = Path(__file__).resolve().parents[1]
OTHER_BLENDERS = {"5.3": ROOT / ".venv313" / "bin" / "python",
                  "4.2": ROOT / ".venv42" / "bin" / "python"}

# Runs in the child: python -c CHILD ZIP OUTPUT.
CHILD = r'''
import importlib.machinery, json, sys

zip_path, out_path = sys.argv[1:3]
site_packages = [p for p in sys.path if p.endswith("site-packages")]


class OnlyExtensionWheels:
    """Finds tempera and embreex only outside the interpreter's own site-packages."""

    def find_spec(self, name, path=None, target=None):
        if name not in ("tempera", "embreex"):
            return None
        elsewhere = [p for p in sys.path if p not in site_packages]
        spec = importlib.machinery.PathFinder.find_spec(name, elsewhere)
        if spec is None:
            raise ModuleNotFoundError(f"No module named {name!r} outside site-packages", name=name)
        return spec


sys.meta_path.insert(0, OnlyExtensionWheels())
import bpy

bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                         enable_on_install=True)
scene = bpy.context.scene  # the default cube, lamp and camera
scene.render.engine = "TEMPERA"
scene.tempera.samples = 4
scene.render.resolution_x, scene.render.resolution_y = 64, 48
scene.render.resolution_percentage = 100
scene.render.filepath = out_path
scene.render.use_file_extension = False
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
bpy.ops.render.render(write_still=True)

import embreex, tempera
print("RESULT " + json.dumps({"blender": bpy.app.version_string, "tempera": tempera.__file__,
                              "embreex": embreex.__file__}))
'''


def extension_zip():
    zips = sorted((ROOT / "dist").glob("tempera-*-linux-x64.zip"))
    if not zips:
        pytest.skip("no extension zip: run `make extension`")
    newest_source = max(p.stat().st_mtime for p in (ROOT / "addon").rglob("*")
                        if p.is_file() and "__pycache__" not in p.parts)
    if zips[-1].stat().st_mtime < newest_source:
        pytest.skip(f"{zips[-1].name} is older than addon/: run `make extension`")
    return zips[-1]


def install_and_render(python, tmp_path):
    out = tmp_path / "out.exr"
    env = {k: v for k, v in os.environ.items() if not k.startswith("BLENDER_")}
    env["BLENDER_USER_RESOURCES"] = str(tmp_path / "user")
    p = subprocess.run([str(python), "-c", CHILD, str(extension_zip()), str(out)],
                       capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    assert p.returncode == 0 and lines, p.stdout[-3000:] + p.stderr[-3000:]
    result = json.loads(lines[-1][len("RESULT "):])
    # The wheels were unpacked into the fresh user directory, and served the render.
    for module in ("tempera", "embreex"):
        assert Path(result[module]).is_relative_to(tmp_path / "user"), result
    pixels, channels, _ = read_exr(str(out))
    assert pixels.shape[:2] == (48, 64) and channels[:4] == ["R", "G", "B", "A"]
    assert np.isfinite(pixels).all() and pixels[..., :3].mean() > 0.02
    return result


def test_zip_installs_and_renders_in_a_clean_user_configuration(tmp_path):
    result = install_and_render(sys.executable, tmp_path)
    assert result["blender"].startswith("5.0")


@pytest.mark.parametrize("version", sorted(OTHER_BLENDERS))
def test_zip_installs_and_renders_in_other_blenders(version, tmp_path):
    python = OTHER_BLENDERS[version]
    if not python.exists():
        pytest.skip(f"no {python.parent.parent.name} (make {python.parent.parent.name[1:]}): "
                    f"the bpy {version} smoke test")
    result = install_and_render(python, tmp_path)
    assert result["blender"].startswith(version)
