# Parameters of nodes/follower_kalman (docs/navigation.md). Load with
#   <rosparam file="$(find assisted_living)/config/follower.yaml" command="load" ns="follower_kalman"/>
# --- the node
input: skeleton               # skeleton: the assisted_living/Skeleton topic (preferred); tf: openni_tracker's torso_<uid> frame
output: cmd_vel               # cmd_vel: Twist only; move_base: approach goals to move_base while following (turns and step aside stay on cmd_vel)
fixed_frame: odom             # world-fixed frame the Kalman filter runs in (REP 105)
base_frame: base_link
torso_frame_prefix: torso_    # input tf: the torso frame is <prefix><uid>
user_id: 0                    # 0: the user of tracking_state; > 0: follow only this user
rate: 20.0                    # Hz of the control loop (cmd_vel while enabled)
tf_timeout: 0.05              # s to wait for the transform at a measurement's stamp
max_tf_skew: 0.1              # s; otherwise the newest transform is used if it is this close
max_pose_age: 0.5             # s; an older odom -> base_link transform means robot pose unknown: hold
state_period: 1.0             # s between repeats of follower/state
enabled: false                # start enabled (normally the reaction node calls follower/enable)
move_base_action: move_base
goal_update_distance: 0.3     # m (output move_base) the goal must move before it is re-sent
goal_update_period: 1.0       # s (output move_base) between goal updates at most
# --- the control law (assisted_living.follower.FollowerParams)
follow_distance: 2.5          # m kept to the person (thesis)
distance_tolerance: 0.1       # m dead band beyond follow_distance
angle_tolerance: 0.2          # rad orientation margin (thesis +-0.2)
collision_distance: 1.0       # m: person predicted this close -> step aside (thesis)
prediction_horizon: 1.0       # s ahead (thesis)
linear_gain: 0.8              # 1/s
angular_gain: 1.5             # 1/s
velocity_feedforward: true    # add the person's speed along the robot's heading
turn_before_drive_angle: 0.8  # rad: beyond this bearing turn in place first
max_linear_speed: 0.5         # m/s
max_angular_speed: 1.5        # rad/s
max_linear_accel: 0.5         # m/s^2
max_angular_accel: 3.0        # rad/s^2
measurement_timeout: 0.5      # s: newest torso older than this = stale: zero velocity
measurement_std: 0.05         # m, torso noise (Kalman R)
acceleration_std: 0.5         # m/s^2, person's white acceleration (Kalman Q)
max_gap: 1.0                  # s: a longer gap between torsos restarts the filter
max_velocity_std: 0.3         # m/s: velocity used (prediction, feed-forward) once this certain
step_aside_angle: 1.2         # rad turned away from the person
step_aside_distance: 0.6      # m driven forward after the turn
step_aside_linear_speed: 0.4  # m/s
step_aside_angular_speed: 1.5 # rad/s (also the turn back to the person's predicted position)
step_aside_max_drop: 0.1      # m: a torso come down more than this in prediction_horizon is falling, not walking past: no step aside (a simulated walker's came down at most 0.073 m in 1 s)
watch: true                   # not following: turn in place to keep the tracked person in view
