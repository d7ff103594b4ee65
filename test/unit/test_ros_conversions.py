"""assisted_living.ros: messages <-> the library's objects, and the tf lookups of the nodes."""
import math
from dataclasses import astuple

import numpy as np
import pytest
import tf2_ros
from geometry_msgs.msg import PoseStamped, TransformStamped

from assisted_living.decision import Decision
from assisted_living.navigation import FreeCells, Pose2D, yaw_from_quaternion
from assisted_living.ros import activity, navigation, sim, skeleton, time as ros_time
from assisted_living.ros.tf import TfListener
from assisted_living.sim.home import HomeState
from assisted_living.tracking import NS_PER_S

CLASSES = ["walking", "falling down", "jumping"]
T0 = 1_700_000_000 * NS_PER_S + 123_456_789


def test_times_are_exact_nanoseconds():
    stamp = ros_time.to_time(T0)
    assert (stamp.secs, stamp.nsecs) == (1_700_000_000, 123_456_789)
    assert ros_time.to_ns(stamp) == T0
    assert ros_time.duration(0.5).to_sec() == 0.5


def test_decision_message_round_trip():
    d = Decision("falling down", np.array([0.1, 0.8, 0.1]), 10.0, 11.5, 45, True, 0.8)
    msg = activity.decision_to_msg(d, CLASSES, {"falling down", "jumping"}, "openni_depth_frame",
                                   3, ros_time.from_sec(12.0))
    assert (msg.label, msg.user_id, msg.is_risk, msg.early, msg.frame_count) == ("falling down", 3, True, True, 45)
    assert msg.confidence == pytest.approx(0.8) and msg.header.stamp.to_sec() == 12.0
    back, classes = activity.decision_from_msg(msg)
    assert classes == tuple(CLASSES) and (back.label, back.window_start, back.window_end) == ("falling down", 10.0, 11.5)
    assert back.early and back.frame_count == 45 and np.allclose(back.posterior, d.posterior)


def test_the_posterior_of_a_frame_is_its_own_message():
    from assisted_living.msg import ActivityPosterior, Skeleton
    header = Skeleton().header
    header.stamp, header.frame_id = ros_time.to_time(T0), "openni_depth_frame"
    msg = activity.posterior_to_msg(np.array([0.2, 0.1, 0.7]), CLASSES, {"jumping"}, header, 5)
    assert isinstance(msg, ActivityPosterior) and msg.header.stamp == header.stamp
    assert (msg.label, msg.is_risk, msg.user_id) == ("jumping", True, 5)
    assert msg.confidence == pytest.approx(0.7)
    assert activity.posterior_from_msg(msg) == (tuple(CLASSES), (0.2, 0.1, 0.7))


