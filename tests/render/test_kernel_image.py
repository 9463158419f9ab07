"""The kernel image estimator against the reference walk it is built on (issue 12).

Scenes are small and use the similarity relation so that the reference, run long over several
seeds, has per-column errors of ~0.5 %: a flat patch with one straight vein and the patch edge in
view, the forearm cylinder, and the TOF path length. Tolerances are 4 combined standard errors (the
reference's from its seed spread, the kernel's from its batch spread) plus the stated
approximation allowance of 0.5 % of the background (issue 12's criterion)."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import scenes
from benchmark.independent_mc.tof import tof_skin_bias_mm
from render.estimators import camera_renderer
from render.image import CameraRenderer
from render.kernel_image import KernelRenderer, KernelSettings
from render.lights import PointLights
from render.sensors import load_sensor, phasor_depth_mm
from render.truth import camera_truth

K_SIGMA = 4.0
ALLOWANCE = 0.005  # of the background: the estimator's stated approximation budget
SETTINGS = KernelSettings(kernel_photons=400_000, profile_photons_per_bin=4_000, batches=4)
LEDS = [{"name": side, "line": {"start_mm": [x, -14.0, 60.0], "end_mm": [x, 14.0, 60.0], "count": 4},
         "aim_point_mm": [0.0, 0.0, 0.0], "peak_nm": 940.0, "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 10.0,
         "half_angle_deg": 55.0} for side, x in (("left", -40.0), ("right", 40.0))]


def patch_scene(width_px=44, height_px=6):
    """A 40 × 40 mm patch, one straight vein (x = 0, centre 2.5 mm deep, radius 1 mm) and a camera
    150 mm above it whose 44 columns span x from −4 to 22 mm (the patch edge at x = 20 mm)."""
    f = 150.0 / 26.0 * width_px
    camera = {"name": "swir", "kind": "swir", "width_px": width_px, "height_px": height_px, "fx": f, "fy": f,
              "cx": (width_px - 1) / 2, "cy": (height_px - 1) / 2, "sensor": "goldeye_p032", "exposure_s": 2.5e-5,
              "position_mm": [9.0, 0.0, 150.0], "look_at_mm": [9.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0]}
    return scenes.Scene.from_data({
        "name": "kernel-patch", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [40.0, 40.0]},
        "demographics": {"fitzpatrick": 3, "bmi": 25.0},
        "veins": [{"name": "v", "points": [[0.0, -20.0, 2.5], [0.0, 20.0, 2.5]], "radius_mm": 1.0}],
        "cameras": [camera], "leds": LEDS,
        "render": {"bands_nm": [940.0], "spp": 64, "similarity": True, "seed": 0}})


def reference_columns(scene, camera, spp, seeds):
    """Column means of the reference radiance and their standard errors from the seed spread."""
    renderer = CameraRenderer(scene, camera)
    columns = np.stack([renderer.render_band(940.0, spp=spp, seed=s).radiance.mean(axis=0) for s in seeds])
    return columns.mean(axis=0), columns.std(axis=0, ddof=1) / math.sqrt(len(seeds))


@pytest.fixture(scope="module")
def patch():
    scene = patch_scene()
    camera = scene.cameras[0]
    kernel = KernelRenderer(scene, camera, settings=SETTINGS).render_band(940.0, spp=16, seed=1)
    ref, ref_se = reference_columns(scene, camera, 1024, seeds=range(4))
    return scene, kernel, ref, ref_se


def test_patch_radiance_and_vein_contrast_match_the_reference_walk(patch):
    scene, kernel, ref, ref_se = patch
    cols = kernel.radiance.mean(axis=0)
    cols_se = np.sqrt((kernel.stderr ** 2).sum(axis=0)) / kernel.radiance.shape[0]
    x = 9.0 + (np.arange(44) - 21.5) * 26.0 / 44  # column centres on the skin, mm
    skin = np.abs(x) < 19.4  # columns that do not straddle the patch edge
    far = (x > 8) & (x < 12)
    background = ref[far].mean()
    tolerance = K_SIGMA * np.hypot(cols_se, ref_se) + ALLOWANCE * background
    bad = skin & (np.abs(cols - ref) > tolerance)
    print("\nkernel / reference per column:", np.round(cols / ref, 3))
    assert not bad.any(), (x[bad], (cols / ref)[bad])
    # the vein's contrast 1 - I/I_far on its axis, ~6 %: the same in both estimators
    axis = np.abs(x) < 0.6
    c_ref = 1 - ref[axis].mean() / background
    c_ker = 1 - cols[axis].mean() / cols[far].mean()
    se = math.hypot(ref_se[axis].mean() / background, cols_se[axis].mean() / background)
    print(f"vein contrast: kernel {c_ker:.4f}, reference {c_ref:.4f} ± {se:.4f}")
    assert c_ref > 0.03
    assert abs(c_ker - c_ref) < K_SIGMA * se + ALLOWANCE


def test_kernel_frames_are_clean_and_carry_their_standard_error(patch):
    _, kernel, _, _ = patch
    skin = kernel.subsurface > 0
    relative = kernel.stderr[skin] / kernel.radiance[skin]
    assert np.median(relative) < 0.005  # the budget of this test; the defaults give ~0.1 %
    assert np.all(np.isfinite(kernel.radiance)) and np.all(kernel.stderr >= 0)
    assert kernel.stats["estimator"] == "kernel" and kernel.stats["paths"] > SETTINGS.kernel_photons


def test_forearm_cylinder_matches_the_reference_walk():
    """The kernel tallied on the cylinder's top line serves every point of the unrolled limb."""
    scene = scenes.load_scene("fernandez2017-forearm")
    data = scene.model_dump(mode="json", exclude_none=True)
    data.update(veins=[], render={**data["render"], "similarity": True, "bands_nm": [940.0]})
    data.pop("extends", None)
    scene = scenes.Scene.from_data(data)
    swir = next(c for c in scene.cameras if c.kind == "swir")
    # 24 x 6 px across the arm's top from 400 mm (x within ±25 mm of the crest, 37° of arc each side)
    camera = swir.model_copy(update={"width_px": 24, "height_px": 6, "fx": 192.0, "fy": 192.0, "cx": 11.5, "cy": 2.5})
    kernel = KernelRenderer(scene, camera, settings=SETTINGS).render_band(940.0, spp=16, seed=1)
    renderer = CameraRenderer(scene, camera)
    runs = np.stack([renderer.render_band(940.0, spp=256, seed=s).radiance for s in range(4)])
    ref, ref_se = runs.mean(0), runs.std(0, ddof=1) / 2
    skin = (kernel.subsurface > 0).all(axis=0)
    cols, cols_ref = kernel.radiance.mean(0), ref.mean(0)
    cols_se = np.sqrt((ref_se ** 2).sum(0)) / ref.shape[0]
    print("\nforearm kernel / reference per column:", np.round(cols / cols_ref, 3))
    tolerance = K_SIGMA * cols_se + ALLOWANCE * cols_ref
    assert skin.all()
    assert np.all(np.abs(cols - cols_ref)[skin] < tolerance[skin])


