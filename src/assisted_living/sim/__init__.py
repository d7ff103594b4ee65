"""The demo's simulated home, without ROS: the room, the person and the Kinect (``home``),
the person's voice (``voice``), and the run judged (``run_report``: what the demo monitor
saw, its checks and its report). The hardware stand-ins and test doubles are in ``mock``."""
