"""`bench-standard`: the stratified benchmark set, one seeded scene per frame, in three splits.

Every frame is its own scene (`standard_scenes`): one of the four sites of the two papers
(hand dorsum, anterior wrist and forearm: paper 1; antecubital fossa: paper 2) with a seeded vein
network (`scenes.networks`: branches, junctions, tapering, the fossa's H/N and M patterns), a
seeded melanin mottling, one band of 850/940/1050/1300/1550 nm from two LED line arrays, and one
320 × 256 px camera: the NIR camera (Firefly MV silicon sensor, paper 2) at 850 nm and on half of
the 940 nm frames, the SWIR camera (GoldEye P-032 InGaAs, paper 1) on the other 940 nm frames and
at 1050–1550 nm (its QE is 0 at 850 nm). Exposure is metered per frame: the brightest 1 % of the
skin pixels at 60 % of the full well (`render.capture.capture(auto_exposure=...)`), as a camera's
auto-exposure would; frames are rendered with the kernel estimator and exposed through the EMVA
1288 sensor models.

Stratification, per split: Fitzpatrick I–VI, the bands and the sites are each balanced (every level
equally often, in a seeded order); BMI is a Latin hypercube over 18–40 kg m⁻²; each trunk vein's
diameter (1.5–4.5 mm) and top depth (from just below the dermis to 6 mm) are Latin-hypercube
quantiles of the range that fits the frame's subcutaneous fat (so thin subjects get shallower and
smaller veins, as a vein must lie inside the fat; the shallowest top is the skin's thickness,
1.1–2.2 mm by site, since a 1.5 mm vein cannot fit in a 1–2 mm dermis).

The splits have their own master seeds, so no scene is shared; learned methods see only `train`.
The scenes are pure functions of the split's seed (NumPy's PCG64 and float arithmetic rounded to
1 µm), so `recipe_sha256` is the same on every machine: it is what the leaderboard pins, because
the rendered bytes differ in the last bits between CPUs (Dr.Jit's LLVM code).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from materials.demographics import subcutaneous_fat_thickness_mm
from scenes import Scene
from scenes.errors import SceneError
from scenes.layer_defaults import default_thickness_mm
from scenes.networks import VeinBudget, network

__all__ = ["SPLITS", "NAME", "StandardSet", "standard_scenes", "recipe_sha256", "BANDS_NM", "REGIONS"]

NAME = "bench-standard"
#: Frames and master seed of each split.
SPLITS = {"train": (32, 101), "validation": (32, 102), "test": (300, 103)}
BANDS_NM = (850.0, 940.0, 1050.0, 1300.0, 1550.0)
REGIONS = ("hand_dorsum", "wrist_anterior", "forearm_anterior", "antecubital_fossa")
BMI_RANGE = (18.0, 40.0)
#: Frame size (px) and the lens: fx = fy = 800 px at 150 mm gives a 60 × 48 mm field of view.
WIDTH_PX, HEIGHT_PX, FOCAL_PX, DISTANCE_MM = 320, 256, 800.0, 150.0
FIELD_MM = (WIDTH_PX * DISTANCE_MM / FOCAL_PX, HEIGHT_PX * DISTANCE_MM / FOCAL_PX)
#: Metered exposure: the brightest 1 % of skin pixels at this fraction of the full well.
AUTO_EXPOSURE = 0.6
#: Limb radius range (mm) per curved site (ASSUMPTION: adult wrist, forearm and elbow circumferences
#: of ~16-19, 22-28 and 24-30 cm as circles).
LIMB_RADIUS_MM = {"wrist_anterior": (25.0, 30.0), "forearm_anterior": (35.0, 45.0), "antecubital_fossa": (38.0, 48.0)}
#: Kernel estimator budgets of every frame: an eighth of the defaults' photons, so by 1/sqrt(N) about 2.8 x
#: their measured ~0.1 % per-pixel render noise (~0.3 %, not measured on these frames), at the GoldEye's
#: shot noise at 60 % of its full well and a third of the Firefly's.
KERNEL = {"kernel_photons": 250_000, "profile_photons_per_bin": 2_000, "batches": 4, "depth_step_mm": 0.5}
#: Scene draws per frame before the split is refused (a network whose tubes cross without a junction).
MAX_DRAWS = 50


@dataclass(frozen=True)
class StandardSet:
    """One split of bench-standard: its name, frame count, master seed and scenes."""

    split: str
    seed: int
    scenes: tuple[Scene, ...]

    @property
    def samples(self) -> int:
        return len(self.scenes)

    @property
    def name(self) -> str:
        return f"{NAME}-{self.split}"


def _balanced(rng: np.random.Generator, levels, n: int) -> list:
    """`n` values that take every level equally often (up to one), in a seeded order."""
    values = [levels[i % len(levels)] for i in range(n)]
    return [values[i] for i in rng.permutation(n)]


def _latin(rng: np.random.Generator, n: int) -> np.ndarray:
    """`n` Latin-hypercube quantiles in [0, 1): one in each of n equal strata, in a seeded order."""
    return (rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n


def _quantile_pairs(rng: np.random.Generator, n: int) -> list[tuple[float, float]]:
    """`n` (diameter, depth) quantile pairs, each coordinate its own Latin hypercube."""
    diameters, depths = _latin(rng, n), _latin(rng, n)
    return list(zip(diameters.tolist(), depths.tolist()))


def _site(region: str, rng: np.random.Generator) -> dict:
    if region == "hand_dorsum":
        return {"kind": "planar", "region": region, "size_mm": [80.0, 100.0]}
    low, high = LIMB_RADIUS_MM[region]
    return {"kind": "forearm", "region": region, "radius_mm": round(float(rng.uniform(low, high)), 3),
            "length_mm": 200.0}


def _camera(kind: str, band_nm: float) -> dict:
    camera = {"name": kind, "kind": kind, "width_px": WIDTH_PX, "height_px": HEIGHT_PX,
              "fx": FOCAL_PX, "fy": FOCAL_PX, "cx": (WIDTH_PX - 1) / 2, "cy": (HEIGHT_PX - 1) / 2,
              "exposure_s": 1e-4,  # replaced by the metered exposure
              "position_mm": [0.0, 0.0, DISTANCE_MM], "look_at_mm": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    if kind == "nir":
        # A 50 nm bandpass centred on the LED (the Firefly's own file has paper 2's 850-1060 nm filter).
        camera |= {"sensor": "firefly_mv_stereo", "filter": {"cwl_nm": band_nm, "fwhm_nm": 50.0}}
    else:
        camera |= {"sensor": "goldeye_p032"}
    return camera


def _leds(band_nm: float) -> list[dict]:
    # Two line arrays of twelve diodes in the camera plane facing the skin, as paper 1's rig (its
    # arrays flank the camera; Epitex SMC template: 40 nm FWHM, 10 mW/sr, 55 deg half angle).
    return [{"name": name, "line": {"start_mm": [x, -40.0, DISTANCE_MM], "end_mm": [x, 40.0, DISTANCE_MM],
                                    "count": 12},
             "direction": [0.0, 0.0, -1.0], "peak_nm": band_nm, "fwhm_nm": 40.0,
             "radiant_intensity_mW_sr": 10.0, "half_angle_deg": 55.0}
            for name, x in (("left", -50.0), ("right", 50.0))]


def _skin_mm(region: str) -> float:
    return default_thickness_mm(region, "epidermis") + default_thickness_mm(region, "dermis")


def _frame(index: int, rng: np.random.Generator, region: str, fitzpatrick: int, bmi: float, band_nm: float,
           camera: str, quantiles: list[tuple[float, float]]) -> Scene:
    skin = _skin_mm(region)
    fat = subcutaneous_fat_thickness_mm(bmi, site="forearm")
    budget = VeinBudget(fat_top_mm=skin, fat_bottom_mm=skin + fat)
    reason = ""
    for _ in range(MAX_DRAWS):
        site = _site(region, rng)
        site["texture"] = [{"kind": "melanin", "amplitude": round(float(rng.uniform(0.1, 0.3)), 3),
                            "feature_mm": round(float(rng.uniform(1.0, 4.0)), 3),
                            "seed": int(rng.integers(0, 2**62))}]
        # On a limb the network spans at most 1.2 radii across, so every vein stays on the top of it.
        across = FIELD_MM[0] if site["kind"] == "planar" else min(FIELD_MM[0], 1.2 * site["radius_mm"])
        veins = network(region, rng, budget, iter(quantiles), (across, FIELD_MM[1]))
        data = {"name": f"{NAME}-{index:05d}",
                "description": f"bench-standard frame {index}: {region}, Fitzpatrick {fitzpatrick}, BMI {bmi:.1f}, "
                               f"{band_nm:g} nm, {camera} camera",
                "site": site, "demographics": {"fitzpatrick": fitzpatrick, "bmi": round(bmi, 3)},
                "veins": veins, "cameras": [_camera(camera, band_nm)], "leds": _leds(band_nm),
                "render": {"bands_nm": [band_nm], "interface": "fast", "estimator": "kernel", "similarity": True,
                           "kernel": KERNEL, "max_depth": 3000, "seed": 0}}
        try:
            return Scene.from_data(data)
        except (SceneError, ValueError) as err:
            reason = str(err)
    raise ValueError(f"{NAME} frame {index}: no valid network in {MAX_DRAWS} draws; last: {reason}")


def standard_scenes(split: str) -> StandardSet:
    """The scenes of one split (`train`, `validation` or `test`) of bench-standard."""
    if split not in SPLITS:
        raise ValueError(f"split: must be one of {sorted(SPLITS)}, got {split!r}")
    n, seed = SPLITS[split]
    rng = np.random.default_rng(seed)
    regions = _balanced(rng, REGIONS, n)
    fitzpatricks = _balanced(rng, (1, 2, 3, 4, 5, 6), n)
    bands = _balanced(rng, BANDS_NM, n)
    bmis = BMI_RANGE[0] + _latin(rng, n) * (BMI_RANGE[1] - BMI_RANGE[0])
    pairs = _quantile_pairs(rng, 4 * n)
    frame_seeds = rng.integers(0, 2**62, n)
    nir_940 = iter(_balanced(rng, (True, False), sum(band == 940.0 for band in bands)))
    scenes = []
    for i in range(n):
        camera = "nir" if bands[i] == 850.0 or (bands[i] == 940.0 and next(nir_940)) else "swir"
        scenes.append(_frame(i, np.random.default_rng(int(frame_seeds[i])), regions[i], fitzpatricks[i],
                             float(bmis[i]), bands[i], camera, pairs[4 * i:4 * i + 4]))
    return StandardSet(split, seed, tuple(scenes))


def recipe_sha256(standard: StandardSet) -> str:
    """The sha256 of a split's scenes (plain JSON, sorted keys): the same on every machine."""
    data = [scene.model_dump(mode="json") for scene in standard.scenes]
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()
