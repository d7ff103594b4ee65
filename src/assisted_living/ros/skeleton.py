"""assisted_living/Skeleton and TrackingState <-> the library's SkeletonFrame / TrackingStatus."""
import math
from typing import Tuple

import numpy as np
from geometry_msgs.msg import Point

from assisted_living.msg import Skeleton, TrackingState

from ..skeleton import OPENNI15
from ..tracking import DEFAULT_SENSOR_FRAME, LOST, TRACKED, SkeletonFrame, TrackingStatus
from .time import to_ns, to_time


def skeleton_to_msg(frame: SkeletonFrame) -> Skeleton:
    """A Skeleton message; never NaN (invalid joints are 0)."""
    msg = Skeleton()
    msg.header.stamp = to_time(frame.stamp_ns)
    msg.header.frame_id = frame.frame_id
    msg.user_id = int(frame.user_id)
    msg.joint_names = list(frame.joint_names)
    valid = (np.asarray(frame.valid, dtype=bool) & np.isfinite(frame.positions).all(axis=1)
             & np.isfinite(frame.positions_torso).all(axis=1))
    sensor = np.where(valid[:, None], frame.positions, 0.0)
    torso = np.where(valid[:, None], frame.positions_torso, 0.0)
    msg.positions = [Point(*map(float, p)) for p in sensor]
    msg.positions_torso = [Point(*map(float, p)) for p in torso]
    msg.valid = [bool(v) for v in valid]
    return msg


def skeleton_from_msg(msg: Skeleton) -> SkeletonFrame:
    """The SkeletonFrame of a Skeleton message, joints reordered to OPENNI15; a joint is
    valid when the message says so and both its positions are finite (invalid ones are 0)."""
    names = tuple(msg.joint_names)
    if sorted(names) != sorted(OPENNI15.joint_names) or len(msg.positions) != len(names) \
            or len(msg.positions_torso) != len(names) or len(msg.valid) != len(names):
        raise ValueError(f"Skeleton message with joints {names} does not hold the 15 OpenNI joints")
    order = [names.index(j) for j in OPENNI15.joint_names]
    sensor = np.array([[p.x, p.y, p.z] for p in msg.positions], dtype=float)[order]
    torso = np.array([[p.x, p.y, p.z] for p in msg.positions_torso], dtype=float)[order]
    valid = np.array([bool(v) for v in msg.valid])[order]
    valid &= np.isfinite(sensor).all(axis=1) & np.isfinite(torso).all(axis=1)
    return SkeletonFrame(user_id=int(msg.user_id), stamp_ns=to_ns(msg.header.stamp),
                         positions=np.where(valid[:, None], sensor, 0.0),
                         positions_torso=np.where(valid[:, None], torso, 0.0), valid=valid,
                         frame_id=msg.header.frame_id or DEFAULT_SENSOR_FRAME)


def torso_from_msg(msg: Skeleton) -> Tuple[float, float, float]:
    """The torso joint in header.frame_id. ValueError when the message has no torso joint or
    it is invalid or not finite."""
    try:
        i = list(msg.joint_names).index("torso")
        point, valid = msg.positions[i], msg.valid[i]
    except (ValueError, IndexError):
        raise ValueError("skeleton message without a torso joint") from None
    xyz = (point.x, point.y, point.z)
    if not valid or not all(math.isfinite(v) for v in xyz):
        raise ValueError("invalid or NaN torso ignored")
    return xyz


def status_to_msg(status: TrackingStatus) -> TrackingState:
    msg = TrackingState()
    msg.header.stamp = to_time(status.stamp_ns)
    msg.state = TrackingState.TRACKED if status.state == TRACKED else TrackingState.LOST
    msg.user_id = int(status.user_id)
    msg.visible_user_ids = [int(u) for u in status.visible_user_ids]
    msg.reason = status.reason
    return msg


def status_from_msg(msg: TrackingState) -> TrackingStatus:
    return TrackingStatus(TRACKED if msg.state == TrackingState.TRACKED else LOST,
                          int(msg.user_id), tuple(int(u) for u in msg.visible_user_ids),
                          msg.reason, to_ns(msg.header.stamp))
