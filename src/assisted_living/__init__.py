"""assisted_living: activity recognition and reactions for an assistive robot.

The pure library (no rospy): skeleton models, the sequence format, features, the DBMM,
datasets, the motion synthesiser, the Kalman follower maths and the reaction policy.
The rospy nodes in ``nodes/`` are thin glue over it.
"""
__version__ = "0.1.0"
