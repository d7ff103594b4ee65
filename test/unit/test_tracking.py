"""Skeletons from a hand-filled tf2 buffer: both frames exact, user policy, lost users, invalid
joints, and their messages."""
import math

import numpy as np
import pytest
import tf2_ros
from geometry_msgs.msg import TransformStamped

from assisted_living.mock.fake_tracker import torso_rotations
from assisted_living.skeleton import OPENNI15
from assisted_living.ros.skeleton import (skeleton_from_msg, skeleton_to_msg, status_from_msg,
                                          status_to_msg)
from assisted_living.ros.tf import TfJointSource
from assisted_living.ros.time import to_time as ros_time
from assisted_living.tracking import (LOST, NS_PER_S, TRACKED, ListenerConfig, SkeletonTracker,
                                      TfSkeletonReader, TickLog, TrackingStatus, choose_user,
                                      group_ticks, is_fresh,
                                      matrix_quaternion, quaternion_matrix, sides_look_swapped,
                                      tracker_frame_bases)
from skeleton_fixtures import walking_in_place

SENSOR = "openni_depth_frame"
T0 = 1_700_000_000 * NS_PER_S  # a realistic epoch stamp, to catch float-seconds rounding
TICK = NS_PER_S // 30
TORSO = OPENNI15.torso_index
# tf2_py stores stamps as double seconds: at epoch times that is ~0.1 us, not 1 ns.
STAMP_TOL_NS = 1000


def _msg(child, stamp_ns, translation, rotation, parent=SENSOR):
    m = TransformStamped()
    m.header.frame_id = parent
    m.header.stamp = ros_time(stamp_ns)
    m.child_frame_id = child
    m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = map(
        float, translation)
    (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z,
     m.transform.rotation.w) = map(float, rotation)
    return m


def fill(buffer, uid, positions, rotation, stamp_ns, skip=(), bases=OPENNI15.joint_names):
    for j, name in enumerate(bases):
        if j not in skip:
            buffer.set_transform(_msg(f"{name}_{uid}", stamp_ns, positions[j], rotation), "test")


class Source(TfJointSource):
    """The tracker's joint source over a buffer that the tests fill, logging every transform
    as tf_listener's RestartingListener does (``logged=False``: the buffer only)."""

    def __init__(self, buffer, logged=True):
        super().__init__(buffer, TickLog(30) if logged else None)

    def set_transform(self, msg, authority):
        self.buffer.set_transform(msg, authority)
        if self.tick_log is not None:
            t, r = msg.transform.translation, msg.transform.rotation
            self.tick_log.add(msg.header.frame_id, msg.child_frame_id,
                              msg.header.stamp.secs * NS_PER_S + msg.header.stamp.nsecs,
                              (t.x, t.y, t.z), (r.x, r.y, r.z, r.w))


def new_buffer():
    return Source(tf2_ros.Buffer(debug=False))


class DuckBuffer:
    """A tf buffer stand-in with only lookup_transform and all_frames_as_string (allows NaN)."""

    def __init__(self):
        self.frames = {}

    def set_transform(self, msg, authority):
        self.frames[msg.child_frame_id] = msg

    def lookup_transform(self, target, source, time):
        if source not in self.frames or self.frames[source].header.frame_id != target:
            raise LookupError(source)
        return self.frames[source]

    def all_frames_as_string(self):
        return "".join(f"Frame {c} exists with parent {m.header.frame_id}.\n"
                       for c, m in self.frames.items())


def test_both_frames_are_exact_from_a_tf2_buffer():
    seq = walking_in_place(12)
    rotations = torso_rotations(seq)
    buffer = new_buffer()
    reader = TfSkeletonReader()
    for i in range(len(seq)):
        fill(buffer, 3, seq.positions[i], rotations[i], T0 + i * TICK)
        frame = reader.read(buffer, 3).frame
        assert abs(frame.stamp_ns - (T0 + i * TICK)) < STAMP_TOL_NS and frame.user_id == 3
        assert frame.valid.all()
        np.testing.assert_allclose(frame.positions, seq.positions[i], rtol=0, atol=1e-9)
        np.testing.assert_allclose(frame.positions_torso, seq.positions_torso[i], rtol=0, atol=1e-9)


