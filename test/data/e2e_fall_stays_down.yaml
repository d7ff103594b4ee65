# End-to-end rostests (test/fall_answer_no.test, fall_no_stays_down.test): stand, walk, fall,
# then lie on the floor until help is called, whatever the person answered.
name: e2e_fall_stays_down
description: stand, walk, fall forward, lie for 40 s
seed: 7
subject: {seed: 905, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
# 3.6 m away, as e2e_fall.yaml: the fallen person stays in the Kinect's view.
person: {x: 3.6, y: 0.3, yaw_deg: 180.0}
noise: calibrated
segments:
  - {activity: standing still, duration: 4.0}
  - {activity: walking, duration: 4.0, waypoints: [[2.8, -0.5], [3.1, 0.2]]}
  - {activity: falling down, duration: 40.0, direction: forward}
