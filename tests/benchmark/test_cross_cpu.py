"""A frame regenerated with another CPU's vector width agrees with this machine's to float rounding:
the premise of pinning the benchmark set by its recipe instead of its bytes (benchmark/bench_cli.py)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmark.cross_cpu import _child
from scenes import load_scene


def test_radiance_agrees_across_vector_widths(tmp_path: Path):
    """The same scene and seed rendered at 8 and 4 lanes: radiance within 1e-4 relative (float32
    sums in another order; measured ~1e-7 to 3e-5), so a set regenerated on another machine is the
    same physics. Guards against a seed or table that depended on the machine (that would change
    the radiance by the Monte Carlo error, ~1e-3)."""
    scene = load_scene("bench-small").with_overrides(paths={
        "cameras[0].width_px": 32, "cameras[0].height_px": 32, "cameras[0].cx": 15.5, "cameras[0].cy": 15.5,
        "render.kernel.kernel_photons": 50_000, "render.kernel.profile_photons_per_bin": 500})
    data = [scene.model_dump(mode="json")]
    renders = {}
    for width in (8, 4):
        folder = tmp_path / str(width)
        folder.mkdir()
        _child(data, [3], width, folder)
        renders[width] = np.load(folder / "0.npz")
    a, b = renders[8]["radiance"], renders[4]["radiance"]
    assert np.all(np.abs(a - b) <= 1e-4 * np.abs(a))
    assert a.mean() > 0
