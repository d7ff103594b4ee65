"""tf2 for the nodes: a buffer and its listener with the lookups they make, the tracker's
tf source, and the fake tracker's broadcast. Lookups that fail raise LookupError (with
tf2's reason), so callers need no tf2 import."""
import re
from typing import List, NamedTuple, Optional, Sequence as SequenceType, Tuple

import numpy as np
import rospy
import tf2_geometry_msgs  # noqa: F401  (registers PointStamped/PoseStamped with Buffer.transform)
import tf2_ros
from geometry_msgs.msg import PointStamped, PoseStamped, TransformStamped

from ..navigation import Pose2D, yaw_from_quaternion
from ..tracking import quaternion_matrix
from .time import to_ns, to_time

TF_ERRORS = (tf2_ros.TransformException, LookupError)
LATEST = rospy.Time(0)


class Transform(NamedTuple):
    """A transform read from tf: its stamp (integer ns and s), translation (m) and rotation
    quaternion (x, y, z, w)."""

    stamp_ns: int
    stamp: float
    translation: Tuple[float, float, float]
    rotation: Tuple[float, float, float, float]

    def matrix(self) -> Tuple[np.ndarray, np.ndarray]:
        """(R, t): the rotation matrix and translation vector."""
        return quaternion_matrix(self.rotation), np.array(self.translation, dtype=float)

    def pose2d(self) -> Pose2D:
        x, y, _ = self.translation
        return Pose2D(x, y, yaw_from_quaternion(*self.rotation))


def transform_from_msg(msg: TransformStamped) -> Transform:
    t, r = msg.transform.translation, msg.transform.rotation
    return Transform(to_ns(msg.header.stamp), msg.header.stamp.to_sec(), (t.x, t.y, t.z),
                     (r.x, r.y, r.z, r.w))


class RestartingListener(tf2_ros.TransformListener):
    """tf2_ros's listener, which clears its buffer when ROS time moves back; but it does so
    at the first message after its clock went back, and `rosbag play --loop` sends a loop's
    first message before its /clock goes back: that message was lost (older than the cache,
    or cleared with the old loop). This one also restarts the buffer when a frame comes
    stamped more than ``restart_s`` before that frame's newest stamp (a new timeline), and
    then does not clear it again when the clock follows.

    With a ``tick_log`` (tracking.TickLog) it also logs every transform it receives there,
    and clears the log with the buffer: the tracker then reads every tick, not only the
    newest one at each poll. A message is handled whole under ``last_update_lock``
    (restart, buffer and log), and ``received`` counts the messages: a clear asked for on
    what the buffer held at a poll (:meth:`TfListener.clear` with ``received``) is skipped
    when a message came in since, so that it never erases a new timeline's first tick."""

    def __init__(self, buffer, restart_s: float = 1.0, tick_log=None):
        self.tick_log = tick_log
        self.restart_ns = int(restart_s * 1e9)
        self.newest_ns = {}          # child frame -> newest stamp received
        self.restarted_ns = None     # the first stamp of a timeline restarted by stamps
        self.received = 0            # messages handled
        super().__init__(buffer)

    def check_for_reset(self):
        pass                         # done in callback, which sees the stamps

    def callback(self, data):
        stamps = {t.child_frame_id: to_ns(t.header.stamp) for t in data.transforms}
        with self.last_update_lock:
            now = rospy.Time.now()
            back = [c for c, ns in stamps.items()
                    if c in self.newest_ns and ns < self.newest_ns[c] - self.restart_ns]
            if back:
                self.buffer.clear()
                self.clear_log()
                self.newest_ns.clear()
                self.restarted_ns = min(stamps.values())
            elif now < self.last_update:
                followed = (self.restarted_ns is not None
                            and to_ns(now) >= self.restarted_ns - self.restart_ns)
                if not followed:
                    rospy.logwarn(f"Detected jump back in time of "
                                  f"{(self.last_update - now).to_sec():f}s. Clearing TF buffer.")
                    self.buffer.clear()
                    self.clear_log()
                    self.newest_ns.clear()
                self.restarted_ns = None
            elif self.restarted_ns is not None and stamps and \
                    min(stamps.values()) > self.restarted_ns + self.restart_ns:
                self.restarted_ns = None     # the stamps moved on without a clock jump
            self.last_update = now
            for child, ns in stamps.items():
                self.newest_ns[child] = max(ns, self.newest_ns.get(child, ns))
            who = data._connection_header.get("callerid", "default_authority")
            log = self.tick_log
            for transform in data.transforms:
                self.buffer.set_transform(transform, who)
                if log is not None:
                    t, r = transform.transform.translation, transform.transform.rotation
                    log.add(transform.header.frame_id, transform.child_frame_id,
                            to_ns(transform.header.stamp), (t.x, t.y, t.z), (r.x, r.y, r.z, r.w))
            self.received += 1

    def clear_log(self):
        if self.tick_log is not None:
            self.tick_log.clear()


