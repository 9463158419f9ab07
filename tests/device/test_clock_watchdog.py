"""Simulated clock and heartbeat watchdog."""
import pytest

from device.clock import SimClock
from device.mock.watchdog import MockWatchdog


def test_events_run_in_time_order_at_their_time():
    clock = SimClock()
    seen = []
    clock.schedule(0.3, lambda: seen.append(("b", clock.now)))
    clock.schedule(0.1, lambda: seen.append(("a", clock.now)))
    cancelled = clock.schedule(0.2, lambda: seen.append(("x", clock.now)))
    clock.cancel(cancelled)
    clock.advance(0.25)
    assert seen == [("a", 0.1)] and clock.now == 0.25
    clock.advance(1.0)
    assert seen == [("a", 0.1), ("b", 0.3)] and clock.now == 1.25


def test_time_never_goes_back():
    with pytest.raises(ValueError, match="dt_s"):
        SimClock().advance(-0.1)


def test_watchdog_expires_timeout_after_the_last_kick_and_runs_fail_safes_once():
    clock = SimClock()
    dog = MockWatchdog(clock, 0.5)
    fired = []
    dog.on_expire(lambda: fired.append(clock.now))
    for _ in range(10):  # fed every 0.4 s: never expires
        clock.advance(0.4)
        dog.kick()
    assert not dog.expired() and fired == []
    last_kick = clock.now
    clock.advance(2.0)
    assert dog.expired() and fired == [pytest.approx(last_kick + 0.5)]
    dog.kick()  # kicks after an expiry do not hide it
    clock.advance(1.0)
    assert dog.expired() and len(fired) == 1
    dog.rearm()
    assert not dog.expired()
