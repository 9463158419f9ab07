"""The camera side of `render.image` without rendering, against geometry written here (issue 16):
pixel-corner grid (pinhole + Brown–Conrady), sub-pixel camera rays, the skin hit on the patch and
on the forearm cylinder, and the directly lit table (a Lambertian surface: L = ρ/π · E). The image
tests see these only through noisy renders.
"""
import math

import numpy as np
import pytest

import scenes
from render.backend import mi
from render.image import LANES_PER_PASS, CameraRenderer, corner_grid, pass_count
from render.probe_scenes import strip_scene

SR4000_DISTORTION = {"k1": -0.8259, "k2": 0.6561, "p1": 2.70e-6, "p2": -3.26e-5}


def brown_conrady(x, y, c):
    r2 = x * x + y * y
    radial = 1 + c.k1 * r2 + c.k2 * r2**2 + c.k3 * r2**3
    xd = x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x)
    yd = y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y
    return c.fx * xd + c.cx, c.fy * yd + c.cy


def camera_dict(**extra):
    return {"name": "cam", "kind": "nir", "width_px": 24, "height_px": 18, "fx": 30.0, "fy": 33.0, "cx": 11.0,
            "cy": 9.5, "sensor": "firefly_mv_stereo", "exposure_s": 0.01, "position_mm": [3.0, -4.0, 80.0],
            "look_at_mm": [0.0, 0.0, 0.0], **extra}


