"""The simulated home's /clock (rosgraph_msgs/Clock) from a :class:`assisted_living.sim.clock.SimClock`."""
import threading
import time

import rospy
from rosgraph_msgs.msg import Clock

from ..sim.clock import SimClock
from .time import quiet_at_shutdown


def start_sim_clock(cfg, wait_s: float = 10.0) -> SimClock:
    """Publish /clock from a daemon thread every ``1 / cfg.publish_rate`` wall seconds, ROS
    time ``cfg.factor`` times as fast as the wall clock (from ``cfg.start``, or the wall
    clock's time now); returns once this node's own ROS time has moved (at most ``wait_s``
    wall seconds), so its first tick is not stamped 0."""
    pub = rospy.Publisher("/clock", Clock, queue_size=1)
    clock = SimClock(cfg.factor, cfg.start or time.time())
    clock.begin(time.monotonic())
    period = 1.0 / cfg.publish_rate

    @quiet_at_shutdown
    def publish():
        while not rospy.core.is_shutdown():
            pub.publish(Clock(clock=rospy.Time.from_sec(clock.now(time.monotonic()))))
            time.sleep(period)

    threading.Thread(target=publish, name="sim_clock", daemon=True).start()
    rospy.loginfo(f"{rospy.get_name()}: /clock at {cfg.factor:g} x the wall clock, "
                  f"{cfg.publish_rate:g} Hz ({cfg.step_s * 1000:.1f} ms steps)")
    deadline = time.monotonic() + wait_s
    while rospy.get_time() <= 0 and time.monotonic() < deadline and not rospy.core.is_shutdown():
        time.sleep(0.01)
    return clock


__all__ = ["start_sim_clock"]
