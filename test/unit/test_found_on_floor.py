"""A fall decided by the body alone: the person found lying on the floor (the fall unseen)."""
import dataclasses
import numpy as np
import pytest

from assisted_living.activities import FALLING_DOWN
from assisted_living.classifica_config import ClassificaConfig
from assisted_living.decision import Decision
from assisted_living.model import ActivityModel, StreamingRecognizer
from assisted_living.synthesis import scenarios


@pytest.fixture(scope="module")
def recognizer():
    cfg, model = ClassificaConfig.from_file(), ActivityModel.load(ActivityModel.default_directory())
    return StreamingRecognizer(model, kinematic_check=cfg.kinematic_overrides(),   # as classifica
                               decision=cfg.decision(model.decision))


def _fall(tilt_deg=-6.0, lie_s=12.0):
    script = {"name": "found", "seed": 11, "subject": {"seed": 2031, "index": 640},
              "sensor": {"x": 0.0, "y": 0.0, "height": 1.1, "yaw_deg": 0.0, "tilt_deg": tilt_deg},
              "person": {"x": 3.6, "y": 0.2, "yaw_deg": 180.0}, "noise": "calibrated",
              "segments": [{"activity": "standing still", "duration": 3.0},
                           {"activity": "falling down", "duration": lie_s, "direction": "forward"}]}
    result = scenarios.run(script)
    pose = result.sensor_pose
    return result.sequence, (pose.rotation(), pose.origin)


def _decisions(rec, seq, start, sensor_pose):
    rec.reset()
    out = []
    for k in range(start, len(seq.times)):
        rec.push(seq.positions[k], seq.valid[k], seq.times[k], sensor_pose)
        out += [(seq.times[k], e) for e in rec.last_events if isinstance(e, Decision)]
    return out


def test_a_person_first_seen_lying_on_the_floor_is_decided_a_fall(recognizer, monkeypatch):
    """Seen from 2.5 s after the onset, lying; the posterior is made to decide anything but
    a fall (as the soak's "other" of a person on the floor): the lie decides it."""
    seq, pose = _fall()
    start = int(np.searchsorted(seq.times - seq.times[0], 5.5))
    update = recognizer.decider.update
    monkeypatch.setattr(recognizer.decider, "update", lambda *a: [
        e for e in update(*a) if not (isinstance(e, Decision) and e.label == FALLING_DOWN)])
    falls = [(t, d) for t, d in _decisions(recognizer, seq, start, pose) if d.label == FALLING_DOWN]
    floor = [(t, d) for t, d in falls if d.found_on_floor]
    assert len(floor) == 1, falls
    t, decision = floor[0]
    assert decision.early and decision.window_end == t
    assert 5.0 <= t - decision.window_start <= 5.1          # long_lie_s after the lie began
    assert t - seq.times[start] <= 5.5


def test_a_fall_seen_and_decided_is_not_decided_again_by_the_lie(recognizer):
    seq, pose = _fall()
    falls = [d for _t, d in _decisions(recognizer, seq, 0, pose) if d.label == FALLING_DOWN]
    assert falls and not any(d.found_on_floor for d in falls)


def test_without_a_sensor_pose_the_lie_decides_nothing_by_itself(recognizer):
    seq, _pose = _fall()
    start = int(np.searchsorted(seq.times - seq.times[0], 5.5))
    assert not any(d.found_on_floor for _t, d in _decisions(recognizer, seq, start, None))


def test_a_fall_lost_mid_way_then_found_lying_is_not_decided_again_by_the_lie(recognizer, monkeypatch):
    """The tracker loses the person mid-fall, the fall decided before or at the loss, then
    finds them lying; the posterior is made to say anything but a fall of the lying frames.
    The lie is that fall's aftermath: no second decision (a second call for help)."""
    update = recognizer.decider.update
    seq, pose = _fall()
    t = seq.times - seq.times[0]
    falls = []
    for cut in (4.0, 4.2, 4.4):                 # lost 1.0-1.4 s after the onset
        recognizer.reset()
        decided = []
        for k in range(int(np.searchsorted(t, cut))):
            recognizer.push(seq.positions[k], seq.valid[k], seq.times[k], pose)
            decided += [e for e in recognizer.last_events if isinstance(e, Decision)]
        decided += recognizer.lost()
        monkeypatch.setattr(recognizer.decider, "update", lambda *a: [
            e for e in update(*a) if not (isinstance(e, Decision) and e.label == FALLING_DOWN)])
        for k in range(int(np.searchsorted(t, 5.5)), len(seq.times)):
            recognizer.push(seq.positions[k], seq.valid[k], seq.times[k], pose)
            decided += [e for e in recognizer.last_events if isinstance(e, Decision)]
        monkeypatch.setattr(recognizer.decider, "update", update)
        falls.append([d.found_on_floor for d in decided if d.label == FALLING_DOWN])
    assert falls == [[False]] * 3, falls        # the fall's own decision, and none after it


def test_an_activity_done_up_is_not_decided_of_a_body_lying_on_the_floor(recognizer, monkeypatch):
    """The hour soak: a person lying after a fall was decided "talking on the phone", which
    the reaction took for the person seen up. The posterior is made to say "talking on the
    phone" of every window: once the whole window lies on the floor it is decided "other",
    the posterior's label in ``overruled``; without a sensor pose nothing is overruled."""
    seq, pose = _fall(lie_s=15.0)
    phone = list(recognizer.classes).index("talking on the phone")
    update = recognizer.decider.update

    def says_phone(stamp, posterior, supported):
        events = update(stamp, posterior, supported)
        return [dataclasses.replace(e, label="talking on the phone",
                                    confidence=float(e.posterior[phone]))
                if isinstance(e, Decision) and not e.early else e for e in events]
    monkeypatch.setattr(recognizer.decider, "update", says_phone)
    lying_from = seq.times[0] + 4.5           # 3 s standing, then the fall's 1.5 s at most
    decided = [d for _t, d in _decisions(recognizer, seq, 0, pose) if not d.early]
    on_floor = [d for d in decided if d.window_start >= lying_from]
    assert len(on_floor) >= 2, decided
    assert all(d.label == "other" and d.overruled == "talking on the phone" for d in on_floor)
    assert decided[0].label == "talking on the phone"     # the window of the standing person
    assert decided[0].overruled is None
    unposed = [d for _t, d in _decisions(recognizer, seq, 0, None) if not d.early]
    assert unposed and all(d.label == "talking on the phone" for d in unposed)
