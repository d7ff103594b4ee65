# Talking on the phone, then the two other risk situations of the thesis: jumping and
# running, then walking back and standing.
name: risk_mix
description: stand, talk on the phone, jump, run, walk, stand
seed: 21
subject: {seed: 902, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.2, yaw_deg: 0.0, tilt_deg: -3.0}
person: {x: 3.0, y: 0.0, yaw_deg: 180.0}
segments:
  - {activity: standing still, duration: 3.0}
  - {activity: talking on the phone, duration: 8.0, posture: standing, hand: left}
  - {activity: jumping, duration: 6.0}
  - {activity: running, duration: 6.0, waypoints: [[3.8, 1.2], [2.4, -0.8], [3.8, -1.0], [2.6, 0.6]]}
  - {activity: walking, duration: 5.0, waypoints: [[3.0, 0.0]]}
  - {activity: standing still, duration: 3.0}
