"""The kinematic evidence for risk classes (risk_check.py) on simple torso trajectories."""
import numpy as np
import pytest

from assisted_living.activities import FALLING_DOWN, JUMPING, RUNNING
from assisted_living.risk_check import KinematicRiskCheck
from assisted_living.skeleton import OPENNI15

RATE = 30.0
TORSO = OPENNI15.torso_index


def frames(torso_xyz):
    """A skeleton per torso position: every joint at a fixed offset from the torso."""
    offsets = np.linspace(-0.5, 0.5, OPENNI15.n_joints)[:, None] * np.array([0.0, 0.2, 1.0])
    for k, p in enumerate(np.asarray(torso_xyz, dtype=float)):
        yield p + offsets - offsets[TORSO], np.ones(OPENNI15.n_joints, bool), k / RATE


def run(check, torso_xyz, valid_torso=None):
    out = []
    for k, (pos, valid, t) in enumerate(frames(torso_xyz)):
        if valid_torso is not None and not valid_torso[k]:
            valid = valid.copy()
            valid[TORSO] = False
            pos = pos.copy()
            pos[TORSO] = 0.0
        out.append(check.push(pos, valid, t))
    return out


def standing(seconds, z=0.1, x=2.5, sway=0.005, seed=0):
    n = int(seconds * RATE)
    rng = np.random.default_rng(seed)
    return np.column_stack([np.full(n, x), np.zeros(n), z + sway * rng.standard_normal(n)])


def test_standing_still_supports_no_risk():
    check = KinematicRiskCheck(OPENNI15)
    assert all(s == frozenset() for s in run(check, standing(6.0)))


def test_fall_is_supported_while_down_and_cleared_on_getting_up():
    z_fall = np.concatenate([np.full(60, 0.1), np.linspace(0.1, -0.75, 30), np.full(90, -0.75),
                             np.linspace(-0.75, 0.1, 60), np.full(60, 0.1)])
    xyz = np.column_stack([np.full(len(z_fall), 2.5), np.zeros(len(z_fall)), z_fall])
    support = [FALLING_DOWN in s for s in run(KinematicRiskCheck(OPENNI15), xyz)]
    first = support.index(True)
    assert 60 + 15 <= first <= 60 + 30          # once half a metre is lost
    assert all(support[90:180])                 # lying: still supported after fall_within_s
    assert not any(support[-50:])               # back up: cleared


@pytest.mark.parametrize("drop, seconds", [(0.4, 0.8),     # sitting down fast: not deep enough
                                           (0.8, 4.0)])    # lying down slowly: not fast enough
def test_sitting_and_slow_lying_are_not_falls(drop, seconds):
    n = int(seconds * RATE)
    z = np.concatenate([np.full(60, 0.1), np.linspace(0.1, 0.1 - drop, n), np.full(90, 0.1 - drop)])
    xyz = np.column_stack([np.full(len(z), 2.5), np.zeros(len(z)), z])
    assert not any(FALLING_DOWN in s for s in run(KinematicRiskCheck(OPENNI15), xyz))


