# End-to-end rostest (test/running_warning.test): stand, then run about.
name: e2e_running
description: stand, run
seed: 8
subject: {seed: 906, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -3.0}
person: {x: 3.2, y: 0.0, yaw_deg: 180.0}
noise: calibrated
segments:
  - {activity: standing still, duration: 3.0}
  - {activity: running, duration: 14.0, waypoints: [[3.8, 1.2], [2.4, -0.8], [3.8, -1.0], [2.6, 0.6], [3.6, 1.0], [2.5, -0.6]]}
