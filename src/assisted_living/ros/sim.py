"""The simulated home's ground truth: sim.home.HomeState <-> assisted_living/HomeSimState."""
from geometry_msgs.msg import Point

from assisted_living.msg import HomeSimState

from ..sim.home import HomeState


def home_state_to_msg(state: HomeState, frame_id: str, stamp) -> HomeSimState:
    msg = HomeSimState()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.scenario = state.scenario
    msg.scenario_time, msg.scenario_duration = state.scenario_time, state.scenario_duration
    msg.started, msg.finished = state.started, state.finished
    msg.ground_truth = state.ground_truth
    msg.user_id = state.user_id
    msg.torso = Point(*state.torso)
    msg.in_view, msg.tracked = state.in_view, state.tracked
    msg.kinect_pose_known = state.kinect is not None
    if state.kinect is not None:
        msg.kinect_x, msg.kinect_y, msg.kinect_z, msg.kinect_yaw = state.kinect
        msg.person_depth, msg.person_bearing = state.person_depth, state.person_bearing
    return msg


def home_state_from_msg(msg: HomeSimState) -> HomeState:
    kinect = ((msg.kinect_x, msg.kinect_y, msg.kinect_z, msg.kinect_yaw)
              if msg.kinect_pose_known else None)
    return HomeState(msg.scenario, msg.scenario_time, msg.scenario_duration, msg.started,
                     msg.finished, msg.ground_truth, int(msg.user_id),
                     (msg.torso.x, msg.torso.y, msg.torso.z), msg.in_view, msg.tracked, kinect,
                     msg.person_depth, msg.person_bearing)
