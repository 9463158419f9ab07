"""Paper 1 (Fernández & Armada 2017) on its three synthetic scenes: Table 1 (vein detection by the
adapted maximum curvature and by k-means, eqs. 5-7) and Table 2 (per-axis position error of points
mapped from the SWIR image onto the TOF camera's 3-D surface).

Per scene (`fernandez2017-hand-dorsum | -wrist | -forearm`):
- SWIR: the clean frame of the kernel estimator (`twin_render`: with and without veins from one
  set of tables, budgets `kernel`; one band at the LED peak, the monochromatic limit) at
  `swir_scale` of the GoldEye's 636×508 pixels, exposed at the preset's exposure by the sensor model, segmented by
  `fernandez2017_max_curvature` and `fernandez2017_kmeans` on the whole frame (the methods find the
  limb themselves, Otsu + 10/15 px dilations, pixel lengths times `swir_scale`). Scored as the
  paper did (Sect. 3): inside the mask the segmentation used (the AND of its two masks), against
  the exact geometric vein mask (`render.truth` vein ids) instead of hand labels;
- TOF: `render.capture` of the SR4000 (its own 850 nm illumination, path-length phasors from the
  same estimator, AMCW taps) at `tof_exposure_s`; a saturated pixel has no valid distance;
- registration (Sect. 2.2): the paper picked 5 control-point pairs in each of 20 scenes (N = 100);
  here `registration_pairs` skin points seen by both cameras are drawn over the three scenes with
  `render.truth.control_points`, their pixel positions get a hand-picking error of
  `picking_sigma_px`, are undistorted with each camera's calibration, and RANSAC
  (`detectors.geometry.ransac_rigid_2d`, threshold `ransac_threshold_px`, with scale because the
  cameras' focal lengths differ) gives the TOF→SWIR transform;
- Table 2: ten further control points per scene (as the paper's ten measured points) are mapped
  from their SWIR pixels onto the TOF xyz image and compared per axis with their true position in
  the TOF camera frame (`benchmark.metrics.position_error`); also the k-means vein pixels against
  the true skin point they see, and the z error after a skin offset calibration (the mean z error
  of the registration points subtracted, as a TOF distance calibration on skin would do).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

import detectors
import scenes
from benchmark.metrics import confusion_counts, pixel_metrics
from detectors.geometry import CameraCalibration, ransac_rigid_2d, swir_pixels_to_tof_points, undistort_pixels
from detectors.methods.fernandez2017 import Fernandez2017MaxCurvatureParams, masked_enhanced_images
from render.capture import capture
from render.camera_views import scaled_camera
from render.image import camera_model
from render.truth import CameraTruth, calibration, camera_truth, control_points
from scenes import Camera, KernelSettings, Scene

from .frames import expose
from .twin_render import render_twin
from .vein_detection import vein_shadow

__all__ = ["PAPER1_SCENES", "METHODS", "Paper1Settings", "SceneResult", "PairSet", "paper1_scene", "detection_scores",
           "registration_pairs", "register_tof_to_swir", "run_paper1"]

PAPER1_SCENES = ("fernandez2017-hand-dorsum", "fernandez2017-wrist", "fernandez2017-forearm")
METHODS = ("fernandez2017_max_curvature", "fernandez2017_kmeans")


@dataclass(frozen=True)
class Paper1Settings:
    """Everything the paper-1 run depends on (px, mm, s)."""

    scenes: tuple[str, ...] = PAPER1_SCENES
    swir_scale: float = 1.0
    #: The kernel estimator's budgets for the SWIR and TOF frames: a quarter of the default photons
    #: (~0.2 % render noise per SWIR pixel, below the GoldEye's shot noise).
    kernel: KernelSettings = KernelSettings(kernel_photons=500_000, profile_photons_per_bin=4_000)
    tof_exposure_s: float = 0.0013
    registration_pairs: int = 100
    picking_sigma_px: float = 0.5
    #: ε of eq. (4) in SWIR px: 3 × the picking error once the TOF's is scaled by f_swir / f_tof (~3.8)
    ransac_threshold_px: float = 6.0
    control_points_per_scene: int = 10
    seed: int = 2017

    def __post_init__(self) -> None:
        if not self.scenes:
            raise ValueError("scenes: give at least one paper-1 scene")
        if not 0 < self.swir_scale <= 1:
            raise ValueError(f"swir_scale: must be in (0, 1], got {self.swir_scale}")
        if not (isinstance(self.registration_pairs, int) and 2 * len(self.scenes) <= self.registration_pairs <= 10_000):
            raise ValueError(f"registration_pairs: must be an integer in [{2 * len(self.scenes)}, 10000], "
                             f"got {self.registration_pairs!r}")
        if not 0 < self.tof_exposure_s <= 0.0258:
            raise ValueError(f"tof_exposure_s: must be in (0, 0.0258] s (SR4000 integration), got {self.tof_exposure_s}")
        if not 0 <= self.picking_sigma_px <= 10:
            raise ValueError(f"picking_sigma_px: must be in [0, 10] px, got {self.picking_sigma_px}")
        if not 0 < self.ransac_threshold_px <= 50:
            raise ValueError(f"ransac_threshold_px: must be in (0, 50] px, got {self.ransac_threshold_px}")
        if not (isinstance(self.control_points_per_scene, int) and 1 <= self.control_points_per_scene <= 1000):
            raise ValueError(f"control_points_per_scene: must be an integer in [1, 1000], "
                             f"got {self.control_points_per_scene!r}")

    def record(self) -> dict[str, Any]:
        return {**{name: getattr(self, name) for name in self.__dataclass_fields__}, "kernel": self.kernel.model_dump()}


@dataclass(frozen=True)
class SceneResult:
    """One scene: Table 1 rows (method -> scores, the true vein share of the scored pixels and the
    rendered vein shadow 1 − ΣR/ΣT over the vein pixels, per cent), and
    for Table 2 the mapped and true control points and vein pixels (TOF frame, mm); the frame and
    segmentations for figures."""

    name: str
    detection: dict[str, dict[str, float]]
    control_mapped_mm: np.ndarray
    control_true_mm: np.ndarray
    vein_mapped_mm: np.ndarray
    vein_true_mm: np.ndarray
    image: np.ndarray
    masks: dict[str, np.ndarray]
    truth_mask: np.ndarray
    seconds: float


def paper1_scene(name: str, settings: Paper1Settings) -> Scene:
    """The preset with the similarity relation, the kernel estimator with the settings' budgets, one
    render band at the LED peak and the TOF camera's integration time set to `tof_exposure_s` (the
    presets' 3.3 ms saturates most skin pixels of the SR4000 model: median skin confidence 0)."""
    scene = scenes.load_scene(name)
    kinds = [c.kind for c in scene.cameras]
    if not {"swir", "tof"} <= set(kinds):
        raise ValueError(f"scenes: {name!r} must have a SWIR and a TOF camera, has {sorted(kinds)}")
    return scene.with_overrides(paths={"render.similarity": True, "render.bands_nm": [scene.leds[0].peak_nm],
                                       "render.estimator": "kernel", "render.kernel": settings.kernel.model_dump(),
                                       f"cameras[{kinds.index('tof')}].exposure_s": settings.tof_exposure_s})


