# A short day for test/home_day.test (config/home.yaml adds its 3 s standing lead-in; the
# test starts the robot at (-1.2, 0.8) facing +x): the person says "follow me", walks
# slowly away to the far wall, turns and walks back past the robot (it steps aside, turns
# back and finds them again), walks on to the other side of the room, turns round, and
# falls backward, away from the robot.
name: home_day_test
description: follow me, walk away, walk back past the robot, walk on, fall
seed: 8
subject: {seed: 911, index: 0}
sensor: {x: -1.2, y: 0.8, height: 1.1, yaw_deg: 0.0, tilt_deg: -6.0}
person: {x: 1.3, y: 0.8, yaw_deg: 0.0}
segments:
  - {activity: standing still, duration: 12.0}
  - {activity: walking, duration: 9.0, speed: 0.35, waypoints: [[4.5, 1.0]]}
  - {activity: walking, duration: 14.0, speed: 0.35, waypoints: [[4.4, 0.3], [-0.4, 0.1]]}
  - {activity: standing still, duration: 8.0}
  - {activity: falling down, duration: 14.0, direction: backward}   # lies through the dialogue
speech:
  - {segment: 0, text: "follow me", after_s: 0.5}
