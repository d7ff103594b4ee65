# A short day for test/home_sim.test (config/home.yaml adds its 6 s standing lead-in): the
# person stands where config/home_day.yaml starts, then falls backward and lies on the floor.
name: home_sim_test
description: stand, fall backward, lie
seed: 5
subject: {seed: 910, index: 0}
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 3.4, y: 0.4, yaw_deg: 220.0}
segments:
  - {activity: standing still, duration: 3.0}
  - {activity: falling down, duration: 7.0, direction: backward}
