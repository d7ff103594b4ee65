"""rviz markers of a skeleton: valid joints only, bones only between valid joints, never NaN."""
import math

import numpy as np
import pytest
from visualization_msgs.msg import Marker

from assisted_living.ros.markers import BONES_ID, JOINTS_ID, clear_markers, skeleton_markers
from assisted_living.skeleton import OPENNI15
from assisted_living.tracking import SkeletonFrame
from skeleton_fixtures import walking_in_place


def _frame(valid=None):
    seq = walking_in_place(1)
    valid = np.ones(15, dtype=bool) if valid is None else valid
    return SkeletonFrame(user_id=4, stamp_ns=1_600_000_000_123_456_789,
                         positions=np.where(valid[:, None], seq.positions[0], 0.0),
                         positions_torso=np.where(valid[:, None], seq.positions_torso[0], 0.0),
                         valid=valid)


def _by_id(array):
    return {m.id: m for m in array.markers}


def test_all_joints_and_bones_in_the_sensor_frame():
    frame = _frame()
    markers = _by_id(skeleton_markers(frame))
    joints, bones = markers[JOINTS_ID], markers[BONES_ID]
    assert joints.type == Marker.SPHERE_LIST and bones.type == Marker.LINE_LIST
    assert joints.header.frame_id == "openni_depth_frame"
    assert joints.header.stamp.secs == 1_600_000_000 and joints.header.stamp.nsecs == 123_456_789
    got = np.array([[p.x, p.y, p.z] for p in joints.points])
    np.testing.assert_array_equal(got, frame.positions)
    assert len(bones.points) == 2 * len(OPENNI15.bones)
    head, neck = OPENNI15.index("head"), OPENNI15.index("neck")
    first = np.array([[p.x, p.y, p.z] for p in bones.points[:2]])
    np.testing.assert_array_equal(first, frame.positions[[head, neck]])
    assert "user 4" in markers[2].text and markers[2].pose.position.z > frame.positions[head, 2]


def test_invalid_joints_are_not_drawn():
    valid = np.ones(15, dtype=bool)
    valid[OPENNI15.index("left_elbow")] = False
    valid[OPENNI15.index("head")] = False
    markers = _by_id(skeleton_markers(_frame(valid)))
    assert len(markers[JOINTS_ID].points) == 13
    # 14 bones minus head-neck, shoulder-elbow, elbow-hand
    assert len(markers[BONES_ID].points) == 2 * 11
    assert 2 not in markers                          # no label without the head
    for m in markers.values():
        for p in m.points:
            assert all(math.isfinite(v) for v in (p.x, p.y, p.z))
            assert (p.x, p.y, p.z) != (0.0, 0.0, 0.0)


def test_clear_markers_deletes_all():
    array = clear_markers("openni_depth_frame")
    assert [m.action for m in array.markers] == [Marker.DELETEALL]


def test_the_simulated_home_is_drawn():
    from types import SimpleNamespace
    from assisted_living.navigation import RoomBounds
    from assisted_living.ros.markers import home_markers
    from assisted_living.ros.time import to_time
    from assisted_living.sim.home import KinectSpec, furniture_from_dicts
    boxes = furniture_from_dicts([{"kind": "table", "center": [1.0, 0.5], "size": [1.0, 0.6],
                                   "height": 0.75}])
    joints = walking_in_place(1).positions[0] + [2.0, 0.0, 0.0]
    tick = SimpleNamespace(tracked=True, in_view=True, joints_world=joints, label="walking")
    array = home_markers(RoomBounds(-1.0, 4.0, -2.0, 2.0), boxes, KinectSpec(), tick, "map",
                         "openni_depth_frame", to_time(5))
    by_ns = {}
    for m in array.markers:
        by_ns.setdefault(m.ns, []).append(m)
    assert sorted(by_ns) == ["furniture", "kinect_view", "person", "robot", "room"]
    assert len(by_ns["room"][0].points) == 5 and by_ns["room"][0].header.frame_id == "map"
    table = by_ns["furniture"][0]
    assert (table.pose.position.x, table.pose.position.z) == (1.0, pytest.approx(0.375))
    bones, label = by_ns["person"]
    assert len(bones.points) == 2 * len(OPENNI15.bones) and label.text == "walking (tracked)"
    view = by_ns["kinect_view"][0]
    assert view.header.frame_id == "openni_depth_frame" and view.frame_locked
    assert len(view.points) == 2 * (8 + 4) and view.color.g > 0.5       # green: in view
    assert by_ns["robot"][0].header.frame_id == "base_link"
    for m in array.markers:
        assert all(math.isfinite(v) for p in m.points for v in (p.x, p.y, p.z))