#: Seed-to-seed standard deviation (mm) of the kernel's TOF skin bias at these budgets: 5.027 ± 0.019
#: over seeds 1-6 (the reference's ~0.07 mm dominates the tolerance).
KERNEL_TOF_BIAS_SE_MM = 0.02


def test_tof_path_length_matches_the_reference_and_not_the_camera_distance():
    """The kernel's TOF skin bias (phase of the tabulated exp(i k L) of the skin's paths, with the
    glare at zero path) against the independent Monte Carlo's, within 3 combined standard errors
    (~0.2 mm: a 10 % error of the tabulated optical path, ~0.5 mm, fails it); the same tables at
    0.5 m and 1 m give the same bias."""
    sys.path.insert(0, str(Path(__file__).parent))
    import test_tof_render as tof_case

    biases = {}
    for distance in (500.0, 1000.0):
        camera = tof_case.tof_camera(0.0, distance, 400.0 * distance / 1000.0)
        scene = scenes.Scene.from_data(tof_case.scene_data([200.0, 200.0], camera, similarity=False))
        cam = scene.cameras[0]
        tof = load_sensor("sr4000")
        lights = PointLights.single(cam.position_mm, cam.extrinsics()[0][2], tof.illumination.radiant_intensity_w_sr,
                                    tof.illumination.half_angle_deg)
        image = KernelRenderer(scene, cam, lights=lights, f_mod_hz=tof.modulation_frequency_hz,
                               settings=SETTINGS).render_band(850.0, spp=4, seed=1)
        radial = np.linalg.norm(camera_truth(scene, cam).surface_point_mm - np.array(camera["position_mm"]), axis=-1)
        biases[distance] = tof_case.central(phasor_depth_mm(image.phasor_re, image.phasor_im,
                                                            tof.modulation_frequency_hz) - radial).mean()
    # against the independent Monte Carlo (benchmark.independent_mc, no renderer code), as the
    # reference walk is in test_tof_independent.py
    reference = tof_skin_bias_mm(scene, 850.0, tof.modulation_frequency_hz, packets=12_000, seed=11)
    tolerance_mm = 3 * math.hypot(reference.bias_se_mm, KERNEL_TOF_BIAS_SE_MM)
    print(f"\nkernel TOF skin bias: {biases}; independent {reference.bias_mm:.2f} ± {reference.bias_se_mm:.2f} mm "
          f"(tolerance {tolerance_mm:.2f} mm)")
    assert abs(biases[1000.0] - reference.bias_mm) <= tolerance_mm
    assert abs(biases[500.0] - biases[1000.0]) < 0.1  # one set of tables: only a distance error splits them


