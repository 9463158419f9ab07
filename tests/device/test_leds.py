"""LED driver thermal model against the SMC870 figures (research/sensors.md §4)."""
import math

import pytest

from device.clock import SimClock
from device.hal import DeviceHalted
from device.mock.leds import MockLedDriver


@pytest.fixture()
def leds(config):
    clock = SimClock()
    scene = config.load_scene()
    driver = MockLedDriver(clock, config.leds, tuple(l.name for l in scene.leds),
                           tuple(l.radiant_intensity_mW_sr for l in scene.leds))
    driver.open()
    for channel in driver.channels:
        driver.set_current(channel, 100.0)
    driver.set_enabled(True)
    return clock, driver


def test_junction_temperature_and_output_at_100_mA(config, leds):
    _, driver = leds
    s = config.leds
    rise = 190.0 * 1.45 * 0.100  # R_th × V_f × I = 27.55 K
    assert driver.temperature_c() == pytest.approx(s.ambient_c + rise)
    # 20 mW/sr at 100 mA (SMC870), derated by the temperature coefficient
    expected = 20.0 * (1 + s.tempco_per_k * (s.ambient_c + rise - 25.0))
    assert driver.radiant_intensity_mW_sr(driver.channels[0]) == pytest.approx(expected)


def test_over_temperature_trips_when_the_junction_reaches_the_limit(config, leds):
    clock, driver = leds
    s = config.leds
    start = clock.now
    driver.warm_heatsink(60.0)
    clock.advance(20.0)
    self_heating = 190.0 * 1.45 * 0.100
    # ambient + 60 (1 - exp(-t/tau)) + self heating = limit
    t_trip = -s.heatsink_time_constant_s * math.log(1 - (s.thermal_limit_c - s.ambient_c - self_heating) / 60.0)
    assert driver.tripped_at_s() - start == pytest.approx(t_trip, abs=1e-4)
    assert driver.over_temperature() and not driver.outputs_on()
    assert driver.radiant_intensity_mW_sr(driver.channels[0]) == 0.0
    with pytest.raises(DeviceHalted, match="over-temperature"):
        driver.set_enabled(True)


def test_current_outside_the_rating_is_refused(leds):
    _, driver = leds
    with pytest.raises(ValueError, match=r"current_mA: must be in \[0, 100\] mA"):
        driver.set_current(driver.channels[0], 150.0)