def _camera(scene: Scene, kind: str) -> Camera:
    return next(c for c in scene.cameras if c.kind == kind)


def _calibration(camera: Camera) -> CameraCalibration:
    return CameraCalibration.from_camera_model(camera_model(camera))


def _detector(method: str, scale: float):
    """The method with its pixel lengths (dilation widths, maximum-curvature sigma) times `scale`."""
    widths = tuple(max(1, round(w * scale)) for w in Fernandez2017MaxCurvatureParams.model_fields["dilation_widths_px"].default)
    params: dict[str, Any] = {"dilation_widths_px": widths}
    if method == "fernandez2017_max_curvature":
        params["sigma"] = Fernandez2017MaxCurvatureParams.model_fields["sigma"].default * scale
    return detectors.get(method, **params)


def detection_scores(pred: np.ndarray, truth: np.ndarray, roi: np.ndarray) -> dict[str, float]:
    """Paper 1's eqs. 5-7 in per cent (TP = precision, accuracy, error rate) plus sensitivity and F1,
    over the `roi` pixels (`benchmark.metrics.pixel_metrics`)."""
    scores = pixel_metrics(confusion_counts(pred, truth, roi))
    return {"tp_percent": 100 * scores["precision"], "accuracy_percent": 100 * scores["accuracy"],
            "error_rate_percent": 100 * scores["error_rate"], "sensitivity_percent": 100 * scores["sensitivity"],
            "f1_percent": 100 * scores["f1"]}


