# The 5-minute soak of test/soak_short.test (docs/home-sim.md, "The soak"), written by
# assisted_living.sim.soak.daily_life(LifeSpec(duration=300, seed=1, falls=2, runs=1, jumps=1,
# min_fall_gap_s=60)); test/unit/test_soak.py checks it is that output. Do not edit by hand.
name: soak_300s_seed1
description: 300 s of daily life, 2 falls, 1 runs, 1 jumps at seeded random times
  (assisted_living.sim.soak)
seed: 1
subject:
  seed: 910
  index: 0
sensor:
  x: -1.0
  y: 0.0
  height: 1.1
  yaw_deg: 0.0
  tilt_deg: -6.0
person:
  x: 2.0
  y: 0.0
  yaw_deg: 180.0
area:
  x: -1.0
  y: 0.0
  yaw_deg: 0.0
  r_min: 2.2
  r_max: 4.2
  half_angle_deg: 22.0
segments:
- activity: walking
  duration: 8.9
  speed: 0.45
- activity: working on computer
  duration: 18.8
  posture: standing
- activity: walking
  duration: 11.5
  speed: 0.44
- activity: sitting down
  duration: 16.5
- activity: running
  duration: 4.8
- activity: standing still
  duration: 9.1
- activity: talking on the phone
  duration: 23.4
  posture: standing
- activity: sitting down
  duration: 22.7
- activity: walking
  duration: 11.9
  speed: 0.55
- activity: standing still
  duration: 17.0
- activity: jumping
  duration: 5.1
- activity: standing still
  duration: 9.1
- activity: talking on the phone
  duration: 22.2
  posture: standing
- activity: falling down
  duration: 20.5
  direction: forward
- activity: standing still
  duration: 6.1
- activity: working on computer
  duration: 23.1
  posture: standing
- activity: standing still
  duration: 19.9
- activity: falling down
  duration: 21.9
  direction: backward
- activity: standing still
  duration: 8.2
- activity: sitting down
  duration: 10.7
- activity: walking
  duration: 11.2
  speed: 0.49
