"""User files read with bounds: sizes checked before bytes are read, image sizes before
pixels are decoded, YAML aliases before they are expanded."""

from __future__ import annotations

import os
import struct
import zlib

import cv2
import numpy as np
import pytest

from legvs.core.files import (
    MAX_IMAGE_PIXELS,
    check_image_size,
    decode_image,
    image_size,
    load_yaml,
    read_bytes,
)
from legvs.errors import InputError


def png_header(width: int, height: int) -> bytes:
    """A PNG that declares ``width x height`` (a few hundred bytes: a decompression bomb)."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    chunk = b"IHDR" + ihdr
    body = struct.pack(">I", len(ihdr)) + chunk + struct.pack(">I", zlib.crc32(chunk))
    return b"\x89PNG\r\n\x1a\n" + body + zlib.compress(b"\x00" * 1000)


def test_regular_files_are_read_whole_within_the_limit(tmp_path):
    f = tmp_path / "a.txt"
    f.write_bytes(b"x" * 100)
    assert read_bytes(f, "file", 100) == b"x" * 100
    with pytest.raises(InputError, match="at most 99 bytes, got 100"):
        read_bytes(f, "file", 99)


def test_a_sparse_huge_file_is_refused_by_its_size_before_reading(tmp_path):
    f = tmp_path / "sparse.yaml"
    with f.open("wb") as fh:
        fh.truncate(2 * 1024**3)
    with pytest.raises(InputError, match="2147483648 bytes"):
        read_bytes(f, "calibration file")


@pytest.mark.parametrize(("path", "kind"), [("/dev/zero", "a device"), (".", "a directory")])
def test_devices_and_directories_are_refused(path, kind):
    with pytest.raises(InputError, match=kind):
        read_bytes(path, "file")


def test_a_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "cam.yaml"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="FIFO"):
        read_bytes(fifo, "calibration file")  # no writer: a blocking open would hang here


def test_image_headers_give_the_size_before_decoding():
    assert image_size(png_header(12000, 12000)) == (12000, 12000)
    for ext in (".png", ".jpg", ".bmp", ".tiff", ".webp", ".pgm"):
        ok, data = cv2.imencode(ext, np.zeros((7, 13), np.uint8))
        assert ok and image_size(data.tobytes()) == (13, 7), ext
    assert image_size(b"not an image") is None


def test_a_decompression_bomb_is_refused_before_it_is_decoded(tmp_path):
    f = tmp_path / "bomb.png"
    f.write_bytes(png_header(50000, 50000))
    with pytest.raises(InputError, match=f"at most {MAX_IMAGE_PIXELS} pixels, got 50000x50000"):
        decode_image(f, "target.image")
    with pytest.raises(InputError, match="PNG, JPEG"):
        check_image_size(b"GIF8 garbage", "x")


def test_undecodable_images_are_one_line_errors(tmp_path):
    f = tmp_path / "cut.png"
    f.write_bytes(png_header(10, 10)[:40])
    with pytest.raises(InputError, match="cannot be decoded"):
        decode_image(f, "frame")


def test_yaml_nested_too_deep_is_an_input_error():
    with pytest.raises(InputError, match="nesting too deep"):
        load_yaml("a: " + "[" * 100_000 + "]" * 100_000, "deep.yaml")
