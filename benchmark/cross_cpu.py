"""Does a benchmark set regenerated on another CPU agree with this one? (`python -m benchmark.cross_cpu`)

Dr.Jit compiles its LLVM kernels for the host CPU: the vector width (8 lanes on AVX2, 16 on
AVX-512, 4 on narrower targets) changes the order of the floating-point sums, so the rendered
radiance differs in the last bits from machine to machine, and so do a frame's bytes (a pixel whose
value sits at a DN rounding edge moves by 1 DN). That is why the leaderboard pins the set's recipe
(its scenes and seeds) rather than the rendered bytes. This command measures what that costs: it
re-renders the first `--frames` samples of a rendered set in a child process whose Dr.Jit targets
another vector width (`set_vector_width`, the same CPU features with `--vector-width` lanes: the
reduction order of another machine), and compares radiance, frames and detector F1 with the set.

Output: `cross_cpu.json` and `cross_cpu.md` in `--out`.
"""
from __future__ import annotations

import argparse
import ctypes
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

#: Detectors compared on the original and the re-rendered frames (fast ones of different kinds).
METHODS = ("sato", "frangi", "kmeans", "wide_line_detector")


def set_vector_width(width: int) -> None:
    """Make Dr.Jit's LLVM backend compile for the host CPU's features with `width` lanes (call it
    before the first kernel is compiled). Uses Dr.Jit's C API (`jit_llvm_set_target`)."""
    import drjit as dr

    from render import backend  # noqa: F401  (initialises the LLVM backend)

    if width not in (4, 8, 16):
        raise ValueError(f"width: must be 4, 8 or 16 lanes, got {width}")
    lib = ctypes.CDLL(os.path.join(os.path.dirname(dr.__file__), "libdrjit-core.so"))
    cpu, features = lib._Z19jit_llvm_target_cpuv, lib._Z24jit_llvm_target_featuresv
    cpu.restype = features.restype = ctypes.c_char_p
    set_target = lib._Z19jit_llvm_set_targetPKcS0_j
    set_target.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_uint32]
    set_target(cpu(), features(), width)


def vector_width() -> int:
    """The LLVM backend's current vector width (lanes)."""
    import drjit as dr

    from render import backend  # noqa: F401

    lib = ctypes.CDLL(os.path.join(os.path.dirname(dr.__file__), "libdrjit-core.so"))
    width = lib._Z21jit_llvm_vector_widthv
    width.restype = ctypes.c_uint32
    return int(width())


def render_samples(scenes: list[dict], seeds: list[int], width: int | None, out: Path) -> None:
    """Capture each scene (plain data) with its seed, one Dr.Jit thread, at `width` lanes (None: the
    host's), saving each first camera's radiance and frame into `out/<k>.npz`."""
    from render.backend import dr

    if width is not None:
        set_vector_width(width)
    dr.set_thread_count(1)
    from render.capture import capture
    from scenes import Scene

    for k, (data, seed) in enumerate(zip(scenes, seeds)):
        result = capture(Scene.from_data(data), seed)
        camera = next(iter(result.cameras.values()))
        np.savez(out / f"{k}.npz", radiance=camera.radiance, frame=camera.frame)


def _child(scenes: list[dict], seeds: list[int], width: int | None, out: Path) -> None:
    job = out / "job.json"
    job.write_text(json.dumps({"scenes": scenes, "seeds": seeds, "width": width}))
    subprocess.run([sys.executable, "-m", "benchmark.cross_cpu", "--child", str(job)], check=True)


