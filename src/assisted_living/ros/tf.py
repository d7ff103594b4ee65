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


class TfListener:
    """A tf2 buffer of ``cache_s`` seconds, filled by a listener (tf2_ros.TransformListener)."""

    def __init__(self, cache_s: float = 10.0):
        self.buffer = tf2_ros.Buffer(cache_time=rospy.Duration(cache_s))
        self.listener = tf2_ros.TransformListener(self.buffer)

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
        """(x, y) in ``target`` of a point of ``frame_id`` at ROS time ``stamp``, waiting up
        to ``timeout`` s for the transform at that stamp; with ``max_skew``, else the newest
        transform if it is within that many seconds of the stamp."""
        point = PointStamped()
        point.header.frame_id, point.header.stamp = frame_id, stamp
        point.point.x, point.point.y, point.point.z = xyz
        try:
            out = self.buffer.transform(point, target, rospy.Duration(timeout))
            return out.point.x, out.point.y
        except tf2_ros.TransformException as exc:
            error = str(exc)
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
        return out.point.x, out.point.y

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
        p, q = pose.pose.position, pose.pose.orientation
        return Pose2D(p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w))

    def clear(self) -> None:
        self.buffer.clear()


class TfJointSource:
    """The tracker's view of a tf2 buffer (tracking.TfSkeletonReader's joint source):
    ``frame_names()`` and ``latest(parent, child)``, (stamp_ns, translation, rotation) or
    None when tf has no such transform."""

    def __init__(self, buffer):
        self.buffer = buffer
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
