"""Planted one-line bugs in the code users run (issue 24): does a test catch each one?

Each bug in `PLANTED` is a one-line change by exact string replacement (the original text must
occur exactly once in the module, else the run stops: a planted bug that silently changes nothing
would report a test's power it does not have). The committed tree (`git archive HEAD`,
`benchmark.mutation.runner.scratch_tree`; the working tree is never touched) is extracted once;
per bug, each of its test entries runs on the unchanged tree (it must pass, else the run stops),
then the bug is planted, each entry runs again (`runner.run_tests`: pytest -x in one process) and
the module is restored. A bug is caught when at least one entry fails with it.

Run: `python -m benchmark.mutation.planted [--bugs NAME ...]`; writes results/planted_bugs.md and
results/planted_bugs.json (per bug: the change, per entry its outcome, first failing test and
seconds, unchanged and planted).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from benchmark.mutation.runner import ROOT, run_tests, scratch_tree
from render.io import write_json, write_text

RESULTS_JSON = ROOT / "results" / "planted_bugs.json"
RESULTS_MD = ROOT / "results" / "planted_bugs.md"
#: Per test entry, the longest run (s) before it counts as a timeout (the machine is shared).
TIMEOUT_S = 1200.0

_KERNEL_TOF = "tests/render/test_kernel_image.py::test_tof_path_length_matches_the_reference_and_not_the_camera_distance"
_CONTRAST = "tests/render/test_vein_contrast_independent.py::test_rendered_vein_contrast_matches_independent_reference"


@dataclass(frozen=True)
class PlantedBug:
    """A one-line bug: `original` replaced by `planted` in `module`; `effect` says what it breaks;
    `tests` are the entries (files or node ids) run one by one, the old ones first."""

    name: str
    module: str
    original: str
    planted: str
    effect: str
    tests: tuple[str, ...]


PLANTED: tuple[PlantedBug, ...] = (
    PlantedBug("kernel_tof_phase", "render/kernel_tally.py",
               "s, c = dr.sincos(self.k_mod * path_mm)", "s, c = dr.sincos(0.9 * self.k_mod * path_mm)",
               "the kernel's TOF phase scaled by 0.9 (every device TOF frame): skin bias 4.52 mm, not 5.05",
               ("tests/render/test_tof_render.py", "tests/render/test_tof_independent.py", _KERNEL_TOF)),
    PlantedBug("walk_optical_path", "render/walk.py",
               "ph.path_mm += n_here * step", "ph.path_mm += 0.9 * n_here * step",
               "the walk's optical path in tissue scaled by 0.9 (the reference walk's and the kernel tables' TOF)",
               ("tests/render/test_tof_independent.py", _KERNEL_TOF,
                "tests/render/test_walk_mutants.py::test_the_phasor_of_single_scattered_light_has_the_exponential_path_law")),
    PlantedBug("design_rose_footprint", "benchmark/design/evaluate.py",
               "return (e_b[:, None] - e_v) * footprint[:, :, None] / sigma[:, None], exposure",
               "return (e_b[:, None] - e_v) / sigma[:, None], exposure",
               "the design objective's Rose footprint √n dropped (every vein's CNR ÷ 4-8)",
               ("tests/benchmark/test_design.py::test_evaluator_matches_the_kernel_image",
                "tests/benchmark/test_design.py::test_quick_study_writes_a_consistent_study",
                "tests/benchmark/test_design.py::test_vein_cnr_is_rose_contrast_times_the_footprint_over_the_noise",
                "tests/benchmark/test_design.py::test_exposure_stops_at_one_frame_period_and_the_cnr_follows_the_photons")),
    PlantedBug("registration_offset_sign", "device/registration.py",
               "points = points * np.clip(1.0 - skin_offset_mm / radius, 0.0, None)",
               "points = points * np.clip(1.0 + skin_offset_mm / radius, 0.0, None)",
               "the skin-offset correction's sign flipped: Table 2's z error 0.87 -> 9.36 mm on the hand",
               ("tests/device/test_localisation.py::test_fault_free_run_maps_veins_on_the_skin",
                "tests/device/test_localisation.py::test_calibration_sequence_recovers_the_rig",
                "tests/device/test_localisation.py::test_table2_errors_are_small_with_the_skin_offset_and_its_size_without",
                "tests/device/test_localisation.py::test_skin_offset_shortens_each_mapped_point_along_its_ray")),
    PlantedBug("registration_offset_missing", "device/registration.py",
               "if skin_offset_mm:", "if False and skin_offset_mm:",
               "the skin-offset correction skipped: Table 2's z error 0.87 -> 4.4 mm on the hand",
               ("tests/device/test_localisation.py::test_fault_free_run_maps_veins_on_the_skin",
                "tests/device/test_localisation.py::test_table2_errors_are_small_with_the_skin_offset_and_its_size_without",
                "tests/device/test_localisation.py::test_skin_offset_shortens_each_mapped_point_along_its_ray")),
    PlantedBug("vein_radius", "render/geometry.py",
               "r = tube.radius_mm", "r = 0.9 * tube.radius_mm",
               "every vein's radius in the renderer's geometry 10 % small (axis contrast -16 to -18 %)",
               (f"{_CONTRAST}[940nm-top1mm]", f"{_CONTRAST}[1300nm-top1mm]")),
    PlantedBug("vein_mua", "render/scene_optics.py",
               'return tuple(np.array([float(np.asarray(getattr(r, k))) for r in rows]) for k in ("mua_mm", "mus_mm", '
               '"g", "n"))',
               'return tuple(np.array([float(np.asarray(getattr(r, k))) * (1.1 if k == "mua_mm" and i >= '
               'len(tissues.layers) else 1.0) for i, r in enumerate(rows)]) for k in ("mua_mm", "mus_mm", "g", "n"))',
               "every vein's absorption in the renderer 10 % high (axis contrast +3 % at 940 nm, +8 % at 1300 nm)",
               (f"{_CONTRAST}[940nm-top1mm]", f"{_CONTRAST}[1300nm-top1mm]")),
    PlantedBug("tof_phase_wrap", "render/sensors/tof.py",
               "phase = np.mod(np.arctan2(im, re), 2.0 * math.pi)", "phase = np.mod(np.arctan2(im, re), math.pi)",
               "phasor_depth_mm wraps modulo π: every distance beyond half the unambiguous range folds back",
               ("tests/render/test_tof_mutants.py",
                "tests/render/test_tof.py::test_phase_wraps_at_the_unambiguous_range_and_distance_encoding_round_trips",
                "tests/render/test_tof.py::test_distances_past_half_the_unambiguous_range_decode_to_themselves")),
)


def plant(source: str, bug: PlantedBug) -> str:
    """`source` with the bug's one-line change; ValueError unless the original occurs exactly once."""
    count = source.count(bug.original)
    if count != 1:
        raise ValueError(f"{bug.name}: {bug.original!r} occurs {count} times in {bug.module} (must be once); "
                         "the code changed: update benchmark/mutation/planted.py")
    return source.replace(bug.original, bug.planted)


