"""The streaming decision rule: windows, early risk decisions, discontinuities."""
import numpy as np
import pytest

from assisted_living.decision import Decision, DecisionSettings, Discontinuity, WindowDecider

CLASSES = ["standing still", "sitting down", "falling down", "running"]


def decider(risk_classes=(), **settings):
    return WindowDecider(CLASSES, risk_classes, DecisionSettings(**settings))


def post(label, confidence=0.9):
    p = np.full(len(CLASSES), (1 - confidence) / (len(CLASSES) - 1))
    p[CLASSES.index(label)] = confidence
    return p


def feed(decider, frames):
    """frames: (timestamp, posterior) pairs -> every event, flattened."""
    events = []
    for t, p in frames:
        events.extend(decider.update(t, p))
    return events


def test_one_decision_per_window_from_the_final_posterior():
    d = decider(window_s=1.0)
    frames = [(i / 10, post("standing still")) for i in range(10)]     # 0.0 .. 0.9
    frames.append((1.0, post("sitting down", 0.6)))                    # closes the window
    events = feed(d, frames)
    assert len(events) == 1
    dec = events[0]
    assert isinstance(dec, Decision) and not dec.early
    assert dec.label == "sitting down"                                 # argmax of the last one
    assert (dec.window_start, dec.window_end, dec.frame_count) == (0.0, 1.0, 11)
    assert dec.confidence == pytest.approx(0.6)
    # The next window starts where this one ended: regular 1 s cadence.
    events = feed(d, [(1.0 + i / 10, post("standing still")) for i in range(1, 11)])
    assert [(e.window_start, e.window_end, e.frame_count) for e in events] == [(1.0, 2.0, 10)]


def test_mean_and_vote_rules():
    frames = [(0.0, post("sitting down", 0.4)), (0.1, post("sitting down", 0.4)),
              (0.2, post("standing still", 0.99)), (1.0, post("running", 0.5))]
    mean = feed(decider(window_s=1.0, rule="mean"), frames)[0]
    vote = feed(decider(window_s=1.0, rule="vote"), frames)[0]
    final = feed(decider(window_s=1.0, rule="final"), frames)[0]
    assert mean.label == "standing still"
    assert vote.label == "sitting down"                                 # 2 of 4 frames
    assert final.label == "running"
    np.testing.assert_allclose(mean.posterior, np.mean([p for _t, p in frames], axis=0))


def test_risk_fires_early_once_per_run_after_its_minimum_time():
    d = decider(["falling down"], window_s=5.0,
                risk_threshold=0.8, risk_min_s=0.3)
    events = feed(d, [(0.0, post("standing still")), (0.1, post("falling down", 0.85)),
                      (0.2, post("falling down", 0.9)), (0.3, post("falling down", 0.9))])
    assert events == []                                                 # 0.2 s above: not yet
    events = feed(d, [(0.4, post("falling down", 0.95))])              # 0.3 s above
    assert len(events) == 1 and events[0].early and events[0].label == "falling down"
    assert (events[0].window_start, events[0].window_end) == (0.1, 0.4)
    assert feed(d, [(0.5, post("falling down", 0.95))]) == []          # same run: once
    # It must drop below the threshold before it can fire again.
    feed(d, [(0.6, post("falling down", 0.5))])
    events = feed(d, [(0.7 + i / 10, post("falling down", 0.9)) for i in range(4)])
    assert [e.early for e in events] == [True]
    # The window still closes normally, with the ordinary rule.
    events = feed(d, [(1.0 + i / 10, post("falling down", 0.9)) for i in range(41)])
    assert len(events) == 1 and not events[0].early and events[0].window_end == 5.0


