"""Atomic, deterministic writers: every file is written under a temporary name and renamed, so a
crash never leaves a half-written output; no timestamps go inside files."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np
import OpenEXR


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.name}.tmp-{os.getpid()}")


def write_text(path: str | Path, text: str) -> None:
    """UTF-8 text, written atomically."""
    path = Path(path)
    tmp = _temporary(path)
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def write_json(path: str | Path, data: Any) -> None:
    """JSON with sorted keys and a trailing newline."""
    path = Path(path)
    tmp = _temporary(path)
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True, default=_jsonable) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} as JSON")


def write_exr(path: str | Path, channels: Mapping[str, np.ndarray]) -> None:
    """Float32 OpenEXR (ZIP compression), one named channel per array (all the same H x W)."""
    path = Path(path)
    tmp = _temporary(path).with_suffix(".exr")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    data = {name: np.ascontiguousarray(a, dtype=np.float32) for name, a in channels.items()}
    with OpenEXR.File(header, data) as exr:
        exr.write(str(tmp))
    os.replace(tmp, path)


def read_exr(path: str | Path) -> dict[str, np.ndarray]:
    """All channels of an OpenEXR file as float32 arrays."""
    with OpenEXR.File(str(path)) as exr:
        return {name: np.array(channel.pixels) for name, channel in exr.channels().items()}


def write_png(path: str | Path, image: np.ndarray) -> None:
    """A uint8 or uint16 PNG (grey or RGB, RGB given in RGB order)."""
    path = Path(path)
    image = np.asarray(image)
    if image.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"image: PNG needs uint8 or uint16 pixels, got {image.dtype}")
    if image.ndim == 3:
        image = image[..., ::-1]
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise ValueError(f"could not encode {path.name} as PNG")
    tmp = _temporary(path)
    tmp.write_bytes(buf.tobytes())
    os.replace(tmp, path)


def preview(radiance: np.ndarray, percentile: float = 99.5) -> np.ndarray:
    """8-bit display image of linear radiance: scaled so the given percentile is white, then sRGB-like gamma."""
    finite = np.nan_to_num(np.asarray(radiance, float), nan=0.0)
    top = np.percentile(finite, percentile) or 1.0
    return (np.clip(finite / top, 0, 1) ** (1 / 2.2) * 255 + 0.5).astype(np.uint8)
