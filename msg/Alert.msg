# A call for help of the reaction node (thesis section 4.5), published latched on
# reaction/alert when the incident is raised, again every alert_repeat_period s until it is
# acknowledged (reaction/acknowledge), and once more with acknowledged=true.
std_msgs/Header header

# The incident, as in the journal (docs/reaction.md).
string incident_id
time incident_time          # wall clock when help was called
string activity             # the decision that started the dialogue (e.g. "falling down")
uint32 user_id
float64 confidence
string[] class_names
float64[] posteriors
string answer               # the recognised answer, "" when none came (timeout)
string reason               # e.g. "answered 'yes'", "no answer within 10 s"

uint32 repeat               # 0 for the first alert of this incident in this run, then 1, 2, ...
bool restored               # read back from the journal: the node restarted before acknowledgement
bool acknowledged
string acknowledged_by
