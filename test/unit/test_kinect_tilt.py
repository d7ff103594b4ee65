"""Tilting the Kinect to keep a fallen person in view (kinect_tilt.py) and the stand-in for
kinect_aux's motor (mock/kinect_aux.py)."""
import math

import pytest
import yaml

from assisted_living.kinect_tilt import (CONFIG_FILE, LYING_TORSO_M, Camera, TiltParams,
                                         TiltPolicy, look_down_angle, nearest_visible,
                                         split_params, spot_in_view)
from assisted_living.mock.kinect_aux import LIMIT, MOVING, STOPPED, KinectMotor

HEIGHT = 1.1
AT_ORIGIN = Camera(0.0, 0.0, 0.0, HEIGHT)     # the Kinect at the origin, looking along x


def test_the_view_of_the_home_robot_misses_a_lying_person_closer_than_1_8_m():
    assert nearest_visible(HEIGHT, -6.0, 43.0, 0.0) == pytest.approx(2.11, abs=0.01)
    assert nearest_visible(HEIGHT, -6.0, 43.0, LYING_TORSO_M) == pytest.approx(1.82, abs=0.01)
    assert nearest_visible(HEIGHT, 25.0, 43.0, 0.0) == math.inf       # looking up: no floor
    for distance in (1.0, 1.5, 2.5):                  # looking down: the lying torso is in view
        tilt = look_down_angle(HEIGHT, distance, -27.0)
        assert nearest_visible(HEIGHT, tilt, 43.0, LYING_TORSO_M) < distance


def test_a_search_longer_than_search_after_s_tilts_to_search_deg_and_a_find_ends_it():
    policy = TiltPolicy()
    assert policy.wanted(0.0, AT_ORIGIN) == -6.0
    _standing(policy, 0.0, 2.0, distance=3.5)
    policy.on_lost(2.0, AT_ORIGIN)                        # walked out sideways: no look-down
    assert not policy.looking_down and policy.wanted(3.9, AT_ORIGIN) is None
    _standing(policy, 3.9, 0.5, distance=3.5)             # back within 2 s (a flap): no move
    policy.on_lost(4.4, AT_ORIGIN)
    assert policy.wanted(6.3, AT_ORIGIN) is None
    policy.on_lost(5.4, AT_ORIGIN)                        # tracking_state repeats LOST
    assert policy.wanted(6.5, AT_ORIGIN) == -15.0 and "searching" in policy.reason
    assert policy.wanted(30.0, AT_ORIGIN) is None         # held while no one is found
    _standing(policy, 30.0, 0.1, distance=2.5)            # found standing: level again
    assert policy.wanted(30.1, AT_ORIGIN) == -6.0 and "found up" in policy.reason
    # found lying close by: looks down at them (the search tilt shows them from 1.4 m)
    policy.on_lost(31.0, AT_ORIGIN)
    assert policy.wanted(33.0, AT_ORIGIN) == -15.0
    assert policy.reason == "searching: no one tracked for 2.0 s"   # not the last find's
    _standing(policy, 34.0, 0.1, distance=1.5, z=0.15)
    assert policy.looking_down and policy.wanted(34.1, AT_ORIGIN) == pytest.approx(
        look_down_angle(HEIGHT, 1.5, -27.0))


def test_lost_sideways_close_by_the_search_looks_down_first_then_at_the_search_tilt():
    """The hour soak's missed fall: the person left the view sideways 1.23 m away, not yet
    coming down, and lay unseen while the robot turned in place at -15 degrees (a lying
    torso shows there from 1.4 m)."""
    policy = TiltPolicy()
    policy.wanted(0.0, AT_ORIGIN)
    for k in range(60):                                    # 1.2 m away, 30 deg to the side
        policy.on_torso(k / 30, (1.04, 0.6, 1.05), AT_ORIGIN)
    policy.on_lost(2.0, AT_ORIGIN)
    assert not policy.looking_down and policy.wanted(3.9, AT_ORIGIN) is None
    first = policy.wanted(4.0, AT_ORIGIN)
    assert first == look_down_angle(HEIGHT, 1.2, -27.0) == -27.0 and "close by" in policy.reason
    assert policy.wanted(19.9, AT_ORIGIN) is None          # the search's turn in place
    assert policy.wanted(20.0, AT_ORIGIN) == -15.0         # then the search tilt
    _standing(policy, 25.0, 0.1, distance=2.5)
    assert policy.wanted(25.1, AT_ORIGIN) == -6.0
    far = TiltPolicy()                                     # farther: the search tilt at once
    far.wanted(0.0, AT_ORIGIN)
    for k in range(60):
        far.on_torso(k / 30, (1.6, 1.0, 1.05), AT_ORIGIN)
    far.on_lost(2.0, AT_ORIGIN)
    assert far.wanted(4.0, AT_ORIGIN) == -15.0


