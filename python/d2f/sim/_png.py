"""A small lossless PNG writer and reader (8-bit RGB/grey and 16-bit grey), standard library only."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

__all__ = ["write_png", "read_png"]


def _chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write an (H, W) or (H, W, 3) uint8 image, or an (H, W) uint16 image, as PNG (atomically)."""
    image = np.asarray(image)
    if image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3:
        colour, depth, row = 2, 8, image.reshape(image.shape[0], -1)
    elif image.dtype == np.uint8 and image.ndim == 2:
        colour, depth, row = 0, 8, image
    elif image.dtype == np.uint16 and image.ndim == 2:
        colour, depth, row = 0, 16, image.astype(">u2").view(np.uint8).reshape(image.shape[0], -1)
    else:
        raise ValueError(f"expected an (H, W, 3) uint8, (H, W) uint8 or (H, W) uint16 image, got {image.dtype} {image.shape}")
    h, w = image.shape[:2]
    raw = np.concatenate([np.zeros((h, 1), np.uint8), np.ascontiguousarray(row)], axis=1).tobytes()
    data = (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, depth, colour, 0, 0, 0))
            + _chunk(b"IDAT", zlib.compress(raw, 6)) + _chunk(b"IEND", b""))
    from d2f._atomic import write_bytes_atomic

    write_bytes_atomic(path, data)


def read_png(path: str | Path) -> np.ndarray:
    """Read a PNG written by `write_png` (no interlace, filter type 0 rows only)."""
    data = Path(path).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path} is not a PNG file")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        tag, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if tag == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, colour = header[0], header[1], header[2], header[3]
    channels = 3 if colour == 2 else 1
    stride = w * channels * depth // 8
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, stride + 1)
    if np.any(raw[:, 0] != 0):
        raise ValueError(f"{path}: only unfiltered PNG rows are supported")
    pix = raw[:, 1:]
    if depth == 16:
        return pix.copy().view(">u2").astype(np.uint16).reshape(h, w)
    return pix.reshape(h, w, channels) if channels == 3 else pix.reshape(h, w).copy()
