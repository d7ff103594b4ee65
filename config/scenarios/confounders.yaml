# Movements that must NOT be called falls, with walking in between: bending to pick
# something up, squatting, sitting down fast, kneeling, tying a shoe, lying down on a sofa.
name: confounders
description: fall confounders - bend, squat, sit down fast, kneel, tie a shoe, lie on a sofa
seed: 11
subject: {seed: 901, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.0, yaw_deg: 0.0, tilt_deg: -4.0}
person: {x: 3.0, y: -0.5, yaw_deg: 160.0}
segments:
  - {activity: walking, duration: 4.0, waypoints: [[2.6, 0.3]]}
  - {activity: bending, duration: 4.0}
  - {activity: walking, duration: 4.0, waypoints: [[3.3, 0.0]]}
  - {activity: squatting, duration: 6.0}
  - {activity: sitting down fast, duration: 5.0}
  - {activity: standing still, duration: 3.0}
  - {activity: kneeling, duration: 6.0}
  - {activity: tying a shoe, duration: 8.0}
  - {activity: walking, duration: 4.0, waypoints: [[3.4, 0.6]]}
  - {activity: lying down, duration: 10.0, furniture: sofa}
