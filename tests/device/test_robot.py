"""The mock needle robot against its kinematics and the research/sensors.md §8 figures."""
import math

import numpy as np
import pytest

from device.clock import SimClock
from device.hal import DeviceHalted
from device.mock.robot import MockRobot
from device.mock.watchdog import MockWatchdog
from device.mock.world import World
from device.robot import NeedleKinematics, insertion_direction, needle_direction


@pytest.fixture()
def rig(config):
    clock = SimClock()
    world = World(config.load_scene())
    dog = MockWatchdog(clock, 5.0)  # long enough for the test moves between kicks
    robot = MockRobot(clock, world, config.robot)
    dog.on_expire(robot.fail_safe)
    robot.open()
    robot.home()
    return clock, world, dog, robot


def _cephalic_target(world, y_mm=10.0):
    vein = world.geometry.veins[0]
    i = int(np.argmin(abs(vein.points_mm[:, 1] - y_mm)))
    return vein.points_mm[i], vein.points_mm[i + 1] - vein.points_mm[i]


def test_inverse_kinematics_puts_the_tip_on_the_target_at_30_degrees_to_the_vein(config, rig):
    _, world, _, _ = rig
    kin = NeedleKinematics(config.robot)
    target, tangent = _cephalic_target(world)
    direction = insertion_direction(tangent, 30.0)
    joints = kin.solve(target, direction)
    pose = kin.pose(joints)
    # angles rounded to the 0.3 deg steps, gantry solved exactly for them: tip within 1 um
    assert np.linalg.norm(pose.tip_mm - target) < 1e-3
    assert joints["theta"] / 0.3 == pytest.approx(round(joints["theta"] / 0.3))
    angle = math.degrees(math.acos(pose.direction @ tangent / np.linalg.norm(tangent)))
    assert angle == pytest.approx(30.0, abs=0.5)  # within the 0.3 deg angle steps
    assert kin.out_of_range(joints) == []


def test_move_limits_are_enforced_with_the_axis_and_range_named(rig):
    _, _, _, robot = rig
    with pytest.raises(ValueError, match=r"targets.phi: must be in \[-15, 15\] deg"):
        robot.move_to({"phi": 20.0})
    with pytest.raises(ValueError, match=r"velocity.insertion: must be in \(0, 30"):
        robot.move_to({"insertion": 5.0}, {"insertion": 50.0})


def test_backlash_lost_motion_on_reversal_and_motor_side_encoder(config, rig):
    _, _, _, robot = rig
    b = config.robot.axes["insertion"].backlash  # 0.112 mm spindle backlash [M3]
    step = config.robot.axes["insertion"].step  # targets are rounded to 0.496 um microsteps
    robot.move_to({"insertion": 10.0})
    forward = robot.true_joints()["insertion"]
    robot.move_to({"insertion": 5.0})
    back = robot.true_joints()["insertion"]
    assert robot.encoders()["insertion"] == pytest.approx(5.0, abs=1e-3)
    assert forward == pytest.approx(10.0 - b / 2, abs=step)  # output trails the motor by b/2 going forward
    assert back == pytest.approx(5.0 + b / 2, abs=step)  # and leads it by b/2 coming back


def test_rotations_are_quantised_to_the_0_3_degree_step(rig):
    _, _, _, robot = rig
    robot.move_to({"theta": 31.07})
    assert robot.encoders()["theta"] == pytest.approx(31.2)


def test_encoder_slip_moves_the_reading_not_the_axis_and_the_home_switch_restores_it(rig):
    _, _, _, robot = rig
    robot.move_to({"insertion": 20.0})
    truth = robot.true_joints()["insertion"]
    robot.slip("insertion", 0.7)
    assert robot.encoders()["insertion"] == pytest.approx(20.7, abs=1e-3)
    assert robot.true_joints()["insertion"] == truth
    robot.retract()
    assert robot.true_joints()["insertion"] == 0.0 and robot.encoders()["insertion"] == 0.0


def test_watchdog_fail_safe_halts_and_retracts_at_full_speed(config, rig):
    clock, _, dog, robot = rig
    robot.move_to({"insertion": 60.0})
    dog.kick()
    start = robot.true_joints()["insertion"]
    clock.advance(dog.timeout_s + 1.0)  # expires one timeout after the kick, then retracts for 1 s
    speed = config.robot.axes["insertion"].max_velocity
    assert robot.true_joints()["insertion"] == pytest.approx(start - speed * 1.0, abs=1e-6)
    with pytest.raises(DeviceHalted):
        robot.move_to({"insertion": 70.0})
    clock.advance(5.0)
    assert robot.true_joints()["insertion"] == 0.0
    assert robot.motions[-1].source == "fail-safe"


def test_flashback_latches_where_the_tip_crosses_the_vein_wall(config, rig):
    clock, world, dog, robot = rig
    kin = NeedleKinematics(config.robot)
    target, tangent = _cephalic_target(world)
    joints = kin.solve(target, insertion_direction(tangent, 30.0))
    robot.move_to({a: joints[a] for a in ("x", "y", "theta", "phi")})
    robot.move_to({"insertion": joints["insertion"] - 8.0})
    assert robot.flashback_mm() is None
    for s in np.arange(joints["insertion"] - 8.0, joints["insertion"] + 0.01, 0.5):
        dog.kick()
        robot.move_to({"insertion": float(s)})
    latched = robot.flashback_mm()
    # Analytic wall crossing along the true needle line (bisection on the true pose).
    true = robot.true_joints()
    d = needle_direction(true["theta"], true["phi"])
    tip_at = lambda s_true: kin.pose({**true, "insertion": s_true}).tip_mm  # noqa: E731
    lo, hi = true["insertion"] - 8.0, true["insertion"]
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if world.vein_at(tip_at(mid)) >= 0 else (mid, hi)
    offset = config.robot.axes["insertion"].backlash / 2  # encoder reads the motor, b/2 ahead going forward
    assert latched == pytest.approx(hi + offset, abs=1e-3)
    assert world.geometry.veins[0].distance(tip_at(hi)[None])[0] == pytest.approx(world.geometry.veins[0].radius_mm, abs=1e-3)
    assert np.linalg.norm(d) == pytest.approx(1.0)
