"""`veinbench bench run` then `bench check` on a tiny rendered dataset: passes unchanged, fails
naming the method and metric when a detector is degraded."""
import dataclasses

import numpy as np
import pytest

import detectors
from benchmark.cli import main
from render.dataset import generate

TINY = {"cameras[0].width_px": 48, "cameras[0].height_px": 40, "cameras[0].fx": 180.0, "cameras[0].fy": 180.0,
        "cameras[0].cx": 23.5, "cameras[0].cy": 19.5, "render.similarity": True,
        "render.kernel.kernel_photons": 100_000, "render.kernel.profile_photons_per_bin": 2_000}
METHODS = "principal_curvature,sato"


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "data"
    generate(out, preset="bench-small", samples=2, seed=3, vary="fitzpatrick=II..III", overrides=TINY)
    return out


def test_run_then_check_passes_and_a_degraded_detector_fails(tiny_dataset, tmp_path, monkeypatch, capsys):
    results = tmp_path / "results"
    assert main(["bench", "run", "--dataset", str(tiny_dataset), "--methods", METHODS, "--out", str(results)]) == 0
    assert (results / "leaderboard.json").exists() and (results / "leaderboard.md").exists()
    committed = str(results / "leaderboard.json")
    assert main(["bench", "check", "--dataset", str(tiny_dataset), "--methods", METHODS, "--committed", committed]) == 0

    original = detectors.get

    def degraded(name, **params):
        detector = original(name, **params)
        if name != "sato":
            return detector

        def worse(image, mask=None):
            result = detector(image, mask)
            keep = np.zeros_like(result.mask)
            keep[::3] = True  # drop two rows in three of the detections
            return dataclasses.replace(result, mask=result.mask & keep)
        return worse

    monkeypatch.setattr(detectors, "get", degraded)
    capsys.readouterr()
    assert main(["bench", "check", "--dataset", str(tiny_dataset), "--methods", METHODS, "--committed", committed]) == 1
    out = capsys.readouterr().out
    assert "sato" in out and "f1" in out and "principal_curvature" not in out
