# test/fall_behind_furniture.test: the person stands just beyond an armchair (the test's
# furniture, 0.8 m high: the standing torso is seen over it) and falls forward, away from
# the robot, to the floor behind it, where the armchair hides them from where the robot is.
name: fall_behind_the_armchair
description: stands beyond an armchair and falls forward behind it
seed: 7
subject: {seed: 910, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 3.2, y: 0.9, yaw_deg: 0.0}
segments:
  - {activity: standing still, duration: 3.0}
  - {activity: falling down, duration: 30.0, direction: forward}
