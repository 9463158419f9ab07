"""Needle detection (grayscale Hough transform + Harris tip) and tracking (LK flow + NCC template).

Images: 320×240 (paper 2's processing size), a 4 px wide bright needle (contrast 0.3 on a 0.45 ± 0.05
smooth background, noise σ 0.01) entering from outside the view and tapering to a point over 8 px.
"""
import numpy as np
import pytest
from scipy import ndimage

from detectors.geometry import NeedleTracker, PointTracker, detect_needle, grayscale_hough_line
from detectors.geometry.synthetic import render_needle

SIZE = (320, 240)


def _truth_line(tip, angle):
    """(θ in [0, π), ρ) of the shaft through ``tip`` with direction ``angle``."""
    theta = (angle + np.pi / 2) % np.pi
    return theta, float(np.dot(tip, (np.cos(theta), np.sin(theta))))


def _cases(count=12, seed=5):
    rng = np.random.default_rng(seed)
    for i in range(count):
        angle = rng.uniform(0, 2 * np.pi)
        tip = np.array([160.0, 120.0]) + rng.uniform(-40, 40, 2)
        yield i, tip, angle, render_needle(SIZE, tip, angle, 400.0, width_px=4.0, taper_px=8.0, contrast=0.3, seed=i)


def test_grayscale_hough_finds_the_shaft_line():
    for _, tip, angle, image in _cases():
        theta, rho = grayscale_hough_line(image, width_px=4.0)
        true_theta, true_rho = _truth_line(tip, angle)
        d_theta = (theta - true_theta + np.pi / 2) % np.pi - np.pi / 2
        assert abs(np.degrees(d_theta)) < 0.2  # measured ≤ 0.13°
        # Distance of the true tip from the detected line.
        assert abs(np.dot(tip, (np.cos(theta), np.sin(theta))) - rho) < 0.5


def test_tip_from_harris_corner_and_shaft_profile():
    """Tip error is mostly along the shaft: the last ~1.5 px of the taper are fainter than half the shaft."""
    for _, tip, angle, image in _cases():
        detection = detect_needle(image, width_px=4.0)
        direction = np.array([np.cos(angle), np.sin(angle)])
        error = np.asarray(detection.tip_xy) - tip
        assert np.linalg.norm(error) < 2.5  # measured 0.4–2.1 px
        assert abs(error @ np.array([-direction[1], direction[0]])) < 0.5
        assert np.linalg.norm(np.asarray(detection.corner_xy) - tip) < 5.0
        assert detection.direction @ direction > np.cos(np.deg2rad(0.5))  # base → tip orientation


def test_blunt_tip_and_dark_needle():
    tip, angle = np.array([150.0, 100.0]), np.deg2rad(200.0)
    blunt = render_needle(SIZE, tip, angle, 400.0, width_px=4.0, taper_px=0.5, contrast=0.3, seed=1)
    assert np.linalg.norm(np.asarray(detect_needle(blunt).tip_xy) - tip) < 1.0
    dark = 1.0 - render_needle(SIZE, tip, angle, 400.0, width_px=4.0, taper_px=0.5, contrast=0.3, seed=1)
    assert np.linalg.norm(np.asarray(detect_needle(dark, bright=False).tip_xy) - tip) < 1.0


def test_known_needle_length_check():
    """Paper 2 checks the tip against the known needle length: here a 120 px needle fully in view."""
    tip, angle = np.array([200.0, 150.0]), np.deg2rad(30.0)
    image = render_needle(SIZE, tip, angle, 120.0, width_px=4.0, taper_px=0.5, contrast=0.3, seed=2)
    detection = detect_needle(image, expected_length_px=120.0, length_tolerance=0.05)
    assert detection.length_px == pytest.approx(120.0, abs=2.0)
    assert detection.length_ok is True
    assert detect_needle(image, expected_length_px=150.0, length_tolerance=0.05).length_ok is False
    assert detect_needle(image).length_ok is None


def test_tracking_follows_an_advancing_needle():
    """12 frames: the needle advances 1.5 px/frame, drifts 0.4 px/frame sideways and turns 0.3°/frame."""
    tip0, angle0 = np.array([140.0, 110.0]), np.deg2rad(25.0)

    def frame(k):
        angle = angle0 + np.deg2rad(0.3 * k)
        tip = tip0 + 1.5 * k * np.array([np.cos(angle0), np.sin(angle0)]) + np.array([0.0, 0.4 * k])
        return render_needle(SIZE, tip, angle, 400.0, seed=100, noise_seed=k), tip, angle

    image, tip, _ = frame(0)
    detection = detect_needle(image)
    initial_error = np.linalg.norm(np.asarray(detection.tip_xy) - tip)
    tracker = NeedleTracker(image, detection)
    for k in range(1, 13):
        image, tip, angle = frame(k)
        tracked_tip, tracked_angle = tracker.update(image)
        assert np.linalg.norm(tracked_tip - tip) < initial_error + 1.0  # measured drift ≤ 0.9 px
        assert abs(np.degrees(tracked_angle - angle)) < 0.1  # measured ≤ 0.013°
    # Without the flow prediction and template refinement (a frozen tip) the error grows to ~20 px.
    assert np.linalg.norm(np.asarray(detection.tip_xy) - tip) > 15.0


def test_point_tracker_follows_a_textured_site():
    """A cannulation site on skin texture, moved by a known sub-pixel shift per frame."""
    rng = np.random.default_rng(3)
    texture = rng.random((260, 340)).astype(np.float32)
    texture = ndimage.gaussian_filter(texture, 2.0)
    texture = (texture - texture.min()) / (texture.max() - texture.min())
    shift = np.array([0.7, -0.4])

    def frame(k):
        return ndimage.shift(texture, (-shift[1] * k, -shift[0] * k), order=3)[10:250, 10:330]

    start = np.array([150.0, 120.0])
    tracker = PointTracker(frame(0), start)
    for k in range(1, 9):
        point = tracker.update(frame(k))
        assert np.linalg.norm(point - (start - shift * k)) < 0.15
        assert tracker.score > 0.95


def test_bad_inputs_raise():
    image = render_needle(SIZE, (150, 100), 0.5, 400.0)
    with pytest.raises(ValueError, match="width_px must be > 0"):
        detect_needle(image, width_px=0)
    with pytest.raises(ValueError, match="expected_length_px must be > 0"):
        detect_needle(image, expected_length_px=-1)
    with pytest.raises(ValueError, match="frame must be a 2D grayscale"):
        PointTracker(np.zeros((4, 4, 3)), (1, 1))
