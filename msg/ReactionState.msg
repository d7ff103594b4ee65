# The reaction node's state in the decision tree of thesis figure 4.6 (docs/reaction.md),
# published latched on reaction/state at every change and periodically.
std_msgs/Header header

string MONITORING=monitoring
string WARNING=warning
string ASKING=asking
string WAITING_FOR_ANSWER=waiting_for_answer
string CALLING_FOR_HELP=calling_for_help
string FOLLOWING=following

string state
string previous_state
string reason               # why the state last changed
string activity             # the last activity decision acted on ("" if none yet)
float64 time_in_state       # s
float64 time_left           # s until the running timeout (answer, speech, person lost); -1 if none
bool listening              # the recogniser is wanted on
uint32 following_user       # the user followed (following only; else 0)
string[] open_incident_ids  # incidents not yet acknowledged