def scene_with(camera, site=None, **render):
    leds = [{"name": "ring", "positions_mm": [[30.0, 0.0, 60.0], [-20.0, 25.0, 70.0]], "aim_point_mm": [0.0, 0.0, 0.0],
             "peak_nm": 940.0, "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 10.0, "half_angle_deg": 35.0}]
    return scenes.Scene.from_data({
        "name": "cam", "site": site or {"kind": "planar", "region": "forearm_anterior", "size_mm": [60.0, 40.0]},
        "demographics": {"fitzpatrick": 2, "bmi": 30.0}, "leds": leds, "cameras": [camera],
        "render": {"bands_nm": [940.0], "spp": 4, **render}})


@pytest.mark.parametrize("distortion", [{}, SR4000_DISTORTION], ids=["pinhole", "sr4000"])
def test_pixel_corners_map_back_to_the_pixel_corners(distortion):
    """Corner (i, j) of the grid is the undistorted point of pixel corner (j − ½, i − ½): the
    pinhole grid is ((u − cx)/fx, (v − cy)/fy) exactly, the distorted one projects back through
    Brown–Conrady to within 1e-3 px."""
    scene = scene_with(camera_dict(**distortion))
    cam = scene.cameras[0]
    grid = corner_grid(cam)
    assert grid.shape == (19, 25, 2)
    v, u = np.mgrid[0:19, 0:25] - 0.5
    if not distortion:
        np.testing.assert_allclose(grid[..., 0], (u - cam.cx) / cam.fx, atol=1e-12)
        np.testing.assert_allclose(grid[..., 1], (v - cam.cy) / cam.fy, atol=1e-12)
    else:
        pu, pv = brown_conrady(grid[..., 0], grid[..., 1], cam)
        assert max(np.abs(pu - u).max(), np.abs(pv - v).max()) < 1e-3


def test_camera_rays_pass_through_their_sub_pixel_point():
    """A lane of pixel p = row·W + col with sub-pixel (u1, u2) starts at the camera centre and goes
    along R^T (x, y, 1), (x, y) the pinhole point of (col − ½ + u1, row − ½ + u2)."""
    scene = scene_with(camera_dict())
    cam = scene.cameras[0]
    renderer = CameraRenderer(scene, cam)
    rng = np.random.default_rng(6)
    pix = rng.integers(0, 24 * 18, 300)
    u1, u2 = rng.uniform(size=300), rng.uniform(size=300)
    o, d = renderer._rays(mi.UInt32(pix.astype(np.uint32)), mi.Float(u1.astype(np.float32)),
                          mi.Float(u2.astype(np.float32)))
    rot, _ = cam.extrinsics()
    col, row = pix % 24, pix // 24
    cam_dirs = np.c_[(col - 0.5 + u1 - cam.cx) / cam.fx, (row - 0.5 + u2 - cam.cy) / cam.fy, np.ones(300)]
    expected = cam_dirs @ rot  # R^T applied to each row
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    np.testing.assert_allclose(np.array(d).reshape(3, -1).T, expected, atol=2e-6)
    np.testing.assert_allclose(np.array(o).ravel(), cam.position_mm, atol=1e-4)


def test_skin_hit_on_the_patch_and_on_the_forearm_is_the_ray_intersection():
    """Rays from above: the patch z = 0 is hit inside |x| ≤ 30, |y| ≤ 20 mm with normal +z; the
    forearm (radius 35 mm about x = 0, z = −35, length 100 mm) at its first crossing, with the
    radial normal; rays going up or beside the skin miss."""
    rng = np.random.default_rng(7)
    o = np.array([5.0, -3.0, 90.0])
    target = np.c_[rng.uniform(-50, 50, 350), rng.uniform(-70, 70, 350), np.zeros(350)]  # around the skin
    d = np.r_[target - o, o - target[:50]]  # and some going up, away from points on the patch
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cases = (({"kind": "planar", "region": "forearm_anterior", "size_mm": [60.0, 40.0]}, "planar"),
             ({"kind": "forearm", "region": "forearm_anterior", "radius_mm": 35.0, "length_mm": 100.0}, "cylinder"))
    for site, kind in cases:
        scene = scene_with(camera_dict(), site=site)
        renderer = CameraRenderer(scene, scene.cameras[0])
        t, hit, normal = renderer._skin_hit(mi.Vector3f(*[float(v) for v in o]), mi.Vector3f(*d.T.astype(np.float32)))
        t, hit, normal = np.array(t, float), np.array(hit, bool), np.array(normal, float).reshape(3, -1).T
        if kind == "planar":
            t_ref = -o[2] / d[:, 2]
            q = o + t_ref[:, None] * d
            hit_ref = (d[:, 2] < 0) & (np.abs(q[:, 0]) <= 30) & (np.abs(q[:, 1]) <= 20)
            n_ref = np.tile([0.0, 0.0, 1.0], (400, 1))
        else:
            oc = o - [0.0, 0.0, -35.0]
            a = d[:, 0] ** 2 + d[:, 2] ** 2
            b = oc[0] * d[:, 0] + oc[2] * d[:, 2]
            c = oc[0] ** 2 + oc[2] ** 2 - 35.0**2
            disc = b * b - a * c
            t_ref = (-b - np.sqrt(np.maximum(disc, 0))) / a
            q = o + t_ref[:, None] * d
            hit_ref = (disc > 0) & (t_ref > 0) & (np.abs(q[:, 1]) <= 50)
            n_ref = np.c_[q[:, 0], np.zeros(400), q[:, 2] + 35.0] / 35.0
        assert hit_ref.sum() > 50 and (~hit_ref).sum() > 50
        np.testing.assert_array_equal(hit, hit_ref)
        np.testing.assert_allclose(t[hit], t_ref[hit], rtol=2e-5)
        np.testing.assert_allclose(normal[hit] if kind == "cylinder" else normal[0], n_ref[hit] if kind == "cylinder"
                                   else n_ref[0], atol=2e-5)


def test_the_table_below_is_a_lambertian_surface_lit_by_the_chosen_diode():
    """A ray that misses the skin meets the table 25 mm below it (planar default) and sees
    L = ρ/π · N I0 cos^m θ cos i / r² of the sampled diode (pick probability 1/N); the light path
    is the camera distance plus the diode distance; rays that go up see nothing."""
    scene = scene_with(camera_dict(), table_albedo=0.6)
    renderer = CameraRenderer(scene, scene.cameras[0])
    o = np.array([3.0, -4.0, 80.0])
    d = np.array([[0.7, 0.1, -0.7], [-0.5, 0.6, -0.6], [0.3, 0.2, 0.9]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    u = np.array([0.2, 0.7, 0.2])  # diode 0, diode 1, diode 0
    radiance, path = renderer._table(mi.Vector3f(*[float(v) for v in o]), mi.Vector3f(*d.T.astype(np.float32)),
                                     mi.Float(u.astype(np.float32)), mi.Bool(True))
    led = scene.leds[0]
    positions, axes = led.diode_positions_mm(), led.diode_directions()
    m = math.log(0.5) / math.log(math.cos(math.radians(35.0)))
    for k, (dk, uk) in enumerate(zip(d, u)):
        if dk[2] >= 0:
            assert float(np.array(radiance)[k]) == 0.0
            continue
        t = (-25.0 - o[2]) / dk[2]
        q = o + t * dk
        j = int(uk * 2)
        to = positions[j] - q
        r = np.linalg.norm(to)
        w = to / r
        expected = 0.6 / math.pi * 2 * 0.010 * max(-(w @ axes[j]), 0) ** m * max(w[2], 0) / r**2
        assert float(np.array(radiance)[k]) == pytest.approx(expected, rel=2e-5)
        assert float(np.array(path)[k]) == pytest.approx(t + r, rel=2e-5)


def test_a_camera_just_above_the_forearm_still_sees_it():
    """A ray from 0.5 mm above the top of the forearm (radius 35 mm) meets it after 0.5 mm."""
    site = {"kind": "forearm", "region": "forearm_anterior", "radius_mm": 35.0, "length_mm": 100.0}
    scene = scene_with(camera_dict(), site=site)
    renderer = CameraRenderer(scene, scene.cameras[0])
    t, hit, _ = renderer._skin_hit(mi.Vector3f(0.0, 0.0, 0.5), mi.Vector3f(0.0, 0.0, -1.0))
    assert bool(np.array(hit)[0]) and float(np.array(t)[0]) == pytest.approx(0.5, rel=1e-5)


def test_an_led_below_the_table_does_not_light_its_top():
    """The table is opaque: diodes 15 mm below its top (z = −40 mm), aimed up at the point the ray
    meets (inside their beams), add nothing to it."""
    scene = scene_with(camera_dict())
    low = scene.leds[0].model_copy(update={"positions_mm": ((30.0, 0.0, -40.0), (-20.0, 25.0, -40.0)),
                                           "aim_point_mm": (0.0, 0.0, 0.0)})
    scene = scene.model_copy(update={"leds": [low]})
    renderer = CameraRenderer(scene, scene.cameras[0])
    o, d = [3.0, -4.0, 80.0], np.array([-3.0, 4.0, -105.0]) / np.linalg.norm([-3.0, 4.0, -105.0])  # to (0, 0, −25)
    radiance, _ = renderer._table(mi.Vector3f(*o), mi.Vector3f(*[float(v) for v in d]), mi.Float(0.3), mi.Bool(True))
    assert float(np.array(radiance)[0]) == 0.0


def test_render_statistics_count_the_camera_paths_and_their_scatterings():
    """Every pixel of a camera that sees only skin sends spp paths in (the fast entry weight is
    > 0); in a medium that does not scatter (μs = 0, one index throughout, no bottom it can reach)
    each path goes straight down and ends at its first interaction, an absorption: as many
    interactions as paths, none truncated."""
    from render.walk import RegionOptics

    camera = camera_dict(width_px=6, height_px=4, cx=2.5, cy=1.5, position_mm=[0.0, 0.0, 80.0])
    scene = scene_with(camera)
    renderer = CameraRenderer(scene, scene.cameras[0])
    clear = RegionOptics.for_geometry(renderer.geometry, 0.5, 0.0, 0.0, 1.4)
    image = renderer.render_band(940.0, spp=4, seed=1, optics=clear)
    assert image.stats["paths"] == 6 * 4 * 4
    # two passes: the standard error of their mean is half their difference; W mm⁻² → W m⁻² is 10⁶
    assert image.passes.shape[0] == 2
    np.testing.assert_allclose(image.stderr, np.abs(image.passes[1] - image.passes[0]) / 2, rtol=1e-9)
    from render.image import PER_MM2_TO_PER_M2

    assert PER_MM2_TO_PER_M2 == 1e6
    assert image.stats["interactions"] == image.stats["paths"] and image.stats["truncated"] == 0.0


def test_the_table_phasor_turns_with_the_camera_table_led_path():
    """A camera that sees only the table (a 1 mm skin patch), one diode, 30 MHz: each pixel's phasor
    is its background radiance times e^{ikL}, k = 2πf/c and L the camera → table → diode path of
    the pixel-centre ray (the spread inside a pixel moves the phase by < 0.01 rad). Also the
    reported render time lies between 0 and the wall time of the call."""
    import time

    camera = camera_dict(width_px=8, height_px=6, cx=3.5, cy=2.5, position_mm=[0.0, 0.0, 100.0],
                         look_at_mm=[0.0, 0.0, 0.0])
    led = {"name": "one", "positions_mm": [[40.0, 10.0, 90.0]], "aim_point_mm": [0.0, 0.0, -25.0], "peak_nm": 940.0,
           "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 10.0, "half_angle_deg": 45.0}
    scene = scenes.Scene.from_data({
        "name": "table", "site": {"kind": "planar", "region": "forearm_anterior", "size_mm": [1.0, 1.0]},
        "demographics": {"fitzpatrick": 2, "bmi": 30.0}, "leds": [led], "cameras": [camera],
        "render": {"bands_nm": [940.0], "spp": 4}})
    cam = scene.cameras[0]
    start = time.perf_counter()
    image = CameraRenderer(scene, cam, f_mod_hz=30e6).render_band(940.0, spp=4, seed=2)
    elapsed = time.perf_counter() - start
    assert 0 < image.stats["seconds"] <= elapsed
    rot, trans = cam.extrinsics()
    origin = -rot.T @ trans
    v, u = np.mgrid[0:6, 0:8].astype(float)
    d = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones_like(u)], -1) @ rot
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    t = (-25.0 - origin[2]) / d[..., 2]
    q = origin + t[..., None] * d
    path = t + np.linalg.norm(np.array([40.0, 10.0, 90.0]) - q, axis=-1)
    k = 2 * math.pi * 30e6 / 2.99792458e11
    seen = image.background > 0
    assert seen.sum() >= 40 and np.all(image.subsurface == 0)
    phasor = image.phasor_re + 1j * image.phasor_im
    np.testing.assert_allclose(np.abs(phasor[seen]), image.background[seen], rtol=1e-4)
    np.testing.assert_allclose(np.angle(phasor[seen] * np.exp(-1j * k * path[seen])), 0.0, atol=0.01)


def test_a_progress_bar_only_when_asked_for():
    """progress=False gives no bar (nothing is drawn on the console of a batch job)."""
    from render.image import _progress

    assert _progress(False, 4, "band") is None
    bar = _progress(True, 4, "band")
    assert bar is not None
    bar.stop()


def test_the_pass_count_is_the_fewest_equal_passes_within_the_lane_budget():
    """`pass_count` is the smallest divisor of spp that is at least 2 and keeps a pass within
    LANES_PER_PASS lanes, found here by trying every count: guards `passes += 1` against
    `passes += 2` (72 spp over 200 000 pixels needs 7 passes at least: 8, not 9)."""
    def fewest(spp, pixels):
        return min(d for d in range(2, spp + 1) if spp % d == 0 and spp // d * pixels <= LANES_PER_PASS)

    assert pass_count(72, 200_000) == fewest(72, 200_000) == 8
    for spp in (2, 3, 4, 6, 12, 15, 16, 30, 64, 72, 100):
        for pixels in (1, 640 * 512, 752 * 480, 1_000_000, 2_000_000):
            if math.ceil(spp * pixels / LANES_PER_PASS) <= spp:  # a pass can hold one sample per pixel
                assert pass_count(spp, pixels) == fewest(spp, pixels), (spp, pixels)


def test_a_frame_larger_than_the_lane_budget_gets_one_sample_per_pass():
    """More pixels than `LANES_PER_PASS` at low spp (e.g. 2 spp on a 3 MP frame): `spp` passes of one
    sample each, instead of searching forever for a divisor of spp above spp (the bug this guards)."""
    assert pass_count(2, 3_000_000) == 2
    assert pass_count(6, 2 * LANES_PER_PASS) == 6
    with pytest.raises(ValueError, match="spp: must be >= 2"):
        pass_count(1, 100)
