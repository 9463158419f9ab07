"""The kernel estimator on vein networks: joints, junctions and neighbours against the reference walk.

Scenes: easy-veins-940's planar patch (940 nm, Fitzpatrick II, thin dermis) with one vein network,
the camera cropped to a strip over the place that matters (0.2 mm per pixel, the camera's own
scale). The reference walk's spread over seeds is its standard error; the kernel's contrast is
taken against its own vein-free twin (1 − I/I_free)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from render.camera_views import cropped_camera
from render.image import CameraRenderer
from render.kernel_image import KernelRenderer
from scenes import Scene, KernelSettings
from scenes.presets import read_scene_data

#: Budgets for small strips: S(d) to ~0.3 %, a few seconds per strip.
SETTINGS = KernelSettings(kernel_photons=200_000, profile_photons_per_bin=8_000, batches=4, sub_samples=1)
DEPTH_MM = 2.3
WHOLE = [dict(name="a", points=[[0.0, -25.0, DEPTH_MM], [0.0, 25.0, DEPTH_MM]], radius_mm=1.0)]
SPLIT = [dict(name="a", points=[[0.0, -25.0, DEPTH_MM], [0.0, 0.0, DEPTH_MM]], radius_mm=1.0),
         dict(name="b", points=[[0.0, 0.0, DEPTH_MM], [0.0, 25.0, DEPTH_MM]], radius_mm=1.0, junction_with=["a"])]
TAPER = [SPLIT[0], {**SPLIT[1], "radius_mm": 0.9}]
PARALLEL = [dict(name="a", points=[[-1.25, -25.0, DEPTH_MM], [-1.25, 25.0, DEPTH_MM]], radius_mm=1.0),
            dict(name="b", points=[[1.25, -25.0, DEPTH_MM], [1.25, 25.0, DEPTH_MM]], radius_mm=0.9)]
Y_JUNCTION = [WHOLE[0] | {"name": "trunk"},
              dict(name="branch", points=[[0.0, 0.0, DEPTH_MM], [12.0, 10.0, DEPTH_MM]], radius_mm=0.8,
                   junction_with=["trunk"])]


def _scene(veins: list[dict]) -> Scene:
    data = read_scene_data("easy-veins-940")
    data["veins"] = veins
    return Scene.model_validate(data)


def _strip(scene: Scene, rows: tuple[int, int], cols: tuple[int, int] = (78, 82)):
    """The camera's window over rows [r0, r1) and columns [c0, c1) (the principal point, column
    79.5 and row 63.5, must lie inside): world y = (63.5 − row) × 0.2 mm, x = (column − 79.5) × 0.2 mm."""
    camera = scene.all_cameras()[0]
    return cropped_camera(camera, cols[0], rows[0], cols[1] - cols[0], rows[1] - rows[0])


def _kernel_contrast(scene: Scene, camera) -> tuple[np.ndarray, np.ndarray]:
    veined, free = KernelRenderer(scene, camera, settings=SETTINGS).render_twin(940.0, seed=3)
    return veined.radiance, free.radiance


def _reference(scene: Scene, camera, seeds: int = 4, spp: int = 1024) -> tuple[float, float]:
    """Mean radiance over the strip and its standard error (the spread over independent seeds)."""
    renderer = CameraRenderer(scene, camera)
    means = np.array([renderer.render_band(940.0, spp=spp, seed=50 + s).radiance.mean() for s in range(seeds)])
    return float(means.mean()), float(means.std(ddof=1) / math.sqrt(seeds))


def test_a_vein_cut_into_two_pieces_joined_end_to_end_renders_as_the_whole_vein():
    """Cutting a tube in two touching pieces changes no blood: the frame must not change. Guards the
    shadows' union at a joint (multiplying the two pieces' infinite shadows darkened the joint ~2×)."""
    whole_scene, split_scene = _scene(WHOLE), _scene(SPLIT)
    camera = _strip(whole_scene, (44, 84), (70, 90))  # y from -4 to +4 mm around the cut at y = 0
    whole, _ = _kernel_contrast(whole_scene, camera)
    split, _ = _kernel_contrast(split_scene, camera)
    assert np.allclose(split, whole, rtol=1e-5, atol=0), float(np.max(np.abs(split / whole - 1)))


@pytest.mark.parametrize("case, veins, rows, tolerance", [
    # the taper joint: the product of shadows read 0.21 here against 0.113 ± 0.003 (8 × 2048 spp)
    ("taper joint", TAPER, (59, 69), 0.05),
    # the Y junction's trunk axis 0-2 mm from the branch start: the product read +45 %, the union
    # of the blood each piece alone holds without the veins' interaction +8 %, with a pair table of
    # 0.5 mm bins across the pair +6.8 %
    ("Y junction", Y_JUNCTION, (54, 65), 0.05),
    # between two parallel veins 2.5 mm apart (no junction): the product of their shadows read +12.5 %
    ("parallel veins", PARALLEL, (58, 70), 0.05),
])
def test_network_joint_contrast_follows_the_reference_walk(case, veins, rows, tolerance):
    scene = _scene(veins)
    camera = _strip(scene, rows)
    veined, free = _kernel_contrast(scene, camera)
    kernel = 1 - veined.mean() / free.mean()
    ref_mean, ref_se = _reference(scene, camera)
    reference = 1 - ref_mean / free.mean()
    se = ref_se / free.mean()
    allowed = max(3 * se, tolerance * reference)
    assert abs(kernel - reference) <= allowed, (case, kernel, reference, se)
