"""The openni_tracker stand-in: faithful conversion, exact replay through tf2, its options."""
import math
import pathlib

import genpy
import numpy as np
import pytest
import tf2_ros
import yaml

from assisted_living.mock.fake_tracker import (UPPER_BODY_JOINTS, FakeTracker, FakeTrackerConfig,
                                               SimulatedUser, TrackerFaults, nite_joint_to_tf,
                                               torso_rotations)
from assisted_living.ros.tf import TfJointSource, transforms_to_msgs
from assisted_living.sequence_io import Sequence
from assisted_living.skeleton import KINECT20, KINECT20_TO_OPENNI15_INDEX, OPENNI15
from assisted_living.tracking import (NS_PER_S, SkeletonTracker, TfSkeletonReader,
                                      quaternion_matrix, to_torso_frame)
from skeleton_fixtures import TORSO_AXES_FACING, walking_in_place

T0 = 1_700_000_000 * NS_PER_S
REPO = pathlib.Path(__file__).resolve().parents[2]


def _load(buffer, transforms, stamp_ns):
    for msg in transforms_to_msgs(transforms, stamp_ns):
        buffer.set_transform(msg, "fake_tracker")


def _run(tracker, ticks, buffer=None):
    """Broadcast ``ticks`` ticks into a tf2 buffer; yield (tick, tracker update).

    The follower polls twice per tick, like tf_listener at 100 Hz: right after the tick
    and after its settle time (a tick with NaN-refused joints waits that long).
    """
    buffer = buffer or tf2_ros.Buffer(debug=False)
    source = TfJointSource(buffer)
    follower = SkeletonTracker(TfSkeletonReader(), settle_time=0.01)
    for k in range(ticks):
        stamp = T0 + k * NS_PER_S // 30
        _load(buffer, tracker.transforms(tracker.tick_time(k)), stamp)
        first = follower.update(source, stamp + 1000)
        later = follower.update(source, stamp + NS_PER_S // 50)
        assert first.frame is None or later.frame is None
        yield k, first if first.frame is not None else later


def test_nite_conversion_matches_openni_tracker():
    # NiTE: x right, y up, z depth, mm. openni_tracker: x = depth, y = -X, z = Y, metres.
    t, q = nite_joint_to_tf([100.0, 200.0, 2500.0], np.eye(3))
    np.testing.assert_allclose(t, [2.5, -0.1, 0.2], atol=2e-5)      # 1.5708 is not quite pi/2
    # NiTE's identity orientation becomes the facing-the-sensor torso axes of the fixtures
    np.testing.assert_allclose(quaternion_matrix(q), TORSO_AXES_FACING, atol=1e-5)


def test_torso_rotations_are_recovered_from_both_frames():
    seq = walking_in_place(20)
    q = torso_rotations(seq)
    torso = seq.positions[:, OPENNI15.torso_index]
    for i in range(len(seq)):
        np.testing.assert_allclose(to_torso_frame(seq.positions[i], torso[i], q[i]),
                                   seq.positions_torso[i], atol=1e-12)
    plain = Sequence.from_sensor_positions(seq.positions, subject="s", activity="a")
    np.testing.assert_array_equal(torso_rotations(plain), np.tile([0.0, 0.0, 0.0, 1.0], (20, 1)))


def test_replay_through_tf2_is_exact_in_both_frames_and_loops():
    seq = walking_in_place(30)
    tracker = FakeTracker([SimulatedUser(1, seq)])
    frames = {k: upd.frame for k, upd in _run(tracker, 65)}
    for k, frame in frames.items():
        i = k % 30                                     # 30 Hz sequence at 30 Hz: tick k = frame k
        assert frame is not None and frame.valid.all()
        np.testing.assert_allclose(frame.positions, seq.positions[i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(frame.positions_torso, seq.positions_torso[i], rtol=0, atol=1e-9)
    t, q = tracker.transforms(0.0)[0].translation, tracker.transforms(0.0)[0].rotation
    assert t.shape == (3,) and q.shape == (4,)


def test_frame_names_parent_and_messages():
    seq = walking_in_place(2)
    tracker = FakeTracker([SimulatedUser(7, seq)])
    transforms = tracker.transforms(0.0)
    assert [t.child for t in transforms] == [f"{j}_7" for j in OPENNI15.joint_names]
    assert {t.parent for t in transforms} == {"openni_depth_frame"}
    msgs = transforms_to_msgs(transforms, T0 + 5)
    assert msgs[0].header.stamp.secs == 1_700_000_000 and msgs[0].header.stamp.nsecs == 5
    assert msgs[2].child_frame_id == "torso_7"
    assert msgs[2].transform.translation.z == seq.positions[0, 2, 2]
    swapped = FakeTracker([SimulatedUser(1, seq)], sides="swapped", default_user_frames=True)
    names = [t.child for t in swapped.transforms(0.0)]
    assert names[OPENNI15.index("left_hand")] == "right_hand_1" and "right_hand" in names
    assert len(names) == 30


def test_slower_sequence_no_loop_and_start_stop():
    seq = walking_in_place(10, rate_hz=15.0)
    user = SimulatedUser(1, seq, start_time=1.0, stop_time=None, loop=False)
    assert user.frame_index(0.5) is None
    assert [user.frame_index(1.0 + k / 30) for k in range(4)] == [0, 0, 1, 1]
    assert user.frame_index(1.0 + 10 / 15 + 0.1) is None          # ended, no loop
    stopping = SimulatedUser(1, seq, stop_time=0.5)
    assert stopping.frame_index(0.4) is not None and stopping.frame_index(0.5) is None
    tracker = FakeTracker([SimulatedUser(1, seq)])
    tracker.set_tracking(1, False)
    assert tracker.transforms(0.0) == []
    tracker.set_tracking(1, True)
    assert len(tracker.transforms(0.0)) == 15


def test_second_user_offset_and_ids():
    seq = walking_in_place(5)
    tracker = FakeTracker([SimulatedUser(1, seq), SimulatedUser(2, seq, offset=(-0.5, 1.0, 0.0),
                                                                start_time=0.1)])
    assert {t.child.rsplit("_", 1)[1] for t in tracker.transforms(0.0)} == {"1"}
    ticks = {u.user_id: u for u in tracker.user_ticks(0.2)}
    np.testing.assert_allclose(ticks[2].positions - ticks[1].positions[0] * 0 - seq.positions[3],
                               np.tile([-0.5, 1.0, 0.0], (15, 1)), atol=1e-12)
    with pytest.raises(ValueError):
        FakeTracker([SimulatedUser(1, seq), SimulatedUser(1, seq)])


def test_sensor_pose_moves_joints_but_not_the_torso_frame():
    seq = walking_in_place(3)
    tracker = FakeTracker([SimulatedUser(1, seq)])
    yaw = 0.7
    rot = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    tracker.set_sensor_pose(rot, [0.5, -0.2, 0.1])
    frames = [upd.frame for _k, upd in _run(tracker, 3)]
    for i, frame in enumerate(frames):
        np.testing.assert_allclose(frame.positions, (seq.positions[i] - [0.5, -0.2, 0.1]) @ rot,
                                   atol=1e-9)
        np.testing.assert_allclose(frame.positions_torso, seq.positions_torso[i], atol=1e-9)
    with pytest.raises(ValueError):
        tracker.set_sensor_pose(np.ones((3, 3)), [0, 0, 0])


def test_noise_is_gaussian_and_repeatable():
    seq = walking_in_place(1)
    a = FakeTracker([SimulatedUser(1, seq)], noise_std=0.01, seed=3)
    b = FakeTracker([SimulatedUser(1, seq)], noise_std=0.01, seed=3)
    diffs = np.array([a.user_ticks(0.0)[0].positions - seq.positions[0] for _ in range(200)])
    assert 0.009 < diffs.std() < 0.011 and abs(diffs.mean()) < 0.001
    np.testing.assert_array_equal(b.user_ticks(0.0)[0].positions - seq.positions[0], diffs[0])


def test_nan_injection_never_reaches_the_frames():
    seq = walking_in_place(30)
    tracker = FakeTracker([SimulatedUser(1, seq)], nan_probability=0.2, seed=1)
    sent = [u for k in range(60) for u in tracker.user_ticks(tracker.tick_time(k))]
    nan_share = np.mean([np.isnan(u.positions).any(axis=1).mean() for u in sent])
    assert 0.15 < nan_share < 0.25
    tracker = FakeTracker([SimulatedUser(1, seq)], nan_probability=0.2, seed=1)
    frames = [upd.frame for _k, upd in _run(tracker, 60) if upd.frame is not None]
    assert len(frames) > 40                         # only torso-NaN ticks are dropped
    invalid = 0
    for frame in frames:
        assert np.isfinite(frame.positions).all() and np.isfinite(frame.positions_torso).all()
        invalid += (~frame.valid).sum()
    assert invalid > 0


def test_invalid_joints_of_the_sequence_are_not_broadcast():
    seq = walking_in_place(2)
    seq.valid[0, OPENNI15.index("left_foot")] = False
    names = [t.child for t in FakeTracker([SimulatedUser(1, seq)]).transforms(0.0)]
    assert "left_foot_1" not in names and len(names) == 14


def test_kinect20_sequences_are_mapped_to_openni15():
    seq15 = walking_in_place(2)
    positions20 = np.zeros((2, 20, 3))
    positions20[:, KINECT20_TO_OPENNI15_INDEX] = seq15.positions
    seq20 = Sequence.from_sensor_positions(positions20, subject="s", activity="a",
                                           joint_model=KINECT20.name)
    ticks = FakeTracker([SimulatedUser(1, seq20)]).user_ticks(0.0)
    np.testing.assert_array_equal(ticks[0].positions, seq15.positions[0])


def test_config_validation(tmp_path):
    with pytest.raises(ValueError, match="sequence_file"):
        FakeTrackerConfig.from_params({})
    for bad in ({"rate": 0}, {"user_id": 0}, {"nan_probability": 2.0}, {"sides": "left"},
                {"second_user": True, "second_user_id": 1}, {"bogus": 1}, {"noise_std": "x"}):
        with pytest.raises(ValueError):
            FakeTrackerConfig.from_params({"sequence_file": "x.alseq", **bad})
    cfg = FakeTrackerConfig.from_params({"sequence_file": "x.alseq", "second_user": True,
                                         "tracking_stop": 2.0})
    tracker = cfg.make_tracker(lambda path: walking_in_place(5))
    assert sorted(tracker.users) == [1, 2] and tracker.users[1].stop_time == 2.0
    assert tracker.users[2].stop_time is None


# --- injected tracker faults (TrackerFaults; config/fake_tracker.yaml) -------------------

def _faulty(faults, frames=60):
    seq = walking_in_place(frames)
    return seq, FakeTracker([SimulatedUser(1, seq)], faults=TrackerFaults(**faults))


def test_the_yaml_defaults_inject_no_fault():
    params = yaml.safe_load((REPO / "config" / "fake_tracker.yaml").read_text())
    params["sequence_file"] = "x.alseq"
    cfg = FakeTrackerConfig.from_params(params)
    assert cfg.faults() == TrackerFaults()
    seq, plain = _faulty({})
    tracker = cfg.make_tracker(lambda path: seq)
    for k in range(60):
        t = tracker.tick_time(k)
        assert tracker.stamp_offset_ns(t) == 0
        got, want = tracker.transforms(t), plain.transforms(t)
        assert [g.child for g in got] == [w.child for w in want]
        np.testing.assert_array_equal([g.translation for g in got], [w.translation for w in want])


def test_flapping_toggles_tracked_and_lost_at_the_rate():
    _seq, tracker = _faulty({"flap_rate": 2.0, "flap_start": 1.0})
    sent = [bool(tracker.transforms(tracker.tick_time(k))) for k in range(30 * 3)]
    # tracked for 1 s, then toggling every 0.5 s (15 ticks at 30 Hz)
    assert sent[:30] == [True] * 30
    assert sent[30:45] == [True] * 15 and sent[45:60] == [False] * 15
    assert sent[60:75] == [True] * 15 and sent[75:90] == [False] * 15


def test_a_jump_moves_every_joint_for_its_frames_only():
    seq, tracker = _faulty({"jump_at": [1.0], "jump_frames": 2, "jump_offset": [0.0, 0.0, -2.0]})
    for k in (28, 29, 30, 31, 32, 33):
        tick = tracker.user_ticks(tracker.tick_time(k))[0]
        shift = [0.0, 0.0, -2.0] if k in (30, 31) else [0.0, 0.0, 0.0]
        np.testing.assert_allclose(tick.positions - seq.positions[k % 60], np.tile(shift, (15, 1)),
                                   atol=1e-12)


def test_upper_body_frames_reach_tf_listener_with_the_legs_invalid():
    _seq, tracker = _faulty({"upper_body_at": [0.5], "upper_body_frames": 3})
    frames = {k: upd.frame for k, upd in _run(tracker, 25)}
    legs = [OPENNI15.index(j) for j in OPENNI15.joint_names if j not in UPPER_BODY_JOINTS]
    assert len(legs) == 6
    for k, frame in frames.items():
        assert frame is not None and np.isfinite(frame.positions).all()
        if k in (15, 16, 17):
            assert not frame.valid[legs].any() and frame.valid.sum() == 9
            assert (frame.positions[legs] == 0).all() and (frame.positions_torso[legs] == 0).all()
        else:
            assert frame.valid.all()


def test_stamp_shift_applies_to_its_ticks_only():
    _seq, tracker = _faulty({"stamp_shift_at": [2.0], "stamp_shift_frames": 3, "stamp_shift": -10.0})
    offsets = [tracker.stamp_offset_ns(tracker.tick_time(k)) for k in range(58, 65)]
    assert offsets == [0, 0, -10 * NS_PER_S, -10 * NS_PER_S, -10 * NS_PER_S, 0, 0]
    _seq, ahead = _faulty({"stamp_shift_at": [0.0], "stamp_shift": 10.0})
    assert ahead.stamp_offset_ns(0.0) == 10 * NS_PER_S and ahead.stamp_offset_ns(1 / 30) == 0


def test_a_user_beyond_max_range_is_not_sent():
    seq = walking_in_place(30)
    distance = np.linalg.norm(seq.positions[0, OPENNI15.torso_index])
    near = FakeTracker([SimulatedUser(1, seq)], faults=TrackerFaults(max_range=distance + 0.5))
    far = FakeTracker([SimulatedUser(1, seq)], faults=TrackerFaults(max_range=distance - 0.5))
    away = FakeTracker([SimulatedUser(1, seq, offset=(1.0, 0.0, 0.0))],
                       faults=TrackerFaults(max_range=distance + 0.5))
    assert len(near.transforms(0.0)) == 15
    assert far.transforms(0.0) == [] and away.transforms(0.0) == []


@pytest.mark.parametrize("bad", [
    {"flap_rate": -1.0}, {"flap_rate": float("nan")}, {"jump_at": 3.0}, {"jump_at": ["x"]},
    {"jump_frames": 0}, {"jump_frames": 1.5}, {"jump_offset": [0.0, 2.0]},
    {"upper_body_frames": True}, {"stamp_shift": float("inf")}, {"stamp_shift_at": [None]},
    {"max_range": -0.1}])
def test_fault_parameters_are_validated_by_name(bad):
    name = next(iter(bad))
    with pytest.raises(ValueError, match=name):
        FakeTrackerConfig.from_params({"sequence_file": "x.alseq", **bad})


def _stream(tracker, ticks, clear_on_request=True):
    """Like :func:`_run`, with each tick stamped by the fake's stamp error, and the tf buffer
    cleared when the tracker asks (as tf_listener does); yields (tick, frames of the tick,
    tracking states of the tick)."""
    buffer = tf2_ros.Buffer(cache_time=genpy.Duration(10), debug=False)
    source = TfJointSource(buffer)
    follower = SkeletonTracker(TfSkeletonReader(), lost_timeout=0.3, settle_time=0.01)
    for k in range(ticks):
        t = tracker.tick_time(k)
        now = T0 + k * NS_PER_S // 30
        _load(buffer, tracker.transforms(t), now + tracker.stamp_offset_ns(t))
        frames, states = [], []
        for poll in (now + 1000, now + NS_PER_S // 50):
            update = follower.update(source, poll)
            if update.frame is not None:
                frames.append(update.frame)
            states += [c.state for c in update.changes]
            if update.clear_source and clear_on_request:
                buffer.clear()
        yield k, frames, states


@pytest.mark.parametrize("shift", [10.0, -10.0])
def test_frames_stamped_off_the_clock_are_dropped_and_the_stream_goes_on(shift):
    _seq, tracker = _faulty({"stamp_shift_at": [1.0], "stamp_shift_frames": 3, "stamp_shift": shift},
                            frames=90)
    ticks = list(_stream(tracker, 90))
    published = {k for k, frames, _s in ticks if frames}
    faulty = {30, 31, 32}
    assert published.isdisjoint(faulty), "a frame stamped 10 s off the clock was published"
    assert published == set(range(90)) - faulty, "the stream did not go on after the fault"
    for k, frames, _s in ticks:
        for frame in frames:
            assert abs(frame.stamp_ns - (T0 + k * NS_PER_S // 30)) < NS_PER_S // 100
    # three ticks (0.1 s) are shorter than the lost timeout: the person stays tracked
    assert [s for _k, _f, states in ticks for s in states] == ["tracked"]


def test_a_tracker_clock_ahead_for_longer_than_the_timeout_loses_the_person():
    _seq, tracker = _faulty({"stamp_shift_at": [1.0], "stamp_shift_frames": 20, "stamp_shift": 10.0},
                            frames=90)
    ticks = list(_stream(tracker, 90))
    states = [(k, s) for k, _f, st in ticks for s in st]
    assert [s for _k, s in states] == ["tracked", "lost", "tracked"]
    lost_at = states[1][0]
    assert 30 + 8 <= lost_at <= 30 + 11            # 0.3 s after the last good tick (29)
    assert states[2][0] == 50                       # back with the first good tick


def test_time_going_back_restarts_the_stream_of_the_same_user():
    # a bag played with --loop: the clock and the stamps go back to the bag's start; tf2's
    # listener clears its buffer then (tf2_ros.TransformListener.check_for_reset)
    seq = walking_in_place(45)
    tracker = FakeTracker([SimulatedUser(1, seq, loop=False)])
    buffer = tf2_ros.Buffer(cache_time=genpy.Duration(10), debug=False)
    source = TfJointSource(buffer)
    follower = SkeletonTracker(TfSkeletonReader(), lost_timeout=0.3, settle_time=0.01)
    loops = []
    for _loop in range(2):
        buffer.clear()
        frames, states = [], []
        for k in range(45):
            now = T0 + k * NS_PER_S // 30
            _load(buffer, tracker.transforms(tracker.tick_time(k)), now)
            for poll in (now + 1000, now + NS_PER_S // 50):
                update = follower.update(source, poll)
                states += [(k, c.state, c.reason) for c in update.changes]
                if update.frame is not None:
                    frames.append((k, update.frame.stamp_ns))
        loops.append((frames, states))
    (frames1, states1), (frames2, states2) = loops
    assert frames1 == frames2 and len(frames1) == 45   # the second loop is the first again
    assert [s[:2] for s in states1] == [(0, "tracked")]
    assert states2 == []             # the same user, still tracked: no LOST to race the frames
