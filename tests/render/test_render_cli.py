"""`veinbench render`: the command writes what one `render_band` call of the scene's estimator
(`render.estimators.camera_renderer`: the kernel with the fast interface, the reference walk with
the exact one) gives for the scene, band, spp, seed, scale, camera and interface it was asked for,
and refuses bad choices.

Guards against the CLI dropping or mixing up an option (e.g. `--band` not reaching `render_band`,
`--scale` not applied, `--interface` ignored, an EXR channel written from the wrong array), and
against help text that names an option the command does not have (`--list`, issue 16).
"""
from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from render import cli
from render.camera_views import scaled_camera
from render.estimators import camera_renderer
from render.io import read_exr
from render.probe_scenes import ring_leds, strip_scene
from scenes import available_presets, save_scene

SPP = 4
SEED = 7
SCALE = 0.25  # the 64 x 32 px strip camera -> 16 x 8 px


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="veinbench")
    cli.register(parser.add_subparsers(dest="command"))
    return parser


def run(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    return args.func(args)


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    """The strip probe scene with near-axis LEDs (so the frame also holds glare), as a YAML file."""
    scene = strip_scene(leds=ring_leds(count=4, radius_mm=6.0, height_mm=100.0)).with_overrides(
        paths={"render.kernel.kernel_photons": 20_000, "render.kernel.profile_photons_per_bin": 400})
    path = tmp_path_factory.mktemp("scene") / "strip.yaml"
    save_scene(scene, path)
    return scene, path


def test_help_names_the_presets_and_no_missing_option(capsys):
    """The scene argument's help lists every preset and names no option the command lacks."""
    subparsers = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    render = subparsers.choices["render"]
    scene_help = next(a.help for a in render._actions if a.dest == "scene")
    assert all(preset in scene_help for preset in available_presets()), scene_help
    options = {s for a in render._actions for s in a.option_strings}
    with pytest.raises(SystemExit):
        render.parse_args(["--help"])
    text = capsys.readouterr().out
    named = {word.strip("`,.()[]") for word in text.split() if word.startswith(("--", "`--"))}
    assert named <= options, named - options


@pytest.mark.parametrize("band_nm, interface", [(940.0, None), (1300.0, "exact")])
def test_render_writes_the_renderers_images_for_the_requested_options(tmp_path, scene_file, band_nm, interface):
    """Every EXR channel equals the matching `BandImage` array of a direct render with the same
    options (float32 written, so to float32 rounding); render.json records band, size and stats."""
    scene, path = scene_file
    argv = ["render", str(path), "--band", f"{band_nm:g}", "--out", str(tmp_path), "--spp", str(SPP),
            "--scale", str(SCALE), "--seed", str(SEED)]
    if interface:
        argv += ["--interface", interface]
    assert run(argv) == 0
    stem = f"strip_{band_nm:g}nm"
    channels = read_exr(tmp_path / f"{stem}.exr")
    camera = scaled_camera(scene.cameras[0], SCALE)
    expected = camera_renderer(scene, camera, interface=interface).render_band(band_nm, spp=SPP, seed=SEED)
    assert channels["radiance"].shape == (8, 16)
    for name in ("radiance", "stderr", "subsurface", "glare", "background"):
        np.testing.assert_allclose(channels[name], getattr(expected, name).astype(np.float32), rtol=1e-6,
                                   err_msg=name)
    assert channels["glare"].max() > 0 and channels["subsurface"].mean() > 0
    assert (tmp_path / f"{stem}.png").stat().st_size > 0
    record = json.loads((tmp_path / "render.json").read_text())
    assert record["band_nm"] == band_nm
    entry = record["cameras"]["strip"]
    assert (entry["width_px"], entry["height_px"]) == (16, 8)
    assert entry["stats"]["interface"] == (interface or "fast")
    assert entry["stats"]["estimator"] == ("reference" if interface == "exact" else "kernel")
    assert entry["stats"]["spp"] == SPP and entry["stats"]["seed"] == SEED
    assert record["units"]["radiance"] == "W m^-2 sr^-1"


@pytest.mark.parametrize("extra, message", [
    (["--camera", "nope"], r"--camera: no camera 'nope' in strip \(cameras: \['strip'\]\)"),
    (["--scale", "5"], r"--scale: must be in \(0, 4\], got 5"),
])
def test_bad_camera_or_scale_is_refused_by_name(tmp_path, scene_file, extra, message):
    _, path = scene_file
    with pytest.raises(ValueError, match=message):
        run(["render", str(path), "--out", str(tmp_path), "--spp", "2"] + extra)
    assert not (tmp_path / "render.json").exists()
