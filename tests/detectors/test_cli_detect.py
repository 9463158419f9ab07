"""`veinbench detect` and `veinbench train-learned` on files."""
from __future__ import annotations

import argparse

import cv2
import numpy as np
import pytest

import detectors
from detectors import cli


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="veinbench")
    cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


@pytest.fixture
def frame_png(tmp_path, easy_scene):
    path = tmp_path / "frame.png"
    cli.write_png(path, np.rint(easy_scene.image * 65535).astype(np.uint16))  # a 16-bit sensor frame
    return path


def test_detect_writes_the_mask_and_an_overlay(tmp_path, frame_png, easy_scene, capsys):
    out, over = tmp_path / "mask.png", tmp_path / "overlay.png"
    roi = tmp_path / "roi.png"
    cli.write_png(roi, easy_scene.skin.astype(np.uint8) * 255)
    code = _run(["detect", str(frame_png), "--method", "chen2013", "--param", "min_length_px=60",
                 "--param", "scales_px=3,6,12", "--mask", str(roi), "--out", str(out), "--overlay", str(over)])
    assert code == 0
    mask = cv2.imread(str(out), cv2.IMREAD_UNCHANGED) > 0
    expected = detectors.get("chen2013", min_length_px=60)(cli.read_image(frame_png), easy_scene.skin).mask
    assert np.array_equal(mask, expected)
    picture = cv2.imread(str(over), cv2.IMREAD_COLOR)
    assert picture.shape == (508, 636, 3)
    b, g, r = (picture[..., i].astype(int) for i in range(3))
    tinted = (r > g + 60) & (r > b + 60)
    yellow = (r > 200) & (g > 200) & (b < 60)
    assert (tinted | yellow)[mask].mean() > 0.99 and not tinted[~mask].any()  # veins red, the rest grey
    text = capsys.readouterr().out
    assert text.startswith("chen2013: ") and '"min_length_px": 60' in text


def test_read_image_scales_8_and_16_bit_to_unit_range(tmp_path):
    ramp = np.arange(256, dtype=np.uint8).reshape(16, 16)
    cli.write_png(tmp_path / "a.png", ramp)
    cli.write_png(tmp_path / "b.png", ramp.astype(np.uint16) * 257)
    np.testing.assert_allclose(cli.read_image(tmp_path / "a.png"), ramp / 255.0, atol=1e-7)
    np.testing.assert_allclose(cli.read_image(tmp_path / "b.png"), ramp / 255.0, atol=1e-7)


def test_parse_param_types():
    assert cli.parse_param("sigma=3") == ("sigma", 3)
    assert cli.parse_param("segment_foreground=false") == ("segment_foreground", False)
    assert cli.parse_param("scales_px=3,6.5") == ("scales_px", [3, 6.5])
    assert cli.parse_param("weights=some/file.npz") == ("weights", "some/file.npz")
    with pytest.raises(ValueError, match="--param: expected key=value, got 'sigma'"):
        cli.parse_param("sigma")


def test_bad_parameter_is_one_clear_line_through_the_veinbench_command(frame_png, capsys):
    from benchmark.cli import main

    assert main(["detect", str(frame_png), "--method", "max_curvature", "--param", "sigma=-2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "veinbench detect: error: max_curvature: parameter 'sigma' = -2 is invalid: "
        "Input should be greater than 0; allowed: float, > 0.0 and <= 50.0"
    )


def test_list_shows_every_method(capsys):
    assert _run(["detect", "--list"]) == 0
    text = capsys.readouterr().out
    for name in detectors.available():
        assert f"\n{name}: " in "\n" + text
    assert "sigma: float, > 0.0 and <= 50.0 (default 5.0)" in text


def test_train_learned_subcommand_writes_weights(tmp_path, phantom, capsys):
    for i, (image, mask) in enumerate(phantom.training_pairs(n_images=1, seed=3000)):
        cli.write_png(tmp_path / f"f{i}_image.png", np.rint(image * 255).astype(np.uint8))
        cli.write_png(tmp_path / f"f{i}_mask.png", mask.astype(np.uint8) * 255)
    out = tmp_path / "w.npz"
    code = _run(["train-learned", "--source", str(tmp_path), "--out", str(out), "--samples-per-class", "500",
                 "--max-iter", "15", "--hidden", "8"])
    assert code == 0 and out.is_file()
    assert "learned_pixel: trained on 1 images" in capsys.readouterr().out
    veins = detectors.get("learned_pixel", weights=str(out))(phantom.training_pairs(n_images=1, seed=3001)[0][0])
    assert veins.mask.any()


def test_radiance_images_need_normalise(tmp_path, easy_scene, capsys):
    path = tmp_path / "radiance.npy"
    np.save(path, (easy_scene.image * 37.5).astype(np.float32))  # e.g. W m^-2 sr^-1, not [0, 1]
    with pytest.raises(ValueError, match=r"image: values span \[1.096, 23.61\], not \[0, 1\]; pass --normalise"):
        _run(["detect", str(path), "--method", "kmeans"])
    out = tmp_path / "m.png"
    assert _run(["detect", str(path), "--method", "fernandez2017_kmeans", "--normalise", "--out", str(out)]) == 0
    expected = detectors.get("fernandez2017_kmeans")(easy_scene.image / easy_scene.image.max()).mask
    assert np.array_equal(cv2.imread(str(out), cv2.IMREAD_UNCHANGED) > 0, expected)