def test_torso_frame_by_hand():
    # Torso at (2, 0, 0), turned +90 deg about z: its x axis is the sensor's y.
    q = [0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)]
    positions = np.zeros((15, 3))
    positions[:] = [2.0, 0.0, 0.0]
    positions[OPENNI15.index("head")] = [2.0, 0.0, 0.5]
    positions[OPENNI15.index("left_hand")] = [2.0, 1.0, 0.0]
    positions[OPENNI15.index("right_hand")] = [3.0, 0.0, 0.0]
    buffer = new_buffer()
    fill(buffer, 1, positions, q, T0)
    frame = TfSkeletonReader().read(buffer, 1).frame
    np.testing.assert_allclose(frame.positions_torso[OPENNI15.index("head")], [0, 0, 0.5], atol=1e-12)
    np.testing.assert_allclose(frame.positions_torso[OPENNI15.index("left_hand")], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(frame.positions_torso[OPENNI15.index("right_hand")], [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(frame.positions_torso[TORSO], 0.0, atol=1e-12)
    np.testing.assert_allclose(frame.torso_rotation, q, atol=1e-15)


def test_quaternion_helpers_round_trip():
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q = q if q[3] >= 0 else -q
        np.testing.assert_allclose(matrix_quaternion(quaternion_matrix(q)), q, atol=1e-12)


def test_user_ids_come_from_frame_names_only():
    seq = walking_in_place(1)
    for buffer in (new_buffer(), Source(DuckBuffer())):
        fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
        fill(buffer, 12, seq.positions[0], [0, 0, 0, 1], T0)
        buffer.set_transform(_msg("head", T0, [1, 0, 0], [0, 0, 0, 1]), "t")        # default user
        buffer.set_transform(_msg("base_link_7", T0, [1, 0, 0], [0, 0, 0, 1]), "t")  # not a joint
        buffer.set_transform(_msg("left_hand_x", T0, [1, 0, 0], [0, 0, 0, 1]), "t")
        assert TfSkeletonReader().discover_user_ids(buffer) == [1, 12]
    prefixed = TfSkeletonReader(frame_prefix="kinect/")
    buffer = new_buffer()
    fill(buffer, 4, seq.positions[0], [0, 0, 0, 1], T0, bases=[f"kinect/{b}" for b in OPENNI15.joint_names])
    assert prefixed.discover_user_ids(buffer) == [4]
    assert prefixed.read(buffer, 4).frame.valid.all()


def test_choose_user_policy():
    assert choose_user(None, {}) is None
    assert choose_user(None, {1: 3.0, 2: 2.0}) == 2                 # closest
    assert choose_user(1, {1: 3.0, 2: 2.0}) == 1                    # keep the current one
    assert choose_user(5, {1: 3.0, 2: 2.0}) == 2                    # current gone: closest
    assert choose_user(None, {4: 2.0, 3: 2.0}) == 3                 # tie: lowest id
    assert choose_user(1, {1: 3.0, 2: 2.0}, pinned=2) == 2          # pinned wins
    assert choose_user(None, {1: 3.0}, pinned=2) is None            # pinned absent: nobody


def test_invalid_joints_missing_stale_and_nan():
    seq = walking_in_place(3)
    reader = TfSkeletonReader()
    head, hand, foot = OPENNI15.index("head"), OPENNI15.index("left_hand"), OPENNI15.index("right_foot")
    buffer = new_buffer()
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    # tick 1 lacks the left hand (stale: stays at tick 0); the head frame never existed for user 2
    fill(buffer, 1, seq.positions[1], [0, 0, 0, 1], T0 + TICK, skip=(hand,))
    frame = reader.read(buffer, 1).frame
    assert not frame.valid[hand] and frame.valid.sum() == 14
    assert np.all(frame.positions[hand] == 0) and np.all(frame.positions_torso[hand] == 0)
    np.testing.assert_array_equal(frame.positions[frame.valid], seq.positions[1][frame.valid])
    fill(buffer, 2, seq.positions[0], [0, 0, 0, 1], T0, skip=(head,))
    frame = reader.read(buffer, 2).frame
    assert not frame.valid[head] and frame.valid.sum() == 14
    # NaN never reaches the frame (tf2 itself refuses NaN, so use a buffer that keeps it)
    duck = Source(DuckBuffer())
    positions = seq.positions[2].copy()
    positions[foot] = [np.nan, 1.0, 1.0]
    fill(duck, 1, positions, [0, 0, 0, 1], T0)
    duck.set_transform(_msg("head_1", T0, [1.0, np.inf, 0.0], [0, 0, 0, 1]), "t")
    frame = reader.read(duck, 1).frame
    assert not frame.valid[foot] and not frame.valid[head] and frame.valid.sum() == 13
    assert np.isfinite(frame.positions).all() and np.isfinite(frame.positions_torso).all()


def test_torso_missing_drops_the_frame():
    seq = walking_in_place(2)
    reader = TfSkeletonReader()
    buffer = new_buffer()
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0, skip=(TORSO,))
    result = reader.read(buffer, 1)
    assert result.frame is None and result.dropped and "torso" in result.reason
    # torso present at tick 0 but not updated at tick 1: tick 1 is dropped, not mixed
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    fill(buffer, 1, seq.positions[1], [0, 0, 0, 1], T0 + TICK, skip=(TORSO,))
    assert reader.read(buffer, 1, can_wait=True).pending
    result = reader.read(buffer, 1)
    assert result.frame is None and result.dropped and "older" in result.reason
    # a NaN torso (duck buffer) is dropped too
    duck = Source(DuckBuffer())
    positions = seq.positions[0].copy()
    positions[TORSO] = np.nan
    fill(duck, 1, positions, [0, 0, 0, 1], T0)
    assert reader.read(duck, 1).dropped


def test_half_arrived_tick_waits_then_marks_stale():
    seq = walking_in_place(2)
    reader = TfSkeletonReader()
    hand = OPENNI15.index("left_hand")
    buffer = new_buffer()
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    fill(buffer, 1, seq.positions[1], [0, 0, 0, 1], T0 + TICK, skip=(hand,))
    young = reader.read(buffer, 1, can_wait=True)
    assert young.pending and young.frame is None
    old = reader.read(buffer, 1)
    assert old.frame is not None and not old.frame.valid[hand]
    # the tracker waits settle_time from when it first sees the tick, then publishes it
    buffer = new_buffer()
    tracker = SkeletonTracker(reader, settle_time=0.01)
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    assert tracker.update(buffer, T0 + 1).frame is not None
    fill(buffer, 1, seq.positions[1], [0, 0, 0, 1], T0 + TICK, skip=(hand,))
    seen = T0 + TICK + NS_PER_S // 20      # arrives late (transport delay): still waits
    assert tracker.update(buffer, seen).frame is None
    assert tracker.update(buffer, seen + NS_PER_S // 200).frame is None
    frame = tracker.update(buffer, seen + NS_PER_S // 50).frame
    assert frame is not None and not frame.valid[hand] and frame.valid.sum() == 14
    assert tracker.update(buffer, seen + NS_PER_S // 25).frame is None     # once only


def test_sides_parameter_swaps_left_and_right():
    seq = walking_in_place(1)
    # a tracker that names the person's left joints right_* (openni_tracker forks)
    published = tracker_frame_bases(sides="swapped")
    assert published[OPENNI15.index("left_hand")] == "right_hand"
    buffer = new_buffer()
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0, bases=published)
    as_published = TfSkeletonReader().read(buffer, 1).frame
    swapped = TfSkeletonReader(sides="swapped").read(buffer, 1).frame
    np.testing.assert_array_equal(swapped.positions, seq.positions[0])
    np.testing.assert_array_equal(as_published.positions,
                                  seq.positions[0][OPENNI15.mirror_permutation()])
    assert sides_look_swapped(swapped) is False      # facing the sensor, left is at -y
    assert sides_look_swapped(as_published) is True
    with pytest.raises(ValueError):
        tracker_frame_bases(sides="mirror")


def _tracker(**kwargs):
    return SkeletonTracker(TfSkeletonReader(), **kwargs)


def test_each_tick_comes_out_once_and_lost_after_timeout():
    seq = walking_in_place(5)
    buffer = new_buffer()
    tracker = _tracker(lost_timeout=0.3)
    stamp = T0
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], stamp)
    first = tracker.update(buffer, stamp + 1000)
    assert first.frame is not None and [c.state for c in first.changes] == [TRACKED]
    assert tracker.update(buffer, stamp + 2000).frame is None        # same tick: not again
    fill(buffer, 1, seq.positions[1], [0, 0, 0, 1], stamp + TICK)
    assert abs(tracker.update(buffer, stamp + TICK + 1000).frame.stamp_ns - (stamp + TICK)) < STAMP_TOL_NS
    last = stamp + TICK
    # no new tf: still tracked just under the timeout, lost just over it, never a frame again
    almost = tracker.update(buffer, last + int(0.29 * NS_PER_S))
    assert almost.frame is None and not almost.changes and tracker.state == TRACKED
    lost = tracker.update(buffer, last + int(0.31 * NS_PER_S))
    assert [c.state for c in lost.changes] == [LOST] and lost.changes[0].user_id == 1
    assert lost.frame is None and tracker.state == LOST
    assert tracker.update(buffer, last + NS_PER_S).frame is None
    # the user comes back: tracked again with fresh frames
    fill(buffer, 1, seq.positions[2], [0, 0, 0, 1], last + 2 * NS_PER_S)
    back = tracker.update(buffer, last + 2 * NS_PER_S + 1000)
    assert back.frame is not None and [c.state for c in back.changes] == [TRACKED]


class _ArrivesDuringPoll(Source):
    """A logged source that gets one more tf message while the tracker reads it (/tf comes
    in on the listener's thread): after the poll's check for future frames, before its
    read of the tick log."""

    def __init__(self, buffer):
        super().__init__(buffer)
        self.arriving = None

    def ticks(self, parent, child, after_ns):
        if self.arriving is not None:
            arriving, self.arriving = self.arriving, None
            arriving(self)
        return super().ticks(parent, child, after_ns)


@pytest.mark.parametrize("logged", [True, False])
def test_a_future_tick_arriving_during_a_poll_is_dropped_and_later_ticks_come_out(logged):
    seq = walking_in_place(8)
    buffer = _ArrivesDuringPoll(tf2_ros.Buffer(debug=False))
    if not logged:
        buffer.tick_log = None          # ticks() then answers None: the tracker samples tf
    tracker = _tracker(lost_timeout=0.3, settle_time=0.0)
    for k in range(3):
        fill(buffer, 1, seq.positions[k], [0, 0, 0, 1], T0 + k * TICK)
        assert len(tracker.update(buffer, T0 + k * TICK + 1000).frames) == 1
    now = T0 + 3 * TICK + 1000
    future = lambda source: fill(source, 1, seq.positions[3], [0, 0, 0, 1], now + 10 * NS_PER_S)
    if logged:
        buffer.arriving = future
    else:                               # the sampling path reads tf twice per poll
        reads = [0]
        sample_user = tracker.reader.sample_user

        def second_read_sees_it(source, uid):
            reads[0] += 1
            if reads[0] == 2:
                future(source)
            return sample_user(source, uid)
        tracker.reader.sample_user = second_read_sees_it
        fill(buffer, 1, seq.positions[3], [0, 0, 0, 1], T0 + 3 * TICK)
    racing = tracker.update(buffer, now)
    assert all(f.stamp_ns < now + NS_PER_S for f in racing.frames)
    assert racing.clear_source and any("after the clock" in w for w in racing.warnings)
    if not logged:
        tracker.reader.sample_user = sample_user
    buffer.buffer.clear()               # tf_listener clears the source
    if buffer.tick_log is not None:
        buffer.tick_log.clear()
    stamps = []
    for k in range(4, 8):
        fill(buffer, 1, seq.positions[k], [0, 0, 0, 1], T0 + k * TICK)
        out = tracker.update(buffer, T0 + k * TICK + 1000)
        assert not out.changes
        stamps += [f.stamp_ns for f in out.frames]
    assert len(stamps) == 4 and max(abs(a - (T0 + k * TICK)) for a, k in
                                    zip(stamps, range(4, 8))) < STAMP_TOL_NS
    assert tracker.state == TRACKED


def _stalled_listener(tracker, buffer, seq, wall):
    """Ticks 0-9 polled on time; then the process stalls 0.5 s: its clock catches up at once,
    ticks 10-24 are still queued; they come in over the next polls. The updates, in order."""
    updates = []
    for k in range(10):
        fill(buffer, 1, seq.positions[k], [0, 0, 0, 1], T0 + k * TICK)
        updates.append(tracker.update(buffer, T0 + k * TICK + 1000, wall(T0 + k * TICK + 1000)))
    resumed = T0 + 9 * TICK + NS_PER_S // 2          # ROS and wall time both 0.5 s on
    updates.append(tracker.update(buffer, resumed, wall(resumed)))
    for k in range(10, 25):                          # the queue drains, 2 ms per message
        fill(buffer, 1, seq.positions[k], [0, 0, 0, 1], T0 + k * TICK)
        now = resumed + (k - 9) * 2_000_000
        updates.append(tracker.update(buffer, now, wall(now)))
    return updates


def test_a_stall_of_the_listener_is_not_a_loss():
    seq = walking_in_place(25)
    held = _tracker(lost_timeout=0.3)
    updates = _stalled_listener(held, new_buffer(), seq, wall=lambda ns: ns)
    assert [c.state for u in updates for c in u.changes] == [TRACKED]      # no LOST
    assert [f.stamp_ns for u in updates for f in u.frames] == [T0 + k * TICK for k in range(25)]
    assert any("process stalled" in w for w in updates[10].warnings)
    # without the wall clock, the same polls lose the person and drop the ticks that follow
    blind = _tracker(lost_timeout=0.3)
    updates = _stalled_listener(blind, new_buffer(), seq, wall=lambda ns: None)
    assert [c.state for u in updates for c in u.changes][:2] == [TRACKED, LOST]
    assert len([f for u in updates for f in u.frames]) < 25


def test_after_a_stall_a_person_gone_is_lost_once_the_hold_ends():
    seq = walking_in_place(3)
    buffer, tracker = new_buffer(), _tracker(lost_timeout=0.3)
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    tracker.update(buffer, T0 + 1000, T0 + 1000)
    stalled = T0 + NS_PER_S // 2
    changes = [(now - stalled, c.state) for now in range(stalled, stalled + NS_PER_S // 2,
                                                         NS_PER_S // 100)   # polls at 100 Hz
               for c in tracker.update(buffer, now, now).changes]
    assert changes == [(NS_PER_S * 30 // 100, LOST)]   # no /tf came: lost when the hold ends


def test_a_second_user_does_not_steal_the_stream():
    near = walking_in_place(1, distance=1.5)
    far = walking_in_place(1, distance=3.0)
    buffer = new_buffer()
    tracker = _tracker()
    fill(buffer, 1, far.positions[0], [0, 0, 0, 1], T0)
    assert tracker.update(buffer, T0 + 1).frame.user_id == 1
    for k in range(1, 5):                                 # user 2 appears, closer to the sensor
        fill(buffer, 1, far.positions[0], [0, 0, 0, 1], T0 + k * TICK)
        fill(buffer, 2, near.positions[0], [0, 0, 0, 1], T0 + k * TICK)
        out = tracker.update(buffer, T0 + k * TICK + 1)
        assert out.frame.user_id == 1
    assert tracker.visible_user_ids == (1, 2) and tracker.status.reason == "visible users changed"
    # user 1 vanishes: after the timeout the stream switches, LOST first, then TRACKED 2
    for k in range(5, 20):
        fill(buffer, 2, near.positions[0], [0, 0, 0, 1], T0 + k * TICK)
    out = tracker.update(buffer, T0 + 19 * TICK + 1)
    assert [(c.state, c.user_id) for c in out.changes] == [(LOST, 1), (TRACKED, 2)]
    assert out.frame.user_id == 2


def test_pinned_user_and_closest_first_choice():
    near = walking_in_place(1, distance=1.5)
    far = walking_in_place(1, distance=3.0)
    buffer = new_buffer()
    fill(buffer, 1, far.positions[0], [0, 0, 0, 1], T0)
    fill(buffer, 2, near.positions[0], [0, 0, 0, 1], T0)
    assert _tracker().update(buffer, T0 + 1).frame.user_id == 2
    pinned = _tracker(pinned_user_id=1)
    assert pinned.update(buffer, T0 + 1).frame.user_id == 1
    nobody = _tracker(pinned_user_id=7)
    out = nobody.update(buffer, T0 + 1)
    assert out.frame is None and nobody.state == LOST and "pinned user 7" in out.changes[-1].reason


def test_listener_config_validation():
    cfg = ListenerConfig.from_params({"lost_timeout": 0.5, "pinned_user_id": 2, "sides": "swapped"})
    assert cfg.make_tracker().pinned_user_id == 2
    for bad in ({"lost_timeout": -1}, {"poll_rate": 10}, {"sides": "left"}, {"pinned_user_id": -3},
                {"nonsense": 1}, {"lost_timeout": 0.01}, {"joint_frames": {"nose": "nose"}},
                {"poll_rate": 40, "lost_timeout": 0.05}):
        with pytest.raises(ValueError) as err:
            ListenerConfig.from_params(bad)
        assert list(bad)[0] in str(err.value) or "frame" in str(err.value)


def test_skeleton_message_round_trip_and_no_nan():
    seq = walking_in_place(1)
    buffer = new_buffer()
    fill(buffer, 5, seq.positions[0], torso_rotations(seq)[0], T0 + 123, skip=(0,))
    frame = TfSkeletonReader().read(buffer, 5).frame
    frame.positions[1] = np.nan            # a bug upstream must still not publish NaN
    msg = skeleton_to_msg(frame)
    assert msg.header.stamp.secs * NS_PER_S + msg.header.stamp.nsecs == frame.stamp_ns
    assert abs(frame.stamp_ns - (T0 + 123)) < STAMP_TOL_NS
    assert msg.header.frame_id == SENSOR and list(msg.joint_names) == list(OPENNI15.joint_names)
    values = [v for p in msg.positions + msg.positions_torso for v in (p.x, p.y, p.z)]
    assert all(math.isfinite(v) for v in values)
    back = skeleton_from_msg(msg)
    assert back.stamp_ns == frame.stamp_ns and back.user_id == 5
    ok = frame.valid & np.isfinite(frame.positions).all(axis=1)
    np.testing.assert_array_equal(back.positions[ok], frame.positions[ok])
    np.testing.assert_array_equal(back.positions_torso[ok], frame.positions_torso[ok])


def test_followed_user_without_torso_stays_tracked_with_warnings_then_lost():
    seq = walking_in_place(1)
    buffer = new_buffer()
    tracker = _tracker(lost_timeout=0.3, settle_time=0.0)
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    assert tracker.update(buffer, T0 + 1).frame is not None
    for k in range(1, 15):                  # 0.47 s of ticks whose torso never comes
        stamp = T0 + k * TICK
        fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], stamp, skip=(TORSO,))
        out = tracker.update(buffer, stamp + 1000)
        assert out.frame is None and tracker.state == TRACKED and not out.changes
        assert out.warnings and "torso" in out.warnings[0]
    out = tracker.update(buffer, T0 + 14 * TICK + int(0.31 * NS_PER_S))
    assert [c.state for c in out.changes] == [LOST] and out.frame is None


def test_a_user_without_torso_is_never_chosen():
    seq = walking_in_place(1)
    buffer = new_buffer()
    fill(buffer, 3, seq.positions[0], [0, 0, 0, 1], T0, skip=(TORSO,))
    tracker = _tracker()
    out = tracker.update(buffer, T0 + 1)
    assert out.frame is None and tracker.state == LOST and tracker.visible_user_ids == ()


def test_the_person_lost_rule_is_the_lost_timeout():
    timeout = int(0.3 * NS_PER_S)
    assert is_fresh(T0, T0 + timeout, timeout)
    assert not is_fresh(T0, T0 + timeout + 1, timeout)


def test_tracking_state_message_round_trip():
    status = TrackingStatus(TRACKED, 3, (2, 3), "new user 3", T0 + 7)
    msg = status_to_msg(status)
    assert msg.state == msg.TRACKED and list(msg.visible_user_ids) == [2, 3]
    assert status_from_msg(msg) == status and status_from_msg(msg).tracked
    lost = status_from_msg(status_to_msg(TrackingStatus(LOST, 3, (), "gone", T0)))
    assert lost.state == LOST and not lost.tracked


def test_every_logged_tick_comes_out_once_in_order_however_late_the_poll():
    seq = walking_in_place(5)
    buffer = new_buffer()
    tracker = _tracker(settle_time=0.01)
    stamps = [T0 + k * TICK for k in range(5)]
    for k, stamp in enumerate(stamps):            # five ticks arrive before one (late) poll
        fill(buffer, 1, seq.positions[k], [0, 0, 0, 1], stamp)
    out = tracker.update(buffer, stamps[-1] + 1000)
    assert [f.stamp_ns for f in out.frames] == stamps        # exact stamps, oldest first
    assert out.frame is out.frames[-1] and [c.state for c in out.changes] == [TRACKED]
    for k, frame in enumerate(out.frames):
        assert frame.valid.all()
        np.testing.assert_allclose(frame.positions, seq.positions[k], rtol=0, atol=1e-9)
    assert tracker.update(buffer, stamps[-1] + 2000).frames == []     # polled again: nothing
    # without a tick log the same poll sees the newest tick only (the defect of a late poll)
    plain = Source(tf2_ros.Buffer(debug=False), logged=False)
    for k, stamp in enumerate(stamps):
        fill(plain, 1, seq.positions[k], [0, 0, 0, 1], stamp)
    assert len(_tracker().update(plain, stamps[-1] + 1000).frames) == 1


def test_irregular_polls_give_each_tick_exactly_once():
    seq = walking_in_place(1)
    buffer = new_buffer()
    tracker = _tracker(settle_time=0.01)
    rng = np.random.default_rng(3)
    seen, k = [], 0
    for _ in range(40):
        for _ in range(int(rng.integers(0, 4))):  # 0-3 ticks between two polls
            fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0 + k * TICK)
            k += 1
        seen += [f.stamp_ns for f in tracker.update(buffer, T0 + k * TICK).frames]
    assert seen == [T0 + i * TICK for i in range(k)]


def test_a_tick_followed_by_a_newer_one_is_complete_the_newest_waits():
    seq = walking_in_place(3)
    buffer = new_buffer()
    tracker = _tracker(settle_time=0.05)
    lower = [OPENNI15.index(j) for j in ("left_hip", "right_hip", "left_knee", "right_knee",
                                         "left_foot", "right_foot")]
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0, skip=lower)          # upper body only
    fill(buffer, 1, seq.positions[1], [0, 0, 0, 1], T0 + TICK)
    fill(buffer, 1, seq.positions[2], [0, 0, 0, 1], T0 + 2 * TICK, skip=lower)
    out = tracker.update(buffer, T0 + 2 * TICK + 1000)
    # tick 0 is published at once, its legs invalid (not interpolated from tick 1); tick 2 is
    # the newest and half there: it waits settle_time from its first sight
    assert [f.stamp_ns for f in out.frames] == [T0, T0 + TICK]
    assert out.frames[0].valid.sum() == 15 - len(lower) and not out.frames[0].valid[lower].any()
    assert np.all(out.frames[0].positions[lower] == 0) and out.frames[1].valid.all()
    assert tracker.update(buffer, T0 + 2 * TICK + NS_PER_S // 50).frames == []
    late = tracker.update(buffer, T0 + 2 * TICK + NS_PER_S // 10).frames
    assert [f.stamp_ns for f in late] == [T0 + 2 * TICK] and late[0].valid.sum() == 9


def test_ticks_group_joints_stamped_apart_and_ticks_without_torso_are_dropped():
    # openni_tracker stamps each joint separately, microseconds apart
    per_joint = [[(T0 + j * 1000, (1.0, 0, 0), (0, 0, 0, 1)), (T0 + TICK + j * 1000, (2.0, 0, 0),
                   (0, 0, 0, 1))] for j in range(15)]
    per_joint[4] = per_joint[4][1:]                # joint 4 absent from the first tick
    ticks = group_ticks(per_joint, NS_PER_S // 100)
    assert len(ticks) == 2 and ticks[0][4] is None and ticks[1][4].translation[0] == 2.0
    assert [s.stamp_ns for s in ticks[1]] == [T0 + TICK + j * 1000 for j in range(15)]
    seq = walking_in_place(1)
    buffer = new_buffer()
    tracker = _tracker(settle_time=0.0)
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0 + TICK, skip=(TORSO,))
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0 + 2 * TICK)
    out = tracker.update(buffer, T0 + 2 * TICK + 1000)
    assert [f.stamp_ns for f in out.frames] == [T0, T0 + 2 * TICK]
    assert len(out.warnings) == 1 and "torso of user 1 missing" in out.warnings[0]


def test_after_time_goes_back_the_new_timeline_comes_out_from_its_first_tick():
    seq = walking_in_place(1)
    buffer = new_buffer()
    tracker = _tracker()
    late = T0 + 100 * NS_PER_S
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], late)
    assert len(tracker.update(buffer, late + 1000).frames) == 1
    buffer.buffer.clear()                          # what the listener does on a new timeline
    buffer.tick_log.clear()
    for k in range(3):
        fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0 + k * TICK)
    out = tracker.update(buffer, T0 + 2 * TICK + 1000)
    assert [f.stamp_ns for f in out.frames] == [T0 + k * TICK for k in range(3)]