@dataclass
class EntryOutcome:
    """One test entry on the unchanged tree and with the bug: 'passed' | 'failed' | 'timeout'."""

    test: str
    unchanged: str
    unchanged_s: float
    planted: str
    planted_s: float
    failed_test: str


def run_bug(tree: Path, bug: PlantedBug) -> list[EntryOutcome]:
    """Each entry of `bug.tests` on `tree` unchanged, then with the bug planted (restored after)."""
    target = tree / bug.module
    original = target.read_text()
    mutated = plant(original, bug)
    before = []
    for test in bug.tests:
        status, seconds, failed = run_tests(tree, [test], TIMEOUT_S)
        if status != "passed":
            raise RuntimeError(f"{bug.name}: {test} does not pass on the unchanged tree ({status}, {failed})")
        before.append((status, seconds))
    out = []
    try:
        target.write_text(mutated)
        for test, (status, seconds) in zip(bug.tests, before):
            planted, planted_s, failed = run_tests(tree, [test], TIMEOUT_S)
            out.append(EntryOutcome(test, status, seconds, planted, planted_s, failed))
            print(f"  {planted:8s} {planted_s:6.0f} s  {test}", flush=True)
    finally:
        target.write_text(original)
    return out


def _caught_by(entries: list[dict]) -> list[str]:
    return [e["failed_test"] or e["test"] for e in entries if e["planted"] != "passed"]


def report(state: dict) -> str:
    """results/planted_bugs.md from the run's state."""
    lines = ["# Planted one-line bugs (issue 24)", "",
             f"`python -m benchmark.mutation.planted` at commit `{state['commit'][:12]}`: each bug planted by exact "
             "string replacement in a scratch copy of the committed tree (`git archive HEAD`), each test entry run "
             "with pytest on the unchanged tree (all pass) and with the bug. Caught: at least one entry fails. "
             f"{state['seconds'] / 60:.0f} min in all on the shared 2-core machine.", "",
             "| bug | module | what it breaks | caught by |", "|---|---|---|---|"]
    for b in state["bugs"]:
        caught = _caught_by(b["entries"])
        lines.append(f"| `{b['name']}` | `{b['module']}` | {b['effect']} | "
                     f"{'<br>'.join(f'`{c}`' for c in caught) if caught else '**not caught**'} |")
    for b in state["bugs"]:
        lines += ["", f"## `{b['name']}`", "", f"`{b['module']}`:", "", "```diff", f"- {b['original']}",
                  f"+ {b['planted']}", "```", "", "| test entry | unchanged | with the bug |", "|---|---|---|"]
        for e in b["entries"]:
            lines.append(f"| `{e['test']}` | {e['unchanged']} ({e['unchanged_s']:.0f} s) | "
                         f"{'**' + e['planted'] + '**' if e['planted'] != 'passed' else e['planted']} "
                         f"({e['planted_s']:.0f} s) |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmark.mutation.planted", description=__doc__.split("\n\n")[0])
    parser.add_argument("--bugs", nargs="*", default=None, help=f"bugs to plant (default all: {[b.name for b in PLANTED]})")
    args = parser.parse_args(argv)
    names = {b.name: b for b in PLANTED}
    unknown = [n for n in args.bugs or () if n not in names]
    if unknown:
        raise ValueError(f"--bugs: not in benchmark/mutation/planted.py: {unknown}")
    chosen = [names[n] for n in args.bugs] if args.bugs else list(PLANTED)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="veinbench-planted-") as tmp:
        tree = Path(tmp)
        commit = scratch_tree(tree)
        for bug in chosen:  # fail before the long runs if a target line moved
            plant((tree / bug.module).read_text(), bug)
        state = {"commit": commit, "bugs": [], "seconds": 0.0}
        for bug in chosen:
            print(f"{bug.name} ({bug.module})", flush=True)
            entries = run_bug(tree, bug)
            state["bugs"].append({**asdict(bug), "entries": [asdict(e) for e in entries],
                                  "caught": any(e.planted != "passed" for e in entries)})
            state["seconds"] = time.perf_counter() - start
            write_json(RESULTS_JSON, state)
            write_text(RESULTS_MD, report(state))
    missed = [b["name"] for b in state["bugs"] if not b["caught"]]
    print(f"{len(state['bugs']) - len(missed)} of {len(state['bugs'])} planted bugs caught" +
          (f"; not caught: {missed}" if missed else ""))
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
