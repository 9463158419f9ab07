"""Vein contrast of veinbench images against the independent Monte Carlo (project issue 11).

The reference numbers are the committed ones of results/vein_contrast_validation.json (written by
`python -m benchmark.vein_contrast_validation`, 10^6 packets per case); a small live run of the
independent code checks that they are still what that code gives. veinbench (fast interface,
similarity relation, as in the validation) is rendered here on the same scenes
(`benchmark.independent_mc.uniform_scene`). Tolerance: max(3σ, 10 % of the reference contrast),
σ the standard errors combined (issue 11)."""
import json
import math
from pathlib import Path

import pytest

from benchmark.independent_mc.reference import reference_contrast
from benchmark.independent_mc.uniform_scene import uniform_light_scene
from benchmark.vein_contrast_validation import CASES, agreement, veinbench_contrast

RESULTS = Path(__file__).resolve().parents[2] / "results" / "vein_contrast_validation.json"


def committed(band_nm: float, depth_mm: float, radius_mm: float) -> dict:
    rows = json.loads(RESULTS.read_text())["cases"]
    match = [r for r in rows if (r["band_nm"], r["centre_depth_mm"], r["radius_mm"]) == (band_nm, depth_mm, radius_mm)]
    assert len(match) == 1, f"results/vein_contrast_validation.json lacks the case {band_nm, depth_mm, radius_mm}"
    return match[0]["independent_fast"]


@pytest.mark.parametrize("case", [CASES[0], CASES[3]], ids=["940nm-top1mm", "1300nm-top1mm"])
def test_rendered_vein_contrast_matches_independent_reference(case):
    band, depth, radius = case
    ref = committed(band, depth, radius)
    scene = uniform_light_scene(depth, radius, band)
    rendered = veinbench_contrast(scene, band, spp=1024, repeats=4, seed=500)
    check = agreement(rendered["contrast"], rendered["se"], ref["contrast"], ref["se"])
    print(f"\n{band:g} nm, vein top {depth - radius:g} mm: veinbench fast {100 * rendered['contrast']:.2f} ± "
          f"{100 * rendered['se']:.2f} %, independent {100 * ref['contrast']:.2f} ± {100 * ref['se']:.2f} % "
          f"(tolerance {100 * check['tolerance']:.2f} %)")
    assert check["agrees"], check


def test_committed_reference_is_what_the_independent_code_gives():
    band, depth, radius = CASES[0]
    ref = committed(band, depth, radius)
    live = reference_contrast(uniform_light_scene(depth, radius, band), band, "fast", packets=400_000, seed=9, batches=8)
    print(f"\nlive independent {100 * live.contrast[0]:.2f} ± {100 * live.contrast_se[0]:.2f} %, committed "
          f"{100 * ref['contrast']:.2f} ± {100 * ref['se']:.2f} %")
    assert abs(live.contrast[0] - ref["contrast"]) <= 3 * math.hypot(live.contrast_se[0], ref["se"])