@dataclass(frozen=True)
class PairSet:
    """Registration control-point pairs: picked pixels (N×2, raw and undistorted) in both cameras,
    the scene each comes from, and their true TOF-frame position (N×3 mm)."""

    tof_px: np.ndarray
    swir_px: np.ndarray
    swir_raw_px: np.ndarray
    scene_index: np.ndarray
    true_tof_mm: np.ndarray


def registration_pairs(scene_list: list[Scene], truths: list[dict[str, CameraTruth]], total: int,
                       picking_sigma_px: float, seed: int) -> PairSet:
    """`total` control-point pairs split evenly over the scenes (`render.truth.control_points` on
    full-resolution truths), with a Gaussian picking error of `picking_sigma_px` on every pixel."""
    rng = np.random.default_rng(seed)
    counts = [len(c) for c in np.array_split(np.arange(total), len(scene_list))]
    parts: dict[str, list[np.ndarray]] = {"tof": [], "swir": [], "raw": [], "scene": [], "mm": []}
    for index, (scene, truth, count) in enumerate(zip(scene_list, truths, counts)):
        swir, tof = _camera(scene, "swir"), _camera(scene, "tof")
        points = control_points(scene, truth, count, int(rng.integers(2**31)))
        picked = {name: points.pixels[name] + rng.normal(0.0, picking_sigma_px, points.pixels[name].shape)
                  for name in (swir.name, tof.name)}
        parts["tof"].append(undistort_pixels(picked[tof.name], _calibration(tof)))
        parts["swir"].append(undistort_pixels(picked[swir.name], _calibration(swir)))
        parts["raw"].append(picked[swir.name])
        parts["scene"].append(np.full(count, index))
        parts["mm"].append(points.camera_mm[tof.name])
    return PairSet(*(np.concatenate(parts[k]) for k in ("tof", "swir", "raw", "scene", "mm")))


def register_tof_to_swir(tof_px: np.ndarray, swir_px: np.ndarray, threshold_px: float, seed: int):
    """RANSAC TOF→SWIR similarity on undistorted pixel pairs (`detectors.geometry.ransac_rigid_2d`)."""
    return ransac_rigid_2d(tof_px, swir_px, threshold_px=threshold_px, max_trials=512, seed=seed, estimate_scale=True)


def _to_tof_frame(points_world_mm: np.ndarray, tof: Camera) -> np.ndarray:
    calib = calibration(tof)
    return points_world_mm @ calib["R"].T + calib["t"]


def _image_scene(scene: Scene, settings: Paper1Settings, seed: np.random.SeedSequence) -> dict[str, Any]:
    swir = scaled_camera(_camera(scene, "swir"), settings.swir_scale)
    tof = _camera(scene, "tof")
    render_seed, noise_seed, tof_seed = (int(s.generate_state(1)[0]) for s in seed.spawn(3))
    truth = camera_truth(scene, swir)
    band = scene.render.bands_nm[0]
    twin = render_twin(scene, swir, band, render_seed)
    _, image = expose(scene, swir, twin.radiance, band, swir.exposure_s, np.random.default_rng(noise_seed))
    shot = capture(scene, tof_seed, cameras=[tof.name])
    shadow, _ = vein_shadow(twin.with_passes, twin.without_passes, (truth.vein_id > 0) & truth.roi)
    return {"swir": swir, "tof": tof, "truth": truth, "image": image, "tof_capture": shot.cameras[tof.name],
            "shadow": shadow}