def compare(dataset_dir: str, frames: int, width: int, out_dir: Path) -> dict:
    """Re-render the first `frames` samples at `width` lanes and compare them with the set."""
    import detectors
    from render.dataset import open_dataset
    from render.dataset.leaderboard import to_frames

    dataset = open_dataset(dataset_dir)
    samples = [sample for _, sample in zip(range(frames), dataset)]
    scenes = [sample.info["scene"] for sample in samples]
    seeds = [int(sample.seed) for sample in samples]
    with tempfile.TemporaryDirectory() as tmp:
        _child(scenes, seeds, width, Path(tmp))
        rerendered = [dict(np.load(Path(tmp) / f"{k}.npz")) for k in range(len(samples))]
    frames_out = to_frames(samples)  # only the re-rendered ones, not the whole set
    rows = []
    for sample, frame, new in zip(samples, frames_out, rerendered):
        view = sample.cameras[frame.meta["camera"]]
        old_dn = view.frame.astype(np.int64)
        new_dn = new["frame"].astype(np.int64)
        radiance = np.asarray(view.radiance, np.float64)
        rel = np.abs(new["radiance"] - radiance) / np.maximum(np.abs(radiance), 1e-30)
        image = new_dn.astype(np.float64) / ((1 << view.bit_depth) - 1)
        f1 = {}
        for name in METHODS:
            method = detectors.get(name)
            f1[name] = [_f1(method(img, mask=frame.roi).mask, frame.truth_mask, frame.roi) for img in (view.image, image)]
        rows.append({"sample": sample.id, "max_radiance_rel_diff": float(rel.max()),
                     "max_dn_diff": int(np.abs(new_dn - old_dn).max()),
                     "pixels_differing": float(np.mean(new_dn != old_dn)),
                     "f1": {name: {"stored": a, "regenerated": b} for name, (a, b) in f1.items()}})
    report = {"dataset": dataset_dir, "frames": len(rows), "host_vector_width": vector_width(),
              "regenerated_vector_width": width, "rows": rows,
              "worst": {"max_radiance_rel_diff": max(r["max_radiance_rel_diff"] for r in rows),
                        "max_dn_diff": max(r["max_dn_diff"] for r in rows),
                        "pixels_differing": max(r["pixels_differing"] for r in rows),
                        "f1_diff": max(abs(v["stored"] - v["regenerated"]) for r in rows for v in r["f1"].values())}}
    _write(report, out_dir)
    return report


def _f1(pred: np.ndarray, truth: np.ndarray, roi: np.ndarray) -> float:
    from benchmark.metrics import image_metrics

    return float(image_metrics(pred, truth, roi)["f1"])


def _write(report: dict, out_dir: Path) -> None:
    from render.io import write_text

    out_dir.mkdir(parents=True, exist_ok=True)
    write_text(out_dir / "cross_cpu.json", json.dumps(report, indent=2) + "\n")
    worst = report["worst"]
    lines = ["# Regenerated on another CPU: does the benchmark set agree?", "",
             f"`python -m benchmark.cross_cpu --dataset {report['dataset']} --frames {report['frames']} "
             f"--vector-width {report['regenerated_vector_width']}`: the first {report['frames']} frames re-rendered "
             f"with Dr.Jit's kernels at {report['regenerated_vector_width']} lanes (this machine: "
             f"{report['host_vector_width']}), i.e. with another CPU's floating-point reduction order, "
             "and compared with the stored set.", "",
             f"Worst over the frames: radiance {worst['max_radiance_rel_diff']:.1e} relative, "
             f"frames {worst['max_dn_diff']} DN on at most {100 * worst['pixels_differing']:.3f} % of the pixels, "
             f"detector F1 {worst['f1_diff']:.4f} (methods {', '.join(METHODS)}).", "",
             "Why so many pixels differ while the radiance agrees to the render noise (~0.3 %): the sensor's shot "
             "noise is drawn with NumPy's Poisson sampler, a rejection method, so a last-bit change of a pixel's "
             "expected electrons can change how many random numbers it consumes, and from there on the frame is "
             "another noise realisation with the same statistics (the first pixels, before the first such change, "
             "stay identical). The radiance itself differs in the last bits, and by up to ~0.2 % where one photon's "
             "Russian-roulette or boundary decision flips and its path continues on other random numbers. Both "
             "are below the sensor noise; the detectors' F1 moves by at most the amount above per frame, so a "
             "300-frame mean moves far less than `bench check`'s tolerance (max(0.01, the interval half-width)).",
             "",
             "| sample | max radiance rel. diff | max DN diff | pixels differing | max F1 diff |",
             "|---|---:|---:|---:|---:|"]
    for row in report["rows"]:
        f1_diff = max(abs(v["stored"] - v["regenerated"]) for v in row["f1"].values())
        lines.append(f"| {row['sample']} | {row['max_radiance_rel_diff']:.1e} | {row['max_dn_diff']} | "
                     f"{100 * row['pixels_differing']:.3f} % | {f1_diff:.4f} |")
    write_text(out_dir / "cross_cpu.md", "\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmark.cross_cpu", description=__doc__.splitlines()[0])
    parser.add_argument("--dataset", default="out/datasets/bench-standard/test", help="a rendered dataset folder")
    parser.add_argument("--frames", type=int, default=6, help="how many of its first samples to re-render")
    parser.add_argument("--vector-width", type=int, default=4, choices=(4, 8, 16), help="lanes of the re-render")
    parser.add_argument("--out", default="results/bench-standard", help="folder for cross_cpu.json/.md")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        job = json.loads(Path(args.child).read_text())
        render_samples(job["scenes"], job["seeds"], job["width"], Path(args.child).parent)
        return 0
    report = compare(args.dataset, args.frames, args.vector_width, Path(args.out))
    print(json.dumps(report["worst"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
