# The simulated home (docs/home-sim.md), loaded by launch/home_sim.launch into the launch's
# namespace: the home_sim section is nodes/home_sim's ~ parameters; the other sections
# override the mock base's and the exploration's defaults with this home's room and start.
# World coordinates are the map frame (= odom in the simulation), metres, REP 103.
home_sim:
  room: &room {x_min: -1.5, x_max: 5.0, y_min: -2.5, y_max: 2.5}   # the living room's walls
  furniture:                   # besides the scenario's own (seat, desk, sofa): drawn, in the map, hide the person
    - {kind: sofa, center: [-1.05, -1.2], size: [2.0, 0.9], yaw_deg: 90.0, height: 0.85}
    - {kind: bookshelf, center: [1.5, 2.3], size: [1.0, 0.35], height: 1.8}
    - {kind: dining table, center: [0.8, -1.7], size: [1.2, 0.8], height: 0.75, bottom: 0.7}
  person:
    scenario_file: config/home_day.yaml   # a synthesiser scenario script, relative to the package; launch arg scenario
    placement: {x: 0.0, y: 0.0, yaw_deg: 0.0}   # the scenario's room frame in the map
    seed: -1                   # < 0: the script's seed
    start: when_found          # when_found: the person waits at the first frame until the robot finds them; at_start
    lead_in_s: 3.0             # s of standing still before the script (the person notices the robot)
    user_id: 1                 # openni_tracker user id
  kinect:
    fov_h_deg: 57.0
    fov_v_deg: 43.0
    min_range: 0.8             # m of depth
    max_range: 4.5
    acquire_delay: 0.3         # s in view before the tracker picks the person up (NiTE)
  answers:
    question: "Do you need help?"   # the robot's question the person answers
    replies: ["yes"]           # to the 1st, 2nd, ... question after a fall (the last repeats); "" = silence
    replies_when_fine: ["no"]  # to a question when the person did not fall (a false alarm)
    delay: 1.0                 # s after the robot stopped speaking
    when_found: ""             # said when the robot has found the person ("" = nothing; e.g. "follow me")
    when_found_delay: 1.0      # s after the tracker picked the person up
    when_found_again_after: 4.0  # s lost before it is said again
    when_found_until: "OK, I will follow you."   # repeated while tracked until the robot says this
    when_found_retry: 5.0      # s between repeats
    when_found_retries: 2      # repeats at most
    voice: en-us               # espeak-ng
    speed: 150                 # words per minute
    input: audio               # audio: streamed on the recogniser's audio topic (a microphone); wav: recognizer/decode_wav
  world_frame: odom            # the simulation's ground truth: the mock base's (perfect) odometry
  map_frame: map               # markers and the map
  sensor_frame: openni_depth_frame
  rate: 30.0                   # Hz, the tracker's
  state_rate: 10.0             # Hz of home_sim/state
  marker_rate: 5.0             # Hz of home_sim/markers
  max_pose_age: 0.5            # s; an older Kinect pose (tf) means the person is not seen
  publish_map: true            # the room and furniture as nav_msgs/OccupancyGrid on `map` (latched)
  map_resolution: 0.05         # m per cell
  output_dir: ""               # the person's WAVs; "" = $ROS_HOME/home_sim
  sides: as_published          # tracker left/right convention (as fake_tracker)

mock_move_base:
  initial_pose: {x: 0.0, y: 1.6, yaw: 3.1416}   # the robot starts facing away from the person
  bounds: *room

simple_navigation_goals:
  bounds: *room
  use_map: true                # goals on free cells of home_sim's map, clear of the furniture
  seed: 3                      # reproducible goals