def test_tick_log_keeps_newer_transforms_per_frame_bounded():
    log = TickLog(3, accept=TfSkeletonReader().is_joint_frame)
    for k in (0, 1, 1, 0, 2, 3):                   # a repeat and an older stamp are ignored
        log.add(SENSOR, "torso_1", T0 + k * TICK, (k, 0, 0), (0, 0, 0, 1))
    log.add(SENSOR, "base_link", T0, (0, 0, 0), (0, 0, 0, 1))       # not a joint frame
    assert [t[0] for t in log.ticks(SENSOR, "torso_1")] == [T0 + k * TICK for k in (1, 2, 3)]
    assert [t[0] for t in log.ticks("/" + SENSOR, "torso_1", T0 + TICK)] == [T0 + 2 * TICK, T0 + 3 * TICK]
    assert log.ticks(SENSOR, "base_link") == [] and log.ticks("odom", "torso_1") == []
    log.clear()
    assert log.ticks(SENSOR, "torso_1") == []
    with pytest.raises(ValueError):
        TickLog(0)


def test_a_newly_followed_user_starts_lost_timeout_after_the_last_tick():
    near = walking_in_place(1, distance=1.5)
    far = walking_in_place(1, distance=3.0)
    buffer = new_buffer()
    tracker = _tracker(lost_timeout=0.3)
    for k in range(3):
        fill(buffer, 1, near.positions[0], [0, 0, 0, 1], T0 + k * TICK)
        fill(buffer, 2, far.positions[0], [0, 0, 0, 1], T0 + k * TICK)
        assert [f.user_id for f in tracker.update(buffer, T0 + k * TICK + 1).frames] == [1]
    for k in range(3, 20):                         # user 1 left after tick 2; one late poll
        fill(buffer, 2, far.positions[0], [0, 0, 0, 1], T0 + k * TICK)
    out = tracker.update(buffer, T0 + 19 * TICK + 1)
    assert [(c.state, c.user_id) for c in out.changes] == [(LOST, 1), (TRACKED, 2)]
    stamps = [f.stamp_ns for f in out.frames]
    # user 2's ticks from over lost_timeout after user 1's last one, in order (not its backlog)
    assert stamps == [T0 + k * TICK for k in range(20) if T0 + k * TICK > T0 + 2 * TICK + 0.3 * NS_PER_S]
    assert {f.user_id for f in out.frames} == {2} and len(stamps) == 8


