"""Read a dataset: `open_dataset(path)` (exported as `render.dataset.open`) gives a `Dataset` of
samples whose arrays are read from the files on first access."""
from __future__ import annotations

import functools
import json
import os
from collections.abc import Iterator
from typing import Any

import numpy as np

from .card import read_card
from .formats import decode_exr, decode_mask, decode_png, decode_ply
from .layout import CENTRELINES, FRAME, RADIANCE, ROI, SAMPLE_JSON, TOF_EXR, TOF_PLY, TRUTH, VEIN_ID
from .manifest import Record, dataset_hash, read_manifest
from .store import Store

__all__ = ["open_dataset", "Dataset", "SampleView", "CameraView"]


class CameraView:
    """One camera of one sample. Arrays are read on first access and kept."""

    def __init__(self, store: Store, sample_id: str, name: str, info: dict[str, Any]) -> None:
        self._store, self._folder, self.name, self.info = store, f"{sample_id}/{name}", name, info
        self.kind: str = info["kind"]
        self.bit_depth: int = info["bit_depth"]
        self.bands_nm = np.asarray(info["bands_nm"], float)

    def _read(self, name: str) -> bytes:
        return self._store.read_bytes(f"{self._folder}/{name}")

    @functools.cached_property
    def calibration(self) -> dict[str, Any]:
        """K (3x3 px), dist (5), R (3x3), t_mm (3), width, height: X_cam = R X_world + t (OpenCV)."""
        cal = self.info["calibration"]
        return {k: (np.asarray(v, float) if isinstance(v, list) else v) for k, v in cal.items()}

    @functools.cached_property
    def frame(self) -> np.ndarray:
        """uint16 sensor frame (DN)."""
        return decode_png(self._read(FRAME))

    @property
    def image(self) -> np.ndarray:
        """The frame as float64 in [0, 1]: DN / (2**bit_depth - 1)."""
        return self.frame.astype(np.float64) / ((1 << self.bit_depth) - 1)

    @functools.cached_property
    def _radiance(self) -> dict[str, np.ndarray]:
        return decode_exr(self._read(RADIANCE))

    @property
    def radiance(self) -> np.ndarray:
        """float32 radiance, W m^-2 sr^-1."""
        return self._radiance["radiance"]

    @property
    def electrons_mean(self) -> np.ndarray | None:
        """Noise-free photo-electrons per pixel (None for a TOF camera)."""
        return self._radiance.get("electrons_mean")

    @functools.cached_property
    def truth(self) -> dict[str, np.ndarray]:
        """float32 truth maps: surface_depth_mm, vein_depth_mm, vein_centre_depth_mm (H, W) and
        surface_point_mm, surface_normal (H, W, 3); NaN where undefined."""
        channels = decode_exr(self._read(TRUTH))
        out = {k: v for k, v in channels.items() if "." not in k}
        for name in ("surface_point_mm", "surface_normal"):
            out[name] = np.stack([channels[f"{name}.{axis}"] for axis in "XYZ"], axis=-1)
        return out

    @functools.cached_property
    def roi(self) -> np.ndarray:
        """bool: the pixel sees skin."""
        return decode_mask(self._read(ROI))

    @functools.cached_property
    def vein_id(self) -> np.ndarray:
        """uint16: 0 none, k = the k-th vein of the sample's `veins`."""
        return decode_png(self._read(VEIN_ID))

    @functools.cached_property
    def centrelines(self) -> dict[str, np.ndarray]:
        """bool 1 px centreline mask per vein name."""
        prefix = f"{CENTRELINES}/"
        names = [f[len(prefix):-len(".png")] for f in self.info["files"] if f.startswith(prefix)]
        return {name: decode_mask(self._read(f"{prefix}{name}.png")) for name in names}

    @functools.cached_property
    def tof(self) -> dict[str, np.ndarray] | None:
        """TOF maps (distance_mm, amplitude_dn, confidence, depth_sigma_mm, saturated), or None."""
        return decode_exr(self._read(TOF_EXR)) if TOF_EXR in self.info["files"] else None

    @functools.cached_property
    def point_cloud(self) -> dict[str, np.ndarray] | None:
        """TOF point cloud: x, y, z (mm, camera frame), amplitude_dn, confidence per pixel, or None."""
        return decode_ply(self._read(TOF_PLY)) if TOF_PLY in self.info["files"] else None


class SampleView:
    """One sample: its manifest record, `sample.json` (`info`) and cameras, all read lazily."""

    def __init__(self, store: Store, record: Record) -> None:
        self._store, self.record = store, record
        self.id, self.index, self.seed, self.parameters = record.id, record.index, record.seed, record.parameters

    @functools.cached_property
    def info(self) -> dict[str, Any]:
        return json.loads(self._store.read_bytes(f"{self.id}/{SAMPLE_JSON}"))

    @functools.cached_property
    def scene(self):
        """The resolved `scenes.Scene` of the sample."""
        from scenes import Scene

        return Scene.from_data(self.info["scene"])

    @functools.cached_property
    def cameras(self) -> dict[str, CameraView]:
        """Cameras in the scene's order (single cameras, then stereo pairs)."""
        order = [c["name"] for c in self.info["scene"]["cameras"]]
        order += [c for c in self.info["cameras"] if c not in order]
        return {n: CameraView(self._store, self.id, n, self.info["cameras"][n]) for n in order}

    @property
    def veins(self) -> list[dict[str, Any]]:
        """Per vein: id, name, radius_mm, diameter_mm, centre/top depth (mm), centreline_mm."""
        return self.info["veins"]

    def __repr__(self) -> str:
        return f"SampleView({self.id!r}, seed={self.seed}, parameters={self.parameters})"


class Dataset:
    """The samples of a dataset (skipped ones excluded), sorted by id. Iterate, `len`, index by
    position or id; `hash` pins the content (`render.dataset.manifest.dataset_hash`)."""

    def __init__(self, url: str | os.PathLike) -> None:
        self.store = Store(url)
        self.card = read_card(self.store)
        if self.card is None:
            raise ValueError(f"path: {self.store.url} holds no dataset.json; is it a dataset folder?")
        records, problems = read_manifest(self.store)
        if problems:
            raise ValueError(f"path: {'; '.join(problems)} (run `veinbench dataset verify`)")
        self.records = sorted(records, key=lambda r: r.id)
        self.skipped = [r for r in self.records if r.status != "ok"]
        self._samples = [SampleView(self.store, r) for r in self.records if r.status == "ok"]
        self._by_id = {s.id: s for s in self._samples}

    @property
    def hash(self) -> str:
        return dataset_hash(self.records)

    @property
    def ids(self) -> list[str]:
        return list(self._by_id)

    def __len__(self) -> int:
        return len(self._samples)

    def __iter__(self) -> Iterator[SampleView]:
        return iter(self._samples)

    def __getitem__(self, key: int | str) -> SampleView:
        if isinstance(key, str):
            if key not in self._by_id:
                raise KeyError(f"sample {key!r} is not in the dataset")
            return self._by_id[key]
        return self._samples[key]

    def to_leaderboard_samples(self, camera: str | None = None) -> list:
        """The frames of one camera per sample as plain scoring data (`leaderboard.Frame`, see
        `leaderboard.to_frames`); `benchmark.leaderboard.run_leaderboard` takes them as they are."""
        from .leaderboard import to_frames

        return to_frames(self, camera)


def open_dataset(path: str | os.PathLike) -> Dataset:
    """The dataset at `path` (a folder or an fsspec URL)."""
    return Dataset(path)
