# A short stream (12 s) for quick rostests of the fake tracker: stand, walk, stand.
name: smoke
description: stand, walk, stand
seed: 1
subject: {seed: 904, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: 0.0}
person: {x: 3.0, y: 0.0, yaw_deg: 180.0}
segments:
  - {activity: standing still, duration: 4.0}
  - {activity: walking, duration: 4.0, waypoints: [[3.2, 0.8], [2.8, -0.4]]}
  - {activity: standing still, duration: 4.0}
