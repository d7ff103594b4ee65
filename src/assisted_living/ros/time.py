"""ROS time (``genpy.Time``, what headers and tf2 take) <-> integer nanoseconds and seconds."""
import time

import genpy

from ..tracking import NS_PER_S


def to_time(stamp_ns: int) -> genpy.Time:
    """A ROS time from integer nanoseconds (exact: no float seconds in between)."""
    secs, nsecs = divmod(int(stamp_ns), NS_PER_S)
    return genpy.Time(secs, nsecs)


def from_sec(seconds: float) -> genpy.Time:
    return genpy.Time.from_sec(float(seconds))


def to_ns(stamp) -> int:
    """Integer nanoseconds of a ROS time."""
    return int(stamp.secs) * NS_PER_S + int(stamp.nsecs)


def duration(seconds: float) -> genpy.Duration:
    return genpy.Duration.from_sec(float(seconds))


def quiet_at_shutdown(publish):
    """``publish`` wrapped for a timer or a thread: a publish racing the node's shutdown
    (rospy closes the topics while the callback runs, and a daemon thread can still be
    running during the interpreter's exit) ends quietly instead of printing a traceback;
    any other failure is raised."""
    import rospy

    def call(*args):
        try:
            return publish(*args)
        except rospy.ROSException as exc:
            if not (rospy.core.is_shutdown() or rospy.core.is_shutdown_requested()
                    or "closed topic" in str(exc)):
                raise
    return call


def spin_at(rate_hz: float, tick, on_time_jump=None) -> None:
    """Call ``tick()`` at ``rate_hz`` (ROS time) until shutdown. When ROS time moves
    backwards (a bag or simulation restarted), ``on_time_jump()`` is called once before the
    next tick and the loop goes on; without one, the node ends with
    ROSTimeMovedBackwardsException. A jump is caught whether it happens during the sleep
    (rospy raises) or during ``tick()`` (rospy.Rate then just restarts its period)."""
    import rospy
    rate = rospy.Rate(rate_hz)
    last = rospy.Time.now()
    while not rospy.is_shutdown():
        tick()
        jumped = False
        try:
            rate.sleep()
        except rospy.ROSTimeMovedBackwardsException:
            jumped = True
        except rospy.ROSInterruptException:
            break
        now = rospy.Time.now()
        if jumped or now < last:
            if on_time_jump is None:
                raise rospy.ROSTimeMovedBackwardsException((last - now).to_sec())
            on_time_jump()
        last = now


def next_stamp(last, poll_s: float = 0.001):
    """ROS time now, once it differs from ``last`` (a rospy.Time, the previous tick's): under
    /use_sim_time this node's clock can lag the published one and then jump several steps at
    once, and a rospy.Rate loop that fell behind ticks again at once, at the same time; two
    ticks with one stamp make tf2 drop the second (TF_REPEATED_DATA). A time before ``last``
    (a bag or simulation restarted) returns at once, for the loop's time-jump handling; with
    the wall clock it returns at once."""
    import rospy
    now = rospy.Time.now()
    while now == last and not rospy.core.is_shutdown():
        time.sleep(poll_s)
        now = rospy.Time.now()
    return now