def test_risk_below_threshold_or_interrupted_does_not_fire():
    d = decider(["falling down", "running"], window_s=5.0,
                risk_threshold={"falling down": 0.8, "running": 0.95},
                risk_min_s={"falling down": 0.2, "running": 0.0})
    events = feed(d, [(i / 10, post("falling down", 0.79)) for i in range(10)])
    assert events == []
    events = feed(d, [(1.0, post("falling down", 0.9)), (1.1, post("standing still")),
                      (1.2, post("falling down", 0.9)), (1.3, post("falling down", 0.9))])
    assert events == []                                                # the run restarted at 1.2
    events = feed(d, [(1.4, post("running", 0.96))])                   # min 0 s: at once
    assert [e.label for e in events] == ["running"]


def test_time_backwards_and_gaps_reset_and_report():
    d = decider(window_s=1.0, max_gap_s=0.5)
    feed(d, [(0.0, post("standing still")), (0.1, post("standing still"))])
    events = d.update(0.05, post("sitting down"))
    assert len(events) == 1 and isinstance(events[0], Discontinuity)
    assert (events[0].reason, events[0].dropped_frames) == ("time_backwards", 2)
    assert d.frames_in_window == 1                                     # a new window opened
    events = d.update(2.0, post("sitting down"))
    assert [type(e) for e in events] == [Discontinuity] and events[0].reason == "gap"
    # The window after a reset starts at the frame that opened it.
    events = feed(d, [(2.0 + i / 10, post("sitting down")) for i in range(1, 11)])
    assert len(events) == 1 and events[0].window_start == 2.0
    assert d.update(3.0, post("sitting down")) == []                   # repeated stamp accepted


def test_flush_and_reset():
    d = decider(window_s=5.0)
    assert d.flush() is None
    feed(d, [(0.0, post("running")), (0.5, post("sitting down"))])
    dec = d.flush()
    assert dec.label == "sitting down" and dec.frame_count == 2
    assert d.frames_in_window == 0 and d.flush() is None


def test_bad_parameters_and_inputs():
    with pytest.raises(ValueError):
        WindowDecider(["a"])
    with pytest.raises(ValueError):
        decider(["flying"])
    with pytest.raises(ValueError):
        decider(window_s=0)
    with pytest.raises(ValueError):
        decider(rule="max")
    with pytest.raises(ValueError):
        decider(["running"], risk_threshold=1.5)
    with pytest.raises(ValueError):
        decider(["running"], risk_threshold={"falling down": 0.5})
    d = decider()
    with pytest.raises(ValueError):
        d.update(0.0, np.ones(3) / 3)
    with pytest.raises(ValueError):
        d.update(float("nan"), post("running"))
    with pytest.raises(ValueError):
        d.update(0.0, np.full(4, np.nan))


@pytest.mark.parametrize("name,value", [("window_s", 0.0), ("window_s", float("nan")),
                                        ("max_gap_s", -1), ("risk_threshold", 1.5),
                                        ("risk_threshold", 0), ("risk_min_s", -0.1),
                                        ("window_s", True), ("rule", "max")])
def test_settings_are_validated_once_with_their_name(name, value):
    with pytest.raises(ValueError, match=name):
        DecisionSettings(**{name: value})


def test_settings_round_trip_and_per_class_values():
    settings = DecisionSettings(window_s=4, risk_threshold={"falling down": 0.8, "running": 0.9})
    assert settings.window_s == 4.0 and isinstance(settings.window_s, float)
    assert DecisionSettings.from_dict(settings.to_dict()) == settings
    assert DecisionSettings().to_dict() == {"window_s": 5.0, "risk_threshold": 0.7, "risk_min_s": 0.5,
                                            "max_gap_s": 1.0, "rule": "final"}
    with pytest.raises(ValueError, match="risk_threshold/running"):
        DecisionSettings(risk_threshold={"running": 1.2})
    with pytest.raises(ValueError, match="window_seconds"):
        DecisionSettings.from_dict({"window_seconds": 5.0})
    with pytest.raises(ValueError, match="given for non-risk classes"):
        WindowDecider(CLASSES, ["falling down"], settings)
    with pytest.raises(ValueError, match="missing for risk classes"):
        WindowDecider(CLASSES, ["falling down", "running"],
                      DecisionSettings(risk_min_s={"running": 0.0}))
    assert settings.replace(max_gap_s=0.5).max_gap_s == 0.5 and settings.max_gap_s == 1.0


