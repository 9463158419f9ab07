"""The random walk against published slab references: MCML (Wang, Jacques & Zheng 1995, manual
Tables 6.1 and 6.2) and the adding-doubling method (Prahl; `iadpython`, quad_pts = 24).

Each Monte Carlo value must agree within max(0.5 % of the reference, 3 standard errors), the
standard error coming from independent passes of the same run.
"""
import json
import math
import subprocess
import sys

import iadpython as iad
import pytest

from render.slab import simulate_slab


def _agrees(value: float, stderr: float, reference: float) -> bool:
    return abs(value - reference) <= max(0.005 * abs(reference), 3 * stderr)


def test_mcml_table_6_1_thin_slab():
    """n = 1 slab, μa 1, μs 9 /mm, g 0.75, d 0.2 mm: Rd 0.09739, Tt 0.66096."""
    r = simulate_slab(1.0, 9.0, 0.75, 1.0, 0.2, paths=1_000_000, seed=11)
    assert _agrees(r.Rd, r.Rd_stderr, 0.09739), r
    assert _agrees(r.Tt, r.Tt_stderr, 0.66096), r
    assert r.Rsp == 0.0


def test_mcml_table_6_2_semi_infinite_matched_index():
    """Semi-infinite, n = 1.5, isotropic, albedo 0.9: total R 0.2600 = 0.04 specular + 0.2200 diffuse."""
    r = simulate_slab(0.1, 0.9, 0.0, 1.5, math.inf, paths=400_000, seed=12)
    assert r.Rsp == pytest.approx(0.04, abs=1e-12)
    assert _agrees(r.Rd, r.Rd_stderr, 0.2200), r
    assert r.Tt == 0.0


def test_isotropic_semi_infinite_albedo_0_9():
    """n = 1, isotropic, albedo 0.9, semi-infinite: R = 0.414947 (adding-doubling)."""
    r = simulate_slab(0.1, 0.9, 0.0, 1.0, math.inf, paths=400_000, seed=13)
    assert _agrees(r.Rd, r.Rd_stderr, 0.414947), r


# (albedo, optical thickness μt·d or inf, g, n): 24 cases spanning n 1 and 1.4, g 0 to 0.9,
# albedo 0.5 to 0.999, finite and semi-infinite.
AD_CASES = [
    (0.5, 1.0, 0.0, 1.0), (0.5, math.inf, 0.0, 1.4), (0.5, 2.0, 0.9, 1.4), (0.5, math.inf, 0.5, 1.0),
    (0.9, 0.5, 0.5, 1.0), (0.9, 4.0, 0.0, 1.4), (0.9, math.inf, 0.9, 1.0), (0.9, math.inf, 0.5, 1.4),
    (0.9, 1.0, 0.9, 1.4), (0.95, 2.0, 0.7, 1.0), (0.95, math.inf, 0.0, 1.4), (0.95, 8.0, 0.9, 1.0),
    (0.99, 1.0, 0.0, 1.0), (0.99, 4.0, 0.5, 1.4), (0.99, math.inf, 0.0, 1.0), (0.99, math.inf, 0.9, 1.4),
    (0.99, 10.0, 0.9, 1.4), (0.999, 2.0, 0.5, 1.0), (0.999, math.inf, 0.0, 1.4), (0.999, 10.0, 0.0, 1.0),
    (0.999, math.inf, 0.9, 1.0), (0.999, 20.0, 0.9, 1.4), (0.8, 3.0, 0.3, 1.4), (0.6, math.inf, 0.8, 1.4),
]


@pytest.mark.parametrize("albedo,tau,g,n", AD_CASES)
def test_adding_doubling(albedo, tau, g, n):
    mut = 10.0  # mm⁻¹; only albedo and optical thickness matter
    ur1, ut1, _, _ = iad.Sample(a=albedo, b=tau, g=g, n=n, quad_pts=24).rt()
    thickness = tau / mut
    paths = 100_000 if (albedo >= 0.99 and math.isinf(tau)) else 200_000
    r = simulate_slab(mut * (1 - albedo), mut * albedo, g, n, thickness, paths=paths, seed=hash((albedo, tau, g, n)) % 2**31)
    total_r = r.Rd + r.Rsp  # adding-doubling reports total reflectance, specular included
    assert _agrees(total_r, r.Rd_stderr, float(ur1)), (r, ur1)
    if math.isinf(tau):
        assert r.Tt == 0.0
    else:
        assert _agrees(r.Tt, r.Tt_stderr, float(ut1)), (r, ut1)
    assert r.truncated < 1e-4


def test_off_origin_beam_is_unbiased():
    """A beam 30 mm off the origin on both axes (42 mm from it) reproduces the reference within
    0.5 %: the walk crosses boundaries exactly, without Mitsuba's position-scaled ray offsets."""
    ur1, _, _, _ = iad.Sample(a=0.999, b=math.inf, g=0.0, n=1.4, quad_pts=24).rt()
    r = simulate_slab(0.002, 1.998, 0.0, 1.4, math.inf, paths=300_000, offset_mm=30.0, seed=14)
    assert 3 * r.Rd_stderr < 0.005 * ur1, "test needs a tighter standard error to resolve 0.5 %"
    assert abs(r.Rd + r.Rsp - ur1) <= 0.005 * ur1, (r, ur1)


def test_slab_command_prints_one_json_object():
    out = subprocess.run(
        [sys.executable, "-m", "benchmark.cli", "slab", "--mua", "1", "--mus", "9", "--g", "0.75",
         "--n", "1", "--thickness", "0.2", "--paths", "2e5", "--seed", "3", "--json"],
        capture_output=True, text=True, check=True)
    result = json.loads(out.stdout)
    assert {"Rd", "Rsp", "Tt", "Rd_stderr", "Tt_stderr"} <= result.keys()
    assert _agrees(result["Rd"], result["Rd_stderr"], 0.09739)


@pytest.mark.parametrize("flag,value,field", [("--mua", "-1", "mua_mm"), ("--g", "1.0", "g"),
                                               ("--thickness", "0", "thickness_mm"), ("--n", "0.5", "n")])
def test_slab_command_rejects_bad_input(flag, value, field):
    args = {"--mua": "1", "--mus": "9", "--g": "0.75", "--n": "1", "--thickness": "0.2"}
    args[flag] = value
    cmd = [sys.executable, "-m", "benchmark.cli", "slab", "--paths", "1000"]
    for k, v in args.items():
        cmd += [k, v]
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 2
    assert field in out.stderr and "must be in" in out.stderr
