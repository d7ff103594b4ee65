# Parameters of nodes/simple_navigation_goals (docs/navigation.md). Load with
#   <rosparam file="$(find assisted_living)/config/navigation.yaml" command="load" ns="simple_navigation_goals"/>
goal_period: 5.0              # s between random goals (thesis: every five seconds)
resume_after_lost: 10.0       # s the person must stay lost before exploring resumes (>= reaction's following lost_timeout)
goal_frame: map               # frame of the goals and bounds (map; odom without a map)
robot_frame: base_link        # goals keep min_goal_distance from it (skipped without tf)
bounds: {x_min: -2.0, x_max: 2.0, y_min: -2.0, y_max: 2.0}   # the room, in goal_frame
margin: 0.3                   # m kept from the bounds
min_goal_distance: 0.5        # m from the robot
seed: -1                      # < 0: random; >= 0: reproducible goals
use_map: false                # goals only on free cells of nav_msgs/OccupancyGrid `map`
map_clearance: 0.3            # m from occupied and unknown cells
map_free_threshold: 20        # occupancy 0..100 at or below which a cell is free
pause_while_following: true   # no exploring while follower/state is not "disabled"
move_base_action: move_base
look_around_turns: 3          # after losing a person, first turn in place this many times (a full turn in all), then wander; 0 = none
