"""The simulated base (kinematics, limits) and the mock move_base logic."""
import math

import pytest

from assisted_living.mock.base_sim import BaseLimits, DiffDriveBase
from assisted_living.mock.move_base import (ABORTED, ACTIVE, IDLE, PREEMPTED, SUCCEEDED,
                                            MockMoveBase, MoveBaseParams)
from assisted_living.navigation import Pose2D, RoomBounds, wrap_angle

DT = 1.0 / 30.0


def drive(base, seconds, linear, angular):
    for _ in range(int(round(seconds / DT))):
        base.step(DT, linear, angular)
    return base.pose


def test_straight_line_with_acceleration_ramp():
    base = DiffDriveBase(BaseLimits(max_linear_speed=0.5, max_linear_accel=1.0))
    pose = drive(base, 3.0, 0.5, 0.0)
    # 0.5 s ramp covers 0.125 m, then 2.5 s at 0.5 m/s.
    assert pose.x == pytest.approx(0.125 + 1.25, abs=1e-6)
    assert pose.y == pytest.approx(0.0) and pose.yaw == pytest.approx(0.0)
    assert base.linear == pytest.approx(0.5)


def test_circle_is_integrated_exactly():
    lim = BaseLimits(max_linear_speed=1.0, max_angular_speed=1.0, max_linear_accel=1e6,
                     max_angular_accel=1e6)
    base = DiffDriveBase(lim)
    base.linear, base.angular = 1.0, 1.0         # already at speed: no ramp
    for _ in range(100):                         # half a circle of radius 1 in pi s
        pose = base.step(math.pi / 100, 1.0, 1.0)
    assert (pose.x, pose.y) == pytest.approx((0.0, 2.0), abs=1e-6)
    assert abs(wrap_angle(pose.yaw - math.pi)) < 1e-6


def test_speed_limits_reverse_limit_and_nan():
    base = DiffDriveBase(BaseLimits(max_linear_speed=0.5, max_reverse_speed=0.1,
                                    max_angular_speed=1.0))
    drive(base, 3.0, 5.0, -5.0)
    assert base.linear == pytest.approx(0.5) and base.angular == pytest.approx(-1.0)
    drive(base, 3.0, -5.0, 0.0)
    assert base.linear == pytest.approx(-0.1)
    drive(base, 3.0, float("nan"), float("inf"))
    assert base.linear == 0.0 and base.angular == 0.0


def test_acceleration_limit_per_step():
    base = DiffDriveBase(BaseLimits(max_linear_accel=1.0, max_angular_accel=2.0))
    base.step(0.1, 10.0, 10.0)
    assert base.linear == pytest.approx(0.1) and base.angular == pytest.approx(0.2)


@pytest.mark.parametrize("bad", [dict(max_linear_speed=0.0), dict(max_angular_accel=-1.0),
                                 dict(max_linear_speed=float("inf"))])
def test_bad_limits(bad):
    with pytest.raises(ValueError):
        BaseLimits(**bad)


def run(mock, seconds, t0=0.0, until_done=True):
    t = t0
    for _ in range(int(round(seconds / DT))):
        t += DT
        mock.step(t)
        if until_done and not mock.active:
            break
    return t


@pytest.mark.parametrize("goal", [Pose2D(2.0, 1.0, 1.0), Pose2D(-1.5, -0.5, -2.5),
                                  Pose2D(0.0, 1.0, math.pi - 0.01), Pose2D(0.05, 0.0, 1.5)])
def test_reaches_goals_within_tolerance(goal):
    mock = MockMoveBase(DiffDriveBase(), MoveBaseParams(), RoomBounds(-3, 3, -3, 3))
    assert mock.set_goal(0.0, goal)
    t = run(mock, 30.0)
    assert mock.state == SUCCEEDED and t < 20.0
    pose = mock.base.pose
    assert pose.distance_to(goal.x, goal.y) <= 0.1
    assert abs(wrap_angle(pose.yaw - goal.yaw)) <= 0.1
    for _ in range(30):                          # and it stays there
        t += DT
        mock.step(t)
    assert mock.base.pose.distance_to(goal.x, goal.y) <= 0.12
    assert mock.base.linear == 0.0 and mock.base.angular == 0.0


