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
