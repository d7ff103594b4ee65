# Parameters of nodes/simple_navigation_goals (docs/navigation.md). Load with
#   <rosparam file="$(find assisted_living)/config/navigation.yaml" command="load" ns="simple_navigation_goals"/>
goal_period: 5.0              # s between random goals (thesis: every five seconds)
first_goal_after: 0.0         # s from start (with use_map: from the map) to the first random goal
goal_frame: map               # frame of the goals and bounds (map; odom without a map)
robot_frame: base_link        # goals keep min_goal_distance from it (skipped without tf)
bounds: {x_min: -2.0, x_max: 2.0, y_min: -2.0, y_max: 2.0}   # the room, in goal_frame
margin: 0.3                   # m kept from the bounds
min_goal_distance: 0.5        # m from the robot
seed: -1                      # < 0: random; >= 0: reproducible goals
use_map: false                # goals only on free cells of nav_msgs/OccupancyGrid `map`
map_clearance: 0.3            # m from occupied and unknown cells
map_free_threshold: 20        # occupancy 0..100 at or below which a cell is free
move_base_action: move_base
search:                       # once the person is lost (tracking_state LOST), in this order:
  order: [spot, back_off, predicted, look_around, explore]   # look at where they went down from elsewhere, back off from a person lost too close, face the follower's 1 s prediction, turn around, explore
  start_after: 0.5            # s lost before the search starts (a tracker flap is not a loss)
  turn_timeout: 2.0           # s each search turn has (turning, then NiTE's pick-up) before the next one
  look_around_turns: 7        # look_around: this many turns in place, 51 deg each (< the Kinect's 57 deg: no blind sector)
  prediction_max_age: 2.0     # s (> 0): an older follower/predicted_person at the loss is not used
  looking_down_max: 3.0       # s at most the search waits while the Kinect looks down at where the person was lost (kinect_tilt/looking_down; the tilt ~1.5 s, NiTE's pick-up ~1 s)
  spot_views: 2               # spot: this many viewpoints of the spot where they went down (kinect_tilt/spot), in turn ...
  spot_min_m: 1.5             # ... this far from the spot at least (the Kinect, looking down, sees a lying torso from 0.8 m) ...
  spot_max_m: 2.5             # ... and at most, with the map's line of sight to it ...
  spot_apart_deg: 60.0        # ... each this far round the spot from where it was already looked at from (furniture hides a person on the floor from some sides)
  spot_look_s: 3.0            # s each viewpoint is looked from once reached (the tilt follows the distance, NiTE picks up)
  spot_timeout: 20.0          # s at most per viewpoint, from its goal
  back_off_within_m: 1.2      # back_off: the person lost (the follower's prediction) nearer than this to the robot (the Kinect sees no depth nearer than 0.8 m; at 1.2 m its view cuts off a standing person's head and feet) ...
  back_off_min_m: 2.0         # ... go to a place this far at least from the midpoint of the robot and the prediction (the whole of a standing person in view from 2 m) ...
  back_off_max_m: 2.8         # ... and at most, facing it, and look from it as from a spot's viewpoint (spot_look_s, spot_timeout)
