"""Planar poses (navigation.Pose2D) <-> geometry_msgs, move_base and nav_msgs messages."""
import math
from typing import Optional

from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PointStamped, PoseStamped, TransformStamped, Twist
from move_base_msgs.msg import MoveBaseGoal
from nav_msgs.msg import OccupancyGrid, Odometry

from ..navigation import FreeCells, Pose2D, quaternion_from_yaw, yaw_from_quaternion

GOAL_STATUS_NAMES = {GoalStatus.SUCCEEDED: "reached", GoalStatus.PREEMPTED: "preempted",
                     GoalStatus.ABORTED: "aborted", GoalStatus.REJECTED: "rejected",
                     GoalStatus.RECALLED: "recalled"}
GOAL_FAILED = (GoalStatus.ABORTED, GoalStatus.REJECTED)


def _set_pose(msg_pose, pose: Pose2D) -> None:
    msg_pose.position.x, msg_pose.position.y = pose.x, pose.y
    o = msg_pose.orientation
    o.x, o.y, o.z, o.w = quaternion_from_yaw(pose.yaw)


def pose_stamped(pose: Pose2D, frame_id: str, stamp) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id, msg.header.stamp = frame_id, stamp
    _set_pose(msg.pose, pose)
    return msg


def move_base_goal(pose: Pose2D, frame_id: str, stamp) -> MoveBaseGoal:
    msg = MoveBaseGoal()
    msg.target_pose = pose_stamped(pose, frame_id, stamp)
    return msg


def goal_problem(target: PoseStamped) -> Optional[str]:
    """Why a goal pose cannot be used (no frame, not a unit quaternion), or None."""
    q = target.pose.orientation
    norm = math.sqrt(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2)
    if not math.isfinite(norm) or abs(norm - 1.0) > 1e-2:
        return f"the goal's orientation is not a unit quaternion (norm {norm:.3f})"
    if not target.header.frame_id:
        return "the goal has no header.frame_id"
    return None


def goal_status_name(status: int) -> str:
    return GOAL_STATUS_NAMES.get(status, f"status {status}")


def twist(linear: float, angular: float) -> Twist:
    msg = Twist()
    msg.linear.x, msg.angular.z = linear, angular
    return msg


def point_stamped(x: float, y: float, frame_id: str, stamp) -> PointStamped:
    msg = PointStamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.point.x, msg.point.y = x, y
    return msg


def odometry(pose: Pose2D, linear: float, angular: float, frame_id: str, child_frame_id: str,
             stamp) -> Odometry:
    """Odometry of a simulated base: perfect, so small diagonal covariances (x, y, yaw;
    z, roll and pitch unused)."""
    msg = Odometry()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.child_frame_id = child_frame_id
    _set_pose(msg.pose.pose, pose)
    msg.twist.twist.linear.x = linear
    msg.twist.twist.angular.z = angular
    for i, value in ((0, 1e-4), (7, 1e-4), (14, 1e6), (21, 1e6), (28, 1e6), (35, 1e-4)):
        msg.pose.covariance[i] = value
        msg.twist.covariance[i] = value
    return msg


def odometry_transform(odom: Odometry) -> TransformStamped:
    """The odom -> base transform of an Odometry message (REP 105)."""
    t = TransformStamped()
    t.header = odom.header
    t.child_frame_id = odom.child_frame_id
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    t.transform.translation.x, t.transform.translation.y = p.x, p.y
    r = t.transform.rotation
    r.x, r.y, r.z, r.w = q.x, q.y, q.z, q.w
    return t


def odometry_speeds(msg: Odometry):
    """(forward m/s, turn rad/s) of an Odometry message."""
    return msg.twist.twist.linear.x, msg.twist.twist.angular.z


def free_cells_from_msg(msg: OccupancyGrid, free_threshold: int, clearance: float) -> FreeCells:
    info = msg.info
    q = info.origin.orientation
    return FreeCells(msg.data, info.width, info.height, info.resolution,
                     Pose2D(info.origin.position.x, info.origin.position.y,
                            yaw_from_quaternion(q.x, q.y, q.z, q.w)),
                     free_threshold, clearance)


def occupancy_grid_msg(cells, origin_xy, resolution: float, frame_id: str, stamp) -> OccupancyGrid:
    """An OccupancyGrid of ``cells`` (rows x columns of 0..100 / -1), cell (0, 0)'s corner at
    ``origin_xy``, axes those of ``frame_id``."""
    msg = OccupancyGrid()
    msg.header.frame_id, msg.header.stamp = frame_id, stamp
    msg.info.resolution = resolution
    msg.info.height, msg.info.width = cells.shape
    msg.info.origin.position.x, msg.info.origin.position.y = origin_xy
    msg.info.origin.orientation.w = 1.0
    msg.data = cells.reshape(-1).tolist()
    return msg
