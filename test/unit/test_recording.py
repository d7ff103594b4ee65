"""The recorder: frames -> labelled .alseq, exact round trip, atomic writes, one user per file."""
import os

import numpy as np
import pytest
import tf2_ros

from assisted_living.mock.fake_tracker import FakeTracker, SimulatedUser
from assisted_living.ros.tf import TfJointSource, transforms_to_msgs
from assisted_living.recording import RecordingSession, SequenceRecorder, part_path
from assisted_living.sequence_io import read_sequence
from assisted_living.tracking import NS_PER_S, SkeletonFrame, SkeletonTracker, TfSkeletonReader
from skeleton_fixtures import walking_in_place

T0 = 1_700_000_000 * NS_PER_S


def _frames(n=8, user_id=1, start_ns=T0, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        valid = rng.random(15) > 0.15
        valid[2] = True
        out.append(SkeletonFrame(user_id=user_id, stamp_ns=start_ns + i * 33_333_333 + i,
                                 positions=np.where(valid[:, None], rng.normal(size=(15, 3)), 0.0),
                                 positions_torso=np.where(valid[:, None], rng.normal(size=(15, 3)), 0.0),
                                 valid=valid))
    return out


def test_recorder_round_trips_exactly(tmp_path):
    frames = _frames()
    rec = SequenceRecorder(subject="s07", activity="walking")
    for i, f in enumerate(frames):
        if i == 5:
            rec.set_label("standing still")
        rec.add(f)
    path = tmp_path / "rec.alseq"
    assert rec.save(path) == len(frames)
    seq = read_sequence(path)
    np.testing.assert_array_equal(seq.positions, np.array([f.positions for f in frames]))
    np.testing.assert_array_equal(seq.positions_torso, np.array([f.positions_torso for f in frames]))
    np.testing.assert_array_equal(seq.valid, np.array([f.valid for f in frames]))
    assert list(seq.labels) == ["walking"] * 5 + ["standing still"] * 3
    assert (seq.subject, seq.activity, seq.frame_id) == ("s07", "walking", "openni_depth_frame")
    assert seq.extra["user_id"] == "1" and int(seq.extra["start_stamp_ns"]) == frames[0].stamp_ns
    stamps = int(seq.extra["start_stamp_ns"]) + np.round(seq.times * NS_PER_S).astype(np.int64)
    np.testing.assert_array_equal(stamps, [f.stamp_ns for f in frames])


def test_replayed_sequence_records_back_to_itself(tmp_path):
    """Sequence -> fake tracker -> tf2 buffer -> tf_listener logic -> recorder -> file."""
    seq = walking_in_place(40)
    fake = FakeTracker([SimulatedUser(1, seq, loop=False)])
    follower = SkeletonTracker(TfSkeletonReader())
    buffer = tf2_ros.Buffer(debug=False)
    rec = SequenceRecorder(subject=seq.subject, activity=seq.activity)
    for k in range(40):
        stamp = T0 + k * NS_PER_S // 30
        for msg in transforms_to_msgs(fake.transforms(fake.tick_time(k)), stamp):
            buffer.set_transform(msg, "test")
        rec.add(follower.update(TfJointSource(buffer), stamp + 1000).frame)
    path = tmp_path / "back.alseq"
    rec.save(path)
    back = read_sequence(path)
    np.testing.assert_array_equal(back.positions, seq.positions)
    np.testing.assert_allclose(back.positions_torso, seq.positions_torso, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.times, seq.times, rtol=0, atol=1e-6)   # tf2 stamps: ~0.1 us


def test_rejects_other_users_and_out_of_order_frames():
    a, b = _frames(2, user_id=1), _frames(1, user_id=2)
    rec = SequenceRecorder(subject="s", activity="walking")
    rec.add(a[0])
    with pytest.raises(ValueError, match="user 2"):
        rec.add(b[0])
    with pytest.raises(ValueError, match="increase"):
        rec.add(a[0])
    with pytest.raises(ValueError):
        SequenceRecorder(subject="", activity="walking")
    with pytest.raises(ValueError):
        rec.set_label("a\tb")


def test_nothing_recorded_writes_nothing(tmp_path):
    rec = SequenceRecorder(subject="s", activity="walking")
    assert rec.save(tmp_path / "empty.alseq") == 0 and not os.listdir(tmp_path)


def test_a_failed_write_keeps_the_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "keep.alseq"
    rec = SequenceRecorder(subject="s", activity="walking")
    for f in _frames(3):
        rec.add(f)
    rec.save(path)
    before = path.read_bytes()
    rec.add(_frames(4)[3])

    def broken_replace(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError):
        rec.save(path)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["keep.alseq"]          # no temporary file left


def test_session_splits_users_into_parts_and_autosaves(tmp_path):
    path = str(tmp_path / "scene.alseq")
    session = RecordingSession(path, subject="s", activity="walking")
    for f in _frames(3, user_id=1):
        session.add(f)
    assert session.autosave() == 3 and len(read_sequence(path)) == 3
    session.set_label("sitting down")
    for f in _frames(2, user_id=4, start_ns=T0 + 10 * NS_PER_S):
        session.add(f)
    files = session.close()
    assert files == [path, part_path(path, 2)] and part_path(path, 2).endswith("scene-2.alseq")
    second = read_sequence(part_path(path, 2))
    assert len(second) == 2 and second.extra["user_id"] == "4"
    assert list(second.labels) == ["sitting down"] * 2
    with pytest.raises(ValueError):
        RecordingSession(str(tmp_path / "x.txt"), subject="s", activity="a")
