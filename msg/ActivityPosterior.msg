# classifica's DBMM posterior after one skeleton frame (thesis section 4.4), published on
# activity_posterior for every frame. Not a decision: decisions are Activity, on `activity`.
# header.stamp: the skeleton frame's stamp; header.frame_id: its sensor frame.
std_msgs/Header header

# The tracked user the skeleton frame is of.
uint32 user_id

# Every class of the model, in the model's order, and its posterior (sums to 1).
string[] class_names
float64[] posteriors

# The most probable class (the argmax of `posteriors`), its posterior, and whether it is a
# risk situation of the model (falling down, running, jumping).
string label
float64 confidence
bool is_risk
