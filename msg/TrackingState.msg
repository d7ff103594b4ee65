# Tracking state of the person the skeleton stream follows, published by tf_listener
# on every change and at 1 Hz, so downstream nodes can reset their buffers.
std_msgs/Header header

uint8 LOST=0       # no user is tracked: no Skeleton messages are published
uint8 TRACKED=1    # user_id is tracked and its Skeleton messages are flowing
uint8 state

# The user the stream follows (TRACKED) or the one last followed (LOST; 0 if none yet).
uint32 user_id

# Every user id whose frames are currently fresh, the followed one included.
uint32[] visible_user_ids

# Why the state last changed, for logs (e.g. "frames older than 0.30 s", "new user 2").
string reason
