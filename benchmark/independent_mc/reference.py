"""Independent vein-contrast references for a `uniform_scene` case, in the two entry/exit models:

* `smooth`: smooth Fresnel surface, collimated light at normal incidence, radiance leaving along
  the normal (vertical next-event estimation, `walk`; flights bent by the vein or by a reflection
  are scored by their exit within 15° of the normal);
* `fast`: veinbench's fast interface model (`surfaces.FastSurface`), light and camera on the normal;
* to separate entry from exit: `collimated_fast_exit` (smooth collimated entry, fast-model exit),
  `fast_normal_exit` (fast-model entry, smooth-surface radiance along the normal) and `smooth_flux`
  (smooth surface, collimated, scored as the flux leaving at any angle, i.e. diffuse reflectance).

`similarity=True` solves the transport with g → 0, μs → μs(1 − g) in every region (as veinbench's
`render.similarity`), so both codes solve the same equation.
"""
from __future__ import annotations

from benchmark.independent_mc.contrast import ContrastResult, vein_contrast
from benchmark.independent_mc.scene_medium import scene_medium
from benchmark.independent_mc.surfaces import FastSurface, MixedSurface, SmoothSurface
from benchmark.independent_mc.uniform_scene import AXIS_HALF_WIDTH_MM

#: Exit-angle cone (degrees) in which bent flights are scored by the smooth model.
BENT_CONE_DEG = 15.0
MODELS = ("smooth", "fast", "collimated_fast_exit", "fast_normal_exit", "smooth_flux")


def reference_contrast(scene, band_nm: float, model: str, packets: int, seed: int, similarity: bool = True,
                       batches: int = 10, progress=None) -> ContrastResult:
    """Axis contrast 1 − I(|x − x_v| < 0.5 mm)/I_far of the scene's vein at `band_nm` (nm) from
    `packets` packets (see the module docstring); `progress()` is called once per batch."""
    if model not in MODELS:
        raise ValueError(f"model: must be one of {MODELS}, got {model!r}")
    medium = scene_medium(scene, band_nm)
    if similarity:
        medium = medium.with_similarity()
    n_skin = medium.n[0]
    normal_exit = SmoothSurface(n_skin, cone_edges_deg=(0.0, BENT_CONE_DEG))
    surface, nee = {
        "smooth": (normal_exit, True),
        "fast": (FastSurface(n_skin), False),
        "collimated_fast_exit": (MixedSurface(SmoothSurface(n_skin), FastSurface(n_skin)), False),
        "fast_normal_exit": (MixedSurface(FastSurface(n_skin), normal_exit), True),
        "smooth_flux": (SmoothSurface(n_skin), False),
    }[model]
    return vein_contrast(medium, surface, packets, seed, batches=batches, axis_half_width_mm=AXIS_HALF_WIDTH_MM,
                         scale_mm=1.5, nee_up=nee, progress=progress)
