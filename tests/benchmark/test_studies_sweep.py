"""The band sweep end to end on three bands (renders): the physically expected ordering of vein
contrast beyond its Monte Carlo standard error, the named best band, the sensor choice and
auto-exposure; and the background estimator on a render without a vein."""
import argparse
import csv
import json
import math

import numpy as np

from benchmark.studies import cli
from benchmark.studies.contrast import background_mask, masked_mean, vein_contrast
from benchmark.studies.parameters import StudySetting
from benchmark.studies.evaluate import evaluate, study_detector
from benchmark.studies.study_scene import STUDY_KERNEL, StudyRig, study_scene, without_veins
from render.image import CameraRenderer
from render.sensors import load_sensor
from render.truth import camera_truth

K_SIGMA = 3.0


def test_band_sweep_orders_contrast_and_names_the_best_band(tmp_path):
    """A 2 mm-deep vein (centre) in Fitzpatrick II skin: IC(940 nm) exceeds IC(470 nm) (blue light
    barely reaches the vein, paper 2's NIR-vs-visible finding) and IC(1300 nm) (water absorption
    past 1150 nm shortens the light's reach) by more than 3 combined standard errors."""
    parser = argparse.ArgumentParser(prog="veinbench")
    cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["study", "sweep", "--param", "band=470,940,1300", "--param", "fitzpatrick=2",
                              "--param", "depth=2", "--out", str(tmp_path), "--quiet"])
    assert args.func(args) == 0
    data = json.loads((tmp_path / "sweep.json").read_text())
    rows = {row["band_nm"]: row for row in data["rows"]}
    nir = rows[940.0]
    for other in (470.0, 1300.0):
        gap = nir["ic"] - rows[other]["ic"]
        assert gap > K_SIGMA * math.hypot(nir["ic_se"], rows[other]["ic_se"]), (nir, rows[other])
    assert data["best"][0]["best"]["band_nm"] == 940.0
    with open(tmp_path / "sweep.csv") as f:
        assert len(list(csv.DictReader(f))) == 3
    assert (tmp_path / "sweep.png").stat().st_size > 10_000
    # auto sensor: silicon where it responds best, InGaAs beyond ~900 nm
    assert [rows[b]["sensor"] for b in (470.0, 940.0, 1300.0)] == ["firefly_mv_stereo", "goldeye_p032", "goldeye_p032"]
    # auto-exposure: the 99th percentile at half the full well, so the mean background stays below it
    full_well = load_sensor("goldeye_p032").emva.full_well_e
    assert 0.25 * full_well < nir["background_e"] <= 0.5 * full_well
    assert nir["snr"] > 5 and nir["saturated_fraction"] == 0


def test_background_estimator_floor_and_agreement_with_the_twin_reference():
    """On a render without a vein, IC against the skin 3 radii away measures only the LED bars'
    shading: below 0.012 (documented as 0.007), a sixth of the 2 mm vein's IC at 940 nm. With the
    vein, IC against the vein-free twin (same seed) is significant and agrees with the background
    estimate within that floor plus 3 combined standard errors."""
    rig = StudyRig(width_px=64, height_px=24, pixel_mm=0.375)
    scene = study_scene(StudySetting(), rig)
    truth = camera_truth(scene, scene.cameras[0])
    vein = (truth.vein_id > 0) & truth.roi
    bare = without_veins(scene)
    with_vein = CameraRenderer(scene, scene.cameras[0]).render_band(940.0, spp=64, seed=5)
    twin = CameraRenderer(bare, bare.cameras[0]).render_band(940.0, spp=64, seed=5)
    background = background_mask(vein, truth.roi, StudySetting().radius_mm / rig.pixel_mm)
    floor = vein_contrast(masked_mean(twin.radiance, twin.stderr, vein),
                          masked_mean(twin.radiance, twin.stderr, background))
    assert floor.ic < 0.012, floor
    iv = masked_mean(with_vein.radiance, with_vein.stderr, vein)
    against_twin = vein_contrast(iv, masked_mean(twin.radiance, twin.stderr, vein))
    against_skin = vein_contrast(iv, masked_mean(with_vein.radiance, with_vein.stderr, background))
    assert against_twin.ic > K_SIGMA * against_twin.ic_se, against_twin
    assert abs(against_twin.ic - against_skin.ic) < 0.012 + K_SIGMA * math.hypot(against_twin.ic_se, against_skin.ic_se)


def test_ic_standard_error_from_passes_matches_the_spread_over_seeds():
    """The kernel estimator's pixels share its tables, so the IC's error is not that of independent
    pixels: the per-pass spread (`pass_contrast_se`) must predict the scatter of IC over independent
    render seeds. Six seeds at a small budget, 940 nm, vein 2 mm deep, twin and background
    references; the ratio's 95 % range for 6 seeds (chi-square, 5 dof) with the per-render se
    itself from 8 batches is about [0.5, 1.6]. Guards against propagating per-pixel errors as
    independent, which understates the error here by ~5x."""
    budget = STUDY_KERNEL.model_copy(update={"kernel_photons": 50_000, "profile_photons_per_bin": 2_000})
    for reference in ("twin", "background"):
        rig = StudyRig(reference=reference, kernel=budget, width_px=48, height_px=16)
        detector = study_detector(rig)
        runs = [evaluate(StudySetting(band_nm=940.0, depth_mm=2.0), rig, detector, np.random.SeedSequence(seed))
                for seed in range(8)]
        spread = np.std([m.ic for m in runs], ddof=1)
        predicted = math.sqrt(np.mean([m.ic_se ** 2 for m in runs]))
        print(f"\n{reference}: IC spread over seeds {spread:.4f}, predicted {predicted:.4f}")
        assert 0.5 < spread / predicted < 1.5, (reference, spread, predicted)
