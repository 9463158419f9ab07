"""`render.lights`: the polariser-axis convention and the one polariser state of a rig. NOTES.md and
the scenes say a polariser's angle is measured from the world x axis projected across the beam
(world y for a beam along x). The image tests cannot see a change of reference axis when LED and
camera polarisers change together (parallel stays parallel), so the convention is checked here on
known beams."""
import math

import numpy as np
import pytest

from render.lights import polarizer_axis


@pytest.mark.parametrize("direction, angle_deg, expected", [
    ((0.0, 0.0, -1.0), 0.0, (1.0, 0.0, 0.0)),           # straight down: x
    ((0.0, 0.0, -1.0), 90.0, (0.0, -1.0, 0.0)),         # turned by 90° about the beam: d × x
    ((0.6, 0.0, -0.8), 0.0, (0.8, 0.0, 0.6)),           # tilted in x-z: x projected across the beam
    ((1.0, 0.0, 0.0), 0.0, (0.0, 1.0, 0.0)),            # along x: world y instead
    ((0.995, 0.0, math.sqrt(1 - 0.995**2)), 0.0, (0.0, 1.0, 0.0)),  # within 0.99 of x: world y too
    ((0.0, 0.8, -0.6), 30.0, None),                     # any beam: unit, across it
])
def test_axis_is_world_x_projected_across_the_beam_then_turned(direction, angle_deg, expected):
    d = np.asarray(direction)
    axis = polarizer_axis(d, angle_deg)
    assert np.linalg.norm(axis) == pytest.approx(1.0) and abs(axis @ d) < 1e-12
    if expected is not None:
        np.testing.assert_allclose(axis, expected, atol=1e-12)
    else:
        e1 = np.array([1.0, 0.0, 0.0]) - d[0] * d
        e1 /= np.linalg.norm(e1)
        assert axis @ e1 == pytest.approx(math.cos(math.radians(angle_deg)))


def test_mixed_polarised_and_unpolarised_arrays_are_refused():
    """`PointLights` carries one polariser state for all diodes: a polarised and an unpolarised
    array together are refused (the scene refuses them too, but the renderer may get arrays directly)."""
    from render.lights import PointLights
    from scenes.rig import LedArray

    base = {"name": "a", "positions_mm": [[0.0, 0.0, 100.0]], "aim_point_mm": [0.0, 0.0, 0.0], "peak_nm": 940.0,
            "fwhm_nm": 40.0, "radiant_intensity_mW_sr": 10.0, "half_angle_deg": 30.0}
    arrays = [LedArray(**base, polarizer_deg=0.0), LedArray(**{**base, "name": "b"})]
    with pytest.raises(ValueError, match=r"leds\[\*\]\.polarizer_deg"):
        PointLights.from_led_arrays(arrays)
    assert PointLights.from_led_arrays(arrays[:1]).polarizer_axes.shape == (1, 3)


def test_a_single_diode_gets_a_unit_axis():
    """`PointLights.single` (a TOF camera's own source) normalises the axis it is given."""
    from render.lights import PointLights

    lights = PointLights.single((0.0, 0.0, 100.0), (0.0, 3.0, -4.0), 1.0, 30.0)
    np.testing.assert_allclose(lights.axes[0], [0.0, 0.6, -0.8])