def test_jump_needs_flight_above_the_baseline_and_a_landing():
    base = standing(3.0)
    t = np.arange(int(0.4 * RATE)) / RATE
    hop = np.column_stack([np.full(len(t), 2.5), np.zeros(len(t)), 0.1 + 4.9 * t * (0.4 - t)])  # 0.2 m
    small = hop.copy()
    small[:, 2] = 0.1 + (small[:, 2] - 0.1) * 0.2                                             # 4 cm
    landed = standing(0.3, seed=1)
    support = run(KinematicRiskCheck(OPENNI15), np.vstack([base, hop, landed]))
    assert any(JUMPING in s for s in support)
    assert not any(JUMPING in s for s in support[:len(base) + len(hop) // 2])   # not before the landing
    assert not any(JUMPING in s for s in run(KinematicRiskCheck(OPENNI15), np.vstack([base, small, landed])))


def test_standing_up_with_inferred_feet_rising_along_is_not_a_jump():
    """Seated, the tracker infers the hidden feet 0.25 m below the floor; standing up, the
    torso and the feet rise together by 0.4 m, as in a jump, but the body stays up."""
    z = np.concatenate([np.full(90, -0.3), np.linspace(-0.3, 0.1, 25), np.full(60, 0.1)])
    assert not any(JUMPING in s for s in run(KinematicRiskCheck(OPENNI15),
                                             np.column_stack([np.full(len(z), 2.5), np.zeros(len(z)), z])))


@pytest.mark.parametrize("speed, expected", [(0.8, False), (1.4, True)])
def test_running_needs_speed(speed, expected):
    n = int(3 * RATE)
    x = 1.0 + speed * np.arange(n) / RATE
    xyz = np.column_stack([x, np.zeros(n), np.full(n, 0.1)])
    assert any(RUNNING in s for s in run(KinematicRiskCheck(OPENNI15), xyz)) == expected


def test_a_lost_torso_keeps_the_last_evidence_and_reset_forgets():
    z = np.concatenate([np.full(60, 0.1), np.linspace(0.1, -0.75, 25), np.full(30, -0.75)])
    xyz = np.column_stack([np.full(len(z), 2.5), np.zeros(len(z)), z])
    valid = np.ones(len(z), bool)
    valid[95:] = False
    check = KinematicRiskCheck(OPENNI15)
    support = run(check, xyz, valid)
    assert FALLING_DOWN in support[94] and FALLING_DOWN in support[-1]
    check.reset()
    pos, ok, _ = next(frames(standing(0.1)))
    assert check.push(pos, ok, 100.0) == frozenset()


def test_classes_without_a_signature_are_always_supported_and_bad_params_rejected():
    check = KinematicRiskCheck(OPENNI15, risk_classes=[FALLING_DOWN, "choking"])
    assert run(check, standing(1.0))[-1] == frozenset({"choking"})
    with pytest.raises(ValueError, match="fall_drop_m"):
        KinematicRiskCheck(OPENNI15, fall_drop_m=-1)
    with pytest.raises(ValueError, match="run_speed_mps"):
        KinematicRiskCheck(OPENNI15, run_speed_mps=float("nan"))


@pytest.mark.parametrize("seconds, expected", [(0.3, True),     # 1.3 m/s down, then gone
                                               (1.2, False)])   # 0.3 m/s: not a fall's speed
def test_lost_while_going_down_fast(seconds, expected):
    n = int(seconds * RATE)
    z = np.concatenate([np.full(60, 0.1), np.linspace(0.1, -0.3, n)])
    xyz = np.column_stack([np.full(len(z), 2.5), np.zeros(len(z)), z])
    check = KinematicRiskCheck(OPENNI15)
    run(check, xyz)
    assert (FALLING_DOWN in check.lost()) == expected


def test_lost_while_standing_supports_nothing():
    check = KinematicRiskCheck(OPENNI15)
    run(check, standing(2.0))
    assert check.lost() == frozenset()
    assert KinematicRiskCheck(OPENNI15).lost() == frozenset()        # nothing seen yet


def test_torso_rising_with_the_feet_on_the_floor_is_not_a_jump():
    """Straightening up from a bend: the torso rises 0.3 m, the feet stay down."""
    check = KinematicRiskCheck(OPENNI15)
    feet = [OPENNI15.index("left_foot"), OPENNI15.index("right_foot")]
    z = np.concatenate([np.full(60, -0.2), np.linspace(-0.2, 0.1, 30), np.full(30, 0.1)])
    seen = []
    for k, (pos, valid, t) in enumerate(frames(np.column_stack([np.full(len(z), 2.5), np.zeros(len(z)), z]))):
        pos[feet, 2] = -0.9                      # on the floor throughout
        seen.append(check.push(pos, valid, t))
    assert not any(JUMPING in s for s in seen)
    # the same with an untracked foot: no jump can be confirmed
    check.reset()
    base = standing(3.0)
    t = np.arange(int(0.4 * RATE)) / RATE
    hop = np.column_stack([np.full(len(t), 2.5), np.zeros(len(t)), 0.1 + 4.9 * t * (0.4 - t)])
    out = []
    for pos, valid, stamp in frames(np.vstack([base, hop])):
        valid = valid.copy()
        valid[feet[0]] = False
        out.append(check.push(pos, valid, stamp))
    assert not any(JUMPING in s for s in out)


def _lying_pose(height_spread):
    """A skeleton stretched out along x, its joints within ``height_spread`` vertically."""
    pos = np.zeros((OPENNI15.n_joints, 3))
    pos[:, 0] = 2.0 + np.linspace(0.0, 1.5, OPENNI15.n_joints)
    pos[:, 2] = -0.9 + np.linspace(0.0, height_spread, OPENNI15.n_joints)
    return pos


@pytest.mark.parametrize("spread, expected", [(0.3, True),     # lying on the floor
                                              (0.9, False)])   # bent over: hips high
def test_a_person_found_lying_supports_a_fall(spread, expected):
    check = KinematicRiskCheck(OPENNI15)
    valid = np.ones(OPENNI15.n_joints, bool)
    out = [check.push(_lying_pose(spread), valid, k / RATE) for k in range(10)]
    assert (FALLING_DOWN in out[-1]) == expected
    # too few joints tracked: no verdict
    valid[:8] = False
    check.reset()
    assert FALLING_DOWN not in check.push(_lying_pose(spread), valid, 0.0)


def test_a_turning_sensor_does_not_make_a_standing_person_run():
    """The robot turns at 0.8 rad/s; the person stands 3 m away. In the sensor frame the
    torso sweeps sideways at ~2.4 m/s; in the fixed frame it stays put."""
    still = standing(3.0, x=3.0)
    in_sensor, in_world = KinematicRiskCheck(OPENNI15), KinematicRiskCheck(OPENNI15)
    seen_sensor, seen_world = [], []
    for k, (pos, valid, t) in enumerate(frames(still)):
        yaw = 0.8 * t
        rot = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0],
                        [0.0, 0.0, 1.0]])                       # sensor -> world
        in_sensor_frame = pos @ rot                              # world -> sensor: R^T p
        seen_sensor.append(in_sensor.push(in_sensor_frame, valid, t))
        seen_world.append(in_world.push(in_sensor_frame, valid, t, sensor_pose=(rot, np.zeros(3))))
    assert any(RUNNING in s for s in seen_sensor)
    assert not any(RUNNING in s for s in seen_world)


