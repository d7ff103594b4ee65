# End-to-end rostests (test/fall_*.test): stand, walk, fall, lie on the floor.
name: e2e_fall
description: stand, walk, fall forward, lie
seed: 7
subject: {seed: 905, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
# 3.6 m away: from 3.2 m a forward fall ends below the Kinect's field of view and the
# tracker loses the person, which is a different test (nothing to recognise).
person: {x: 3.6, y: 0.3, yaw_deg: 180.0}
noise: calibrated
segments:
  - {activity: standing still, duration: 4.0}
  - {activity: walking, duration: 4.0, waypoints: [[2.8, -0.5], [3.1, 0.2]]}
  - {activity: falling down, duration: 10.0, direction: forward}
