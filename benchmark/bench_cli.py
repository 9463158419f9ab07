"""`veinbench bench run` and `veinbench bench check`: the regression leaderboard.

`run` scores detectors on a benchmark set and writes `leaderboard.json`, `leaderboard.md` and the
stratified plots; `check` scores them again and compares with the committed leaderboard: exit 1
naming every method and metric that regressed beyond max(0.01, CI half-width).

Sets (`--dataset`): `bench-standard` (the default: the test split of the stratified set of
`render.dataset.standard`, 300 frames), `bench-small` (the 12-frame CI smoke set) or any dataset
folder. The two bundled sets are rendered on first use into `out/datasets/` (resumable), and
`learned_pixel` is trained on first use from the set's own training frames (bench-standard's
`train` split; bench-small's recipe at another seed), cached by the training set's identity and
recorded by the weights' content hash. What the leaderboard pins (`dataset_hash`) is the set's
recipe: the sha256 of its scenes and seeds, which is the same on every machine, while the rendered
bytes differ in the last bits between CPUs (Dr.Jit's LLVM code); the hash of the rendered bytes is
recorded beside it (`dataset.rendered_sha256`).

How each method's parameters are chosen is `PARAMS_EPILOG` (`bench run --help`); the scaling is
`detectors.methods.fernandez2017.paper_scale_params`.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

#: The committed leaderboard and where `bench run` writes by default.
RESULTS_DIR = Path("results")
#: Where the bundled benchmark sets are rendered.
DATASETS_DIR = Path("out/datasets")
#: Master seed of bench-small (test) and of its training set.
BENCH_SMALL_SEED, BENCH_SMALL_TRAIN_SEED = 0, 1
#: The bundled sets `--dataset` names.
BUNDLED = ("bench-standard", "bench-small")
#: Per-frame budget (s) after which a detector is recorded as failed (too slow).
DEFAULT_TIMEOUT_S = 20.0
#: Local worker processes that render a bundled set on first use.
RENDER_WORKERS = 2
#: How the bench chooses each method's parameters (shown by `bench run --help`).
PARAMS_EPILOG = ("Methods run with their defaults, except the fernandez2017_* pipelines: their 10 and 15 px "
                 "background dilations (for the paper's 636 px wide frames) are scaled to the dataset's frame "
                 "width, round(w x width / 636), at least 1 px; and learned_pixel, whose weights are trained on "
                 "first use from the set's training frames. The parameters used are recorded in the results.")


def register(subparsers) -> None:
    bench = subparsers.add_parser("bench", help="score detectors on a pinned dataset; guard against regressions")
    sub = bench.add_subparsers(dest="bench_command", metavar="SUBCOMMAND")
    for name, help_text, func in (
            ("run", "score every (or the listed) detector and write the leaderboard", _run),
            ("check", "score again and compare with the committed leaderboard (exit 1 on regression)", _check)):
        p = sub.add_parser(name, help=help_text, description=help_text, epilog=PARAMS_EPILOG)
        p.add_argument("--dataset", default="bench-standard",
                       help=f"{' or '.join(BUNDLED)} (rendered into {DATASETS_DIR} on first use), or a dataset "
                            "folder or fsspec URL (default: bench-standard)")
        p.add_argument("--methods", default="all", help="'all' or a comma-separated list of registered detectors")
        p.add_argument("--camera", default=None, help="camera of each sample to score (default: the first non-TOF one)")
        p.add_argument("--timeout-s", type=float, default=DEFAULT_TIMEOUT_S, help="per-frame budget, s")
        p.add_argument("--seed", type=int, default=0, help="seed of the bootstrap intervals")
        if name == "run":
            p.add_argument("--out", default=None,
                           help=f"folder for leaderboard.json/.md and the plots (default: {RESULTS_DIR}/<set> for a "
                                "bundled set, else results/)")
        else:
            p.add_argument("--committed", default=None,
                           help=f"the leaderboard to compare with (default: {RESULTS_DIR}/<set>/leaderboard.json "
                                "for a bundled set)")
        p.set_defaults(func=func)
    bench.set_defaults(func=lambda args: (bench.print_help(), 2)[1])


@dataclass(frozen=True)
class BenchSet:
    """A set to score: the dataset, the identity the leaderboard pins, what is recorded beside it,
    and where learned methods get training frames (None: none)."""

    dataset: object
    identity: str
    record: dict
    #: Renders the training split on demand: returns (a callable giving its (image, truth, roi)
    #: triples, the training set's identity).
    training: Callable[[], tuple[Callable[[], list], str]] | None


def _render_bundled(name: str, split: str, progress: bool = True) -> tuple[Path, str]:
    """Render (or finish) one split (`test` or `train`) of a bundled set; return its folder and its
    recipe identity."""
    from render.dataset import generate, standard
    from render.dataset.recipes import recipe

    if name == "bench-small":
        plan = recipe("bench-small")
        seed = BENCH_SMALL_SEED if split == "test" else BENCH_SMALL_TRAIN_SEED
        folder = DATASETS_DIR / ("bench-small" if split == "test" else "bench-small-train")
        spec = {"preset": "bench-small", "seed": seed, "samples": plan.samples, "vary": plan.vary,
                "overrides": plan.overrides}
        identity = "bench-small:" + hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()
        render = dict(preset="bench-small", samples=plan.samples, seed=seed, vary=plan.vary, overrides=plan.overrides)
        what = f"bench-small {split} ({plan.samples} frames)"
    else:
        chosen = standard.standard_scenes(split)
        folder = DATASETS_DIR / standard.NAME / split
        identity = f"{chosen.name}:{standard.recipe_sha256(chosen)}"
        render = dict(preset=chosen.name, samples=chosen.samples, seed=chosen.seed, scenes=list(chosen.scenes),
                      auto_exposure=standard.AUTO_EXPOSURE)
        what = f"{chosen.name} ({chosen.samples} frames)"
    if not (folder / "dataset.json").exists():
        print(f"rendering {what} into {folder} (first use; resumable: rerun to finish)", file=sys.stderr)
    generate(folder, workers=RENDER_WORKERS, progress=progress, **render)
    return folder, identity


def bench_set(spec: str) -> BenchSet:
    """The set `--dataset` names: a bundled set (rendered on first use) or a dataset folder/URL."""
    from render.dataset import open_dataset

    if spec in BUNDLED:
        test, identity = _render_bundled(spec, "test")
        dataset = open_dataset(str(test))
        record = {"name": spec, "split": "test", "recipe": identity, "rendered_sha256": dataset.hash}

        def training():
            train, train_identity = _render_bundled(spec, "train")
            return _training_pairs(open_dataset(str(train))), train_identity
        return BenchSet(dataset, identity, record, training)
    dataset = open_dataset(spec)
    return BenchSet(dataset, dataset.hash, {"name": spec, "rendered_sha256": dataset.hash}, None)


def _training_pairs(dataset) -> Callable[[], list]:
    def pairs():
        return [(frame.image, frame.truth_mask, frame.roi) for frame in dataset.to_leaderboard_samples()]
    return pairs


def results_dir(spec: str) -> Path:
    """Where a set's leaderboard is committed: results/<set> for a bundled set, else results/."""
    return RESULTS_DIR / spec if spec in BUNDLED else RESULTS_DIR


