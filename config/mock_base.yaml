# Parameters of nodes/mock_move_base, the stand-in for move_base and the robot base
# (docs/navigation.md). Load with
#   <rosparam file="$(find assisted_living)/config/mock_base.yaml" command="load" ns="mock_move_base"/>
rate: 30.0                    # Hz of the simulation, odom and tf
odom_frame: odom              # goals are transformed into it (tf); bounds are in it
base_frame: base_link
publish_tf: true              # odom -> base_link (REP 105)
transform_timeout: 0.5        # s to wait for a goal frame -> odom transform
initial_pose: {x: 0.0, y: 0.0, yaw: 0.0}
bounds: {x_min: -5.0, x_max: 5.0, y_min: -5.0, y_max: 5.0}   # goals outside are aborted; remove for none
limits:                       # the simulated base (Nomad Scout-like)
  max_linear_speed: 0.6       # m/s
  max_reverse_speed: 0.2      # m/s (the follower never reverses)
  max_angular_speed: 1.5      # rad/s
  max_linear_accel: 1.0       # m/s^2
  max_angular_accel: 3.0      # rad/s^2
controller:                   # rotate-then-go goal following
  xy_goal_tolerance: 0.1      # m
  yaw_goal_tolerance: 0.1     # rad
  heading_tolerance: 0.3      # rad: larger heading errors are fixed by turning in place
  linear_gain: 1.0            # 1/s
  angular_gain: 2.5           # 1/s
  goal_timeout: 60.0          # s, then the goal is aborted
  cmd_vel_timeout: 0.5        # s without cmd_vel (no goal active): stop
