"""The ROS boundary: every message type the package uses, and every conversion between
messages and the library's plain objects (the library is to this package what smach is to
smach_ros).

* ``time``: ROS time <-> integer nanoseconds and seconds;
* ``skeleton``: Skeleton and TrackingState <-> tracking.SkeletonFrame / TrackingStatus;
* ``activity``: Activity (decisions) and ActivityPosterior (every frame's posterior);
* ``navigation``: Pose2D <-> PoseStamped / MoveBaseGoal / Odometry, maps, Twist;
* ``tf``: tf2 lookups for the nodes, and the tracker's tf source and broadcasts;
* ``markers``: rviz markers of a skeleton and of the simulated home;
* ``reaction``: Activity -> reaction.ActivityEvent, incidents and status -> Alert, ReactionState;
* ``sim``: the simulated home's state message.
* ``startup``: a node's exit on a bad configuration, one line naming the file and the key.

Only this package imports message modules; the rest of ``assisted_living`` stays free of
ROS (test/unit/test_ros_boundary.py). Import the submodule you need: this file loads none.
"""
