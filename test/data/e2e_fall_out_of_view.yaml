# End-to-end rostest (test/fall_out_of_view.test): a forward fall 2.8 m from the Kinect,
# which ends below its field of view, so the tracker loses the person mid-fall and
# classifica must decide at the loss (StreamingRecognizer.lost).
name: e2e_fall_out_of_view
description: stand, walk, fall forward out of the Kinect's view
seed: 7
subject: {seed: 905, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 2.8, y: 0.3, yaw_deg: 180.0}
noise: calibrated
segments:
  - {activity: standing still, duration: 4.0}
  - {activity: walking, duration: 4.0, waypoints: [[2.0, -0.5], [2.3, 0.2]]}
  - {activity: falling down, duration: 10.0, direction: forward}
