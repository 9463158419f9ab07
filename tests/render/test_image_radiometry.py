"""Absolute image radiometry against the validated slab walk (see `render/validation.py`): the fast
skin interface must reproduce the smooth-surface radiance factor within 2 % (+ 3 standard errors)."""
import math

from render.validation import forward_radiance_factor, image_radiance_factor


def test_fast_interface_matches_smooth_surface_radiance_factor():
    reference, ref_se = forward_radiance_factor()
    fast, fast_se = image_radiance_factor("fast")
    assert abs(fast - reference) <= 0.02 * reference + 3 * math.hypot(ref_se, fast_se), (fast, reference, ref_se, fast_se)
