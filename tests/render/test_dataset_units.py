"""Dataset building blocks: per-sample seeds, --vary parsing and sampling, deterministic file formats."""
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats

from render.dataset.formats import (decode_exr, decode_mask, decode_png, decode_ply, encode_exr, encode_mask,
                                    encode_png, encode_ply)
from render.dataset.seeds import sample_id, sample_seed
from render.dataset.vary import MAX_ATTEMPTS, draw, parameter_stream, parse_vary


def test_sample_seeds_depend_only_on_master_seed_and_index():
    seeds = [sample_seed(7, i) for i in range(2000)]
    assert len(set(seeds)) == 2000 and all(0 <= s < 2**63 for s in seeds)
    assert sample_seed(7, 1234) == seeds[1234]  # no dependence on how many were asked before
    assert not set(seeds) & {sample_seed(8, i) for i in range(2000)}
    # the top bits are uniform: mean of s / 2**63 over 2000 seeds is 1/2 within 4 standard errors
    assert abs(np.mean(np.array(seeds) / 2**63) - 0.5) < 4 * math.sqrt(1 / 12 / 2000)
    assert sample_id(12) == "s000012"
    with pytest.raises(ValueError, match=r"seed: must be an integer in \[0, 2\*\*63 - 1\]"):
        sample_seed(-1, 0)
    with pytest.raises(ValueError, match="index: must be an integer >= 0"):
        sample_seed(0, -3)


def test_vary_parses_categorical_numeric_and_listed_ranges_in_name_order():
    ranges = parse_vary("fitzpatrick=I..VI, bmi=18..40,band=850..1550,led_power=5|10|20")
    assert [r.name for r in ranges] == ["band_nm", "bmi", "fitzpatrick", "led_power_mW_sr"]
    band, bmi, fitz, power = ranges
    assert fitz.choices == (1, 2, 3, 4, 5, 6) and parse_vary("fitzpatrick=2..4")[0].choices == (2, 3, 4)
    assert (bmi.low, bmi.high) == (18.0, 40.0) and (band.low, band.high) == (850.0, 1550.0)
    assert power.choices == (5.0, 10.0, 20.0)
    assert parse_vary("bmi=18..40,fitzpatrick=I..VI") == parse_vary("fitzpatrick=I..VI,bmi=18..40")
    assert parse_vary("") == () and parse_vary(None) == ()


@pytest.mark.parametrize("text, message", [
    ("colour=1..2", "vary: unknown parameter 'colour'"),
    ("bmi=40..18", r"vary.bmi: '40..18' needs LOW <= HIGH"),
    ("bmi=a..b", "vary.bmi: 'a' is not a number"),
    ("fitzpatrick=I..VII", r"vary.fitzpatrick: 'VII' must be a type I..VI"),
    ("fitzpatrick=V..II", "vary.fitzpatrick: 'V..II' must go from a lower to a higher type"),
    ("bmi", "vary: 'bmi' must look like NAME=LOW..HIGH"),
    ("bmi=20..30,bmi=22..24", "vary: bmi given more than once"),
])
def test_vary_rejects_bad_ranges_naming_the_field(text, message):
    with pytest.raises(ValueError, match=message):
        parse_vary(text)


def test_vary_draws_are_uniform_and_reproducible_per_sample_seed():
    ranges = parse_vary("fitzpatrick=I..VI,bmi=18..40")
    draws = [draw(ranges, parameter_stream(sample_seed(0, i))) for i in range(3000)]
    assert draws[17] == draw(ranges, parameter_stream(sample_seed(0, 17)))
    bmi = np.array([d["bmi"] for d in draws])
    assert bmi.min() >= 18 and bmi.max() <= 40
    assert stats.kstest((bmi - 18) / 22, "uniform").pvalue > 1e-3
    counts = np.bincount([d["fitzpatrick"] for d in draws], minlength=7)[1:]
    assert stats.chisquare(counts).pvalue > 1e-3
    assert MAX_ATTEMPTS >= 10


def test_png_and_exr_round_trip_exactly():
    rng = np.random.default_rng(3)
    frame = rng.integers(0, 2**14, size=(12, 20)).astype(np.uint16)
    assert np.array_equal(decode_png(encode_png(frame)), frame) and decode_png(encode_png(frame)).dtype == np.uint16
    mask = rng.random((12, 20)) > 0.5
    assert np.array_equal(decode_mask(encode_mask(mask)), mask)
    depth = rng.random((12, 20)).astype(np.float32) * 5
    depth[0, :3] = np.nan
    channels = decode_exr(encode_exr({"depth_mm": depth, "radiance": depth * 2}))
    assert set(channels) == {"depth_mm", "radiance"}
    np.testing.assert_array_equal(channels["depth_mm"], depth)  # NaNs in place, bits equal
    with pytest.raises(ValueError, match="image: PNG needs a uint8 or uint16"):
        encode_png(depth)
    with pytest.raises(ValueError, match="channels: need"):
        encode_exr({"a": depth, "b": depth[:5]})


def test_ply_point_cloud_round_trips_and_is_read_by_vtk(tmp_path):
    pyvista = pytest.importorskip("pyvista")
    rng = np.random.default_rng(5)
    xyz = rng.normal(size=(50, 3)).astype(np.float32) * 100
    amp = rng.integers(0, 2**16, 50).astype(np.uint16)
    data = encode_ply({"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2], "amplitude": amp})
    back = decode_ply(data)
    assert np.array_equal(back["x"], xyz[:, 0]) and np.array_equal(back["amplitude"], amp)
    (tmp_path / "cloud.ply").write_bytes(data)
    mesh = pyvista.read(tmp_path / "cloud.ply")
    np.testing.assert_array_equal(np.asarray(mesh.points), xyz)


_ENCODE = """
import hashlib, numpy as np
from render.dataset.formats import encode_exr, encode_png, encode_ply
rng = np.random.default_rng(11)
a = rng.random((30, 40)).astype(np.float32)
parts = [encode_exr({"r": a, "d": a * 3}), encode_png((a * 65535).astype(np.uint16)),
         encode_ply({"x": a[0], "y": a[1], "z": a[2]})]
print(" ".join(hashlib.sha256(p).hexdigest() for p in parts))
"""


def test_encoders_give_the_same_bytes_in_two_processes():
    runs = [subprocess.run([sys.executable, "-c", _ENCODE], capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    assert runs[0] == runs[1]
    assert len(set(runs[0].split())) == 3
