# tf_listener parameters (docs/skeleton-stream.md). Loaded into ~ by the launch files.
sensor_frame: openni_depth_frame   # openni_tracker's ~camera_frame_id: parent of the joint frames
joint_frames: {}                   # rename tracker frames, e.g. {left_foot: left_ankle}; default: joint names
frame_prefix: ""                   # a tf prefix before every joint frame name
sides: as_published                # as_published: tracker's left_* is the person's left; swapped: it is the right
tracker_rate: 30.0                 # Hz, openni_tracker's rate
poll_rate: 100.0                   # Hz, how often the buffer is read (every tick is published once, in order)
lost_timeout: 0.3                  # s: a user whose frames are older than this is lost (the one person-lost rule: other nodes act on tracking_state)
joint_sync_tolerance: 0.01         # s: joints of one tick are within this of the torso's stamp
settle_time: 0.01                  # s: how long a half-arrived tick may wait for its other joints
pinned_user_id: 0                  # follow only this openni_tracker user id (0: the policy)
tick_history: 1.0                  # s of ticks logged per joint frame: a poll later than this loses the oldest
state_period: 1.0                  # s: tracking_state is also re-sent this often
publish_markers: true              # skeleton_markers for rviz (only built when subscribed)
warning_period: 5.0                # s: each kind of warning (its figures aside) is logged at most once in this time
