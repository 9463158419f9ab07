"""End-to-end dataset generation on a tiny bench-small scene (32 x 24 px, small kernel tables): an interrupted
run (Ctrl-C, then SIGKILL) resumed gives the same bytes as an uninterrupted one, verify names a
truncated file, a Dask cluster writing to memory:// gives the same samples, unrealisable draws are
skipped or redrawn, and the loader returns what the renderer's ground truth says."""
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import numpy as np
import pytest

import render.dataset as rd
from benchmark.cli import main
from render.dataset.manifest import MANIFEST, read_manifest
from render.dataset.seeds import sample_seed
from render.dataset.store import Store
from render.dataset.task import SampleTask, realise
from render.dataset.vary import parse_vary
from scenes import load_scene

TINY = {"cameras[0].width_px": 32, "cameras[0].height_px": 24, "cameras[0].cx": 16, "cameras[0].cy": 12,
        "cameras[0].fx": 120, "cameras[0].fy": 120, "cameras[0].exposure_s": 1e-5,
        "render.estimator": "kernel", "render.kernel.kernel_photons": 20000, "render.kernel.profile_photons_per_bin": 400,
        "render.similarity": True}  # every setting of the bench-small recipe, so CLI and API runs agree
N = 6


def command(out, workers=1):
    sets = [a for k, v in TINY.items() for a in ("--set", f"{k}={v}")]
    return [sys.executable, "-m", "benchmark.cli", "dataset", "generate", "--preset", "bench-small", "--samples",
            str(N), "--out", str(out), "--seed", "5", "--vary", "none", "--workers", str(workers), "--no-progress",
            *sets]


def file_hashes(root: Path) -> dict[str, str]:
    """sha256 of every file below root except the manifest (its line order and timings vary)."""
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file() and p.name != MANIFEST}


def manifest_lines(root: Path) -> int:
    path = root / MANIFEST
    return path.read_text().count("\n") if path.exists() else 0