def test_goal_outside_bounds_or_not_finite_is_aborted():
    mock = MockMoveBase(DiffDriveBase(), bounds=RoomBounds(-1, 1, -1, 1))
    assert not mock.set_goal(0.0, Pose2D(2.0, 0.0, 0.0))
    assert mock.state == ABORTED and "outside the room bounds" in mock.status_text
    assert not mock.set_goal(0.0, Pose2D(float("nan"), 0.0, 0.0))
    assert mock.state == ABORTED


def test_cancel_and_newer_goal_preempt():
    mock = MockMoveBase(DiffDriveBase())
    mock.set_goal(0.0, Pose2D(5.0, 0.0, 0.0))
    t = run(mock, 1.0)
    mock.cancel()
    assert mock.state == PREEMPTED
    moving = mock.base.linear
    t = run(mock, 2.0, t, until_done=False)
    assert moving > 0 and mock.base.linear == 0.0          # stops after a cancel
    mock.set_goal(t, Pose2D(5.0, 0.0, 0.0))
    mock.set_goal(t, Pose2D(0.0, 0.0, 0.0))
    assert mock.state == ACTIVE and mock.goal == Pose2D(0.0, 0.0, 0.0)


def test_goal_timeout_aborts():
    mock = MockMoveBase(DiffDriveBase(), MoveBaseParams(goal_timeout=1.0))
    mock.set_goal(0.0, Pose2D(10.0, 0.0, 0.0))
    run(mock, 3.0)
    assert mock.state == ABORTED and "not reached" in mock.status_text


def test_cmd_vel_is_followed_and_times_out():
    mock = MockMoveBase(DiffDriveBase(), MoveBaseParams(cmd_vel_timeout=0.5))
    assert mock.state == IDLE
    t = 0.0
    for _ in range(30):                         # 1 s of commands at 30 Hz
        t += DT
        assert mock.on_cmd_vel(t, 0.3, 0.0)
        mock.step(t)
    assert mock.base.linear == pytest.approx(0.3)
    last_cmd = t
    while t < last_cmd + 0.45:
        t += DT
        mock.step(t)
    assert mock.base.linear == pytest.approx(0.3)      # still inside the timeout
    while t < last_cmd + 1.0:
        t += DT
        mock.step(t)
    assert mock.base.linear == 0.0                      # stopped (0.5 s timeout + braking)


def test_cmd_vel_is_ignored_while_a_goal_is_active():
    mock = MockMoveBase(DiffDriveBase())
    mock.set_goal(0.0, Pose2D(0.0, 0.0, 2.0))          # turn in place
    assert not mock.on_cmd_vel(0.01, 0.5, 0.0)
    assert mock.ignored_cmd_vel == 1
    run(mock, 10.0)
    assert mock.state == SUCCEEDED and mock.base.pose.distance_to(0.0, 0.0) < 0.02


def test_bad_move_base_params():
    with pytest.raises(ValueError):
        MoveBaseParams(xy_goal_tolerance=0.0)


def test_shipped_config_loads_and_node_config_is_checked():
    import yaml
    from conftest import REPO
    from assisted_living.mock.move_base import MockBaseConfig

    shipped = yaml.safe_load((REPO / "config" / "mock_base.yaml").read_text())
    cfg = MockBaseConfig.from_params(shipped)
    assert cfg.limits == BaseLimits() and cfg.controller == MoveBaseParams()
    assert cfg.bounds == RoomBounds(-5, 5, -5, 5) and cfg.rate == 30.0
    assert MockBaseConfig.from_params({**shipped, "bounds": None}).bounds is None
    mock = cfg.make()
    assert mock.base.pose == Pose2D(0.0, 0.0, 0.0) and mock.state == IDLE
    for bad, match in ((dict(rate=-1), "rate"), (dict(limits={"max_linear_speed": 0}), "max_linear_speed"),
                       (dict(controller={"goal_timeout": "x"}), "goal_timeout"),
                       (dict(initial_pose={"x": 9.0}), "outside"), (dict(limits=[1]), "nested"),
                       (dict(odom_frame=""), "odom_frame"), (dict(ratee=1), "unknown")):
        with pytest.raises(ValueError, match=match):
            MockBaseConfig.from_params({**shipped, **bad})