def test_a_look_down_that_finds_no_one_gives_way_to_the_search_tilt():
    policy = TiltPolicy(TiltParams(hold_s=2.0))
    policy.wanted(0.0, AT_ORIGIN)
    _standing(policy, 0.0, 2.0, distance=2.0, z=0.3)      # seen low: looks down
    policy.on_lost(2.0, AT_ORIGIN)
    assert policy.wanted(2.0, AT_ORIGIN) == pytest.approx(look_down_angle(HEIGHT, 2.0, -27.0))
    assert policy.wanted(3.0, AT_ORIGIN) is None
    assert policy.wanted(4.1, AT_ORIGIN) == -15.0         # held 2 s, still no one: searching
    assert not policy.looking_down


def _standing(policy, t0, seconds, distance=2.5, z=1.05):
    for k in range(int(seconds * 30)):
        policy.on_torso(t0 + k / 30, (distance, 0.0, z), AT_ORIGIN)


def test_lost_going_down_looks_down_holds_then_looks_back_up():
    policy = TiltPolicy()
    assert policy.wanted(0.0) == -6.0 and policy.wanted(0.1) is None    # the default, once
    _standing(policy, 0.0, 3.0)
    for k in range(10):                                   # 0.25 m down in 1/3 s, then lost
        policy.on_torso(3.0 + k / 30, (1.6, 0.0, 1.05 - 0.025 * k), AT_ORIGIN)
    policy.on_lost(3.4, AT_ORIGIN)
    down = policy.wanted(3.4, AT_ORIGIN)
    assert down == pytest.approx(look_down_angle(HEIGHT, 1.6, -27.0)) and down < -25
    assert policy.looking_down and policy.spot == pytest.approx((1.6, 0.0))
    assert policy.wanted(3.5, AT_ORIGIN) is None
    policy.on_lost(4.4, AT_ORIGIN)                        # tracking_state repeats LOST
    assert policy.wanted(8.3, AT_ORIGIN) is None          # the spot in view, no one: held
    assert policy.wanted(8.5, AT_ORIGIN) == -15.0         # in view hold_s on end: gives up;
    assert not policy.looking_down and policy.spot is None   # still no one: the search tilt
    assert "no one at the spot" in policy.reason


def test_seen_lying_stays_down_and_looks_up_once_the_person_is_up():
    policy = TiltPolicy()
    policy.wanted(0.0)
    _standing(policy, 0.0, 2.0, distance=1.4, z=0.15)     # found lying close by: looks down
    assert policy.wanted(2.0) < -25
    _standing(policy, 2.0, 30.0, distance=1.4, z=0.15)    # seen lying: stays down, however long
    assert policy.wanted(32.0) is None and policy.looking_down
    _standing(policy, 32.0, 1.5, distance=1.4, z=1.0)     # up for 1.5 s: not yet
    assert policy.wanted(33.5) is None
    _standing(policy, 33.5, 1.0, distance=1.4, z=1.0)
    assert policy.wanted(34.5) == -6.0


def test_walking_out_of_view_or_sitting_on_a_chair_does_not_tilt():
    policy = TiltPolicy()
    policy.wanted(0.0)
    _standing(policy, 0.0, 2.0, distance=3.5)
    policy.on_lost(2.1, AT_ORIGIN)                        # no descent, torso up: lost sideways
    _standing(policy, 3.0, 2.0, distance=1.5, z=0.55)     # seated on a chair
    assert policy.wanted(5.0) is None and not policy.looking_down


def test_commands_are_at_least_min_interval_s_apart():
    policy = TiltPolicy(TiltParams(min_interval_s=1.0, up_s=0.1))
    policy.wanted(0.0)
    _standing(policy, 0.0, 0.5, distance=1.4, z=0.15)
    assert policy.wanted(0.5) is None                     # 0.5 s after the default: too soon
    assert policy.wanted(1.0) < -25


