"""ROS time (``genpy.Time``, what headers and tf2 take) <-> integer nanoseconds and seconds."""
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


def spin_at(rate_hz: float, tick, on_time_jump=None) -> None:
    """Call ``tick()`` at ``rate_hz`` (ROS time) until shutdown. When ROS time moves
    backwards (a bag or simulation restarted), ``on_time_jump()`` is called and the loop
    goes on; without one, the exception ends the node."""
    import rospy
    rate = rospy.Rate(rate_hz)
    while not rospy.is_shutdown():
        tick()
        try:
            rate.sleep()
        except rospy.ROSTimeMovedBackwardsException:
            if on_time_jump is None:
                raise
            on_time_jump()
        except rospy.ROSInterruptException:
            break