def interrupt_after_lines(out: Path, lines: int, sig: int) -> subprocess.CompletedProcess:
    """Start the generate command, send `sig` to its process group once the manifest has `lines` lines."""
    # A shell's background job (`cmd &`) starts with SIGINT ignored, and Python then keeps it ignored:
    # give the child the default disposition, as a terminal's foreground job has.
    proc = subprocess.Popen(command(out), start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while manifest_lines(out) < lines and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, sig)
    out_text, err_text = proc.communicate(timeout=60)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out_text, err_text)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The uninterrupted run (2 workers)."""
    out = tmp_path_factory.mktemp("uninterrupted") / "ds"
    subprocess.run(command(out, workers=2), check=True, capture_output=True, text=True, timeout=300)
    return out


def test_interrupted_then_killed_run_resumes_to_identical_bytes(reference, tmp_path, capsys):
    out = tmp_path / "ds"
    done = 0
    for sig in (signal.SIGINT, signal.SIGTERM):  # Ctrl-C, a batch scheduler's stop
        stopped = interrupt_after_lines(out, done + 1, sig)
        assert stopped.returncode == 130 and "rerun the same command to resume" in stopped.stderr
        assert not [p for p in out.iterdir() if p.name.startswith(".tmp-")]  # no half-written sample
        assert manifest_lines(out) > done
        done = manifest_lines(out)
    killed = interrupt_after_lines(out, done + 1, signal.SIGKILL)
    assert killed.returncode == -signal.SIGKILL
    done = manifest_lines(out)
    assert done < N, "the kill must land mid-run"
    assert main(["dataset", "verify", str(out)]) == 1
    assert f"{N - done} of {N} samples not generated yet" in capsys.readouterr().err
    resumed = subprocess.run(command(out), check=True, capture_output=True, text=True, timeout=300)
    assert f"{N - done} rendered by this run" in resumed.stdout
    assert file_hashes(out) == file_hashes(reference)
    assert len(file_hashes(out)) == 1 + N * 9  # the card, then 9 files per sample
    assert rd.open(out).hash == rd.open(reference).hash
    assert main(["dataset", "verify", str(out)]) == 0


def test_verify_names_a_truncated_file(reference, tmp_path, capsys):
    copy = tmp_path / "copy"
    shutil.copytree(reference, copy)
    victim = copy / "s000003" / "swir" / "radiance.exr"
    size = victim.stat().st_size
    victim.write_bytes(victim.read_bytes()[: size // 2])
    assert main(["dataset", "verify", str(copy)]) == 1
    err = capsys.readouterr().err
    assert f"s000003/swir/radiance.exr: {size // 2} bytes, the manifest says {size} (truncated or changed)" in err
    assert "1 problem(s)" in err


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        yield c


def test_dask_cluster_into_memory_url_gives_the_same_samples(reference, cluster):
    url = f"memory://veinbench-{uuid.uuid4().hex}"
    summary = rd.generate(url, preset="bench-small", samples=2, seed=5, overrides=TINY,
                          scheduler=cluster.scheduler_address)
    assert (summary.ok, summary.rendered) == (2, 2)
    assert rd.verify(url) == []
    mem, disk = read_manifest(Store(url))[0], {r.id: r for r in read_manifest(Store(reference))[0]}
    assert {r.id: r.sample_sha256 for r in mem} == {i: disk[i].sample_sha256 for i in ("s000000", "s000001")}
    Store(url).remove("")


def test_unrealisable_draws_are_skipped_and_recorded(cluster):
    url = f"memory://veinbench-{uuid.uuid4().hex}"
    # BMI < 21 gives a fat layer too thin for bench-small's deepest vein: no draw can be realised
    summary = rd.generate(url, preset="bench-small", samples=2, seed=1, vary="bmi=12..20", overrides=TINY,
                          scheduler=cluster.scheduler_address)
    assert (summary.ok, summary.skipped) == (0, 2)
    records = read_manifest(Store(url))[0]
    assert all(r.status == "skipped" and "must lie inside one layer" in r.reason and r.attempts == 100 for r in records)
    assert rd.verify(url) == [] and len(rd.open(url)) == 0 and len(rd.open(url).skipped) == 2
    Store(url).remove("")


def test_refused_draws_are_redrawn_deterministically_from_the_sample_seed():
    scene = load_scene("bench-small").model_dump(mode="json")
    vary = parse_vary("bmi=18..40")
    results = [realise(SampleTask(i, f"s{i:06d}", sample_seed(0, i), scene, vary, {})) for i in range(40)]
    bmis = [r[1]["bmi"] for r in results]
    assert all(r[0] is not None for r in results)
    assert min(bmis) >= 21.0 and max(bmis) <= 40.0  # bench-small's veins need BMI >= 22 (21-22 partly)
    assert any(r[2] > 1 for r in results)  # some first draws were refused (18..21 is 14 % of the range)
    again = realise(SampleTask(7, "s000007", sample_seed(0, 7), scene, vary, {}))
    assert again[1] == results[7][1] and again[2] == results[7][2]
    assert results[7][0].render.seed == sample_seed(0, 7)


def test_loader_gives_lazy_arrays_matching_the_geometric_truth(reference):
    from render.truth import camera_truth

    dataset = rd.open(reference)
    assert len(dataset) == N and dataset.ids == [f"s{i:06d}" for i in range(N)]
    sample = dataset["s000002"]
    assert sample is dataset[2] and sample.seed == sample_seed(5, 2)
    view = sample.cameras["swir"]
    assert "frame" not in vars(view)  # nothing read yet
    assert view.frame.dtype == np.uint16 and view.frame.shape == (24, 32) and "frame" in vars(view)
    truth = camera_truth(sample.scene, sample.scene.cameras[0])
    np.testing.assert_array_equal(view.vein_id, truth.vein_id)
    np.testing.assert_array_equal(view.roi, truth.roi)
    np.testing.assert_allclose(view.truth["vein_depth_mm"], truth.vein_depth_mm, rtol=1e-6, equal_nan=True)
    np.testing.assert_allclose(view.truth["surface_point_mm"], truth.surface_point_mm, atol=1e-4, equal_nan=True)
    for name, mask in truth.centreline_masks.items():
        np.testing.assert_array_equal(view.centrelines[name], mask)
    cal = view.calibration
    assert cal["K"][0, 0] == 120 and cal["t_mm"][2] == pytest.approx(120.0)
    assert view.bit_depth == 14 and np.isfinite(view.radiance).all() and (view.radiance > 0).all()
    # the stored frame is the EMVA response to the stored mean electrons: DN = offset + K e (GoldEye
    # file: K = 0.08 DN/e-, offset 200 DN), the fit within its noise
    slope, intercept = np.polyfit(view.electrons_mean.ravel(), view.frame.ravel().astype(float), 1)
    assert slope == pytest.approx(0.08, rel=0.05) and intercept == pytest.approx(200, abs=15)
    assert view.frame.max() < 2**14 - 1


def test_leaderboard_samples_carry_image_truth_and_strata(reference):
    dataset = rd.open(reference)
    samples = dataset.to_leaderboard_samples()
    assert [s.id for s in samples] == [f"s{i:06d}/swir" for i in range(N)]
    first, view = samples[0], dataset[0].cameras["swir"]
    np.testing.assert_array_equal(first.image, view.frame / (2**14 - 1))
    np.testing.assert_array_equal(first.truth_mask, view.vein_id > 0)
    assert set(first.veins) == set(np.unique(view.vein_id[view.vein_id > 0]).tolist())
    # bench-small: the shallow vein (id 1) has its centre 1.9 mm deep and radius 0.5 mm
    assert first.veins[1] == {"depth_mm": pytest.approx(1.4, abs=1e-3), "diameter_mm": 1.0}
    assert first.meta["fitzpatrick"] == 3 and first.meta["bmi"] == 25.0 and first.meta["band_nm"] == 940.0
    with pytest.raises(ValueError, match="camera: 'tof' is not a camera of sample s000000"):
        dataset.to_leaderboard_samples(camera="tof")


def test_a_rerun_with_other_settings_or_fewer_samples_is_refused(reference, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(reference, copy)
    with pytest.raises(ValueError, match="master_seed: the folder was generated with 5, this run asks for 6"):
        rd.generate(copy, preset="bench-small", samples=N, seed=6, overrides=TINY)
    fewer = rf"samples: the folder already holds sample s00000{N - 1}; use --samples >= {N}"
    with pytest.raises(ValueError, match=fewer):
        rd.generate(copy, preset="bench-small", samples=N - 2, seed=5, overrides=TINY)
    assert file_hashes(copy) == file_hashes(reference)
