"""Build the Blender extension zip: the add-on, the tempera-render wheels and embreex's.

    python tools/build_extension.py [--python313 PATH] [--output dist/NAME.zip]

The cp311 wheel is built with this interpreter (Blender 4.2 to 5.0 embed Python 3.11), the
cp313 one with --python313 (Blender 5.1 and later); embreex's wheels come from PyPI. The
zip is made by Blender's own extension build tool (the one `blender --command extension
build` runs), which validates the manifest and the wheels' platforms.
"""
from __future__ import annotations

import argparse
import glob
import importlib.util
import os
import shutil
import subprocess
import sys
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADDON = os.path.join(ROOT, "addon")
STAGE = os.path.join(ROOT, "build", "extension")
EMBREEX = "4.4.0.post1"
EMBREEX_PLATFORM = "manylinux_2_28_x86_64"


def run(*cmd):
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)


def blender_ext_tool() -> str:
    """blender_ext.py from the bpy package: Blender's extension build command."""
    spec = importlib.util.find_spec("bpy")
    roots = spec.submodule_search_locations if spec else []
    for root in roots or []:
        found = glob.glob(os.path.join(root, "*", "scripts", "addons_core", "bl_pkg", "cli",
                                       "blender_ext.py"))
        if found:
            return sorted(found)[-1]
    sys.exit("build_extension: the bpy package (with Blender's extension tools) is not installed")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--python313", default="python3.13", help="a Python 3.13 interpreter")
    p.add_argument("--output", help="the zip to write (default dist/tempera-VERSION-linux-x64.zip)")
    args = p.parse_args()

    with open(os.path.join(ADDON, "blender_manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    output = args.output or os.path.join(
        ROOT, "dist", f"{manifest['id']}-{manifest['version']}-linux-x64.zip")

    # Stage a clean copy: the add-on sources without caches, and the wheels beside them.
    shutil.rmtree(STAGE, ignore_errors=True)
    shutil.copytree(ADDON, STAGE, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    wheels = os.path.join(STAGE, "wheels")
    os.makedirs(wheels)
    run(sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
        "-w", wheels, ROOT)
    # An isolated build: Python 3.13 gets scikit-build-core and nanobind of its own.
    run(args.python313, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", wheels, ROOT)
    for version in ("3.11", "3.13"):
        run(sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
            "--only-binary=:all:", "--python-version", version, "--platform", EMBREEX_PLATFORM,
            "-d", wheels, f"embreex=={EMBREEX}")

    listed = sorted(os.path.basename(w) for w in manifest["wheels"])
    built = sorted(os.listdir(wheels))
    if listed != built:
        sys.exit("build_extension: blender_manifest.toml lists other wheels than were built.\n"
                 f"  listed: {listed}\n  built:  {built}\nUpdate the manifest's `wheels`.")

    os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    run(sys.executable, blender_ext_tool(), "build", "--source-dir", STAGE,
        "--output-filepath", output)
    print(f"wrote {os.path.relpath(output, ROOT)}")


if __name__ == "__main__":
    main()