def test_switching_frames_restarts_the_history():
    # 0.4 m down before the switch, 0.2 m more after: 0.6 m in all, but not in one frame
    z = np.concatenate([np.linspace(0.1, -0.3, 30), np.linspace(-0.3, -0.5, 10), np.full(10, -0.5)])
    xyz = np.column_stack([np.full(len(z), 2.5), np.zeros(len(z)), z])
    for switch, expected in ((None, True), (30, False)):
        check = KinematicRiskCheck(OPENNI15)
        out = []
        for k, (pos, valid, t) in enumerate(frames(xyz)):
            pose = (np.eye(3), np.zeros(3)) if switch is not None and k >= switch else None
            out.append(check.push(pos, valid, t, sensor_pose=pose))
        assert any(FALLING_DOWN in s for s in out) == expected


def test_a_stamp_going_back_restarts_the_history():
    """A replayed bag: after a fall, time jumps back to before it; the new, standing
    stream must not inherit the fall (nor the old baseline)."""
    z_fall = np.concatenate([np.full(60, 0.1), np.linspace(0.1, -0.75, 30), np.full(60, -0.75)])
    xyz = np.column_stack([np.full(len(z_fall), 2.5), np.zeros(len(z_fall)), z_fall])
    check = KinematicRiskCheck(OPENNI15)
    assert FALLING_DOWN in run(check, xyz)[-1]
    # the same check, stamps from 0 again: standing, slightly higher than the lying torso
    after = run(check, standing(1.0, z=0.1))
    assert all(s == frozenset() for s in after)
    fresh = run(KinematicRiskCheck(OPENNI15), standing(1.0, z=0.1))
    assert after == fresh