class TfListener:
    """A tf2 buffer of ``cache_s`` seconds, filled by a listener (tf2_ros.TransformListener,
    or with ``restart_on_old_stamps`` a :class:`RestartingListener`: for tf_listener, which
    must not lose a replayed bag's first tick; its ``tick_log`` logs every transform)."""

    def __init__(self, cache_s: float = 10.0, restart_on_old_stamps: bool = False,
                 tick_log=None):
        if tick_log is not None and not restart_on_old_stamps:
            raise ValueError("a tick_log is filled by the restarting listener only")
        self.tick_log = tick_log
        self.buffer = tf2_ros.Buffer(cache_time=rospy.Duration(cache_s))
        self.listener = (RestartingListener(self.buffer, tick_log=tick_log)
                         if restart_on_old_stamps else tf2_ros.TransformListener(self.buffer))

    def latest(self, target: str, source: str, now=None, max_age: Optional[float] = None
               ) -> Transform:
        """The newest transform from ``source`` to ``target``; with ``max_age``, not older
        than that many seconds at ROS time ``now``."""
        try:
            t = transform_from_msg(self.buffer.lookup_transform(target, source, LATEST))
        except tf2_ros.TransformException as exc:
            raise LookupError(str(exc)) from None
        if max_age is not None and now.to_sec() - t.stamp > max_age:
            raise LookupError(f"the newest {target} -> {source} transform is "
                              f"{now.to_sec() - t.stamp:.2f} s old")
        return t

    def newer(self, target: str, source: str, after_ns: Optional[int]) -> Optional[Transform]:
        """The newest transform if tf has one stamped after ``after_ns`` (None: any), else None."""
        try:
            t = self.latest(target, source)
        except LookupError:
            return None
        return t if after_ns is None or t.stamp_ns > after_ns else None

    def pose2d(self, target: str, source: str, now=None, max_age: Optional[float] = None
               ) -> Optional[Pose2D]:
        """``source``'s planar pose in ``target`` (newest transform), or None when tf has
        none, or (``max_age`` s) when it is older than that at ROS time ``now``."""
        if target == source:
            return Pose2D(0.0, 0.0, 0.0)
        try:
            return self.latest(target, source, now, max_age).pose2d()
        except LookupError:
            return None

    def point_xy(self, frame_id: str, stamp, xyz, target: str, timeout: float,
                 max_skew: Optional[float] = None) -> Tuple[float, float]:
        """(x, y) of :meth:`point_xyz`."""
        return self.point_xyz(frame_id, stamp, xyz, target, timeout, max_skew)[:2]

    def point_xyz(self, frame_id: str, stamp, xyz, target: str, timeout: float,
                  max_skew: Optional[float] = None) -> Tuple[float, float, float]:
        """(x, y, z) in ``target`` of a point of ``frame_id`` at ROS time ``stamp``, waiting up
        to ``timeout`` s for the transform at that stamp; with ``max_skew``, else the newest
        transform if it is within that many seconds of the stamp. ROS time going back during
        the wait raises LookupError (the point's stamp is of the old timeline)."""
        point = PointStamped()
        point.header.frame_id, point.header.stamp = frame_id, stamp
        point.point.x, point.point.y, point.point.z = xyz
        try:
            out = self.buffer.transform(point, target, rospy.Duration(timeout))
            return out.point.x, out.point.y, out.point.z
        except tf2_ros.TransformException as exc:
            error = str(exc)
        except rospy.ROSTimeMovedBackwardsException:   # tf2's wait sleeps in ROS time
            raise LookupError(f"ROS time jumped back while waiting for {frame_id} -> {target}"
                              ) from None
        if max_skew is None:
            raise LookupError(error)
        try:
            t = self.buffer.lookup_transform(target, frame_id, LATEST)
        except tf2_ros.TransformException as exc:
            raise LookupError(str(exc)) from None
        skew = abs((t.header.stamp - stamp).to_sec())
        if skew > max_skew:
            raise LookupError(f"newest transform is {skew:.2f} s from the measurement")
        out = tf2_geometry_msgs.do_transform_point(point, t)
        return out.point.x, out.point.y, out.point.z

    def pose2d_of(self, pose: PoseStamped, target: str, timeout: float) -> Pose2D:
        """A PoseStamped as a planar pose in ``target`` (the newest transform, waiting up to
        ``timeout`` s for one)."""
        if pose.header.frame_id.lstrip("/") != target:
            request = PoseStamped(header=pose.header, pose=pose.pose)
            request.header.stamp = LATEST
            try:
                pose = self.buffer.transform(request, target, rospy.Duration(timeout))
            except tf2_ros.TransformException as exc:
                raise LookupError(str(exc)) from None
            except rospy.ROSTimeMovedBackwardsException:   # tf2's wait sleeps in ROS time
                raise LookupError(f"ROS time jumped back while waiting for "
                                  f"{pose.header.frame_id} -> {target}") from None
        p, q = pose.pose.position, pose.pose.orientation
        return Pose2D(p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w))

    @property
    def received(self) -> Optional[int]:
        """Messages the restarting listener has handled (None for tf2_ros's listener)."""
        return getattr(self.listener, "received", None)

    def clear(self, received: Optional[int] = None) -> bool:
        """Clear the buffer and the tick log; with ``received`` (:attr:`received` when the
        caller read the buffer), only if no message has come in since (what came is newer
        than what the caller saw, e.g. a replayed bag's first tick). Whether it cleared."""
        with self.listener.last_update_lock:
            if received is not None and self.received != received:
                return False
            self.buffer.clear()
            if self.tick_log is not None:
                self.tick_log.clear()
            return True


