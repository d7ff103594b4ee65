# End-to-end rostest (test/fall_no_gets_up.test): a fall the person recovers from: they lie
# a few seconds, get up, stand and walk away. Answered "no" twice, they are seen up.
name: e2e_fall_gets_up
description: stand, walk, fall forward, lie, get up, stand, walk
seed: 7
subject: {seed: 905, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 3.6, y: 0.3, yaw_deg: 180.0}
noise: calibrated
segments:
  - {activity: standing still, duration: 4.0}
  - {activity: walking, duration: 4.0, waypoints: [[2.8, -0.5], [3.1, 0.2]]}
  - {activity: falling down, duration: 6.0, direction: forward}
  - {activity: standing still, duration: 8.0}
  - {activity: walking, duration: 6.0, waypoints: [[3.4, 0.6], [3.0, -0.4]]}