def test_bad_parameters_are_refused_with_their_name():
    for bad in ({"min_deg": -40.0}, {"default_deg": -30.0, "min_deg": -27.0}, {"hold_s": 0.0}):
        with pytest.raises(ValueError) as err:
            TiltParams(**bad)
        assert list(bad)[0] in str(err.value)


def test_the_motor_slews_at_its_speed_clamps_and_counts_overuse():
    motor = KinectMotor(initial_deg=0.0, speed_dps=15.0)
    motor.step(0.0)
    motor.command(-27.0, 0.0)
    assert motor.step(1.0) == pytest.approx(-15.0) and motor.status == MOVING
    assert motor.step(2.0) == pytest.approx(-27.0) and motor.status == STOPPED
    motor.command(-40.0, 3.0)
    assert motor.target == -31.0 and motor.status == LIMIT
    assert motor.overused == 0
    motor.command(0.0, 3.5)                               # twice within a second
    assert motor.overused == 1
    motor.command(float("nan"), 5.0)                      # ignored
    assert motor.target == 0.0


def test_lost_getting_up_looks_back_up_at_once():
    policy = TiltPolicy()
    policy.wanted(0.0)
    _standing(policy, 0.0, 2.0, distance=1.4, z=0.15)
    assert policy.wanted(2.0) < -25
    for k in range(15):                                   # gets up; the view's top cuts them off
        policy.on_torso(2.0 + k / 30, (1.4, 0.0, 0.15 + 0.06 * k), AT_ORIGIN)
    policy.on_lost(2.6, AT_ORIGIN)
    assert policy.wanted(3.0) == -6.0


def test_the_node_parameters_are_the_config_files_and_typos_are_named():
    tilt, node = split_params(yaml.safe_load(CONFIG_FILE.read_text()))
    assert tilt == TiltParams.from_file() and node["tilt_frame"] == "kinect_base"
    assert TiltParams.from_file() == TiltParams()           # the defaults mirror the file
    for bad, key in (({"rate": 0}, "rate"), ({"hold_sec": 1.0}, "hold_sec")):
        with pytest.raises(ValueError, match=key):
            split_params(bad)


def test_a_command_the_motor_did_not_reach_is_sent_again():
    """The first command can go out before the driver has subscribed (seen live: the Kinect
    stayed level at start); the motor then reports its old angle."""
    policy = TiltPolicy()
    assert policy.wanted(0.0) == -6.0
    policy.on_motor(0.0)                                  # still level: the command was lost
    assert policy.wanted(4.9) is None                     # the motor may still be moving
    assert policy.wanted(5.0) == -6.0 and "sent again" in policy.reason
    policy.on_motor(-6.0)                                 # reached: never sent again
    assert policy.wanted(20.0) is None


def test_a_spot_is_in_view_inside_both_fields_of_view_and_the_range():
    params = TiltParams()
    assert spot_in_view(AT_ORIGIN, (2.0, 0.0), look_down_angle(HEIGHT, 2.0, -27.0), params)
    assert not spot_in_view(AT_ORIGIN, (1.0, 0.0), -6.0, params)        # below the view
    assert not spot_in_view(AT_ORIGIN, (2.0, 1.5), -20.0, params)       # 37 deg to the side
    assert not spot_in_view(AT_ORIGIN, (-2.0, 0.0), -20.0, params)      # behind
    assert not spot_in_view(AT_ORIGIN, (5.0, 0.0), -6.0, params)        # out of range
    turned = Camera(0.0, 0.0, math.pi / 2, HEIGHT)
    assert spot_in_view(turned, (0.0, 2.0), -20.0, params)


def _lost_going_down(policy, distance=1.6):
    policy.wanted(0.0, AT_ORIGIN)
    _standing(policy, 0.0, 3.0, distance=distance)
    for k in range(10):
        policy.on_torso(3.0 + k / 30, (distance, 0.0, 1.05 - 0.025 * k), AT_ORIGIN)
    policy.on_lost(3.4, AT_ORIGIN)
    return policy.wanted(3.4, AT_ORIGIN)


