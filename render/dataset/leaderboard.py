"""A dataset's frames as plain scoring data (image, truth, ROI, per-vein covariates, meta).

`benchmark` sits above `render` in the import order: this module imports nothing from it;
`benchmark.leaderboard` turns each :class:`Frame` into its `Sample` (`benchmark.leaderboard.as_sample`).
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Frame", "to_frames", "default_camera"]


@dataclass(frozen=True)
class Frame:
    """One camera view of one dataset sample, ready to score (the fields of `benchmark.leaderboard.Sample`).

    ``image``: frame / (2**bit_depth - 1) in [0, 1]; ``truth_mask``/``roi``: bool HxW;
    ``truth_centreline``: union of the vein centrelines or None; ``vein_id_mask``: int HxW, 0 = no vein;
    ``veins``: per vein id ``{"depth_mm", "diameter_mm"}``; ``meta``: fitzpatrick, bmi, band_nm,
    site (region), camera_kind, sample, camera, seed.
    """

    id: str
    image: np.ndarray
    truth_mask: np.ndarray
    roi: np.ndarray
    truth_centreline: np.ndarray | None = None
    vein_id_mask: np.ndarray | None = None
    veins: Mapping[int, Mapping[str, float]] = field(default_factory=dict)
    meta: Mapping[str, Any] = field(default_factory=dict)


def default_camera(sample) -> str:
    """The first camera of the sample's scene that is not a TOF camera."""
    for name, view in sample.cameras.items():
        if view.kind != "tof":
            return name
    raise ValueError(f"camera: sample {sample.id} has no SWIR/NIR camera; name one of {list(sample.cameras)}")


def _band_nm(sample) -> float:
    leds = sample.info["scene"]["leds"]
    peaks = {led["peak_nm"] for led in leds}
    return float(peaks.pop()) if len(peaks) == 1 else float(sample.info["scene"]["render"]["bands_nm"][0])


def _veins(sample, view) -> dict[int, dict[str, float]]:
    """Per vein id seen by the camera: diameter and the median depth of the vein's top below the
    skin over its pixels (centre depth of the nearest centreline point minus the radius)."""
    ids = view.vein_id
    centre = view.truth["vein_centre_depth_mm"]
    out = {}
    for vein in sample.veins:
        pixels = ids == vein["id"]
        if pixels.any():
            out[vein["id"]] = {"depth_mm": float(np.nanmedian(centre[pixels]) - vein["radius_mm"]),
                               "diameter_mm": float(vein["diameter_mm"])}
    return out


def to_frames(dataset, camera: str | None = None) -> list[Frame]:
    """One :class:`Frame` per dataset sample: image = frame / (2**bit_depth - 1), truth_mask = vein_id > 0,
    roi, the union of the vein centrelines, vein ids with per-vein depth/diameter, and meta
    (fitzpatrick, bmi, band_nm = LED peak, site region, camera kind, sample, camera, seed). `camera` defaults to the first
    non-TOF camera of each sample."""
    samples = []
    for sample in dataset:
        name = camera or default_camera(sample)
        if name not in sample.cameras:
            raise ValueError(f"camera: {name!r} is not a camera of sample {sample.id}; it has {list(sample.cameras)}")
        view = sample.cameras[name]
        ids = view.vein_id.astype(np.int64)
        lines = list(view.centrelines.values())
        demographics = sample.info["scene"]["demographics"]
        samples.append(Frame(
            id=f"{sample.id}/{name}", image=view.image, truth_mask=ids > 0, roi=view.roi,
            truth_centreline=np.logical_or.reduce(lines) if lines else None, vein_id_mask=ids,
            veins=_veins(sample, view),
            meta={"fitzpatrick": demographics["fitzpatrick"], "bmi": demographics["bmi"], "band_nm": _band_nm(sample),
                  "site": sample.info["scene"]["site"]["region"], "camera_kind": view.kind,
                  "sample": sample.id, "camera": name, "seed": sample.seed},
        ))
    return samples
