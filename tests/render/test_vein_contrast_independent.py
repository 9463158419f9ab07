"""Vein contrast of veinbench images against the independent Monte Carlo (project issues 11 and 24).

References: the independent code's fast-model axis contrasts of results/vein_contrast_reference.json
(`python -m benchmark.vein_contrast_reference`, 7·10⁷ packets per case, standard errors ~0.07
contrast points), on the scenes of `benchmark.independent_mc.uniform_scene`. veinbench (fast
interface, similarity relation, as in the validation) renders each as a twin: the axis camera with
and without the vein at the same seeds (`benchmark.vein_contrast_reference.twin_contrast`), so only
the paths that meet the vein add noise. Tolerance: 3σ, σ the two standard errors combined, with no
relative floor: a vein radius or absorption 10 % off moves the contrast by 2.4 or 0.5 points at
940 nm and 1.3 or 0.6 at 1300 nm (the reference file's `veinbench_sensitivity`), and each case
checks that its σ keeps the power to catch both (90 %). A small live run of the independent code
checks that the committed references are still what it gives, and the two committed sets agree."""
import json
import math
from pathlib import Path

import pytest
from scipy.stats import norm

from benchmark.independent_mc.reference import reference_contrast
from benchmark.independent_mc.uniform_scene import uniform_light_scene
from benchmark.vein_contrast_reference import twin_contrast
from benchmark.vein_contrast_validation import CASES

RESULTS = Path(__file__).resolve().parents[2] / "results"
K_SIGMA = 3.0
#: Smallest chance the test must have of failing for a vein radius or μa 10 % off.
POWER = 0.9


def committed(name: str, band_nm: float, depth_mm: float, radius_mm: float) -> dict:
    """The case's row of results/`name`.json."""
    rows = json.loads((RESULTS / f"{name}.json").read_text())["cases"]
    match = [r for r in rows if (r["band_nm"], r["centre_depth_mm"], r["radius_mm"]) == (band_nm, depth_mm, radius_mm)]
    assert len(match) == 1, f"results/{name}.json lacks the case {band_nm, depth_mm, radius_mm}"
    return match[0]


def power(shift: float, sigma: float) -> float:
    """Chance that |N(shift, σ)| exceeds K_SIGMA σ: a bias of `shift` failing the test."""
    z = abs(shift) / sigma
    return float(norm.sf(K_SIGMA - z) + norm.cdf(-K_SIGMA - z))


@pytest.mark.parametrize("case, spp, repeats", [(CASES[0], 2048, 4), (CASES[3], 4096, 5)],
                         ids=["940nm-top1mm", "1300nm-top1mm"])
def test_rendered_vein_contrast_matches_independent_reference(case, spp, repeats):
    band, depth, radius = case
    row = committed("vein_contrast_reference", band, depth, radius)
    ref, shift = row["independent_fast"], row["veinbench_sensitivity"]
    values, _ = twin_contrast(uniform_light_scene(depth, radius, band), band, spp, repeats, seed=500)
    contrast, se = float(values.mean()), float(values.std(ddof=1) / math.sqrt(repeats))
    sigma = math.hypot(se, ref["se"])
    print(f"\n{band:g} nm, vein top {depth - radius:g} mm: veinbench fast {100 * contrast:.2f} ± {100 * se:.2f} %, "
          f"independent {100 * ref['contrast']:.2f} ± {100 * ref['se']:.2f} % (tolerance {100 * K_SIGMA * sigma:.2f} %; "
          f"power against radius -10 % {power(shift['radius_minus_10pc'], sigma):.3f}, vein μa +10 % "
          f"{power(shift['vein_mua_plus_10pc'], sigma):.3f})")
    assert abs(contrast - ref["contrast"]) <= K_SIGMA * sigma
    assert power(shift["radius_minus_10pc"], sigma) >= POWER and power(shift["vein_mua_plus_10pc"], sigma) >= POWER


def test_committed_references_are_what_the_independent_code_gives():
    band, depth, radius = CASES[0]
    live = reference_contrast(uniform_light_scene(depth, radius, band), band, "fast", packets=400_000, seed=9, batches=8)
    print(f"\nlive independent {100 * live.contrast[0]:.2f} ± {100 * live.contrast_se[0]:.2f} %")
    for name in ("vein_contrast_reference", "vein_contrast_validation"):
        ref = committed(name, band, depth, radius)["independent_fast"]
        assert abs(live.contrast[0] - ref["contrast"]) <= K_SIGMA * math.hypot(live.contrast_se[0], ref["se"]), name
    for band, depth, radius in (CASES[0], CASES[3]):  # two runs of the same code, other seeds and packets
        precise, earlier = (committed(name, band, depth, radius)["independent_fast"]
                            for name in ("vein_contrast_reference", "vein_contrast_validation"))
        assert abs(precise["contrast"] - earlier["contrast"]) <= K_SIGMA * math.hypot(precise["se"], earlier["se"])
