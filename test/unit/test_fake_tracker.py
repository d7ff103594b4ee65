"""The openni_tracker stand-in: faithful conversion, exact replay through tf2, its options."""
import math

import numpy as np
import pytest
import tf2_ros

from assisted_living.mock.fake_tracker import (FakeTracker, FakeTrackerConfig, SimulatedUser,
                                               nite_joint_to_tf, torso_rotations)
from assisted_living.ros.tf import TfJointSource, transforms_to_msgs
from assisted_living.sequence_io import Sequence
from assisted_living.skeleton import KINECT20, KINECT20_TO_OPENNI15_INDEX, OPENNI15
from assisted_living.tracking import (NS_PER_S, SkeletonTracker, TfSkeletonReader,
                                      quaternion_matrix, to_torso_frame)
from skeleton_fixtures import TORSO_AXES_FACING, walking_in_place

T0 = 1_700_000_000 * NS_PER_S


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