def test_bad_estimator_settings_fail_with_the_field_named():
    scene = patch_scene(8, 4)
    with pytest.raises(ValueError, match="estimator: must be one of"):
        camera_renderer(scene, scene.cameras[0], "walk")
    with pytest.raises(ValueError, match="interface: the kernel estimator needs the 'fast'"):
        camera_renderer(scene, scene.cameras[0], "kernel", interface="exact")
    with pytest.raises(ValueError, match=r"(?s)kernel_photons.*must be in \[2, 1e\+09\], got 0"):
        KernelSettings(kernel_photons=0)
    with pytest.raises(ValueError, match=r"(?s)cell_mm.*must be in \[0.05, 2\] mm"):
        KernelSettings(cell_mm=float("nan"))
    with pytest.raises(ValueError, match=r"render\.kernel\.batches: must be in \[2, 64\], got 1"):
        scene.with_overrides(paths={"render.kernel.batches": 1})
    with pytest.raises(ValueError, match="estimator: 'kernel' needs interface 'fast'"):
        scene.with_overrides(paths={"render.interface": "exact", "render.estimator": "kernel"})
    with pytest.raises(ValueError, match="spp: the kernel estimator takes 1 to 1024"):
        KernelRenderer(scene, scene.cameras[0], settings=SETTINGS).render_band(940.0, spp=0)


def test_the_kernel_is_the_default_estimator_of_fast_scenes_only():
    """`render.estimator` unset: the kernel renders the fast interface and the reference walk the
    exact one (which the kernel cannot render); an explicit choice wins."""
    scene = patch_scene(8, 4)
    camera = scene.cameras[0]
    assert type(camera_renderer(scene, camera)) is KernelRenderer
    assert type(camera_renderer(scene, camera, interface="exact")) is CameraRenderer
    exact = scene.with_overrides(paths={"render.interface": "exact"})
    assert type(camera_renderer(exact, exact.cameras[0])) is CameraRenderer
    chosen = scene.with_overrides(paths={"render.estimator": "reference"})
    assert type(camera_renderer(chosen, chosen.cameras[0])) is CameraRenderer
    assert type(camera_renderer(chosen, chosen.cameras[0], "kernel")) is KernelRenderer


