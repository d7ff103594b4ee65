# One tracked person's 15 OpenNI joints at one instant (thesis section 4.4).
# header.stamp: the tf time of the joints (the tracker's stamp, not the publish time).
# header.frame_id: the sensor frame the `positions` are in (openni_depth_frame by default;
#                  REP 103 axes: x forward, y left, z up; metres).
std_msgs/Header header

# openni_tracker user id (the <uid> of the `<joint>_<uid>` tf frames).
uint32 user_id

# Joint names, always in this fixed order (assisted_living.skeleton.OPENNI15.joint_names):
# head, neck, torso, left_shoulder, left_elbow, left_hand, right_shoulder, right_elbow,
# right_hand, left_hip, left_knee, left_foot, right_hip, right_knee, right_foot.
# "left"/"right" are the person's own sides after the tracker-convention parameter is applied.
string[] joint_names

# Joint positions in header.frame_id, metres; one per joint_names entry.
geometry_msgs/Point[] positions

# The same joints relative to the torso, in the skeleton's own frame of reference
# (the torso_<uid> tf frame: origin at the torso, axes of the tracker's torso orientation).
geometry_msgs/Point[] positions_torso

# False where the joint's transform was missing, stale or not finite; the position
# fields of an invalid joint are 0 and must be ignored.
bool[] valid
