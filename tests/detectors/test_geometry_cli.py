"""`veinbench calibrate` (detectors.geometry.cli) on rendered circle-grid views written to disk."""
import argparse
import json

import cv2
import numpy as np
import pytest

from detectors.geometry import CalibrationPattern, CameraCalibration
from detectors.geometry.cli import register
from detectors.geometry.synthetic import render_pattern


def _parse(argv):
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_calibrate_writes_a_calibration_that_matches_the_lens(tmp_path, capsys):
    truth = CameraCalibration([[400.0, 0, 161.0], [0, 400.0, 118.5], [0, 0, 1]], (-0.1, 0.02, 0, 0, 0), (320, 240))
    pattern = CalibrationPattern("circles", 7, 5, 12.0)
    rng = np.random.default_rng(4)
    centre = np.array([3.0, 2.0, 0.0]) * 12.0
    paths = []
    for i in range(12):
        rotation, _ = cv2.Rodrigues(rng.uniform(-0.5, 0.5, 3) * np.array([1.0, 1.0, 0.3]))
        translation = np.array([*rng.uniform(-15, 15, 2), rng.uniform(170, 260)]) - rotation @ centre
        path = tmp_path / f"view{i:02d}.png"
        cv2.imwrite(str(path), render_pattern(pattern, truth, rotation, translation))
        paths.append(str(path))
    out = tmp_path / "calib" / "camera.json"
    args = _parse(["calibrate", *paths, "--pattern", "circles", "--columns", "7", "--rows", "5",
                   "--pitch-mm", "12", "--fix-k3", "--out", str(out)])
    assert args.func(args) == 0
    record = json.loads(out.read_text())
    found = CameraCalibration.from_dict(record["calibration"])
    np.testing.assert_allclose(found.focal_px, truth.focal_px, rtol=2e-3)
    np.testing.assert_allclose(found.principal_point_px, truth.principal_point_px, atol=1.0)
    assert found.dist_coeffs[0] == pytest.approx(-0.1, abs=0.01) and found.dist_coeffs[4] == 0.0
    assert record["rms_px"] < 0.05 and len(record["used_views"]) >= 10
    assert "RMS" in capsys.readouterr().out
    assert not list(out.parent.glob("*.tmp"))


def test_calibrate_rejects_unreadable_images(tmp_path):
    bad = tmp_path / "not_an_image.png"
    bad.write_text("hello")
    args = _parse(["calibrate", str(bad), "--columns", "7", "--rows", "5", "--pitch-mm", "12",
                   "--out", str(tmp_path / "c.json")])
    with pytest.raises(ValueError, match="cannot read"):
        args.func(args)
    args = _parse(["calibrate", str(bad), "--columns", "2", "--rows", "5", "--pitch-mm", "12",
                   "--out", str(tmp_path / "c.json")])
    with pytest.raises(ValueError, match="columns and rows must be >= 3"):
        args.func(args)