def _replay_tail(buffer, tracker, seq, late):
    """The followed user's last three ticks of a bag loop ending at ``late``."""
    for k in range(3):
        fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], late + k * TICK)
        tracker.update(buffer, late + k * TICK + 1000)
    assert tracker.state == TRACKED
    return late + 2 * TICK


def test_a_clock_back_before_the_new_loops_first_tick_is_a_jump_not_a_loss():
    # rosbag play --loop: /clock and the new loop's first /tf come on two topics, in either
    # order. Clock first: the buffer holds only the old loop (future to the new clock; the
    # listener clears it), and the poll after that finds nothing yet
    seq = walking_in_place(1)
    buffer = new_buffer()
    tracker = _tracker(lost_timeout=0.3, settle_time=0.0)
    end = _replay_tail(buffer, tracker, seq, T0 + 11 * NS_PER_S)
    jump = tracker.update(buffer, T0 + 1000)
    assert jump.clear_source and not jump.changes and not jump.frames
    buffer.buffer.clear()
    buffer.tick_log.clear()
    empty = tracker.update(buffer, T0 + 10_000_000)   # 10 ms later, the tick not there yet
    assert not empty.changes and tracker.state == TRACKED
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    first = tracker.update(buffer, T0 + 12_000_000)
    assert not first.changes and [f.stamp_ns for f in first.frames] == [T0]
    assert first.frames[0].stamp_ns < end                # the consumers' stream goes back
    # and a new timeline that never shows the user loses it lost_timeout after the jump
    again = _replay_tail(buffer, tracker, seq, T0 + 5 * NS_PER_S)
    tracker.update(buffer, T0 + 1000)
    buffer.buffer.clear()
    buffer.tick_log.clear()
    assert not tracker.update(buffer, T0 + int(0.29 * NS_PER_S)).changes
    lost = tracker.update(buffer, T0 + int(0.31 * NS_PER_S))
    assert [c.state for c in lost.changes] == [LOST] and again > T0


