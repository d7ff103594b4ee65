"""The reaction node's messages <-> the library's objects (assisted_living.ros.reaction)."""
import pytest

msg = pytest.importorskip("assisted_living.msg")
genpy = pytest.importorskip("genpy")

from assisted_living.reaction import Incident, ReactionStatus  # noqa: E402
from assisted_living.ros import reaction as messages  # noqa: E402


def test_activity_message_to_event():
    m = msg.Activity(label="falling down", confidence=0.8, is_risk=True, user_id=3,
                     class_names=["falling down", "walking"], posteriors=[0.8, 0.2], early=True)
    m.header.stamp = genpy.Time(12, 500000000)
    m.window_start, m.window_end = genpy.Time(7, 250000000), genpy.Time(12, 250000000)
    event = messages.activity_event(m)
    assert (event.window_start, event.window_end) == (7.25, 12.25)
    assert (event.label, event.confidence, event.is_risk, event.user_id, event.early) == \
        ("falling down", 0.8, True, 3, True)
    assert event.class_names == ("falling down", "walking") and event.posteriors == (0.8, 0.2)
    assert event.stamp == 12.5


def test_age_of_a_stamp():
    assert messages.age(genpy.Time(0, 0), genpy.Time(10, 0)) is None
    assert messages.age(genpy.Time(7, 500000000), genpy.Time(10, 0)) == 2.5


def test_alert_and_state_messages():
    incident = Incident(id="inc-1", time=1.7e9 + 0.25, activity="falling down", answer="yes",
                        reason="answered 'yes'", user_id=2, confidence=0.9,
                        class_names=["falling down"], posteriors=[0.9], repeat=1, restored=True)
    stamp = genpy.Time(5, 0)
    alert = messages.alert_msg(incident, stamp, acknowledged_by="nurse")
    assert (alert.incident_id, alert.activity, alert.answer, alert.repeat, alert.restored) == \
        ("inc-1", "falling down", "yes", 1, True)
    assert alert.acknowledged and alert.acknowledged_by == "nurse" and alert.header.stamp == stamp
    assert alert.incident_time.to_sec() == pytest.approx(1.7e9 + 0.25)
    assert not messages.alert_msg(incident, stamp).acknowledged
    status = ReactionStatus("following", "monitoring", "heard 'follow me'", "", 1.5, 4.0, True, 7)
    state = messages.reaction_state_msg(status, ["inc-1"], stamp)
    assert (state.state, state.previous_state, state.following_user, state.listening) == \
        (msg.ReactionState.FOLLOWING, msg.ReactionState.MONITORING, 7, True)
    assert state.open_incident_ids == ["inc-1"] and state.time_left == 4.0


def test_service_classes():
    trigger = messages.service_class("std_srvs/Trigger", "~recognizer_service_type")
    assert trigger.__name__ == "Trigger"
    with pytest.raises(ValueError, match="~recognizer_service_type: no service type 'std_srvs/Nope'"):
        messages.service_class("std_srvs/Nope", "~recognizer_service_type")
    say = messages.say_service_class()
    assert say is None or "text" in say._request_class.__slots__
