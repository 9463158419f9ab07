"""How exactly each classic method's mode="reference" reproduces its paper, measured.

For every classic method: its reference mode and the independent transcription of its paper
(tests/detectors/transcriptions/, no code shared with detectors/) run on the method's synthetic test image
(8-bit dark veins of known width on a gradient, seeded noise, an ROI edge 12 px from the left); reported:
the pixels on which they disagree, the disagreement of the transcription's mutant (the one-line change the
test guards against, which the image must expose), and how far the scaled default is from the reference on
the same image. Maximum curvature is compared with tests/detectors/miura2007_reference.py. The table also
says what the scaled default changes and why. Paper 1's pipelines run on a raw frame (a limb on a dark
background) with their paper's 10 and 15 px dilations, both modes.

Run: `python -m benchmark.reference_modes`; writes results/reference_modes.{md,json}.
"""
from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
import time
from pathlib import Path
from types import ModuleType

import numpy as np

import detectors
from detectors.methods import chen2013
from detectors.preprocess import otsu_threshold
from render.io import write_json, write_text
from render.provenance import code_version

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
TESTS = ROOT / "tests" / "detectors"
#: The issue's bound: a reference mode may disagree with its transcription on at most this fraction of pixels.
MAX_DISAGREEMENT = 0.0005

#: Per method: the paper, the reference implementation whose conventions fill the paper's gaps, what the
#: scaled default does differently, and why.
ABOUT = {
    "wide_line_detector": (
        "Huang, Dai, Li, Tang & Li 2010 (ICPR)", "bob.bio.vein WideLineDetector (without its 0.24 rescale)",
        "r = 16 px and t = 3 levels instead of 5 and 1; g as a fraction (41/81) of the neighbours inside the "
        "image and the ROI, instead of the absolute 41 over every neighbour; border centres are evaluated",
        "the benchmark's veins are wider than a 5 px disc and its frames noisier than 1 level; the fraction keeps "
        "border and ROI-edge pixels from being biased towards 'vein'"),
    "max_curvature": (
        "Miura, Nagasaka & Miyatake 2007 (IEICE Trans. Inf. & Syst.)", "bob.bio.vein MaximumCurvature",
        "nothing: the default is the reference (sigma = 5)", "-"),
    "repeated_line_tracking": (
        "Miura, Nagasaka & Miyatake 2004 (Machine Vision and Applications)",
        "bob.bio.vein RepeatedLineTracking (without its 0.6 rescale; ending walks at a non-positive valley as the "
        "paper, where bob never does)",
        "walks batched and vectorised (NumPy Generator draws, start points with replacement from the ROI less 1 px); "
        "depths sampled bilinearly exactly r ahead and (W-1)/2 to the sides on the diagonals; every visited point "
        "counted (start and end included); no 2 x 2 closing",
        "3000 sequential walks cost seconds per frame in Python; the batched walk is the same algorithm at a "
        "fraction of the cost, with its own random stream"),
    "principal_curvature": (
        "Choi, Lee, Kim & Kim 2009 (Proc. SPIE 7251)", "bob.bio.vein PrincipalCurvature",
        "sigma = 6 px instead of 3; OpenCV kernels normalised to unit sum with replicated borders instead of SciPy's "
        "with mirrored ones; off-diagonal d(n_x)/dy instead of d(n_r)/dc; binarised at the median of the positive "
        "raw curvature instead of after bob's frame-wide [0, 1] rescale",
        "Choi's 3 px is for 320 x 128 px fingers (bob advises 6 for 672 x 380); the rescale makes the threshold "
        "depend on the lowest curvature anywhere in the frame"),
    "frangi": (
        "Frangi, Niessen, Vincken & Viergever 1998 (MICCAI)", "the paper's Eqs. (12), (13), (15) in 2-D",
        "scikit-image's frangi: Hessians not sigma^2-normalised (two sigma/sqrt 2 first-derivative passes, "
        "truncated at 8 sigma); c from the first scale only; l2 clipped at 1e-10",
        "the library filter the leaderboard was built on; scikit-image PR #6446 and issue #6436 list its "
        "departures from the paper"),
    "sato": (
        "Sato, Nakajima, Shiraga et al. 1998 (Medical Image Analysis)",
        "the paper's generalised line measure, reduced to 2-D (gamma = 1, alpha = 0.25)",
        "scikit-image's sato: sigma^2 max(l, 0) of the larger eigenvalue, without the shape factor",
        "the library filter the leaderboard was built on (its simpler measure, scikit-image issue #6801)"),
    "meijering": (
        "Meijering, Jacob, Sarria et al. 2004 (Cytometry A)", "the paper's neuriteness, alpha = -1/3",
        "scikit-image's meijering: alpha = +1/3 (the sign slip of scikit-image PR #8333), normalised by the "
        "per-scale maximum",
        "the library filter the leaderboard was built on"),
    "kmeans": (
        "Fernández & Armada 2017 (Sensors 17:897), Eq. (1)",
        "the paper's masked image (outside the ROI set to 0), 3 clusters, Eq. (1)'s exact minimum (1-D dynamic "
        "programming, Wang & Song 2011)",
        "clusters only the ROI's pixels, at 4096 levels, by scikit-learn's k-means++ (5 restarts: a local minimum "
        "of Eq. (1), which can lie above the exact one)",
        "on a skin ROI the darkest cluster is then the veins directly, without the zeroed background cluster"),
    "chen2013": (
        "Chen, Nikitczuk, Nikitczuk, Maguire & Yarmush 2013 (Technology), Eq. (1)",
        "the paper's chain with exact filters (compared: its Eq. (1) stage)",
        "fast filters: blur-and-difference Hessians from 4 px, decimated ones from 8 px, decimated blurs above 8 px "
        "(the 40 px DoG and the 16 px local RMS)",
        "speed on full frames: the Hessians 3x faster from 4 px (within 1.1 %) and 5-10x from 8 px (within 3 %), "
        "as `detectors.methods.hessian` measures; the wide blurs 10-30x (within 0.5 % on smooth fields)"),
    "fernandez2017_max_curvature": (
        "Fernández & Armada 2017 (Sensors 17:897), Sect. 2",
        "MATLAB's tools (graythresh, imdilate, adapthisteq with its ClipLimit on Zuiderveld 1994's CLAHE as "
        "OpenCV runs it, imadjust/stretchlim); max_curvature's reference",
        "nothing in the defaults (the paper's); the bench passes its frames' width-scaled 10 and 15 px dilations",
        "the paper's sizes are for its 636 px wide frames"),
    "fernandez2017_kmeans": (
        "Fernández & Armada 2017 (Sensors 17:897), Sect. 2 and Eq. (1)",
        "as fernandez2017_max_curvature, with kmeans' reference (Eq. (1)'s exact minimum)",
        "k-means++ (a local minimum of Eq. (1)); the bench passes its frames' width-scaled 10 and 15 px dilations",
        "the paper's sizes are for its 636 px wide frames"),
}


