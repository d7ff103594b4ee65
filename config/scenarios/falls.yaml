# Three falls in one stream, each followed by getting up: backward, sideways (left) and
# forward after walking. Fall onsets are in the sequence's 'events' metadata.
name: falls
description: walk, fall backward, get up, walk, fall left, get up, walk, fall forward
seed: 31
subject: {seed: 903, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -8.0}
person: {x: 3.6, y: 0.5, yaw_deg: 190.0}
segments:
  - {activity: walking, duration: 4.0, waypoints: [[3.0, -0.2]]}
  - {activity: standing still, duration: 1.5}
  - {activity: falling down, duration: 6.0, direction: backward}
  - {activity: walking, duration: 4.0, waypoints: [[3.4, 0.5]]}
  - {activity: falling down, duration: 6.0, direction: left, descent_s: 0.7}
  - {activity: walking, duration: 4.0, waypoints: [[3.0, -0.5]]}
  - {activity: falling down, duration: 7.0, direction: forward, descent_s: 1.3}
