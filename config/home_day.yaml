# The person's day in the simulated home (config/home.yaml, docs/home-sim.md): a scenario
# script of the motion synthesiser (format: docs/synthesis.md), in the home's map frame.
# A living-room afternoon with short walks: the robot's Kinect sees 57 degrees, so a person
# who crosses the room leaves its view unless the robot follows them; and a person who falls
# behind furniture, or towards the robot within ~1.9 m, lands outside it (docs/home-sim.md).
#   assisted-living synthesize scenario config/home_day.yaml --out /tmp/home_day.alseq
name: home_day
description: walk, work on the computer standing, sit, talk on the phone, stand up, fall sideways, lie
seed: 12
subject: {seed: 910, index: 0}
# the synthesiser's own Kinect for this script (its tracker errors are kept; the home's
# robot sees the person from wherever it is)
sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 3.4, y: 0.4, yaw_deg: 200.0}
segments:
  - {activity: walking, duration: 3.0, waypoints: [[3.0, -0.1]]}
  - {activity: working on computer, duration: 8.0, posture: standing}
  - {activity: sitting down, duration: 4.0}
  - {activity: talking on the phone, duration: 6.0, posture: seated}
  - {activity: standing still, duration: 3.0}
  - {activity: falling down, duration: 8.0, direction: left}