def test_twin_without_veins_is_the_vein_free_scene_from_the_same_tables():
    """`render_twin`'s vein-free image equals a render of the scene with its vein removed at the
    same seed (the kernel tally depends on the seed and the layers only), its veined image equals
    `render_band`, and each image is the mean of its per-batch passes."""
    small = SETTINGS.model_copy(update={"kernel_photons": 40_000, "profile_photons_per_bin": 800})
    scene = patch_scene(12, 4)
    renderer = KernelRenderer(scene, scene.cameras[0], settings=small)
    veined, free = renderer.render_twin(940.0, seed=3)
    data = scene.model_dump()
    data["veins"] = []
    bare = scenes.Scene.from_data(data)
    alone = KernelRenderer(bare, bare.cameras[0], settings=small).render_band(940.0, seed=3)
    np.testing.assert_allclose(free.radiance, alone.radiance, rtol=1e-6)
    np.testing.assert_allclose(veined.radiance, renderer.render_band(940.0, seed=3).radiance, rtol=1e-6)
    for image in (veined, free):
        assert image.passes.shape == (small.batches, 4, 12)
        np.testing.assert_allclose(image.passes.mean(axis=0), image.radiance, rtol=1e-9)
    vein_columns = veined.radiance.mean(axis=0)[:3]  # the vein at x = 0 under the first columns
    assert np.all(vein_columns < free.radiance.mean(axis=0)[:3])


def test_tof_intensity_is_the_unmodulated_radiance_and_bounds_the_phasor():
    """With TOF the kernel tallies the intensity beside the phasor from the same photons: the
    frame's radiance (the TOF's DC) equals the unmodulated render at the same seed, and
    |phasor| <= DC in every pixel (a sum of unit phasors cannot exceed its weight). Guards against
    taking the phasor's real part as the radiance (a few per cent low at 30 MHz, and |P| > DC)."""
    small = SETTINGS.model_copy(update={"kernel_photons": 40_000, "profile_photons_per_bin": 800})
    scene = patch_scene(12, 4)
    camera = scene.cameras[0]
    plain = KernelRenderer(scene, camera, settings=small).render_band(940.0, seed=4)
    tof = KernelRenderer(scene, camera, settings=small, f_mod_hz=30e6).render_band(940.0, seed=4)
    np.testing.assert_allclose(tof.radiance, plain.radiance, rtol=1e-5)
    magnitude = np.hypot(tof.phasor_re, tof.phasor_im)
    assert np.all(magnitude <= tof.radiance * (1 + 1e-6))
    assert np.all(tof.phasor_re < 0.9999 * tof.radiance)  # the path length turns the phasor


def test_a_seed_gives_the_same_bytes_whatever_the_thread_count():
    """The tables' sums are fixed point, so the order in which threads add scores does not matter:
    one seed renders the same bytes twice with two threads and once with one (float atomics on a
    shared kernel grid changed the last bits from run to run)."""
    from render.backend import dr

    small = SETTINGS.model_copy(update={"kernel_photons": 20_000, "profile_photons_per_bin": 400})
    scene = patch_scene(12, 4)
    threads = dr.thread_count()
    images = []
    try:
        for count in (2, 2, 1):
            dr.set_thread_count(count)
            images.append(KernelRenderer(scene, scene.cameras[0], settings=small).render_band(940.0, seed=8))
    finally:
        dr.set_thread_count(threads)
    for image in images[1:]:
        assert image.radiance.tobytes() == images[0].radiance.tobytes()
        assert image.passes.tobytes() == images[0].passes.tobytes()
