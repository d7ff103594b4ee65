# End-to-end rostest (test/fall_false_then_real.test): a fall the person recovers from
# (answered "no" twice, seen up), then, about 10 s after the first "no", a real fall: it must
# still be asked.
name: e2e_false_then_real_fall
description: stand, walk, fall backward, get up, stand, fall forward, lie
seed: 7
subject: {seed: 905, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 3.6, y: 0.3, yaw_deg: 180.0}
noise: calibrated
segments:
  - {activity: standing still, duration: 4.0}
  - {activity: walking, duration: 4.0, waypoints: [[2.8, -0.5], [3.1, 0.2]]}
  - {activity: falling down, duration: 5.0, direction: backward}
  - {activity: standing still, duration: 4.0}
  - {activity: falling down, duration: 12.0, direction: forward}