class TfJointSource:
    """The tracker's view of a tf2 buffer (tracking.TfSkeletonReader's joint source):
    ``frame_names()`` and ``latest(parent, child)``, (stamp_ns, translation, rotation) or
    None when tf has no such transform; with a ``tick_log`` (tracking.TickLog, filled by
    :class:`RestartingListener`) also ``ticks(parent, child, after_ns)``, every transform
    received after a stamp (None without a log)."""

    def __init__(self, buffer, tick_log=None):
        self.buffer = buffer
        self.tick_log = tick_log
        self._lookup = getattr(buffer, "lookup_transform_core", None) or buffer.lookup_transform

    def frame_names(self) -> List[str]:
        getter = getattr(self.buffer, "_getFrameStrings", None)
        if getter is not None:
            return list(getter())
        text = self.buffer.all_frames_as_string()
        return re.findall(r"^Frame (\S+) exists with parent", text, flags=re.MULTILINE)

    def latest(self, parent: str, child: str):
        try:
            msg = self._lookup(parent, child, LATEST)
        except TF_ERRORS:
            return None
        t, r = msg.transform.translation, msg.transform.rotation
        return to_ns(msg.header.stamp), (t.x, t.y, t.z), (r.x, r.y, r.z, r.w)

    def ticks(self, parent: str, child: str, after_ns: Optional[int] = None):
        if self.tick_log is None:
            return None
        return self.tick_log.ticks(parent, child, after_ns)


def transforms_to_msgs(transforms: SequenceType, stamp_ns: int) -> List[TransformStamped]:
    """TransformStamped messages of the fake tracker's ``TfTransform`` s, all at ``stamp_ns``."""
    stamp = to_time(stamp_ns)
    msgs = []
    for tf in transforms:
        m = TransformStamped()
        m.header.stamp = stamp
        m.header.frame_id = tf.parent
        m.child_frame_id = tf.child
        m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = (
            float(v) for v in tf.translation)
        (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z,
         m.transform.rotation.w) = (float(v) for v in tf.rotation)
        msgs.append(m)
    return msgs
