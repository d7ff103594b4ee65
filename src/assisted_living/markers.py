"""rviz markers of a skeleton: joints as spheres, bones as lines, the user id as text.

Pure conversion from :class:`assisted_living.tracking.SkeletonFrame` to a
``visualization_msgs/MarkerArray`` (no rospy). Only valid joints are drawn, and a bone only
when both its ends are valid, so a missing joint never shows at the sensor origin.
"""
from typing import Tuple

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .skeleton import get_joint_model
from .tracking import SkeletonFrame, ros_time

JOINT_COLOR = (0.1, 0.9, 0.2, 1.0)
BONE_COLOR = (0.95, 0.75, 0.1, 1.0)
TEXT_COLOR = (1.0, 1.0, 1.0, 1.0)
JOINTS_ID, BONES_ID, LABEL_ID = 0, 1, 2


def _duration(seconds: float):
    import genpy
    return genpy.Duration.from_sec(seconds)


def _base(frame: SkeletonFrame, ns: str, marker_id: int, marker_type: int, lifetime: float,
          color: Tuple[float, float, float, float]) -> Marker:
    m = Marker()
    m.header.stamp = ros_time(frame.stamp_ns)
    m.header.frame_id = frame.frame_id
    m.ns = ns
    m.id = marker_id
    m.type = marker_type
    m.action = Marker.ADD
    m.pose.orientation.w = 1.0
    m.color = ColorRGBA(*color)
    m.lifetime = _duration(lifetime)
    m.frame_locked = False
    return m


def skeleton_markers(frame: SkeletonFrame, model_name: str = "openni15", ns: str = "skeleton",
                     joint_diameter: float = 0.07, bone_width: float = 0.03,
                     lifetime: float = 0.5, show_label: bool = True) -> MarkerArray:
    """The MarkerArray of one skeleton frame, in the frame's sensor frame.

    ``lifetime`` (s) makes the skeleton vanish by itself when the stream stops.
    """
    model = get_joint_model(model_name)
    if tuple(frame.joint_names) != model.joint_names:
        raise ValueError(f"frame joints {frame.joint_names} are not {model.name}")
    ok = frame.valid & np.isfinite(frame.positions).all(axis=1)
    points = [Point(*map(float, p)) for p in frame.positions]

    joints = _base(frame, ns, JOINTS_ID, Marker.SPHERE_LIST, lifetime, JOINT_COLOR)
    joints.scale.x = joints.scale.y = joints.scale.z = joint_diameter
    joints.points = [points[i] for i in np.flatnonzero(ok)]

    bones = _base(frame, ns, BONES_ID, Marker.LINE_LIST, lifetime, BONE_COLOR)
    bones.scale.x = bone_width
    for a, b in model.bone_indices():
        if ok[a] and ok[b]:
            bones.points += [points[a], points[b]]

    out = MarkerArray()
    out.markers = [joints, bones]
    head = model.index("head") if "head" in model.joint_names else None
    if show_label and head is not None and ok[head]:
        label = _base(frame, ns, LABEL_ID, Marker.TEXT_VIEW_FACING, lifetime, TEXT_COLOR)
        label.pose.position = Point(points[head].x, points[head].y, points[head].z + 0.25)
        label.scale.z = 0.15
        label.text = f"user {frame.user_id}"
        out.markers.append(label)
    return out


def clear_markers(frame_id: str, ns: str = "skeleton") -> MarkerArray:
    """A MarkerArray that deletes every marker of ``ns`` (sent when the user is lost)."""
    m = Marker()
    m.header.frame_id = frame_id
    m.ns = ns
    m.action = Marker.DELETEALL
    out = MarkerArray()
    out.markers = [m]
    return out
