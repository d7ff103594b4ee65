# fake_tracker parameters (docs/skeleton-stream.md). Times are seconds after the node starts;
# a negative stop time means never.
sequence_file: ""                  # the .alseq to replay (required; launch arg sequence_file)
rate: 30.0                         # Hz, like openni_tracker
loop: true                         # replay forever; false: the user is lost at the end
user_id: 1
tracking_start: 0.0
tracking_stop: -1.0                # stop tracking the user (simulated loss)
time_shift: 0.0                    # start this far into the sequence
second_user: false                 # also track a second person
second_user_id: 2
second_user_file: ""               # its .alseq (empty: the same sequence)
second_user_offset: [-0.6, 0.8, 0.0]  # m, added to its joints (default: nearer and to the left)
second_user_start: 1.0
second_user_stop: -1.0
second_user_time_shift: 0.0
noise_std: 0.0                     # m, Gaussian noise on every joint
nan_probability: 0.0               # chance per joint and tick of a NaN translation
seed: 0
sensor_frame: openni_depth_frame
sides: as_published                # swapped: publish the person's left joints as right_* (forks)
joint_frames: {}
frame_prefix: ""
default_user_frames: false         # also send the first user's joints without _<uid> (later master)
# Tracker faults (TrackerFaults in assisted_living/mock/fake_tracker.py), for the fault tests;
# times are tracker seconds, as above. Each list holds the start times of its fault.
flap_rate: 0.0                     # Hz of tracked <-> lost toggles (2.0: 0.5 s tracked, 0.5 s lost); 0: off
flap_start: 0.0                    # s, when the flapping starts
jump_at: []                        # s; from each, jump_frames ticks have every joint moved by jump_offset
jump_frames: 1
jump_offset: [0.0, 0.0, -2.0]      # m, sensor frame (a 2 m glitch towards the floor)
upper_body_at: []                  # s; from each, upper_body_frames ticks send only head to hands
upper_body_frames: 1
stamp_shift_at: []                 # s; from each, stamp_shift_frames ticks are stamped stamp_shift off
stamp_shift_frames: 1
stamp_shift: 0.0                   # s added to those stamps (-10: in the past, 10: in the future)
max_range: 0.0                     # m; a user whose torso is farther from the sensor is not sent; 0: no limit