def _synthetic(activity, index, seconds=4.0):
    """A held-out synthetic person (subjects 600+, never the training ones) standing 2 s,
    then doing ``activity``, seen by a sensor 1.1 m high; and the frame where it starts."""
    from assisted_living.synthesis import scenarios
    segment = {"activity": activity, "duration": seconds}
    if activity == "walking":            # away from the sensor and across it: out of view
        segment["waypoints"] = [[3.6, 1.2], [4.3, -0.8]]
    script = {"name": f"lost_{index}", "seed": 2027 + index,
              "subject": {"seed": 2027, "index": 600 + index},
              "sensor": {"x": 0.0, "y": 0.0, "height": 1.1, "yaw_deg": 0.0, "tilt_deg": -5.0},
              "person": {"x": 2.6, "y": 0.0, "yaw_deg": 180.0 + 40.0 * index},
              "segments": [{"activity": "standing still", "duration": 2.0}, segment]}
    seq = scenarios.run(script).sequence
    return seq, int(np.searchsorted(seq.times - seq.times[0], 2.0))


def _lost_as_fall_at(seq, start):
    """Frames after ``start`` at which a loss (the tracker losing the person right after
    that frame) would be supported as a fall."""
    check = KinematicRiskCheck(OPENNI15)
    out = []
    for k in range(len(seq)):
        check.push(seq.positions[k], seq.valid[k], float(seq.times[k]))
        if k >= start and FALLING_DOWN in check.lost():
            out.append(k)
    return out


@pytest.mark.parametrize("index", [0, 1, 2])
def test_walking_out_of_view_is_never_a_fall_wherever_the_tracker_loses_it(index):
    seq, start = _synthetic("walking", index)
    assert _lost_as_fall_at(seq, start) == []


@pytest.mark.xfail(strict=True, reason="open: the synthesiser's fast sit brings the torso down "
                   "0.3-0.45 m at 1-2 m/s, faster than many falls; a loss mid-sit is supported "
                   "as a fall by the kinematic check alone (the DBMM posterior must then veto it)")
@pytest.mark.parametrize("activity", ["sitting down fast", "bending"])
def test_a_fast_sit_or_a_bend_lost_mid_motion_is_not_a_fall(activity):
    supported = [k for index in range(4) for k in _lost_as_fall_at(*_synthetic(activity, index))]
    assert supported == []


def _on_floor_pose(torso_z):
    """Lying (joints within 0.25 m vertically) with the torso ``torso_z`` above the floor,
    in a fixed frame whose z = 0 is the floor."""
    pos = _lying_pose(0.25)
    pos[:, 2] += torso_z - pos[TORSO, 2]
    return pos


@pytest.mark.parametrize("torso_z, pose, expected", [
    (0.15, "fixed", True),     # lying on the floor
    (0.55, "fixed", False),    # lying on a couch or a bed
    (0.15, None, False)])      # no sensor pose: where the floor is is unknown
def test_lying_on_the_floor_is_timed_in_the_fixed_frame_only(torso_z, pose, expected):
    check = KinematicRiskCheck(OPENNI15)
    valid = np.ones(OPENNI15.n_joints, bool)
    sensor_pose = (np.eye(3), np.zeros(3)) if pose else None
    for k in range(int(6 * RATE)):
        check.push(_on_floor_pose(torso_z), valid, k / RATE, sensor_pose)
    assert (check.lying_on_floor_for(6.0) > 5.9) == expected