def test_while_the_robot_goes_to_look_from_elsewhere_the_kinect_keeps_looking_down():
    """The hold counts only while the spot is in view: turned away to drive to another
    viewpoint, the Kinect stays down, and its angle follows the spot's distance."""
    policy = TiltPolicy()
    first = _lost_going_down(policy, distance=2.4)
    assert first == pytest.approx(look_down_angle(HEIGHT, 2.4, -27.0))
    away = Camera(0.0, 0.0, math.pi, HEIGHT)                # turned round to drive off
    for k in range(1, 100):                                 # 10 s with the spot behind
        assert policy.wanted(3.4 + k / 10, away) in (None,)
    assert policy.looking_down
    viewpoint = Camera(2.4, 1.6, -math.pi / 2, HEIGHT)      # 1.6 m from the spot, facing it
    angle = policy.wanted(13.5, viewpoint)
    assert angle == pytest.approx(look_down_angle(HEIGHT, 1.6, -27.0))
    policy.on_motor(angle)
    assert "1.60 m away" in policy.reason
    assert policy.wanted(18.4, viewpoint) is None and policy.looking_down
    assert policy.wanted(18.6, viewpoint) == -15.0          # in view 5 s, no one: gives up,
    assert not policy.looking_down                           # still lost: the search tilt
    assert "no one at the spot" in policy.reason and "searching" in policy.reason


def test_lost_looking_down_gives_up_after_hold_max_s_however_the_robot_moves():
    policy = TiltPolicy(TiltParams(hold_max_s=12.0))
    _lost_going_down(policy)
    away = Camera(0.0, 0.0, math.pi, HEIGHT)
    assert all(policy.wanted(3.4 + k / 10, away) is None for k in range(1, 119))
    assert policy.wanted(15.4, away) == -15.0 and "not found in 12 s" in policy.reason


def test_without_the_camera_pose_the_hold_counts_from_the_loss():
    policy = TiltPolicy()
    _lost_going_down(policy)
    assert policy.wanted(8.3) is None and policy.wanted(8.5) == -15.0


def test_hold_max_s_below_hold_s_is_refused():
    with pytest.raises(ValueError, match="hold_max_s"):
        TiltParams(hold_s=10.0, hold_max_s=5.0)


def test_lost_close_by_in_front_looks_down_but_not_lost_at_the_side():
    """Close up the legs and head are already out of view; a fall there starts out of view,
    before the torso has come down (seen in the simulated home: lost 0.08 m down)."""
    policy = TiltPolicy()
    policy.wanted(0.0, AT_ORIGIN)
    _standing(policy, 0.0, 2.0, distance=1.1)
    policy.on_lost(2.0, AT_ORIGIN)
    assert policy.looking_down and "lost close by (1.10 m), in front" in policy.reason
    assert policy.wanted(2.0, AT_ORIGIN) == -27.0
    beside = TiltPolicy()
    beside.wanted(0.0, AT_ORIGIN)
    for k in range(60):                                    # 1.1 m away, 27 deg to the side
        beside.on_torso(k / 30, (1.0, 0.5, 1.05), AT_ORIGIN)
    beside.on_lost(2.0, AT_ORIGIN)
    assert not beside.looking_down
    going_down_beside = TiltPolicy()                       # the same, coming down: a fall
    going_down_beside.wanted(0.0, AT_ORIGIN)
    for k in range(60):
        going_down_beside.on_torso(k / 30, (1.0, 0.5, 1.05 - (0.004 * (k - 30) if k > 30 else 0.0)), AT_ORIGIN)
    going_down_beside.on_lost(2.0, AT_ORIGIN)
    assert going_down_beside.looking_down and "0.12 m down" in going_down_beside.reason


def test_from_a_new_viewpoint_the_hold_counts_afresh():
    """The robot backs away with the spot kept in view: each place it looks from gets its
    hold_s (seen in the hour soak: the hold ran out at the first viewpoint, and the Kinect
    was level when the robot reached the second)."""
    policy = TiltPolicy()
    policy.on_motor(_lost_going_down(policy, distance=2.0))   # the motor got there
    assert policy.wanted(7.0, AT_ORIGIN) is None           # 3.6 s in view from here
    farther = Camera(-0.5, 0.0, 0.0, HEIGHT)                # moved 0.5 m back, facing the spot
    for k in range(49):
        policy.wanted(7.0 + k / 10, farther)
    assert policy.looking_down                               # 4.8 s from the new place
    assert policy.wanted(12.1, farther) == -15.0 and not policy.looking_down
