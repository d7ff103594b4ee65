"""rviz markers of a skeleton: valid joints only, bones only between valid joints, never NaN."""
import math

import numpy as np
from visualization_msgs.msg import Marker

from assisted_living.markers import BONES_ID, JOINTS_ID, clear_markers, skeleton_markers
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