def load_transcriptions() -> ModuleType:
    """tests/detectors/transcriptions as the package `veinbench_transcriptions`; returns its `cases`."""
    package = "veinbench_transcriptions"
    if package not in sys.modules:
        folder = TESTS / "transcriptions"
        spec = importlib.util.spec_from_file_location(package, folder / "__init__.py", submodule_search_locations=[str(folder)])
        sys.modules[package] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[package])
    return importlib.import_module(f"{package}.cases")


def _miura2007() -> ModuleType:
    spec = importlib.util.spec_from_file_location("veinbench_miura2007", TESTS / "miura2007_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _mask(name: str, image: np.ndarray, roi: np.ndarray, params: dict) -> np.ndarray:
    """The method's mask in `params`' mode; chen2013: its Eq. (1) stage, Otsu-thresholded in the ROI."""
    if name != "chen2013":
        return detectors.get(name, **params)(image, roi).mask
    p = chen2013.Chen2013Params(**params)
    if p.mode == "reference":
        v, _ = chen2013.vesselness_reference(image, roi, p)
    else:
        from detectors import preprocess

        band = preprocess.difference_of_gaussians(image, p.dog_sigma_small_px, p.dog_sigma_large_px)
        v, _ = chen2013.vesselness(preprocess.gaussian(band, p.lowpass_sigma_px), roi, p)
    return roi & (np.asarray(v, np.float32) > otsu_threshold(v[roi]))


def measure() -> list[dict]:
    """One row per classic method (see the module docstring)."""
    cases = load_transcriptions()
    rows = []
    for name, case in cases.CASES.items():
        image, roi = case.image(), case.roi()
        params = dict(case.params)
        start = time.perf_counter()
        expected = case.transcribe(image, roi)
        seconds = time.perf_counter() - start
        got = _mask(name, image, roi, {**params, "mode": "reference"})
        scaled = _mask(name, image, roi, params)
        rows.append(_row(name, _describe(case), got, expected, case.mutant(image, roi), scaled, case.guards, seconds,
                         detectors.get(name, mode="reference", **params).params_dict()))
    case = cases.CASES["kmeans"]
    image, roi = case.image(), case.roi()
    start = time.perf_counter()
    expected = _miura2007().maximum_curvature(image, 5.0, roi)
    seconds = time.perf_counter() - start
    got = detectors.get("max_curvature", mode="reference")(image, roi).mask
    rows.append(_row("max_curvature", _describe(case), got, expected, None, detectors.get("max_curvature")(image, roi).mask,
                     "(tests/detectors/test_max_curvature.py)", seconds, detectors.get("max_curvature", mode="reference").params_dict()))
    return rows


def _describe(case) -> str:
    h, w = case.shape
    if case.raw_frame:
        return f"`limb_on_background` {h} x {w} px, seed 0 (24 px of dark background on the left), no ROI"
    return f"`veins_on_gradient` {h} x {w} px, seed 0, ROI without the 12 leftmost columns"


def _row(name, image, got, expected, mutant, scaled, guards, seconds, params) -> dict:
    return {
        "method": name, "params": params, "image": image,
        "pixels": int(got.size), "vein_pixels": int(expected.sum()),
        "disagreeing": int(np.sum(got != expected)), "disagreeing_pct": 100.0 * float(np.mean(got != expected)),
        "mutant_pct": None if mutant is None else 100.0 * float(np.mean(mutant != expected)),
        "scaled_vs_reference_pct": 100.0 * float(np.mean(scaled != got)), "guards": guards,
        "transcription_s": round(seconds, 2),
    }


def _table(rows: list[dict]) -> list[str]:
    lines = []
    for row in rows:
        paper, implementation, differs, why = ABOUT[row["method"]]
        params = ", ".join(f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}" for k, v in row["params"].items() if k != "mode")
        lines += [f"### {row['method']}", "", "| | |", "|---|---|", f"| paper | {paper} |",
                  f"| conventions where the paper is silent | {implementation} |",
                  f"| reference-mode parameters | `mode=\"reference\"`: {params} |"]
        ok = "within" if row["disagreeing_pct"] <= 100 * MAX_DISAGREEMENT else "OUTSIDE"
        lines += [f"| test image | {row['image']}; {row['vein_pixels']} vein pixels in the known output |",
                  f"| pixels disagreeing | {row['disagreeing']} of {row['pixels']} = {row['disagreeing_pct']:.3f} % "
                  f"({ok} the 0.05 % bound) |"]
        if row["mutant_pct"] is not None:
            lines += [f"| guarded change | {row['guards']}: {row['mutant_pct']:.2f} % of pixels change |"]
        lines += [f"| scaled default vs reference on this image | {row['scaled_vs_reference_pct']:.2f} % of pixels differ |"]
        lines += [f"| what the scaled default changes | {differs} |", f"| why | {why} |", ""]
    return lines


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    rows = measure()
    header = [
        "# Reference modes of the classic detectors",
        "",
        "Every classic method takes `mode=\"reference\"`: the algorithm as its paper specifies it, with the paper's "
        "parameters and, where the paper is silent, the conventions of its public reference implementation; the "
        "default `mode=\"scaled\"` is what the leaderboard runs (unchanged, and not recorded in its parameters). "
        "Each reference mode is compared with an independent transcription of its paper "
        "(`tests/detectors/transcriptions/`, loops and SciPy, no code shared with `detectors/`) on a synthetic "
        "image whose known output the transcription gives; the bound is 0.05 % of the pixels. The mutant line "
        "shows that the image exposes the one-line change the test guards against.",
        "",
        f"Measured by `python -m benchmark.reference_modes` (code {code_version()}).",
        "",
    ]
    write_text(RESULTS / "reference_modes.md", "\n".join(header + _table(rows)))
    write_json(RESULTS / "reference_modes.json", {"rows": rows, "max_disagreement": MAX_DISAGREEMENT, "code_version": code_version()})
    worst = max(row["disagreeing_pct"] for row in rows)
    print(f"results/reference_modes.md written: {len(rows)} methods, worst disagreement {worst:.3f} %")
    return 0 if worst <= 100 * MAX_DISAGREEMENT else 1


if __name__ == "__main__":
    raise SystemExit(main())
