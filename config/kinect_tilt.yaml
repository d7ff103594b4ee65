# kinect_tilt parameters (assisted_living.kinect_tilt; docs/navigation.md, "Keeping a fallen
# person in view"). Degrees above the horizon, as kinect_aux (-6: 6 degrees down).
default_deg: -6.0          # the tilt kept while nothing calls for another
min_deg: -27.0             # the lowest it looks (the Kinect for Windows SDK's limit; the motor's is -31)
max_deg: 27.0
vertical_fov_deg: 43.0     # the depth camera's vertical field of view
horizontal_fov_deg: 57.0   # ... and its horizontal one
max_range_m: 4.5           # m: the farthest the tracker sees a person
descent_drop_m: 0.15       # lost with the torso this far below its top of the last descent_within_s ...
descent_within_s: 1.0      # ... s, or below low_torso_m: look down at where they were
low_torso_m: 0.45          # m above the floor: a lower torso is lying or sitting on the floor (seated on a chair it is 0.5 m or more)
front_half_angle_deg: 18.5 # or lost nearer than a lying torso is in view, this close to the optical axis (the 57 deg view's half less 10: not walked out sideways) ...
close_drop_m: 0.05         # ... or with the torso this far down (close up a fall leaves the view early: seen at 0.12 m in the simulated home)
search_deg: -15.0          # no one tracked for search_after_s: the tilt of the search (a standing torso in view at any distance, a lying one from 1.4 m; -6: from 1.8 m)
search_after_s: 2.0        # s; shorter losses (the tracker flapping) do not move the motor
close_search_s: 16.0       # s: lost sideways nearer than search_deg shows a lying torso (1.4 m), the search first looks down at that distance (simple_navigation_goals' prediction and turn in place take ~16 s)
hold_s: 5.0                # s the spot where the person was lost is in view on end from one place, no one found (the tilt takes ~1.5 s, NiTE's pick-up ~0.3-1 s), then back to default_deg
hold_max_s: 30.0           # s after the loss at most (the robot going to look at the spot from elsewhere takes ~10 s)
hold_place_m: 0.3          # the Kinect moved this far: a new viewpoint, whose hold_s counts afresh
follow_step_deg: 3.0       # lost, the angle follows the spot's distance as the robot moves, in steps of at least this
up_s: 2.0                  # s the person must be seen up (torso above low_torso_m) before looking back up
min_interval_s: 1.0        # s between two commands at least (the motor is not made for constant use)
settle_s: 5.0              # s for the motor to reach a command; not there by then, it is sent again
fixed_frame: odom          # a floor-level frame fixed in the world (REP 105): the torso's height and the spot are in it
tilt_frame: kinect_base    # the Kinect's base (the mount, level); the tilt turns sensor_frame about its y axis
sensor_frame: openni_depth_frame
rate: 10.0                 # Hz of the policy
