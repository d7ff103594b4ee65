"""Stand-ins for hardware and software Debian does not ship: openni_tracker/NiTE
(``fake_tracker``), move_base (``move_base``) and the robot base (``base_sim``).

Library side only: each mock computes what the real component would publish; the nodes in
``nodes/`` turn that into ROS messages (through ``assisted_living.ros``). The demo's simulated
home is in ``assisted_living.sim``.
"""
