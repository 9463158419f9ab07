"""Deterministic encoders/decoders (bytes in, bytes out) for the files of a sample.

PNG through OpenCV (no timestamp chunks), OpenEXR float32 with ZIP compression and single-threaded
encoding (only the default header attributes, no dates), binary little-endian PLY point clouds.
The same arrays always give the same bytes.
"""
from __future__ import annotations

import io
from collections.abc import Mapping

import cv2
import numpy as np
import OpenEXR

__all__ = ["encode_png", "decode_png", "encode_mask", "decode_mask", "encode_exr", "decode_exr",
           "encode_ply", "decode_ply"]

_PLY_TYPES = {"f4": "float", "f8": "double", "u1": "uchar", "u2": "ushort", "u4": "uint", "i4": "int"}
_PLY_DTYPES = {v: k for k, v in _PLY_TYPES.items()}


def encode_png(image: np.ndarray) -> bytes:
    """A single-channel uint8 or uint16 PNG."""
    image = np.asarray(image)
    if image.ndim != 2 or image.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"image: PNG needs a uint8 or uint16 (H, W) array, got {image.dtype} {image.shape}")
    ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 6])
    if not ok:
        raise ValueError("image: OpenCV could not encode it as PNG")
    return buf.tobytes()


def decode_png(data: bytes) -> np.ndarray:
    """The array of a PNG, with its stored bit depth."""
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise ValueError("PNG: the data is not a readable PNG")
    return image


def encode_mask(mask: np.ndarray) -> bytes:
    """A boolean mask as an 8-bit PNG (0 / 255, viewable)."""
    return encode_png(np.where(np.asarray(mask, bool), 255, 0).astype(np.uint8))


def decode_mask(data: bytes) -> np.ndarray:
    return decode_png(data) > 0


def encode_exr(channels: Mapping[str, np.ndarray]) -> bytes:
    """A float32 scanline OpenEXR with one channel per (H, W) array, ZIP compressed."""
    if not channels:
        raise ValueError("channels: an EXR needs at least one channel")
    arrays = {name: np.ascontiguousarray(a, dtype=np.float32) for name, a in channels.items()}
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) != 1 or len(next(iter(shapes))) != 2:
        raise ValueError(f"channels: need (H, W) arrays of one shape, got {sorted(shapes)}")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    out = io.BytesIO()
    with OpenEXR.File(header, arrays, num_threads=1) as exr:
        exr.write(out)
    return out.getvalue()


def decode_exr(data: bytes) -> dict[str, np.ndarray]:
    """Every channel of an EXR as a float32 (H, W) array."""
    with OpenEXR.File(io.BytesIO(data), separate_channels=True, num_threads=1) as exr:
        return {name: np.array(ch.pixels, dtype=np.float32) for name, ch in exr.channels().items()}


def encode_ply(properties: Mapping[str, np.ndarray]) -> bytes:
    """A binary little-endian PLY with one `vertex` element; `properties` maps a property name to
    an (N,) array (include `x`, `y`, `z` for a point cloud)."""
    columns = {name: np.asarray(v) for name, v in properties.items()}
    lengths = {v.shape for v in columns.values()}
    if not columns or len(lengths) != 1 or len(next(iter(lengths))) != 1:
        raise ValueError(f"properties: need (N,) arrays of one length, got {sorted(lengths)}")
    fields = []
    for name, v in columns.items():
        code = v.dtype.str.lstrip("<>|=")
        if code not in _PLY_TYPES:
            raise ValueError(f"properties.{name}: dtype {v.dtype} has no PLY type (use {sorted(_PLY_TYPES)})")
        fields.append((name, "<" + code))
    table = np.empty(next(iter(lengths))[0], dtype=fields)
    for name, v in columns.items():
        table[name] = v
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {table.size}"]
    header += [f"property {_PLY_TYPES[t[1:]]} {name}" for name, t in fields]
    return ("\n".join(header + ["end_header"]) + "\n").encode("ascii") + table.tobytes()


def decode_ply(data: bytes) -> dict[str, np.ndarray]:
    """The vertex properties of a PLY written by `encode_ply`."""
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        raise ValueError("PLY: no 'ply' magic or 'end_header' line")
    lines = data[:end].decode("ascii").splitlines()
    if "format binary_little_endian 1.0" not in lines:
        raise ValueError("PLY: only binary_little_endian 1.0 files are read")
    count = next(int(line.split()[2]) for line in lines if line.startswith("element vertex"))
    kinds = [line.split()[1:3] for line in lines if line.startswith("property")]
    unknown = sorted({kind for kind, _ in kinds} - set(_PLY_DTYPES))
    if unknown:
        raise ValueError(f"PLY: property types {unknown} are not read (allowed: {sorted(_PLY_DTYPES)})")
    fields = [(name, "<" + _PLY_DTYPES[kind]) for kind, name in kinds]
    body = data[end + len(b"end_header\n"):]
    table = np.frombuffer(body, dtype=fields, count=count)
    return {name: table[name].copy() for name, _ in fields}