def test_a_short_break_does_not_end_a_lie_on_the_floor_a_long_one_does():
    check = KinematicRiskCheck(OPENNI15)
    valid = np.ones(OPENNI15.n_joints, bool)
    pose = (np.eye(3), np.zeros(3))
    sitting_up = _on_floor_pose(0.15)
    sitting_up[:, 2] = np.linspace(0.0, 0.9, OPENNI15.n_joints)   # head 0.9 m above the feet
    stamps = iter(k / RATE for k in range(1000))
    for frames_lying, frames_up, lying_since in ((30, 9, 0.0), (30, 30, None)):
        for _ in range(frames_lying):
            check.push(_on_floor_pose(0.15), valid, next(stamps), pose)
        for _ in range(frames_up):
            check.push(sitting_up, valid, next(stamps), pose)
        assert check.on_floor_since == lying_since     # 0.3 s bridged; 1 s ends the lie


def _pitch(degrees):
    """sensor -> fixed frame rotation of a sensor pitched ``degrees`` up (REP 103: about y)."""
    a = np.radians(degrees)
    return np.array([[np.cos(a), 0.0, -np.sin(a)], [0.0, 1.0, 0.0], [np.sin(a), 0.0, np.cos(a)]])


def _tilting_sensor(check, torso_world, angle_at, pose_angle_at, height=1.1):
    """Push a person (torso positions in the fixed frame) seen by a sensor at ``height``
    whose pitch is ``angle_at(t)`` when the frame is taken, placed with the pose of
    ``pose_angle_at(t)`` (the tf the node has when the frame arrives)."""
    mount = np.array([0.0, 0.0, height])
    out = []
    for pos, valid, t in frames(torso_world):
        seen = (pos - mount) @ _pitch(angle_at(t))          # fixed -> sensor: R^T (p - t)
        out.append(check.push(seen, valid, t, sensor_pose=(_pitch(pose_angle_at(t)), mount)))
    return out


def _tilt_back(t, start=3.0, speed=15.0, low=-14.0, high=-6.0):
    """The Kinect's motor tilting back up from ``low`` at ``speed`` deg/s from ``start``."""
    return float(np.clip(low + speed * (t - start), low, high)) if t >= start else low


def test_a_tilting_sensor_placing_frames_with_a_late_pose_does_not_make_a_standing_person_jump():
    """Measured in the simulated home: while the motor tilts back up, frames are placed with a
    pose 0.1 s newer than the one they were taken at, so the whole body, feet included, rises
    4-8 cm in odom, then drops back when the motor stops: a rise and a landing."""
    still = standing(6.0, z=0.9, x=3.5)
    late = lambda t: _tilt_back(t + 0.1)  # noqa: E731
    gated = _tilting_sensor(KinematicRiskCheck(OPENNI15), still, _tilt_back, late)
    assert not any(JUMPING in s for s in gated)
    # the same frames with the gate shortened to nothing: the jump the gate is there for
    ungated = _tilting_sensor(KinematicRiskCheck(OPENNI15, tilt_settle_s=1e-6, tilt_change_deg=50.0),
                              still, _tilt_back, late)
    assert any(JUMPING in s for s in ungated)


def test_a_jump_after_the_tilt_settles_is_still_seen():
    base = standing(4.5, z=0.9, x=3.0)
    t = np.arange(int(0.4 * RATE)) / RATE
    hop = np.column_stack([np.full(len(t), 3.0), np.zeros(len(t)), 0.9 + 4.9 * t * (0.4 - t)])
    landed = standing(0.5, z=0.9, x=3.0, seed=1)
    support = _tilting_sensor(KinematicRiskCheck(OPENNI15), np.vstack([base, hop, landed]),
                              _tilt_back, _tilt_back)    # the motor stops at 3.53 s; the hop at 4.5 s
    assert any(JUMPING in s for s in support[len(base):])
    assert not any(JUMPING in s for s in support[:len(base)])


def test_a_level_sensor_turning_in_place_is_not_tilting():
    check = KinematicRiskCheck(OPENNI15)
    for pos, valid, t in frames(standing(2.0, z=0.9, x=3.0)):
        yaw = 0.8 * t
        rot = np.array([[np.cos(yaw), -np.sin(yaw), 0.0], [np.sin(yaw), np.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
        check.push(pos @ rot, valid, t, sensor_pose=(rot, np.zeros(3)))
    assert check._sensor_settled(2.0)
