# A day-in-the-life stream ending in a fall: walk -> stand -> sit -> work on the
# computer -> stand -> walk -> fall forward -> lie on the floor with small movements.
# The Kinect is on the robot at the room origin, looking along +x, 1.1 m high, tilted 6 deg
# down; room coordinates in metres, angles in degrees. Run:
#   assisted-living synthesize scenario config/scenarios/daily_fall.yaml --out /tmp/daily_fall.alseq
name: daily_fall
description: walk, stand, sit, work on the computer, stand, walk, fall forward, lie
seed: 4
subject: {seed: 900, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 3.8, y: 0.9, yaw_deg: 200.0}
noise: calibrated
segments:
  - {activity: walking, duration: 6.0, waypoints: [[2.6, 0.2], [3.0, -0.8]]}
  - {activity: standing still, duration: 4.0}
  - {activity: sitting down, duration: 5.0}
  - {activity: working on computer, duration: 12.0, posture: seated}
  - {activity: standing still, duration: 4.0}
  - {activity: walking, duration: 5.0, waypoints: [[3.4, 0.4], [2.8, 0.6]]}
  - {activity: falling down, duration: 8.0, direction: forward}
