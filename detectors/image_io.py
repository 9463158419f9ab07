"""Grey-level image files in and out: the readers and the atomic PNG writer shared by `veinbench detect`
and the learned baseline's training (a module of its own so that neither imports the other)."""
from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np


def read_image(path: Path) -> np.ndarray:
    """A grey-level image in [0, 1] from PNG/TIFF/JPEG (8 or 16 bit), OpenEXR or .npy (colour -> grey)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"image: no file {path}")
    suffix = path.suffix.lower()
    if suffix == ".npy":
        data = np.load(path, allow_pickle=False)
    elif suffix == ".exr":
        import OpenEXR

        with OpenEXR.File(str(path)) as exr:
            channels = exr.channels()
            name = next((c for c in ("Y", "L", "R", "RGB", "RGBA") if c in channels), next(iter(channels)))
            data = np.array(channels[name].pixels)
    else:
        data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if data is None:
            raise ValueError(f"image: cannot read {path} (not an image OpenCV knows)")
    if data.ndim == 3:
        data = data[..., :3].mean(axis=2) if suffix in (".npy", ".exr") else cv2.cvtColor(data[..., :3], cv2.COLOR_BGR2GRAY)
    if data.dtype == np.uint8:
        return data.astype(np.float32) / 255.0
    if data.dtype == np.uint16:
        return data.astype(np.float32) / 65535.0
    if data.dtype == bool:
        return data.astype(np.float32)
    return data.astype(np.float32)


def write_png(path: Path, array: np.ndarray) -> None:
    """Encode as PNG and write atomically (temporary name, then rename)."""
    path = Path(path)
    ok, encoded = cv2.imencode(".png", array)
    if not ok:
        raise ValueError(f"out: cannot encode an array of shape {array.shape} as PNG")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(encoded.tobytes())
    os.replace(tmp, path)
