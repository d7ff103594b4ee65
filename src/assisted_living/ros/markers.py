"""rviz markers (visualization_msgs/MarkerArray): a skeleton, and the simulated home.

Skeleton: joints as spheres, bones as lines, the user id as text. Only valid joints are
drawn, and a bone only when both its ends are valid, so a missing joint never shows at the
sensor origin.
"""
from typing import Tuple

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..navigation import quaternion_from_yaw
from ..skeleton import OPENNI15, get_joint_model
from ..tracking import SkeletonFrame
from .time import duration, to_time

JOINT_COLOR = (0.1, 0.9, 0.2, 1.0)
BONE_COLOR = (0.95, 0.75, 0.1, 1.0)
TEXT_COLOR = (1.0, 1.0, 1.0, 1.0)
JOINTS_ID, BONES_ID, LABEL_ID = 0, 1, 2
LATEST = to_time(0)    # with frame_locked: drawn at the newest transform


def marker(ns: str, marker_id: int, marker_type: int, frame_id: str, stamp,
           color: Tuple[float, float, float, float], scale=(1.0, 1.0, 1.0)) -> Marker:
    m = Marker()
    m.header.frame_id, m.header.stamp = frame_id, stamp
    m.ns, m.id, m.type, m.action = ns, marker_id, marker_type, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = scale
    m.color = ColorRGBA(*color)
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
    stamp = to_time(frame.stamp_ns)

    def base(marker_id, marker_type, color, scale):
        m = marker(ns, marker_id, marker_type, frame.frame_id, stamp, color, scale)
        m.lifetime = duration(lifetime)
        m.frame_locked = False
        return m

    joints = base(JOINTS_ID, Marker.SPHERE_LIST, JOINT_COLOR, (joint_diameter,) * 3)
    joints.points = [points[i] for i in np.flatnonzero(ok)]
    bones = base(BONES_ID, Marker.LINE_LIST, BONE_COLOR, (bone_width, 0.0, 0.0))
    for a, b in model.bone_indices():
        if ok[a] and ok[b]:
            bones.points += [points[a], points[b]]

    out = MarkerArray()
    out.markers = [joints, bones]
    head = model.index("head") if "head" in model.joint_names else None
    if show_label and head is not None and ok[head]:
        label = base(LABEL_ID, Marker.TEXT_VIEW_FACING, TEXT_COLOR, (0.0, 0.0, 0.15))
        label.pose.position = Point(points[head].x, points[head].y, points[head].z + 0.25)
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


def home_markers(room, boxes, kinect, tick, map_frame: str, sensor_frame: str, stamp,
                 robot_frame: str = "base_link") -> MarkerArray:
    """The simulated home in ``map_frame``: the room's walls, the furniture ``boxes``, the
    person of ``tick`` (sim.home.HomeTick) with their true activity, the Kinect's view
    (``kinect``: sim.home.KinectSpec, green while the person is in it) and the robot."""
    out = MarkerArray()
    walls = marker("room", 0, Marker.LINE_STRIP, map_frame, stamp, (0.8, 0.8, 0.8, 1.0), (0.05, 0, 0))
    walls.points = [Point(x, y, 0.0) for x, y in ((room.x_min, room.y_min), (room.x_max, room.y_min),
                                                  (room.x_max, room.y_max), (room.x_min, room.y_max),
                                                  (room.x_min, room.y_min))]
    out.markers.append(walls)
    for k, box in enumerate(boxes):
        m = marker("furniture", k, Marker.CUBE, map_frame, stamp, (0.55, 0.4, 0.25, 0.8),
                   (box.size[0], box.size[1], box.height - box.bottom))
        m.pose.position = Point(box.center[0], box.center[1], (box.height + box.bottom) / 2)
        q = m.pose.orientation
        q.x, q.y, q.z, q.w = quaternion_from_yaw(box.yaw)
        out.markers.append(m)
    color = (0.2, 0.5, 1.0, 1.0) if tick.tracked else (0.6, 0.6, 0.6, 1.0)
    bones = marker("person", 0, Marker.LINE_LIST, map_frame, stamp, color, (0.04, 0, 0))
    points = [Point(*map(float, p)) for p in tick.joints_world]
    for a, b in OPENNI15.bone_indices():
        bones.points += [points[a], points[b]]
    out.markers.append(bones)
    head = tick.joints_world[OPENNI15.index("head")]
    label = marker("person", 1, Marker.TEXT_VIEW_FACING, map_frame, stamp, (1.0, 1.0, 1.0, 1.0),
                   (0, 0, 0.2))
    label.pose.position = Point(float(head[0]), float(head[1]), float(head[2]) + 0.3)
    label.text = f"{tick.label} ({'tracked' if tick.tracked else 'not seen'})"
    out.markers.append(label)
    fov = marker("kinect_view", 0, Marker.LINE_LIST, sensor_frame, LATEST,
                 (0.1, 0.9, 0.2, 0.8) if tick.in_view else (0.9, 0.3, 0.1, 0.8), (0.02, 0, 0))
    fov.frame_locked = True
    near, far = kinect.corners(kinect.min_range), kinect.corners(kinect.max_range)
    for ring in (near, far):
        for i in range(4):
            fov.points += [Point(*ring[i]), Point(*ring[(i + 1) % 4])]
    for corner in far:
        fov.points += [Point(0.0, 0.0, 0.0), Point(*corner)]
    out.markers.append(fov)
    robot = marker("robot", 0, Marker.CYLINDER, robot_frame, LATEST, (0.3, 0.3, 0.35, 0.9),
                   (0.45, 0.45, 0.3))
    robot.pose.position.z = 0.15
    robot.frame_locked = True
    out.markers.append(robot)
    return out