def test_the_new_loops_first_tick_before_its_clock_is_a_jump_not_a_loss():
    # /tf first: the listener restarted the buffer on the old stamps; the clock still says
    # the old loop's end when the tracker polls, then goes back
    seq = walking_in_place(1)
    buffer = new_buffer()
    tracker = _tracker(lost_timeout=0.3, settle_time=0.0)
    end = _replay_tail(buffer, tracker, seq, T0 + 11 * NS_PER_S)
    buffer.buffer.clear()
    buffer.tick_log.clear()
    fill(buffer, 1, seq.positions[0], [0, 0, 0, 1], T0)
    before = tracker.update(buffer, end + 1000)
    assert not before.changes and not before.frames and tracker.state == TRACKED
    after = tracker.update(buffer, T0 + 1000)
    assert not after.changes and [f.stamp_ns for f in after.frames] == [T0]


class _Subscription:
    def __init__(self, *args, **kwargs):
        pass

    def unregister(self):
        pass


def _tf_message(uid, positions, stamp_ns):
    from tf2_msgs.msg import TFMessage
    msg = TFMessage(transforms=[_msg(f"{name}_{uid}", stamp_ns, positions[j], [0, 0, 0, 1])
                                for j, name in enumerate(OPENNI15.joint_names)])
    msg._connection_header = {"callerid": "/rosbag"}
    return msg


