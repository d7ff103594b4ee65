"""The reaction node's messages: Activity -> ActivityEvent, and the library's incidents and
status -> Alert and ReactionState; the service types it calls."""
from typing import List, Optional

import roslib.message

from assisted_living.msg import Activity, Alert, ReactionState

from ..reaction import ActivityEvent, Incident, ReactionStatus
from .time import from_sec


def activity_event(msg: Activity) -> ActivityEvent:
    return ActivityEvent(label=str(msg.label), confidence=float(msg.confidence),
                         is_risk=bool(msg.is_risk), user_id=int(msg.user_id),
                         class_names=tuple(msg.class_names),
                         posteriors=tuple(float(p) for p in msg.posteriors),
                         stamp=msg.header.stamp.to_sec(), early=bool(msg.early),
                         window_start=msg.window_start.to_sec(), window_end=msg.window_end.to_sec())


def age(stamp, now) -> Optional[float]:
    """s from ``stamp`` to ``now`` (ROS times); None when ``stamp`` is zero (not stamped)."""
    return None if stamp.is_zero() else (now - stamp).to_sec()


def alert_msg(incident: Incident, stamp, acknowledged_by: str = "") -> Alert:
    """The alert of ``incident`` (acknowledged when ``acknowledged_by`` is given)."""
    msg = Alert(incident_id=incident.id, incident_time=from_sec(incident.time),
                activity=incident.activity, user_id=incident.user_id,
                confidence=incident.confidence, class_names=incident.class_names,
                posteriors=incident.posteriors, answer=incident.answer, reason=incident.reason,
                repeat=incident.repeat, restored=incident.restored,
                acknowledged=bool(acknowledged_by), acknowledged_by=acknowledged_by)
    msg.header.stamp = stamp
    return msg


def reaction_state_msg(status: ReactionStatus, open_incident_ids: List[str], stamp) -> ReactionState:
    msg = ReactionState(state=status.state, previous_state=status.previous_state,
                        reason=status.reason, activity=status.activity,
                        time_in_state=status.time_in_state, time_left=status.time_left,
                        listening=status.listening, following_user=status.following_user,
                        open_incident_ids=list(open_incident_ids))
    msg.header.stamp = stamp
    return msg


def say_service_class():
    """assisted_living/Say, or None when it is not built (or lacks the request field text)."""
    try:
        from assisted_living.srv import Say
    except ImportError:
        return None
    return Say if "text" in Say._request_class.__slots__ else None


def service_class(type_name: str, param: str):
    """The service class of ``type_name`` (e.g. std_srvs/Trigger); ValueError naming
    ``param`` when no such type is built."""
    try:
        srv_class = roslib.message.get_service_class(type_name)
    except (TypeError, ValueError):
        srv_class = None
    if srv_class is None:
        raise ValueError(f"{param}: no service type {type_name!r} is built")
    return srv_class
