"""Stand-ins for what Debian does not ship (openni_tracker/NiTE, move_base, sound_play).

Library side only: each mock computes what the real component would publish; the nodes in
``nodes/`` turn that into ROS messages.
"""
