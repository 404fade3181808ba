#!/bin/sh
# Installs Mitsuba 3 for the benchmark only, beside the project's venv:
#   bench/mitsuba/.venv   pip `mitsuba` (and numpy)
#   bench/mitsuba/llvm    Debian's libllvm19, unpacked (not installed): Mitsuba's llvm
#                         variants need LLVM >= 16, and Debian 12's default LLVM 15 crashes
# bench/mitsuba/env.sh then points DRJIT_LIBLLVM_PATH at it. Safe to run again.
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
PYTHON=${PYTHON:-python3.11}
if [ ! -x "$HERE/.venv/bin/python" ]; then
    "$PYTHON" -m venv "$HERE/.venv"
fi
"$HERE/.venv/bin/python" -m pip install --quiet "mitsuba==3.9.1" numpy
if [ -z "$(ls "$HERE"/llvm/usr/lib/*/libLLVM.so.19* 2>/dev/null)" ]; then
    mkdir -p "$HERE/llvm"
    (cd "$HERE/llvm" && apt-get download libllvm19 >/dev/null && dpkg -x libllvm19_*.deb . && rm -f libllvm19_*.deb)
fi
. "$HERE/env.sh"
"$HERE/.venv/bin/python" -c "import mitsuba as mi; mi.set_variant('llvm_ad_rgb'); print('mitsuba', mi.__version__, 'llvm_ad_rgb ok')"