def test_a_clear_asked_at_a_poll_spares_a_tick_that_came_since(monkeypatch):
    # tf_listener's poll finds the old loop's frames (future to the new clock) and asks for
    # a clear; the new loop's first message comes in before the clear: it must survive
    import rospy
    from assisted_living.ros.tf import TfListener
    clock = [ros_time(T0 + 11 * NS_PER_S)]
    monkeypatch.setattr(rospy, "Subscriber", _Subscription)        # no master in unit tests
    buffer_class = tf2_ros.Buffer
    monkeypatch.setattr(tf2_ros, "Buffer", lambda cache_time: buffer_class(cache_time, debug=False))
    monkeypatch.setattr(rospy.Time, "now", staticmethod(lambda: clock[0]))
    cfg = ListenerConfig()
    tracker = cfg.make_tracker()
    log = cfg.make_tick_log(tracker.reader)
    tf = TfListener(10.0, restart_on_old_stamps=True, tick_log=log)
    source = TfJointSource(tf.buffer, log)
    seq = walking_in_place(1)
    late = T0 + 11 * NS_PER_S
    for k in range(3):
        tf.listener.callback(_tf_message(1, seq.positions[0], late + k * TICK))
        clock[0] = ros_time(late + k * TICK + 1000)
        assert len(tracker.update(source, late + k * TICK + 1000).frames) == 1
    clock[0] = ros_time(T0 + 1000)                      # the clock goes back first
    received = tf.received
    update = tracker.update(source, T0 + 1000)
    assert update.clear_source
    tf.listener.callback(_tf_message(1, seq.positions[0], T0))   # the new loop's first tick
    assert not tf.clear(received)
    out = tracker.update(source, T0 + 10_000_000)
    assert not out.changes and [f.stamp_ns for f in out.frames] == [T0]
    # with nothing new since the poll, the clear happens
    received = tf.received
    assert tf.clear(received) and source.latest(SENSOR, "torso_1") is None


def test_each_kind_of_warning_is_throttled_on_its_own():
    """Seen in replay_loop: a stall's warning, 0.1 s after a frames-from-the-future one from
    the same log call, was throttled away with it."""
    from assisted_living.tracking import WarningThrottle
    throttle = WarningThrottle(5.0)
    future = "user 1's frames are stamped 0.30 s after the clock (the tracker's clock is off): dropped"
    stall = "polled 0.80 s after the previous poll (this process stalled): user 1 is not lost for 0.30 s"
    assert throttle.due(future, 100.0)
    assert throttle.due(stall, 100.1)                          # another kind: logged
    assert not throttle.due(future.replace("0.30", "0.41"), 101.0)   # the same kind, other figures
    assert not throttle.due(stall, 104.0)
    assert throttle.due(stall, 105.2)                          # the period is over
    assert throttle.due(future, 50.0)                          # the clock went back: logged again
