# The simulated home's ground truth (nodes/home_sim, docs/home-sim.md), at ~state_rate.
# header.stamp: the tick's time; header.frame_id: the world frame of `torso` and `kinect_*`
# (odom: the mock base's odometry is the simulation's ground truth; map = odom in the sim).
std_msgs/Header header

string scenario             # the scenario's name
float64 scenario_time       # s into the scenario (0 until it starts)
float64 scenario_duration   # s until its last frame (held afterwards)
bool started                # the scenario clock runs (from the start, or since the person was found)
bool finished               # the last frame has been reached
string ground_truth         # the person's true activity now (the scenario frame's label)

uint32 user_id              # the openni_tracker user id of the simulated person
geometry_msgs/Point torso   # the person's true (noise-free) torso
bool in_view                # the torso and a third of the joints are in the Kinect's view, line of sight clear
bool tracked                # the simulated tracker broadcasts the person's frames now

bool kinect_pose_known      # the Kinect's pose came from tf (false: nothing can be seen)
float64 kinect_x            # the Kinect's origin and heading (rad), when known
float64 kinect_y
float64 kinect_z
float64 kinect_yaw
float64 person_depth        # the true torso in the Kinect's frame: depth along the optical axis (m)
float64 person_bearing      # and bearing (rad, left positive), when the pose is known