# ---------------------------------------------------------------- kinematic evidence (rule 4)
def test_early_risk_waits_for_kinematic_evidence():
    d = decider(["falling down", "running"], window_s=10.0,
                risk_threshold=0.7, risk_min_s=0.2)
    fall = post("falling down")
    # posterior says fall from t=0, but the body only shows it from t=0.5
    events = []
    for i in range(10):
        t = i / 10
        events += d.update(t, fall, supported=frozenset({"falling down"}) if t >= 0.5 else frozenset())
    early = [e for e in events if e.early]
    assert len(early) == 1 and early[0].label == "falling down"
    assert early[0].window_end == pytest.approx(0.5) and early[0].window_start == 0.0


def test_early_risk_never_fires_without_evidence_and_window_falls_back():
    d = decider(["falling down", "running"], window_s=1.0,
                risk_threshold=0.7, risk_min_s=0.0)
    p = np.array([0.3, 0.05, 0.6, 0.05])       # fall favoured, standing second
    events = []
    for i in range(11):
        events += d.update(i / 10, p, supported=frozenset({"running"}))
    assert not [e for e in events if e.early]
    (dec,) = events
    assert dec.label == "standing still" and dec.overruled == "falling down"
    assert dec.confidence == pytest.approx(0.3)
    np.testing.assert_allclose(dec.posterior, p)  # the posterior itself is reported unchanged


def test_window_risk_decision_needs_evidence_on_one_frame_only():
    d = decider(["falling down"], window_s=1.0, risk_threshold=0.99)
    events = []
    for i in range(11):
        events += d.update(i / 10, post("falling down", 0.9),
                           supported=frozenset({"falling down"}) if i == 3 else frozenset())
    (dec,) = events
    assert dec.label == "falling down" and dec.overruled is None
    # the next window has no evidence at all: overruled
    events = [e for i in range(1, 11)
              for e in d.update(1.0 + i / 10, post("falling down", 0.9), supported=frozenset())]
    assert [(e.label, e.overruled) for e in events] == [("standing still", "falling down")]


def test_no_evidence_argument_means_posterior_alone():
    d = decider(["falling down"], window_s=1.0, risk_min_s=0.0)
    events = feed(d, [(i / 10, post("falling down")) for i in range(11)])
    assert [(e.label, e.early) for e in events] == [("falling down", True), ("falling down", False)]


def test_lost_decides_a_supported_risk_at_once_then_resets():
    d = decider(["falling down", "running"], window_s=5.0,
                risk_threshold=0.7, risk_min_s=0.5)
    feed(d, [(i / 10, post("falling down")) for i in range(3)])        # 0.2 s: too short to fire
    (dec,) = d.lost(supported=frozenset({"falling down"}))
    assert dec.label == "falling down" and dec.early
    assert (dec.window_start, dec.window_end) == (0.0, pytest.approx(0.2))
    assert d.frames_in_window == 0                                    # reset
    feed(d, [(i / 10, post("falling down")) for i in range(3)])
    assert d.lost(supported=frozenset()) == []                        # no evidence: nothing
    feed(d, [(i / 10, post("standing still")) for i in range(3)])
    assert d.lost(supported=frozenset({"falling down"})) == []        # posterior disagrees
    # already fired in this run: not again
    feed(d, [(i / 10, post("falling down")) for i in range(8)])
    assert d.lost(supported=frozenset({"falling down"})) == []


def test_lost_right_after_a_window_closed_still_decides():
    d = decider(["falling down"], window_s=1.0, risk_min_s=0.5)
    events = feed(d, [(i / 10, post("standing still")) for i in range(8)] +
                  [(0.8, post("falling down")), (0.9, post("falling down")), (1.0, post("falling down"))])
    assert [e.early for e in events] == [False]                        # the window closed at 1.0
    (dec,) = d.lost(supported=frozenset({"falling down"}))
    assert dec.label == "falling down" and dec.window_start == pytest.approx(0.8)
