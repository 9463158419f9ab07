"""Mutation testing of the physics core with cosmic-ray's mutation operators (issue 16).

For each module in `config.toml` the mutants are enumerated with cosmic-ray (the operators listed
there), each is written into a scratch copy of the committed tree (`git archive HEAD`; the
working tree is never touched), and the module's mapped tests run on it with pytest (`-x`, one
process, a timeout of `timeout_factor` × the unmutated run, at least `min_timeout_s`). Outcomes:
`killed` (a test failed or could not be collected), `survived` (every mapped test passed), `timeout`
(the tests ran past the timeout twice, the second time with twice the timeout, so that a run starved
on a shared machine is not counted as a hang). Survivors listed in
`equivalent.toml` (with the reason the change cannot alter any result) are `equivalent` and left out
of the score, killed + timeout over the non-equivalent mutants.

Results go to results/mutation.json (every mutant, with the diff of each survivor) and
results/mutation.md; a rerun keeps the mutants already run (`--fresh` drops them). A mutant is run
again when its module's source changed; when only the mapped tests changed, killed mutants keep
their outcome if every old test id is still mapped, or if the test that killed them still is (tests
are assumed to be strengthened, not weakened), timed-out ones keep theirs if the old tests still run
first in the same order, and the survivors and the other timed-out ones are run again (first, and
whether or not `--sample` draws them). `--budget-s` stops starting mutants after that many seconds,
leaving the rest `pending` (a re-run it cuts off keeps its earlier outcome).

Sampling: each module's non-skipped mutants are put in one seeded random order (`--seed`, default
`sample_seed` in config.toml, mixed with the module path), and `--sample N` runs the first N of that
order, in that order, so a larger N or a rerun after a budget cut extends the same uniformly random
sample. The score is estimated over the longest measured prefix of the order (a simple random sample
without replacement of the module's mutants, so an unbiased estimate of the full module's score),
with a 95 % Wilson interval whose sample size carries the finite-population correction (exact when
every mutant ran); the overall score is the stratified estimate over the modules, weighted by their
estimated non-equivalent mutant counts, with a Wilson interval on the Kish effective sample size.
Mutants run outside the prefix (earlier draws) keep their outcome but are left out of the estimate.
Each mutant also keeps `first_outcome`, how it fared the first time it ran, before any test was
written against it: the score over first outcomes is a conservative estimate (tests were only added
since), and the one over current outcomes is optimistic by as much as the tests written against the
sampled survivors do not generalise to the unsampled ones.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import difflib
import hashlib
import io
import json
import os
import random
import re
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

from statsmodels.stats.proportion import proportion_confint

from render.io import write_json, write_text

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
RESULTS_JSON = ROOT / "results" / "mutation.json"
RESULTS_MD = ROOT / "results" / "mutation.md"


@dataclass
class Mutant:
    """One mutant: where, which operator, what happened. `key` is stable across runs at one commit."""

    module: str
    operator: str
    occurrence: int
    line: int
    col: int
    outcome: str = "pending"  # killed | survived | timeout | equivalent | skipped | pending
    seconds: float = 0.0
    failed_test: str = ""
    diff: str = ""
    reason: str = ""
    rank: int = -1  # position in the module's seeded random sampling order (-1: skipped)
    first_outcome: str = ""  # the outcome the first time it ran (before tests written against it)

    @property
    def key(self) -> str:
        return f"{self.module}:{self.line}:{self.col}:{self.operator}:{self.occurrence}"


def load_config(path: Path = HERE / "config.toml") -> dict:
    """The operators, timeouts and module → tests mapping."""
    with open(path, "rb") as f:
        return tomllib.load(f)


def load_equivalent(path: Path = HERE / "equivalent.toml") -> dict[tuple[str, int, str, str], str]:
    """(module, line, operator, mutated line stripped) → reason, for mutants that cannot change a result."""
    if not path.exists():
        return {}
    with open(path, "rb") as f:
        data = tomllib.load(f)
    return {(e["module"], int(e["line"]), e["operator"], e["mutated"].strip()): e["reason"]
            for e in data.get("equivalent", [])}


def enumerate_mutants(module: str, operators: list[str], root: Path, skip_lines: list[str] = ()) -> list[Mutant]:
    """Every mutant cosmic-ray's `operators` make in `module` (a path under `root`); those on a
    line that matches a `skip_lines` regular expression are marked `skipped`."""
    from cosmic_ray.ast import ast_nodes, get_ast_from_path
    from cosmic_ray.plugins import get_operator

    source_lines = (root / module).read_text().splitlines()
    patterns = [re.compile(p) for p in skip_lines]
    tree = get_ast_from_path(root / module)
    out = []
    for name in operators:
        operator = get_operator(name)()
        positions = [start for node in ast_nodes(tree) for start, _ in operator.mutation_positions(node)]
        for k, (line, col) in enumerate(positions):
            mutant = Mutant(module, name, k, line, col)
            if any(p.search(source_lines[line - 1]) for p in patterns):
                mutant.outcome, mutant.reason = "skipped", "input-validation bound (skip_lines)"
            out.append(mutant)
    return out


def sampling_order(mutants: list[Mutant], module: str, seed: int, legacy_draws: list[list[int]] = ()) -> None:
    """Set each non-skipped mutant's `rank`: its place in one seeded uniformly random order. The
    union of `legacy_draws` ([seed, n] each: `random.Random(seed).sample(range(len(mutants)), n)`, the
    earlier runner's draws, whose mutants were measured) leads the order; the rest follow shuffled.
    The union of independent uniform draws is, given its size, a uniform random subset, so every
    prefix of the order is still a simple random sample."""
    rng = random.Random(f"{seed}:{module}")
    legacy = set().union(*(random.Random(s).sample(range(len(mutants)), n) for s, n in legacy_draws))
    indices = [k for k, m in enumerate(mutants) if m.outcome != "skipped"]
    head, rest = [k for k in indices if k in legacy], [k for k in indices if k not in legacy]
    rng.shuffle(head)
    rng.shuffle(rest)
    for rank, k in enumerate(head + rest):
        mutants[k].rank = rank


def _from_dict(m: dict) -> Mutant:
    return Mutant(**{f: m[f] for f in Mutant.__dataclass_fields__ if f in m})


def mutated_source(source: str, mutant: Mutant) -> str | None:
    """The module source with the mutant applied (None if cosmic-ray finds nothing to change)."""
    from cosmic_ray.mutating import mutate_code
    from cosmic_ray.plugins import get_operator

    return mutate_code(source, get_operator(mutant.operator)(), mutant.occurrence)


def _diff(original: str, mutated: str, module: str) -> str:
    return "".join(difflib.unified_diff(original.splitlines(True), mutated.splitlines(True), f"a/{module}",
                                        f"b/{module}", n=1))


def _mutated_line(diff: str) -> str:
    added = [line[1:] for line in diff.splitlines() if line.startswith("+") and not line.startswith("+++")]
    return added[0].strip() if added else ""


def scratch_tree(dest: Path) -> str:
    """Extract the committed tree (HEAD) into `dest`; returns the commit id."""
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, check=True, capture_output=True,
                            text=True).stdout.strip()
    archive = subprocess.run(["git", "archive", "--format=tar", commit], cwd=ROOT, check=True,
                             capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(dest, filter="data")
    return commit


def run_tests(tree: Path, tests: list[str], timeout_s: float) -> tuple[str, float, str]:
    """pytest on `tests` in `tree`: ('passed' | 'failed' | 'timeout', seconds, first failing test)."""
    cmd = [sys.executable, "-m", "pytest", "-p", "no:xdist", "-p", "no:cacheprovider", "-x", "-q",
           "--no-header", "-rf", *tests]
    start = time.perf_counter()
    # no bytecode cache: a mutant of the same size written in the same second as an earlier
    # version of the file could otherwise be run from that version's stale .pyc
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    try:
        proc = subprocess.run(cmd, cwd=tree, capture_output=True, text=True, timeout=timeout_s, env=env)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start, ""
    seconds = time.perf_counter() - start
    if proc.returncode == 0:
        return "passed", seconds, ""
    if proc.returncode == 5:
        raise RuntimeError(f"no tests collected for {tests} (check config.toml)")
    failed = next((line.split()[1] for line in proc.stdout.splitlines() if line.startswith(("FAILED", "ERROR"))),
                  f"exit {proc.returncode}")
    return "failed", seconds, failed


class _Trees:
    """A pool of scratch trees, one per parallel job, each restored after every mutant."""

    def __init__(self, base: Path, jobs: int):
        self.paths = [base / f"tree{k}" for k in range(jobs)]
        self.commit = ""
        for path in self.paths:
            path.mkdir(parents=True)
            self.commit = scratch_tree(path)
        self._free = list(self.paths)
        self._lock = threading.Lock()

    def take(self) -> Path:
        with self._lock:
            return self._free.pop()

    def give(self, path: Path) -> None:
        with self._lock:
            self._free.append(path)


def files_sha256(tree: Path, paths: list[str]) -> str:
    """Hash of the named files' paths and contents."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(path.encode() + b"\0" + (tree / path).read_bytes())
    return digest.hexdigest()


def _still_mapped(test_id: str, tests: list[str]) -> bool:
    """Whether the failing test `test_id` (a pytest node id) is among the mapped `tests` (files or ids)."""
    return any(test_id == t or test_id.startswith(t + "::") or test_id.startswith(t + "[") for t in tests)


def reusable(before: dict, module_sha: str, tests_sha: str, tests: list[str]) -> dict[str, dict]:
    """Outcomes of an earlier run that still hold (see the module docstring), by mutant key."""
    if before.get("module_sha256") != module_sha:
        return {}
    same_tests = before.get("tests_sha256") == tests_sha and before.get("tests") == tests
    extended = set(before.get("tests", [])) <= set(tests)
    old = before.get("tests", [])
    appended = tests[:len(old)] == old  # the old tests still run first, in the same order

    def holds(m: dict) -> bool:
        if m["outcome"] == "pending":
            return False
        if same_tests:
            return True
        if m["outcome"] == "timeout":  # it hung in the tests that still run first
            return appended
        return m["outcome"] == "killed" and (extended or _still_mapped(m["failed_test"], tests))

    return {m["key"]: m for m in before.get("mutants", []) if holds(m)}


def _run_mutant(trees: _Trees, mutant: Mutant, tests: list[str], timeout_s: float) -> Mutant:
    tree = trees.take()
    target = tree / mutant.module
    original = target.read_text()
    try:
        mutated = mutated_source(original, mutant)
        if mutated is None:
            mutant.outcome, mutant.reason = "killed", "no mutation possible (cosmic-ray)"
            return mutant
        target.write_text(mutated)
        status, mutant.seconds, mutant.failed_test = run_tests(tree, tests, timeout_s)
        if status == "timeout":  # on a shared machine a starved run is not a hang: once more, twice as long
            status, mutant.seconds, mutant.failed_test = run_tests(tree, tests, 2 * timeout_s)
        mutant.outcome = {"passed": "survived", "failed": "killed", "timeout": "timeout"}[status]
        mutant.first_outcome = mutant.first_outcome or mutant.outcome
        if mutant.outcome == "survived":
            mutant.diff = _diff(original, mutated, mutant.module)
        return mutant
    finally:
        target.write_text(original)
        trees.give(tree)


def wilson(successes: float, n: float, population: float | None = None, z_alpha: float = 0.05) -> tuple[float, float]:
    """95 % Wilson interval of a proportion from a simple random sample of `n` out of `population`
    (None: infinite): the finite-population correction scales the sample size to n (N - 1) / (N - n),
    and a sample of the whole population gives the exact proportion."""
    p = successes / n
    if population is not None and n >= population:
        return p, p
    n_eff = n if population is None else n * (population - 1) / (population - n)
    low, high = proportion_confint(p * n_eff, n_eff, alpha=z_alpha, method="wilson")
    return float(low), float(high)


def _counts(mutants: list[Mutant], field: str = "outcome") -> dict[str, int]:
    return {k: sum(getattr(m, field) == k for m in mutants) for k in ("killed", "survived", "timeout", "equivalent",
                                                                      "skipped", "pending")}


def _raw(outcome: str) -> str:
    """A run's outcome before triage (an equivalent mutant survived its tests)."""
    return "survived" if outcome == "equivalent" else outcome


def _first_outcome(m: Mutant) -> str:
    """How the mutant fared the first time it ran, triaged like its current outcome."""
    first = m.first_outcome or m.outcome
    return "equivalent" if m.outcome == "equivalent" else first


def _summary(mutants: list[Mutant]) -> dict[str, int | float | None]:
    """Counts over every mutant, and the score estimate over the measured prefix of the sampling order."""
    count = _counts(mutants)
    count["total"] = len(mutants)
    ranked = sorted((m for m in mutants if m.rank >= 0), key=lambda m: m.rank)
    prefix = next((i for i, m in enumerate(ranked) if m.outcome == "pending"), len(ranked))
    sample = ranked[:prefix]
    c = _counts(sample)
    scored = c["killed"] + c["timeout"] + c["survived"]
    first = [_first_outcome(m) for m in sample]
    first_killed = sum(f in ("killed", "timeout") for f in first)
    # the module's non-equivalent mutants, estimated from the sample's equivalent fraction
    population = len(ranked) * scored / len(sample) if sample else 0.0
    count.update(population=len(ranked), sample=len(sample), sample_scored=scored,
                 sample_killed=c["killed"] + c["timeout"], sample_timeout=c["timeout"], sample_survived=c["survived"],
                 sample_equivalent=c["equivalent"], first_killed=first_killed,
                 non_equivalent_estimate=population, outside_sample=sum(m.outcome != "pending" for m in ranked) - prefix)
    count["score"] = count["score_low"] = count["score_high"] = None
    count["first_score"] = count["first_low"] = count["first_high"] = None
    if scored:
        count["score"] = (c["killed"] + c["timeout"]) / scored
        count["score_low"], count["score_high"] = wilson(c["killed"] + c["timeout"], scored, max(population, scored))
        count["first_score"] = first_killed / scored
        count["first_low"], count["first_high"] = wilson(first_killed, scored, max(population, scored))
    return count


def overall(summaries: list[dict]) -> dict[str, float | None]:
    """Stratified score over modules (weights: estimated non-equivalent mutants), Wilson interval on the
    Kish effective sample size, for the current and the first outcomes."""
    strata = [s for s in summaries if s.get("sample_scored")]
    out: dict[str, float | None] = {"modules": len(strata), "sample_scored": sum(s["sample_scored"] for s in strata)}
    weight = sum(s["non_equivalent_estimate"] for s in strata)
    if not strata or weight == 0:
        return out
    inv_n = 0.0
    for s in strata:
        n, big = s["sample_scored"], max(s["non_equivalent_estimate"], s["sample_scored"])
        if n < big:
            inv_n += (s["non_equivalent_estimate"] / weight) ** 2 * (big - n) / (n * (big - 1))
    for prefix, killed in (("score", "sample_killed"), ("first", "first_killed")):
        p = sum(s["non_equivalent_estimate"] / weight * s[killed] / s["sample_scored"] for s in strata)
        low, high = (p, p) if inv_n == 0 else proportion_confint(p / inv_n, 1 / inv_n, alpha=0.05, method="wilson")
        out["score" if prefix == "score" else "first_score"] = p
        out[prefix + "_low"], out[prefix + "_high"] = float(low), float(high)
    out["effective_n"] = None if inv_n == 0 else 1 / inv_n
    return out


def _retriaged(module: str, entry: dict, equivalent: dict, seed: int, legacy_draws: list[list[int]]) -> dict:
    """A module's earlier results with its survivors checked again against equivalent.toml, and
    ranked in the sampling order of `seed`."""
    mutants = [_from_dict(m) for m in entry.get("mutants", [])]
    sampling_order(mutants, module, seed, legacy_draws)
    for m in mutants:
        reason = equivalent.get((m.module, m.line, m.operator, _mutated_line(m.diff)))
        if m.outcome == "survived" and reason:
            m.outcome, m.reason = "equivalent", reason
    return {**entry, "seed": seed, "mutants": [{**asdict(m), "key": m.key} for m in mutants],
            "summary": _summary(mutants)}


def _interval(score: float | None, low: float | None, high: float | None) -> str:
    if score is None:
        return "—"
    if low == high:
        return f"{100 * score:.1f} % (exact)"
    return f"{100 * score:.1f} % [{100 * low:.1f}, {100 * high:.1f}]"


def write_results(state: dict) -> None:
    """results/mutation.json and results/mutation.md from the run state."""
    state["overall"] = overall([e["summary"] for e in state["modules"].values()])
    write_json(RESULTS_JSON, state)
    lines = ["# Mutation testing of the physics core", "",
             f"`python -m benchmark.mutation` (cosmic-ray {state['cosmic_ray']}, {len(state['operators'])} operators, "
             f"see benchmark/mutation/config.toml), commit `{state['commit'][:10]}`, "
             f"{state['jobs']} job(s), sampling seed {state['seed']}. "
             "Score = (killed + timeout) / (killed + timeout + survived); equivalent mutants "
             "(benchmark/mutation/equivalent.toml) and skipped ones (input-validation bounds, `skip_lines`) are left out.",
             "",
             "**Sampling.** Each module's non-skipped mutants are put in one seeded uniformly random order and run in "
             "that order; the score is estimated over the longest measured prefix of the order (*sample*): a simple "
             "random sample without replacement, so an unbiased estimate of the whole module's score. The interval is "
             "the 95 % Wilson interval with the finite-population correction (n (N − 1) / (N − n); exact when every "
             "mutant ran). *Overall* is the stratified estimate over the modules (weights: each module's estimated "
             "number of non-equivalent mutants), Wilson interval on the Kish effective sample size. *First run* counts "
             "each sampled mutant as it fared the first time it ran, before any test was written against it: tests "
             "were only added since, so it is a conservative estimate, while *score* (the current tests) is optimistic "
             "by as much as the tests written against sampled survivors do not generalise to unsampled ones. "
             "Mutants run outside the prefix (earlier draws; *outside*) keep their outcome, are listed below when they "
             "survive, and are not in the estimate.", "",
             "| module | mutants | skipped | sample | killed | timeout | survived | equivalent | score [95 % CI] | "
             "first run [95 % CI] | outside | tests |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for module, entry in sorted(state["modules"].items()):
        c = entry["summary"]
        lines.append(f"| `{module}` | {c['total']} | {c.get('skipped', 0)} | {c['sample']} of {c['population']} | "
                     f"{c['sample_killed'] - c['sample_timeout']} | {c['sample_timeout']} | {c['sample_survived']} | "
                     f"{c['sample_equivalent']} | {_interval(c['score'], c['score_low'], c['score_high'])} | "
                     f"{_interval(c['first_score'], c['first_low'], c['first_high'])} | {c['outside_sample']} | "
                     f"{len(entry['tests'])} |")
    o = state["overall"]
    if o.get("score") is not None:
        lines.append(f"| **overall** ({o['modules']} modules) | | | {o['sample_scored']} scored | | | | | "
                     f"**{_interval(o['score'], o['score_low'], o['score_high'])}** | "
                     f"{_interval(o['first_score'], o['first_low'], o['first_high'])} | | |")
    for module, entry in sorted(state["modules"].items()):
        survivors = [m for m in entry["mutants"] if m["outcome"] in ("survived", "equivalent")]
        if not survivors:
            continue
        lines += ["", f"## `{module}`: surviving mutants", ""]
        prefix = entry["summary"]["sample"]
        for m in sorted(survivors, key=lambda m: (m["outcome"] == "equivalent", m["line"])):
            label = "equivalent: " + m["reason"] if m["outcome"] == "equivalent" else "survived"
            where = "in the sample" if 0 <= m.get("rank", -1) < prefix else "outside the sample"
            lines += [f"- line {m['line']}, `{m['operator'].split('/')[-1]}` #{m['occurrence']}, {where} ({label})", "",
                      "```diff", m["diff"].rstrip(), "```", ""]
    write_text(RESULTS_MD, "\n".join(lines).rstrip() + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmark.mutation", description=__doc__.split("\n\n")[0])
    parser.add_argument("--modules", nargs="*", default=None, help="modules to mutate (default: all in config.toml)")
    parser.add_argument("--jobs", type=int, default=1, help="mutants run in parallel (one scratch tree each)")
    parser.add_argument("--sample", type=int, default=None,
                        help="run the first N mutants per module of its seeded random order (default: all)")
    parser.add_argument("--seed", type=int, default=None, help="seed of the sampling order (default: config's sample_seed)")
    parser.add_argument("--budget-s", type=float, default=None, help="start no mutant after this many seconds")
    parser.add_argument("--fresh", action="store_true", help="forget mutants run before at this commit")
    args = parser.parse_args(argv)
    from importlib.metadata import version

    config = load_config()
    seed = config["sample_seed"] if args.seed is None else args.seed
    equivalent = load_equivalent()
    modules = args.modules or list(config["modules"])
    unknown = [m for m in modules if m not in config["modules"]]
    if unknown:
        raise ValueError(f"--modules: not in benchmark/mutation/config.toml: {unknown}")
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="veinbench-mutation-") as tmp:
        trees = _Trees(Path(tmp), max(1, args.jobs))
        previous = json.loads(RESULTS_JSON.read_text()) if RESULTS_JSON.exists() and not args.fresh else {}
        state = {"cosmic_ray": version("cosmic-ray"), "commit": trees.commit, "operators": config["operators"],
                 "jobs": args.jobs, "sample": args.sample, "seed": seed,
                 "modules": {m: _retriaged(m, e, equivalent, seed, config["modules"].get(m, {}).get("legacy_draws", []))
                             for m, e in previous.get("modules", {}).items()
                             if m not in modules}}
        for module in modules:
            tests = config["modules"][module]["tests"]
            module_sha = files_sha256(trees.paths[0], [module])
            tests_sha = files_sha256(trees.paths[0], sorted({t.split("::")[0] for t in tests}))
            before = previous.get("modules", {}).get(module, {})
            done = reusable(before, module_sha, tests_sha, tests)
            # mutants run before stay measured: those whose outcome no longer holds run again, sampled or not
            same_module = before.get("module_sha256") == module_sha
            ran_before = {m["key"] for m in before.get("mutants", []) if m["outcome"] != "pending"} if same_module else set()
            first_before = {m["key"]: m.get("first_outcome") or _raw(m["outcome"]) for m in before.get("mutants", [])
                            if m["outcome"] not in ("pending", "skipped")} if same_module else {}
            status, baseline_s, failed = run_tests(trees.paths[0], tests, timeout_s=1800)
            if status != "passed":
                raise RuntimeError(f"{module}: the mapped tests fail without a mutant ({failed})")
            timeout_s = max(config["min_timeout_s"], config["timeout_factor"] * baseline_s)
            mutants = enumerate_mutants(module, config["operators"], trees.paths[0], config.get("skip_lines", []))
            sampling_order(mutants, module, seed, config["modules"][module].get("legacy_draws", []))
            size = len(mutants) if args.sample is None else args.sample
            rerun, todo = [], []
            for k, mutant in enumerate(mutants):
                if mutant.outcome == "skipped":
                    continue
                if mutant.key in done:
                    mutants[k] = _from_dict({**done[mutant.key], "rank": mutant.rank})
                    if mutants[k].outcome == "equivalent":
                        mutants[k].outcome = "survived"  # re-triaged against equivalent.toml below
                    mutants[k].first_outcome = mutants[k].first_outcome or _raw(done[mutant.key]["outcome"])
                    continue
                mutant.first_outcome = first_before.get(mutant.key, "")
                if mutant.key in ran_before:  # measured before, no longer holds: first, whether in the sample or not
                    rerun.append(mutant)
                elif mutant.rank < size:
                    todo.append(mutant)
            todo = rerun + sorted(todo, key=lambda m: m.rank)
            print(f"{module}: {len(mutants)} mutants, {len(todo)} to run, tests {baseline_s:.0f} s unmutated, "
                  f"timeout {timeout_s:.0f} s", flush=True)
            entry = {"tests": tests, "seed": seed, "module_sha256": module_sha, "tests_sha256": tests_sha, "commit": trees.commit,
                     "baseline_s": baseline_s, "timeout_s": timeout_s}
            state["modules"][module] = entry

            def record() -> None:
                for m in mutants:
                    if m.outcome == "survived":
                        reason = equivalent.get((m.module, m.line, m.operator, _mutated_line(m.diff)))
                        if reason:
                            m.outcome, m.reason = "equivalent", reason
                entry["mutants"] = [{**asdict(m), "key": m.key} for m in mutants]
                entry["summary"] = _summary(mutants)
                write_results(state)

            with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
                futures = {}
                for mutant in todo:
                    if args.budget_s is not None and time.perf_counter() - start > args.budget_s:
                        break
                    futures[pool.submit(_run_mutant, trees, mutant, tests, timeout_s)] = mutant
                    while len(futures) >= max(1, args.jobs):
                        finished, _ = concurrent.futures.wait(futures, return_when="FIRST_COMPLETED")
                        for f in finished:
                            m = f.result()
                            print(f"  {m.outcome:9s} {m.line:4d} {m.operator.split('/')[-1]} #{m.occurrence} "
                                  f"{m.seconds:.0f} s", flush=True)
                            del futures[f]
                        record()
                for f in concurrent.futures.as_completed(futures):
                    m = f.result()
                    print(f"  {m.outcome:9s} {m.line:4d} {m.operator.split('/')[-1]} #{m.occurrence} {m.seconds:.0f} s",
                          flush=True)
            earlier = {m["key"]: m for m in before.get("mutants", [])}
            for m in rerun:  # over the budget: the earlier outcome (a survivor stays one) rather than a gap
                if m.outcome == "pending":
                    prev = earlier[m.key]
                    m.outcome, m.diff, m.seconds, m.failed_test = (_raw(prev["outcome"]), prev["diff"], prev["seconds"],
                                                                   prev["failed_test"])
            record()
    return 0
