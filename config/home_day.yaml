# The person's day in the simulated home (config/home.yaml, docs/home-sim.md): the thesis's
# day (section 4.6) as a scenario script of the motion synthesiser (format:
# docs/synthesis.md), in the home's map frame. The robot wanders until it finds the person
# at the door (they wait there, config/home.yaml's start: when_found); they walk in, work
# on the computer, talk on the phone, sit down, get up and jump (the robot warns), then say
# "follow me" and walk slowly to the far end of the room with the robot behind them; there
# they turn and walk back past the robot (it steps aside and turns back to them) to the
# other side of the room, and fall there.
#   assisted-living synthesize scenario config/home_day.yaml --out /tmp/home_day.alseq
name: home_day
description: walk in, computer, phone, sit, jump, follow me, walk away and back past the robot, fall
seed: 12
subject: {seed: 910, index: 0}
# the synthesiser's own Kinect for this script (its tracker errors are kept; the home's
# robot sees the person from wherever it is)
sensor: {x: 0.3, y: -1.0, height: 1.1, yaw_deg: 30.0, tilt_deg: -6.0}
person: {x: 4.2, y: -1.9, yaw_deg: 135.0}
segments:
  - {activity: walking, duration: 6.0, speed: 0.5, waypoints: [[2.2, 0.2]]}
  - {activity: working on computer, duration: 10.0, posture: standing}
  - {activity: talking on the phone, duration: 8.0, posture: standing}
  - {activity: sitting down, duration: 7.0}
  - {activity: standing still, duration: 4.0}
  - {activity: jumping, duration: 5.0}
  - {activity: standing still, duration: 5.0}
  - {activity: walking, duration: 14.0, speed: 0.35, waypoints: [[4.2, 1.4], [4.4, -1.0]]}
  - {activity: walking, duration: 13.0, speed: 0.35, waypoints: [[-0.3, 0.5]]}
  - {activity: standing still, duration: 3.0}
  - {activity: falling down, duration: 10.0, direction: left}
speech:
  - {segment: 6, text: "follow me", after_s: 0.5}   # the robot answers, then follows the walk