def run_paper1(settings: Paper1Settings, progress: Callable[[str], None] | None = None
               ) -> tuple[list[SceneResult], dict[str, Any]]:
    """Both tables' raw material for every scene, and the registration: transform, inlier count,
    number of pairs, and the skin offset calibration (mean z error of the pairs mapped to 3-D, mm)."""
    seeds = np.random.SeedSequence(settings.seed).spawn(len(settings.scenes) + 2)
    scene_list = [paper1_scene(name, settings) for name in settings.scenes]
    imaged = []
    for scene, seed in zip(scene_list, seeds):
        start = time.perf_counter()
        imaged.append({**_image_scene(scene, settings, seed), "start": start})
        if progress:
            progress(f"{scene.name}: rendered in {time.perf_counter() - start:.0f} s")
    # control points are pixel-exact on the full-resolution SWIR, as on the real rig
    truths = [{_camera(s, "swir").name: camera_truth(s, _camera(s, "swir")), i["tof"].name: i["tof_capture"].truth}
              for s, i in zip(scene_list, imaged)]
    pair_seed, ransac_seed = (int(s.generate_state(1)[0]) for s in seeds[-2:])
    pairs = registration_pairs(scene_list, truths, settings.registration_pairs, settings.picking_sigma_px, pair_seed)
    ransac = register_tof_to_swir(pairs.tof_px, pairs.swir_px, settings.ransac_threshold_px, ransac_seed)
    results, pair_errors = [], []
    for index, (scene, item) in enumerate(zip(scene_list, imaged)):
        tof, truth, image = item["tof"], item["truth"], item["image"]
        tof_frame = item["tof_capture"].tof
        xyz = np.where(tof_frame.saturated[..., None], np.nan, tof_frame.xyz_mm)  # no valid distance there
        full = _camera(scene, "swir")
        swir_cal, tof_cal = _calibration(full), _calibration(tof)
        detection, masks = {}, {}
        for method in METHODS:
            detector = _detector(method, settings.swir_scale)
            found = detector(image)
            roi = np.logical_and.reduce([m for m, _ in masked_enhanced_images(image, np.ones(image.shape, bool),
                                                                             detector.params)])
            detection[method] = {**detection_scores(found.mask, truth.vein_id > 0, roi),
                                 "vein_fraction_percent": 100 * float(np.mean((truth.vein_id > 0)[roi])),
                                 "vein_shadow_percent": 100 * item["shadow"],
                                 "scored_pixels": int(roi.sum())}
            masks[method] = found.mask & roi
        points = control_points(scene, truths[index], settings.control_points_per_scene,
                                int(seeds[index].spawn(1)[0].generate_state(1)[0]))
        mapped = swir_pixels_to_tof_points(points.pixels[full.name], swir_cal, tof_cal, ransac.transform, xyz)
        rows, cols = np.nonzero(masks["fernandez2017_kmeans"])
        full_px = np.stack([(cols + 0.5) / settings.swir_scale - 0.5, (rows + 0.5) / settings.swir_scale - 0.5], axis=1)
        vein_mapped = swir_pixels_to_tof_points(full_px, swir_cal, tof_cal, ransac.transform, xyz)
        vein_true = _to_tof_frame(truth.surface_point_mm[rows, cols], tof)
        mine = pairs.scene_index == index
        pair_errors.append(swir_pixels_to_tof_points(pairs.swir_raw_px[mine], swir_cal, tof_cal, ransac.transform, xyz)
                           - pairs.true_tof_mm[mine])
        results.append(SceneResult(scene.name, detection, mapped, points.camera_mm[tof.name], vein_mapped, vein_true,
                                   image, masks, truth.vein_id > 0, time.perf_counter() - item["start"]))
    errors = np.concatenate(pair_errors)
    z_offset = float(np.nanmean(errors[:, 2])) if np.isfinite(errors[:, 2]).any() else 0.0
    registration = {"transform": ransac.transform, "inliers": ransac.inlier_count, "pairs": len(pairs.tof_px),
                    "skin_z_offset_mm": z_offset}
    return results, registration
