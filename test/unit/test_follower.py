"""The follower maths: Kalman prediction (eq. 4.1-4.7), the control law and its safety rules."""
import math

import numpy as np
import pytest

from assisted_living.follower import (DISABLED, FACING, FOLLOWING, HOLD, STEP_ASIDE, WATCHING,
                                      FollowerParams, PersonFollower, PersonPredictor,
                                      StepAsideManoeuvre, approach_goal,
                                      finite_difference_velocity, follower_enabled)
from assisted_living.navigation import Pose2D

RATE = 30.0
ORIGIN = Pose2D(0.0, 0.0, 0.0)


def walk(predictor, start, velocity, seconds, t0=0.0, noise=0.0, seed=0):
    """Feed a person walking at constant velocity; returns the last time."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE)
    for k in range(n):
        t = t0 + k / RATE
        x, y = np.asarray(start) + np.asarray(velocity) * (t - t0) + rng.normal(0, noise, 2)
        assert predictor.update(t, x, y)
    return t0 + (n - 1) / RATE


# ---- the Kalman filter ---------------------------------------------------------------

def test_eq_4_7_divides_by_dt():
    v = finite_difference_velocity([1.05, 2.0], [1.0, 2.1], 0.1)
    np.testing.assert_allclose(v, [0.5, -1.0])
    with pytest.raises(ValueError):
        finite_difference_velocity([0, 0], [0, 0], 0.0)


def test_transition_is_eq_4_1():
    F = PersonPredictor.transition(0.5)
    np.testing.assert_allclose(F @ [1.0, 2.0, 0.4, -0.2], [1.2, 1.9, 0.4, -0.2])


def test_two_measurements_initialise_velocity_by_eq_4_7():
    kf = PersonPredictor()
    kf.update(0.0, 1.0, 0.0)
    kf.update(0.1, 1.1, -0.05)
    np.testing.assert_allclose(kf.velocity, [1.0, -0.5])
    np.testing.assert_allclose(kf.position, [1.1, -0.05])


def test_predicts_a_person_walking_at_constant_velocity_one_second_ahead():
    velocity = np.array([0.6, -0.3])
    errors, nees = [], []
    for seed in range(10):
        kf = PersonPredictor(measurement_std=0.03)
        t = walk(kf, [2.0, 1.0], velocity, 3.0, noise=0.03, seed=seed)
        truth = np.array([2.0, 1.0]) + velocity * (t + 1.0)
        error = kf.position_at(t + 1.0) - truth
        F = PersonPredictor.transition(1.0)
        covariance = (F @ kf.kf.P @ F.T)[:2, :2]
        errors.append(np.linalg.norm(error))
        nees.append(error @ np.linalg.solve(covariance, error))
        np.testing.assert_allclose(kf.velocity, velocity, atol=0.15)
        assert kf.velocity_std < 0.3
    assert np.mean(errors) < 0.1 and np.max(errors) < 0.25
    # The filter's own one-second-ahead covariance is consistent with its errors
    # (normalised estimation error squared near its expectation 2, not far above).
    assert np.mean(nees) < 3.0


def test_noise_free_walk_is_predicted_exactly():
    kf = PersonPredictor()
    t = walk(kf, [0.0, 0.0], [1.0, 0.5], 2.0)
    np.testing.assert_allclose(kf.position_at(t + 1.0), [t + 1.0, 0.5 * (t + 1.0)], atol=1e-6)


def test_nan_and_old_measurements_are_ignored():
    kf = PersonPredictor()
    assert kf.update(0.0, 1.0, 1.0)
    assert not kf.update(0.1, float("nan"), 1.0)
    assert not kf.update(0.0, 5.0, 5.0)          # not newer
    assert not kf.update(-1.0, 5.0, 5.0)         # older
    assert kf.n_updates == 1 and kf.last_time == 0.0
    np.testing.assert_allclose(kf.position, [1.0, 1.0])


def test_a_long_gap_restarts_the_filter():
    kf = PersonPredictor(max_gap=1.0)
    walk(kf, [0.0, 0.0], [1.0, 0.0], 1.0)
    assert kf.update(5.0, 10.0, 10.0)
    assert kf.n_updates == 1
    np.testing.assert_allclose(kf.velocity, [0.0, 0.0])


def test_a_measurement_from_the_future_does_not_blind_the_filter():
    # one torso stamped 10 s ahead, then the good ones again: they restart the filter
    # instead of being ignored as "not newer" until the clock catches up
    f = make_follower()
    t = feed_static(f, 3.0, 0.0)
    assert f.on_measurement(t + 10.0, 3.0, 0.0)
    assert f.command(t + 0.05, ORIGIN).mode == HOLD
    assert f.on_measurement(t + 0.05, 3.0, 0.0)
    assert f.predictor.n_updates == 1 and f.predictor.last_time == t + 0.05
    assert f.command(t + 0.1, ORIGIN).mode == FOLLOWING


# ---- the control law -----------------------------------------------------------------

def make_follower(**overrides):
    follower = PersonFollower(FollowerParams(**overrides))
    follower.enable()
    follower.on_tracking(True, 1)
    return follower


def feed_static(follower, x, y, seconds=1.0, t0=0.0):
    n = int(seconds * RATE)
    for k in range(n):
        follower.on_measurement(t0 + k / RATE, x, y, 1)
    return t0 + (n - 1) / RATE


def run(follower, robot, x, y, t0, seconds=2.0):
    """Keep a static person fresh at 30 Hz and command at each frame; the last command."""
    cmd = None
    for k in range(1, int(seconds * RATE) + 1):
        t = t0 + k / RATE
        follower.on_measurement(t, x, y, 1)
        cmd = follower.command(t, robot)
    return cmd


def test_far_person_ahead_drives_forward_without_turning():
    f = make_follower()
    cmd = run(f, ORIGIN, 4.0, 0.05, feed_static(f, 4.0, 0.05))
    assert cmd.mode == FOLLOWING
    assert cmd.linear > 0.3 and cmd.angular == 0.0
    assert cmd.goal is not None and cmd.goal.x == pytest.approx(1.5, abs=0.05)


def test_speed_is_limited_and_ramped():
    f = make_follower(max_linear_speed=0.4, max_linear_accel=0.5)
    t = feed_static(f, 9.0, 0.0)
    first = f.command(t, ORIGIN)
    f.on_measurement(t + 0.1, 9.0, 0.0, 1)
    second = f.command(t + 0.1, ORIGIN)
    assert first.linear == 0.0                      # no time elapsed yet: no jump
    assert second.linear == pytest.approx(0.05)     # 0.5 m/s^2 * 0.1 s
    assert run(f, ORIGIN, 9.0, 0.0, t + 0.1).linear == pytest.approx(0.4)


def test_close_person_turns_in_place_and_never_reverses():
    f = make_follower()
    t = feed_static(f, 1.5, 1.0)                   # 1.8 m away, bearing 0.59 rad
    for k in range(1, 31):
        f.on_measurement(t + k / RATE, 1.5, 1.0, 1)
        cmd = f.command(t + k / RATE, ORIGIN)
        assert cmd.linear == 0.0 and cmd.mode == FACING
    assert cmd.angular > 0.5


def test_within_angle_tolerance_no_turn_and_hysteresis():
    f = make_follower()
    y = 2.0 * math.tan(0.15)                        # bearing 0.15 < 0.2
    cmd = run(f, ORIGIN, 2.0, y, feed_static(f, 2.0, y))
    assert cmd.angular == 0.0 and cmd.linear == 0.0 and cmd.mode == FACING
    # Outside the margin it turns, and keeps turning down to half the margin.
    f2 = make_follower()
    y = -2.0 * math.tan(0.3)
    t = feed_static(f2, 2.0, y)
    assert run(f2, ORIGIN, 2.0, y, t, 1.0).angular < 0
    # bearing now -0.15: inside the margin but still turning
    assert run(f2, Pose2D(0.0, 0.0, -0.15), 2.0, y, t + 1.0, 1.0).angular < 0
    # bearing -0.05, within half the margin: stops turning
    assert run(f2, Pose2D(0.0, 0.0, -0.25), 2.0, y, t + 2.0, 1.0).angular == 0.0


def test_large_bearing_turns_before_driving():
    f = make_follower()
    cmd = run(f, ORIGIN, 0.5, 4.0, feed_static(f, 0.5, 4.0))     # far, at 1.45 rad
    assert cmd.mode == FOLLOWING and cmd.linear == 0.0 and cmd.angular > 0


def test_person_walking_away_adds_feed_forward():
    """Robot already at speed 0.4 behind a person walking away at 0.4 m/s, 2.55 m ahead."""
    speeds = {}
    for feedforward in (True, False):
        f = make_follower(velocity_feedforward=feedforward)
        for k in range(90):
            t = k / RATE
            robot = Pose2D(0.4 * t, 0.0, 0.0)
            f.on_measurement(t, robot.x + 2.55, 0.0, 1)
            cmd = f.command(t, robot)
        speeds[feedforward] = cmd.linear
    assert speeds[True] == pytest.approx(0.4, abs=0.05)
    assert speeds[False] == pytest.approx(0.0, abs=0.01)   # inside the dead band


def test_predicted_collision_starts_step_aside_away_from_the_person():
    f = make_follower()
    # Person slightly to the left, walking at 1.5 m/s towards the robot.
    commands = []
    for k in range(30):
        t = k / RATE
        f.on_measurement(t, 3.0 - 1.5 * t, 0.3, 1)
        commands.append(f.command(t, ORIGIN))
    modes = [c.mode for c in commands]
    start = modes.index(STEP_ASIDE)
    assert start > 0 and set(modes[start:]) == {STEP_ASIDE}
    assert "predicted" in commands[start].reason      # the command that started it says why
    turning = commands[start + 3:]                   # from 0.1 s in: turning right, on the spot
    assert all(c.angular < 0 and c.linear == 0.0 for c in turning) and turning[-1].angular < -0.5
    assert (len(commands) - start) / RATE < StepAsideManoeuvre(f.params, -1, 0.0).turn_time


# The torso of a five-minute soak's first fall, at home_sim's 10 Hz (s from the onset, x, y,
# height, in odom), up to the frame before it left the view; the Kinect stood at (1.709,
# -0.163) facing 0.65 rad. The person stood still 1.17 m away, then fell towards the robot.
RECORDED_FALL = ((-0.06, 2.709, 0.431, 0.912), (0.04, 2.694, 0.435, 0.911),
                 (0.13, 2.622, 0.454, 0.900), (0.24, 2.603, 0.459, 0.844),
                 (0.33, 2.567, 0.469, 0.779), (0.44, 2.333, 0.531, 0.722))


@pytest.mark.parametrize("max_drop, steps_aside", [(0.1, False),      # config/follower.yaml's
                                                   (10.0, True)])     # no height rule
def test_a_person_falling_towards_the_robot_is_not_stepped_aside_from(max_drop, steps_aside):
    """Measured in the 5-minute soak: the prediction of the falling torso came within 1 m,
    and the robot stepped aside 0.39 s after the onset, turned the fall out of view and found
    the person only getting up, 21 s later. With the height rule it stays facing them."""
    f = make_follower(step_aside_max_drop=max_drop)
    robot = Pose2D(1.709, -0.163, 0.65)
    times = np.arange(-2.0, 0.44, 1.0 / RATE)
    track = np.array(RECORDED_FALL)
    standing = times < track[0, 0]
    x = np.where(standing, track[0, 1], np.interp(times, track[:, 0], track[:, 1]))
    y = np.where(standing, track[0, 2], np.interp(times, track[:, 0], track[:, 2]))
    z = np.where(standing, track[0, 3], np.interp(times, track[:, 0], track[:, 3]))
    modes = []
    for t, xk, yk, zk in zip(times, x, y, z):
        f.on_measurement(t, xk, yk, 1, zk)
        modes.append(f.command(t, robot).mode)
    assert (STEP_ASIDE in modes) == steps_aside
    if not steps_aside:
        assert modes[-1] == FACING and f.going_down() > max_drop


def test_step_aside_manoeuvre_is_turn_then_forward():
    p = FollowerParams()
    m = StepAsideManoeuvre(p, direction=1, start=10.0)
    assert m.command(10.1) == (0.0, p.step_aside_angular_speed)
    assert m.command(10.0 + m.turn_time + 0.1) == (p.step_aside_linear_speed, 0.0)
    assert m.command(10.0 + m.duration + 0.01) is None
    assert m.duration == pytest.approx(p.step_aside_angle / p.step_aside_angular_speed
                                       + p.step_aside_distance / p.step_aside_linear_speed)


def test_standing_person_farther_than_collision_distance_does_not_trigger():
    f = make_follower()
    t = feed_static(f, 1.2, 0.0, seconds=2.0)
    assert run(f, ORIGIN, 1.2, 0.0, t).mode == FACING


def test_unconverged_velocity_does_not_trigger_step_aside():
    f = make_follower()
    f.on_measurement(0.0, 2.0, 0.0, 1)
    f.on_measurement(1 / RATE, 1.9, 0.0, 1)            # a 3 m/s jump between two frames
    assert f.predictor.velocity_std > f.params.max_velocity_std
    assert f.command(1 / RATE, ORIGIN).mode == FACING


# ---- safety --------------------------------------------------------------------------

def test_stale_measurement_stops_at_once():
    f = make_follower()
    moving = run(f, ORIGIN, 5.0, 0.0, feed_static(f, 5.0, 0.0))
    assert moving.linear > 0.3
    t = f.predictor.last_time
    assert f.command(t + 0.49, ORIGIN).linear > 0.3
    stale = f.command(t + 0.51, ORIGIN)
    assert stale.mode == HOLD and stale.is_stop and "stale" in stale.reason
    # Fresh data again: it restarts from zero (ramped), not from the old speed.
    f.on_measurement(t + 0.6, 5.0, 0.0, 1)
    again = f.command(t + 0.6, ORIGIN)
    assert again.mode == FOLLOWING
    assert again.linear <= f.params.max_linear_accel * 0.09 + 1e-9


def _simulate(f, robot, t, dt=1.0 / RATE):
    """Integrate one command on a unicycle robot; returns (command, new pose)."""
    cmd = f.command(t, robot)
    yaw = robot.yaw + cmd.angular * dt
    return cmd, Pose2D(robot.x + cmd.linear * math.cos(yaw) * dt,
                       robot.y + cmd.linear * math.sin(yaw) * dt, yaw)


def test_step_aside_completes_when_the_person_is_lost_and_ends_facing_the_prediction():
    f = make_follower()
    for k in range(30):
        t = k / RATE
        f.on_measurement(t, 3.0 - 1.5 * t, 0.3, 1)
    assert f.command(t, ORIGIN).mode == STEP_ASIDE
    f.on_tracking(False, 1)                 # the turn took the person out of view
    robot, modes, reversed_ = ORIGIN, [], False
    for k in range(1, int(12 * RATE)):
        cmd, robot = _simulate(f, robot, t + k / RATE)
        modes.append(cmd.mode)
        reversed_ |= cmd.linear < 0
    assert not reversed_
    aside = modes.index(HOLD)               # then it holds: tracking is lost
    assert set(modes[:aside]) == {STEP_ASIDE} and set(modes[aside:]) == {HOLD}
    p = f.params
    assert math.hypot(robot.x, robot.y) == pytest.approx(p.step_aside_distance, abs=0.1)
    manoeuvre = StepAsideManoeuvre(p, 1, 0.0)
    turned_back_at = t + aside / RATE
    look_at = f.predictor.position_at(turned_back_at)  # where the walking person then is
    x, y = robot.to_local(*look_at)
    assert abs(math.atan2(y, x)) <= 0.5 * p.angle_tolerance + 0.05   # faces the prediction
    assert aside / RATE > manoeuvre.duration        # the turn back took time


def test_no_step_aside_for_a_person_who_is_close_but_not_coming_closer():
    f = make_follower()
    modes = []
    for k in range(45):                     # has passed: walks away, 0.3 m to the left, 0.3 m/s
        t = k / RATE
        f.on_measurement(t, 0.3 + 0.3 * t, 0.3, 1)
        if t >= 1.0:                        # predicted within 1 m all along (0.95 m at 1 s)
            modes.append(f.command(t, ORIGIN).mode)
    assert modes and STEP_ASIDE not in modes
    g = make_follower()
    t = feed_static(g, 0.7, 0.0, seconds=2.0)   # standing 0.7 m in front
    assert run(g, ORIGIN, 0.7, 0.0, t).mode == FACING


def test_step_aside_stops_without_a_robot_pose_or_when_disabled():
    for stop in ("pose", "disable"):
        f = make_follower()
        for k in range(30):
            t = k / RATE
            f.on_measurement(t, 3.0 - 1.5 * t, 0.0, 1)
        assert f.command(t, ORIGIN).mode == STEP_ASIDE
        if stop == "pose":
            assert f.command(t + 0.1, None).is_stop and f.command(t + 0.1, None).mode == HOLD
        else:
            f.disable()
            assert f.command(t + 0.1, ORIGIN).mode == DISABLED
        f.on_measurement(t + 3.0, 6.0, 0.0, 1)      # far away and fresh: no manoeuvre left
        f.enable() if stop == "disable" else None
        f.on_measurement(t + 3.1, 6.0, 0.0, 1)
        assert f.command(t + 3.1, ORIGIN).mode in (FOLLOWING, HOLD)
        assert f.command(t + 3.1, ORIGIN).mode != STEP_ASIDE


def test_watching_turns_in_place_towards_the_person_and_stops_on_stale_data():
    f = PersonFollower(FollowerParams(watch=True))
    f.on_tracking(True, 1)
    t = feed_static(f, 1.0, 2.0)            # to the left, 2.2 m away; not following
    f.command(t - 1.0 / RATE, ORIGIN)
    cmd = f.command(t, ORIGIN)              # (the first command starts the acceleration limit)
    assert cmd.mode == WATCHING and cmd.linear == 0.0 and cmd.angular > 0
    robot = ORIGIN
    for k in range(int(4 * RATE)):
        f.on_measurement(t + k / RATE, 1.0, 2.0, 1)
        cmd, robot = _simulate(f, robot, t + k / RATE)
        assert cmd.linear == 0.0
    x, y = robot.to_local(1.0, 2.0)
    assert abs(math.atan2(y, x)) <= f.params.angle_tolerance
    late = t + 4.0 + f.params.measurement_timeout + 0.1
    assert f.command(late, robot).mode == DISABLED and f.command(late, robot).is_stop
    f.on_measurement(late, 1.0, 2.0, 1)
    f.on_tracking(False, 1)
    assert f.command(late, robot).is_stop
    assert PersonFollower(FollowerParams(watch=False)).command(0.0, ORIGIN).mode == DISABLED


def test_tracking_lost_holds_even_with_fresh_measurements():
    f = make_follower()
    t = feed_static(f, 5.0, 0.0)
    f.on_tracking(False, 1)
    cmd = f.command(t, ORIGIN)
    assert cmd.mode == HOLD and cmd.is_stop and cmd.reason == "tracking lost"


def test_no_data_no_pose_disabled_and_future_stamp():
    f = make_follower()
    assert f.command(0.0, ORIGIN).reason == "no person measurement yet"
    t = feed_static(f, 5.0, 0.0)
    assert f.command(t, None).reason == "robot pose unknown"
    assert f.command(t - 1.0, ORIGIN).mode == HOLD         # stamp 1 s in the future
    f.disable()
    assert f.command(t, ORIGIN).mode == DISABLED
    assert not f.predictor.initialized


def test_nan_torso_is_ignored_and_does_not_refresh():
    f = make_follower()
    t = feed_static(f, 5.0, 0.0)
    assert not f.on_measurement(t + 0.4, float("nan"), 0.0, 1)
    assert f.command(t + 0.6, ORIGIN).mode == HOLD


def test_new_user_restarts_the_filter():
    f = make_follower()
    feed_static(f, 5.0, 0.0)
    f.on_tracking(True, 2)
    assert not f.predictor.initialized and f.user_id == 2


def test_control_uses_robot_pose_in_the_fixed_frame():
    f = make_follower()
    robot = Pose2D(6.0, 6.0, math.pi / 4)            # facing the person, 5.66 m away
    cmd = run(f, robot, 10.0, 10.0, feed_static(f, 10.0, 10.0))
    assert cmd.mode == FOLLOWING and cmd.angular == 0.0 and cmd.linear > 0.3


def test_approach_goal():
    goal = approach_goal([4.0, 0.0], ORIGIN, 2.5)
    assert (goal.x, goal.y, goal.yaw) == pytest.approx((1.5, 0.0, 0.0))
    goal = approach_goal([0.0, 5.0], Pose2D(0.0, 1.0, 0.0), 2.5)
    assert (goal.x, goal.y, goal.yaw) == pytest.approx((0.0, 2.5, math.pi / 2))
    assert approach_goal([2.0, 0.0], ORIGIN, 2.5) is None


@pytest.mark.parametrize("bad", [dict(follow_distance=-1.0), dict(collision_distance=3.0),
                                 dict(max_linear_speed=float("nan")), dict(velocity_feedforward=1),
                                 dict(step_aside_linear_speed=2.0), dict(measurement_timeout=0)])
def test_bad_params_are_rejected(bad):
    with pytest.raises(ValueError):
        FollowerParams(**bad)


def test_unknown_param_is_rejected():
    with pytest.raises(ValueError, match="unknown follower parameter"):
        FollowerParams.from_dict({"follow_distanse": 2.0})
    assert FollowerParams.from_dict({"follow_distance": 3.0}).follow_distance == 3.0


def test_shipped_config_loads_and_node_config_is_checked():
    import yaml
    from conftest import REPO
    from assisted_living.follower import FollowerNodeConfig

    shipped = yaml.safe_load((REPO / "config" / "follower.yaml").read_text())
    cfg = FollowerNodeConfig.from_params(shipped)
    assert cfg.params == FollowerParams()           # the YAML states the library defaults
    assert (cfg.input, cfg.output, cfg.fixed_frame) == ("skeleton", "cmd_vel", "odom")
    for bad, match in ((dict(input="kinect"), "input"), (dict(output="twist"), "output"),
                       (dict(rate=0), "rate"), (dict(user_id=-1), "user_id"),
                       (dict(fixed_frame="base_link"), "velocity_feedforward"),
                       (dict(follow_distanse=1.0), "unknown")):
        with pytest.raises(ValueError, match=match):
            FollowerNodeConfig.from_params({**shipped, **bad})


# ---- the node's rules: the followed user, goal re-sends, the outputs ---------------------

def _status(tracked, user_id, visible=()):
    from assisted_living.tracking import LOST, TRACKED, TrackingStatus
    return TrackingStatus(TRACKED if tracked else LOST, user_id, tuple(visible), "", 0)


def test_the_tracker_user_is_followed_and_kept_while_lost():
    from assisted_living.follower import FollowedUser
    user = FollowedUser()
    assert user.user_id is None and user.accepts(5)           # before any user: any skeleton
    assert user.on_tracking(True, 3, (3,)) and user.user_id == 3
    assert user.accepts(3) and not user.accepts(4)
    assert not user.on_tracking(False, 3, ())
    assert user.user_id == 3 and not user.accepts(4)          # still the last one
    assert user.on_tracking(True, 4, (4,)) and user.user_id == 4


def test_a_pinned_user_is_followed_only_while_visible():
    from assisted_living.follower import FollowedUser
    user = FollowedUser(2)
    assert user.user_id == 2 and not user.accepts(1) and user.accepts(2)
    assert not user.on_tracking(True, 1, (1,))                # the tracker follows someone else
    assert user.on_tracking(True, 1, (1, 2))                  # ... but the pinned user is visible
    assert user.user_id == 2
    assert user.on_tracking(True, 2, (2,)) and not user.on_tracking(False, 2, (1,))
    with pytest.raises(ValueError):
        FollowedUser(-1)


def test_the_follower_reads_tracking_states_through_the_pinned_user_rule():
    follower = PersonFollower(FollowerParams(), pinned_user_id=2)
    follower.enable()
    follower.on_tracking_state(_status(True, 1, (1,)))
    assert follower.tracking is False and follower.user_id is None
    follower.on_tracking_state(_status(True, 1, (1, 2)))
    assert follower.tracking is True and follower.user_id == 2
    follower = PersonFollower()
    follower.on_tracking_state(_status(True, 7, (7,)))
    assert follower.tracking is True and follower.user_id == 7


def test_goal_re_sent_only_after_moving_enough_and_waiting_enough():
    from assisted_living.follower import GoalThrottle
    throttle = GoalThrottle(update_distance=0.3, update_period=1.0)
    goal = Pose2D(1.0, 0.0, 0.0)
    assert throttle.due(goal, 0.0)                      # nothing sent yet: at once
    throttle.sent(goal, 0.0)
    assert not throttle.due(Pose2D(1.2, 0.0, 0.0), 5.0)   # moved 0.2 m: not worth it
    assert not throttle.due(Pose2D(2.0, 0.0, 0.0), 0.5)   # moved 1 m, but too soon
    assert throttle.due(Pose2D(1.0, 0.3, 0.0), 1.0)       # both limits reached
    throttle.cleared()                                  # cancelled: the next goal at once
    assert throttle.due(Pose2D(1.0, 0.05, 0.0), 1.1)
    with pytest.raises(ValueError):
        GoalThrottle(0.0, 1.0)


def test_goal_throttle_after_the_clock_went_back_sends_a_moved_goal_at_once():
    from assisted_living.follower import GoalThrottle
    throttle = GoalThrottle(update_distance=0.3, update_period=1.0)
    throttle.sent(Pose2D(1.0, 0.0, 0.0), 100.0)
    assert throttle.due(Pose2D(2.0, 0.0, 0.0), 5.0)      # a replay's loop: not 95 s later
    assert not throttle.due(Pose2D(1.1, 0.0, 0.0), 5.0)  # still only a goal that moved


def _cmd(mode, goal=None, linear=0.2, angular=0.1):
    from assisted_living.follower import FollowerCommand
    return FollowerCommand(linear, angular, mode, "", goal)


def test_outputs_velocity_or_throttled_goals_and_one_stop_when_disabled():
    from assisted_living.follower import FollowerOutput, GoalThrottle, Output
    out = FollowerOutput(move_base=True, throttle=GoalThrottle(0.3, 1.0))
    assert out.route(_cmd(DISABLED), 0.0) == Output()      # never active: nothing
    goal = Pose2D(1.0, 0.0, 0.0)
    first = out.route(_cmd(FOLLOWING, goal), 0.0)
    assert first.goal == goal and first.twist is None and not first.cancel
    out.goal_sent(goal, 0.0)
    assert out.route(_cmd(FOLLOWING, Pose2D(1.1, 0.0, 0.0)), 0.5).goal is None
    facing = out.route(_cmd(FACING), 0.6)                 # velocity again: the goal is cancelled
    assert facing.cancel and facing.twist == (0.2, 0.1)
    assert not out.route(_cmd(FACING), 0.7).cancel        # once
    stop = out.route(_cmd(DISABLED), 0.8)
    assert stop.twist == (0.0, 0.0) and not stop.cancel
    assert out.route(_cmd(DISABLED), 0.9).twist is None   # one stop, then other nodes may drive
    velocity_only = FollowerOutput(move_base=False, throttle=GoalThrottle(0.3, 1.0))
    assert velocity_only.route(_cmd(FOLLOWING, goal), 0.0).twist == (0.2, 0.1)


def test_the_mode_is_announced_on_change_and_repeated():
    from assisted_living.follower import ModeAnnouncer
    announcer = ModeAnnouncer(period=1.0)
    assert announcer.update(HOLD, 0.0) == (True, True)
    assert announcer.update(HOLD, 0.5) == (False, False)
    assert announcer.update(HOLD, 1.0) == (True, False)
    assert announcer.update(FACING, 1.2) == (True, True)
    # a replayed bag's clock goes back: repeated at once, then every period from there
    assert announcer.update(FACING, 0.1) == (True, False)
    assert announcer.update(FACING, 0.6) == (False, False)
    assert announcer.update(FACING, 1.1) == (True, False)


def test_estimates_only_from_fresh_data_and_while_moving():
    follower = PersonFollower(FollowerParams())
    follower.enable()
    follower.on_tracking(True, 1)
    assert follower.estimates(0.0, FACING) is None            # no measurement yet
    for k in range(10):
        follower.on_measurement(k / RATE, 3.0 + 0.03 * k, 0.0, 1)
    now = 9 / RATE
    person, ahead = follower.estimates(now, FOLLOWING)
    assert person[0] == pytest.approx(follower.predictor.position_at(now)[0])
    assert ahead[0] > person[0]                               # walking away: ahead is farther
    assert follower.estimates(now, HOLD) is None and follower.estimates(now, DISABLED) is None
    assert follower.estimates(now + 2.0, FOLLOWING) is None   # stale


def test_follower_enabled_is_read_from_every_published_mode():
    assert {m: follower_enabled(m) for m in (DISABLED, FACING, FOLLOWING, HOLD, STEP_ASIDE, WATCHING)} \
        == {DISABLED: False, FACING: True, FOLLOWING: True, HOLD: True, STEP_ASIDE: True,
            WATCHING: False}
    with pytest.raises(ValueError, match="unknown follower mode"):
        follower_enabled("")