def frame_scaled_params(name: str, frame_width_px: int) -> dict:
    """Parameters the bench gives method `name` on frames `frame_width_px` wide: the paper-scale
    dilation widths for the `fernandez2017_*` pipelines, none (the defaults) for every other method."""
    from detectors.methods import fernandez2017

    if name in {method.name for method in fernandez2017.METHODS}:
        return fernandez2017.paper_scale_params(frame_width_px)
    return {}


def _frame_width_px(samples) -> int:
    widths = sorted({sample.image.shape[1] for sample in samples})
    if len(widths) != 1:
        raise ValueError(f"--dataset: the bench needs frames of one width (it scales paper-1 pixel sizes to it), "
                         f"got widths {widths} px")
    return widths[0]


def _score(args: argparse.Namespace, out_dir: Path) -> dict:
    import detectors
    from benchmark.leaderboard import run_leaderboard, select_methods

    chosen = bench_set(args.dataset)
    names = select_methods(args.methods, detectors.available())
    samples = chosen.dataset.to_leaderboard_samples(args.camera)
    width = _frame_width_px(samples)
    params = {name: frame_scaled_params(name, width) for name in names}
    if "learned_pixel" in names and chosen.training is not None:
        from detectors.learned import ensure_weights

        pairs, identity = chosen.training()
        params["learned_pixel"] = {"weights": str(ensure_weights(pairs, identity))}
        chosen.record["training"] = identity
    methods = {name: detectors.get(name, **params[name]) for name in names}
    return run_leaderboard(methods, samples, chosen.identity, args.timeout_s, seed=args.seed, out_dir=out_dir,
                           dataset=chosen.record)


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out) if args.out else results_dir(args.dataset)
    board = _score(args, out)
    failed = [name for name, entry in board["methods"].items() if entry.get("status") != "ok"]
    print(f"leaderboard written to {out}/leaderboard.md ({len(board['methods'])} methods"
          + (f", failed: {', '.join(failed)}" if failed else "") + ")")
    return 0


def _check(args: argparse.Namespace) -> int:
    from benchmark.leaderboard import check_against, load_leaderboard

    committed_path = Path(args.committed) if args.committed else results_dir(args.dataset) / "leaderboard.json"
    if not committed_path.exists():
        raise ValueError(f"--committed: no leaderboard at {committed_path}; run `veinbench bench run` first")
    committed = load_leaderboard(committed_path)
    with tempfile.TemporaryDirectory() as tmp:
        new = _score(args, Path(tmp))
    regressions = check_against(committed, new)
    for regression in regressions:
        print(f"REGRESSION {regression}")
    if regressions:
        return 1
    print(f"no regression against {committed_path} ({len(new['methods'])} methods)")
    return 0