def test_torso_of_a_skeleton_message():
    from assisted_living.msg import Skeleton
    from geometry_msgs.msg import Point
    msg = Skeleton(joint_names=["head", "torso"], positions=[Point(0, 0, 2), Point(2.0, 0.1, 1.0)],
                   valid=[True, True])
    assert skeleton.torso_from_msg(msg) == (2.0, 0.1, 1.0)
    msg.valid = [True, False]
    with pytest.raises(ValueError, match="invalid"):
        skeleton.torso_from_msg(msg)
    msg.valid, msg.positions[1] = [True, True], Point(math.nan, 0.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        skeleton.torso_from_msg(msg)
    with pytest.raises(ValueError, match="without a torso"):
        skeleton.torso_from_msg(Skeleton(joint_names=["head"], positions=[Point()], valid=[True]))


def test_poses_goals_odometry_and_maps():
    pose = Pose2D(1.0, -2.0, 0.5)
    goal = navigation.move_base_goal(pose, "map", ros_time.from_sec(3.0))
    target = goal.target_pose
    assert target.header.frame_id == "map" and (target.pose.position.x, target.pose.position.y) == (1.0, -2.0)
    q = target.pose.orientation
    assert yaw_from_quaternion(q.x, q.y, q.z, q.w) == pytest.approx(0.5)
    assert navigation.goal_problem(target) is None
    target.pose.orientation.w = 2.0
    assert "unit quaternion" in navigation.goal_problem(target)
    assert "frame_id" in navigation.goal_problem(navigation.pose_stamped(pose, "", ros_time.from_sec(0)))
    odom = navigation.odometry(pose, 0.3, -0.1, "odom", "base_link", ros_time.from_sec(4.0))
    assert navigation.odometry_speeds(odom) == (0.3, -0.1) and odom.pose.covariance[0] == 1e-4
    t = navigation.odometry_transform(odom)
    assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
    assert (t.transform.translation.x, t.transform.rotation.z) == (1.0, q.z)
    cells = np.zeros((4, 6), dtype=np.int8)
    cells[:, 0] = 100
    grid = navigation.occupancy_grid_msg(cells, (-1.0, -2.0), 0.5, "map", ros_time.from_sec(0))
    assert (grid.info.width, grid.info.height) == (6, 4) and len(grid.data) == 24
    free = navigation.free_cells_from_msg(grid, 20, 0.0)
    assert isinstance(free, FreeCells) and len(free) == 20     # all but the first column
    assert free.centres[:, 0].min() == pytest.approx(-1.0 + 1.5 * 0.5)
    assert navigation.goal_status_name(3) == "reached" and navigation.goal_status_name(42) == "status 42"


def test_home_state_message_round_trip():
    state = HomeState("day", 3.0, 60.0, True, False, "walking", 1, (2.0, 1.0, 1.1), True, True,
                      (0.5, 0.0, 1.1, 0.2), 2.5, -0.1)
    msg = sim.home_state_to_msg(state, "odom", ros_time.from_sec(5.0))
    assert msg.kinect_pose_known and msg.header.frame_id == "odom" and msg.torso.x == 2.0
    assert sim.home_state_from_msg(msg) == state
    blind = HomeState("day", 0.0, 60.0, False, False, "standing still", 1, (2.0, 1.0, 1.1), False,
                      False)
    assert sim.home_state_from_msg(sim.home_state_to_msg(blind, "odom", ros_time.from_sec(0))) == blind


def _transform(parent, child, stamp_s, xyz, yaw=0.0):
    t = TransformStamped()
    t.header.frame_id, t.child_frame_id = parent, child
    t.header.stamp = ros_time.from_sec(stamp_s)
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = xyz
    t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return t


@pytest.fixture
def tf():
    """A TfListener without a ROS master: its buffer filled by hand."""
    listener = TfListener.__new__(TfListener)
    listener.buffer = tf2_ros.Buffer(debug=False)
    listener.buffer.set_transform(_transform("odom", "base_link", 10.0, (1.0, 2.0, 0.0), math.pi / 2), "t")
    return listener


def test_lookups_poses_points_and_ages(tf):
    now = ros_time.from_sec(10.2)
    assert astuple(tf.pose2d("odom", "base_link")) == pytest.approx((1.0, 2.0, math.pi / 2))
    assert tf.pose2d("odom", "base_link", now, max_age=0.5) is not None
    assert tf.pose2d("odom", "base_link", now, max_age=0.1) is None       # too old
    assert tf.pose2d("odom", "odom") == Pose2D(0.0, 0.0, 0.0)
    assert tf.pose2d("map", "base_link") is None
    with pytest.raises(LookupError, match="0.20 s old"):
        tf.latest("odom", "base_link", now, 0.1)
    assert tf.newer("odom", "base_link", None).stamp_ns == 10 * NS_PER_S
    assert tf.newer("odom", "base_link", 10 * NS_PER_S) is None
    # a point of base_link at the transform's stamp, and (max_skew) near it
    x, y = tf.point_xy("base_link", ros_time.from_sec(10.0), (1.0, 0.0, 0.0), "odom", 0.0)
    assert (x, y) == pytest.approx((1.0, 3.0))
    with pytest.raises(LookupError):
        tf.point_xy("base_link", ros_time.from_sec(10.05), (1.0, 0.0, 0.0), "odom", 0.0)
    assert tf.point_xy("base_link", ros_time.from_sec(10.05), (1.0, 0.0, 0.0), "odom", 0.0,
                       max_skew=0.1) == pytest.approx((1.0, 3.0))
    with pytest.raises(LookupError, match="from the measurement"):
        tf.point_xy("base_link", ros_time.from_sec(10.5), (1.0, 0.0, 0.0), "odom", 0.0, max_skew=0.1)
    goal = navigation.pose_stamped(Pose2D(1.0, 0.0, 0.0), "base_link", ros_time.from_sec(10.0))
    assert astuple(tf.pose2d_of(goal, "odom", 0.0)) == pytest.approx((1.0, 3.0, math.pi / 2))
    assert tf.pose2d_of(goal, "base_link", 0.0) == Pose2D(1.0, 0.0, 0.0)
    R, t = tf.latest("odom", "base_link").matrix()
    assert np.allclose(R @ [1.0, 0.0, 0.0] + t, [1.0, 3.0, 0.0])
    assert isinstance(goal, PoseStamped)


def test_a_publish_racing_the_shutdown_ends_quietly_and_other_failures_are_raised(monkeypatch):
    import rospy
    from assisted_living.ros.time import quiet_at_shutdown

    def closed():
        raise rospy.ROSException("publish() to a closed topic")

    def other():
        raise rospy.ROSException("something else")
    assert quiet_at_shutdown(closed)() is None          # the topic is gone: nothing to do
    monkeypatch.setattr(rospy.core, "is_shutdown", lambda: True)
    assert quiet_at_shutdown(other)() is None
    monkeypatch.setattr(rospy.core, "is_shutdown", lambda: False)
    with pytest.raises(rospy.ROSException):
        quiet_at_shutdown(other)()
    assert quiet_at_shutdown(lambda x: x + 1)(1) == 2
