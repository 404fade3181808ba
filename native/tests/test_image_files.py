"""Image files: written atomically (a reader never sees half a file, two writers never mix),
unreadable files raise, every channel finite."""
from __future__ import annotations

import multiprocessing
import os
import sys

import numpy as np
import pytest

from tempera import image_io

try:
    image_io.openimageio()
except ImportError:
    pytest.skip("OpenImageIO is not available", allow_module_level=True)


def image(value, size=128):
    rgba = np.full((size, size, 4), value, np.float32)
    rgba[..., 3] = 1.0
    return rgba


def keep_writing(path, value, times):
    for _ in range(times):
        image_io.write_exr(path, image(value), {"tempera:value": float(value)})


def test_readers_and_concurrent_writers_see_only_whole_files(tmp_path):
    """Two processes rewrite one EXR while this one reads it. Written in place, 85% of the
    reads failed and two writers left a corrupt file in 11 of 15 trials (issue 9)."""
    path = str(tmp_path / "shared.exr")
    image_io.write_exr(path, image(1.0), {"tempera:value": 1.0})
    context = multiprocessing.get_context("spawn")  # no fork of a threaded test process
    writers = [context.Process(target=keep_writing, args=(path, v, 15)) for v in (2.0, 3.0)]
    for w in writers:
        w.start()
    reads = 0
    while any(w.is_alive() for w in writers) or reads < 20:
        pixels, _, meta = image_io.read_exr(path)  # raises on a torn file
        value = meta["tempera:value"]
        assert value in (1.0, 2.0, 3.0) and np.all(pixels[..., 0] == value)  # one writer's
        reads += 1
    for w in writers:
        w.join()
        assert w.exitcode == 0
    assert [f for f in os.listdir(tmp_path) if f != "shared.exr"] == []  # no temporaries left


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "keep.exr"
    image_io.write_exr(str(path), image(1.0))
    before = path.read_bytes()
    with pytest.raises(ValueError):
        image_io.write_exr(str(path), np.zeros((4, 4, 3, 2), np.float32))  # not an image
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["keep.exr"]


@pytest.mark.parametrize("content", [b"", b"not an exr at all", b"v/1\x01" + b"\x00" * 64])
def test_read_exr_raises_on_a_file_it_cannot_read(tmp_path, content):
    path = tmp_path / "bad.exr"
    path.write_bytes(content)
    with pytest.raises(OSError, match="cannot read"):
        image_io.read_exr(str(path))


def test_variance_channels_stay_finite_for_huge_radiance(tmp_path):
    path = str(tmp_path / "hot.exr")
    variance = np.full((8, 8, 3), 1e39, np.float64)  # what a pixel at ~1.8e19 gives
    variance[0, 0] = np.inf
    variance[0, 1] = np.nan
    image_io.write_exr(path, image(1.0, size=8), extra={"variance": variance})
    pixels, channels, _ = image_io.read_exr(path)
    assert channels[4:] == ["variance.R", "variance.G", "variance.B"]
    assert np.isfinite(pixels).all()


def test_check_writable_names_the_reason(tmp_path):
    with pytest.raises(OSError, match="is a directory"):
        image_io.check_writable(str(tmp_path))
    (tmp_path / "f").write_text("x")
    with pytest.raises(OSError, match="is a file, not a directory"):
        image_io.check_writable(str(tmp_path / "f" / "x.exr"))
    if sys.platform.startswith("linux"):
        with pytest.raises(OSError, match="cannot write in '/proc'"):
            image_io.check_writable("/proc/x.exr")
    image_io.check_writable(str(tmp_path / "a" / "b" / "x.png"))
    assert (tmp_path / "a" / "b").is_dir() and not list((tmp_path / "a" / "b").iterdir())
