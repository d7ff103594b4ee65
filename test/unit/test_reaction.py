"""The reaction table and the decision-tree state machine (thesis figure 4.6), no ROS."""
import copy

import pytest
import yaml

from assisted_living import activities
from assisted_living import reaction as rx
from assisted_living.reaction import (ASKING, CALLING_FOR_HELP, FOLLOWING, MONITORING,
                                      WAITING_FOR_ANSWER, WARNING, ActivityEvent, CallForHelp,
                                      EnableFollower, HelpAsked, Listen, Note, ReactionMachine,
                                      ReactionTable, ReactionTableError, Say, StateChange)
from assisted_living.speech.vocabulary import normalise_phrase

from conftest import REPO

TABLE_PATH = REPO / "config" / "reactions.yaml"


@pytest.fixture(scope="module")
def raw_table():
    with open(TABLE_PATH, encoding="utf-8") as f:
        return yaml.safe_load(f)


@pytest.fixture(scope="module")
def table():
    return ReactionTable.load(TABLE_PATH)


def _table(raw, **changes):
    data = copy.deepcopy(raw)
    for dotted, value in changes.items():
        node = data
        *path, last = dotted.split("__")
        for key in path:
            node = node.setdefault(key, {})
        node[last] = value
    return ReactionTable.from_dict(data)


def _of(effects, kind):
    return [e for e in effects if isinstance(e, kind)]


def _says(effects):
    return [e.text for e in _of(effects, Say)]


def ev(label, confidence=0.9, is_risk=None, window_start=0.0, window_end=0.0):
    if is_risk is None:
        is_risk = label in activities.RISK_ACTIVITIES
    return ActivityEvent(label, confidence, is_risk, user_id=1,
                         class_names=("falling down", "walking"), posteriors=(0.9, 0.1),
                         window_start=window_start, window_end=window_end)


WINDOW = 5.0  # s of frames a decision covers (config/classifica.yaml's window_s)


class Driver:
    """A machine plus its clock; every call returns the effects."""

    def __init__(self, table, t0=100.0, open_incidents=0):
        self.m = ReactionMachine(table)
        self.t = t0
        self.table = table
        self.start_effects = self.m.start(self.t, open_incidents)

    def at(self, dt):
        self.t += dt
        return self

    def tick(self, dt=0.0):
        return self.at(dt).m.tick(self.t)

    def activity(self, label, dt=0.0, window=WINDOW, **kw):
        """A decision at the clock's time over its last ``window`` s (stamps on the same clock)."""
        self.at(dt)
        return self.m.on_activity(ev(label, window_start=self.t - window, window_end=self.t, **kw),
                                  self.t)

    def hear(self, text, dt=0.0):
        return self.at(dt).m.on_speech(text, self.t)

    def done(self, effects_or_uid, dt=0.0, ok=True):
        uid = effects_or_uid
        if not isinstance(uid, int):
            uid = _of(effects_or_uid, Say)[-1].utterance_id
        return self.at(dt).m.on_speech_done(uid, self.t, ok)

    def speaking(self, flag, dt=0.0):
        return self.at(dt).m.on_speaking(flag, self.t)

    def tracking(self, tracked, user=1, dt=0.0):
        return self.at(dt).m.on_tracking(tracked, user, self.t)

    @property
    def state(self):
        return self.m.state

    def to_waiting(self):
        """Fall -> question spoken -> waiting for the answer (past the echo guard)."""
        asked = self.activity("falling down")
        self.done(asked, dt=1.0)
        self.at(self.table.speech.echo_guard + 0.1)
        assert self.state == WAITING_FOR_ANSWER
        return asked

    def to_second_question(self):
        """Fall -> question -> "no" -> the second question spoken, listening again."""
        self.to_waiting()
        effects = self.hear("no")
        assert self.state == ASKING and _says(effects) == [self.table.dialogue.confirm_question]
        self.done(effects, dt=1.0)
        self.at(self.table.speech.echo_guard + 0.1)
        assert self.state == WAITING_FOR_ANSWER
        return effects

    def to_following(self):
        self.tracking(True, user=7)
        effects = self.hear("follow me", dt=0.1)
        assert self.state == FOLLOWING
        self.done(effects, dt=0.5)
        self.at(self.table.speech.echo_guard + 0.1)
        return effects


# --- the table -------------------------------------------------------------------------

def test_shipped_table_covers_every_thesis_activity_as_figure_4_6(table):
    assert set(table.reactions) == set(activities.THESIS_ACTIVITIES)
    actions = {label: r.action for label, r in table.reactions.items()}
    assert actions == {"running": rx.WARN, "jumping": rx.WARN, "falling down": rx.ASK_FOR_HELP,
                       "walking": rx.MONITOR, "standing still": rx.MONITOR,
                       "working on computer": rx.MONITOR, "talking on the phone": rx.MONITOR,
                       "sitting down": rx.MONITOR}
    assert "not allowed" in table.reactions["running"].text
    assert "not allowed" in table.reactions["jumping"].text
    assert table.dialogue.question == "Do you need help?"


@pytest.mark.parametrize("label", activities.THESIS_ACTIVITIES)
def test_every_table_entry_in_monitoring(table, label):
    d = Driver(table)
    effects = d.activity(label)
    entry = table.reactions[label]
    if entry.action == rx.MONITOR:
        assert effects == [] and d.state == MONITORING
    elif entry.action == rx.WARN:
        assert _says(effects) == [entry.text] and d.state == WARNING
        assert Listen(False) in effects
    else:
        assert _says(effects) == [table.dialogue.question] and d.state == ASKING
        assert Listen(False) in effects


@pytest.mark.parametrize("text, intents", [
    ("yes", {rx.YES}), ("help", {rx.YES}), ("please help me", {rx.YES}),
    ("  Please, HELP me! ", {rx.YES}), ("no", {rx.NO, rx.STOP_FOLLOWING}),
    ("follow me", {rx.FOLLOW}), ("stop", set()), ("me", set()), ("", set())])
def test_phrases(table, text, intents):
    assert table.intents(text) == intents


def test_phrases_are_normalised_as_the_recogniser_publishes_them():
    assert normalise_phrase(" Please,  HELP me!\n") == "please help me"
    assert normalise_phrase("Don't!") == "don't"
    assert normalise_phrase("123") == ""


@pytest.mark.parametrize("changes, message", [
    ({"activities__runing": {"action": "monitor"}}, "did you mean 'running'"),
    ({"activities__running": {"action": "shout"}}, "activities.running.action: must be one of"),
    ({"activities__running": {"action": "warn"}}, "activities.running.text: must not be empty"),
    ({"activities__running": {"action": "warn", "text": "x", "repeat_after": -1}},
     "activities.running.repeat_after: must be >= 0"),
    ({"activities__running": {"action": "warn", "text": "x", "repeat_afer": 3}},
     "did you mean 'repeat_after'"),
    ({"activities__walking": {"action": "monitor", "text": "hello"}}, "unknown key 'text'"),
    ({"activities__walking": {"action": "monitor", "min_confidence": 1.5}},
     "min_confidence: must be >= 0 and <= 1"),
    ({"ask_for_help__answer_timeout": 0}, "ask_for_help.answer_timeout: must be > 0"),
    ({"ask_for_help__answer_timeout": "10"}, "must be a finite number"),
    ({"ask_for_help__question": ""}, "ask_for_help.question: must not be empty"),
    ({"ask_for_help__confirm_question": " "}, "ask_for_help.confirm_question: must not be empty"),
    ({"ask_for_help__confirm_timeout": 0}, "ask_for_help.confirm_timeout: must be > 0"),
    ({"ask_for_help__get_up_timeout": -1}, "ask_for_help.get_up_timeout: must be > 0"),
    ({"ask_for_help__still_down_ask_again_after": 0},
     "ask_for_help.still_down_ask_again_after: must be > 0"),
    ({"ask_for_help__upright_activities": []}, "ask_for_help.upright_activities: must be a non-empty"),
    ({"ask_for_help__upright_activities": "walking"}, "must be a non-empty list of activity labels"),
    ({"ask_for_help__upright_activities": ["walkin"]}, "did you mean 'walking'"),
    ({"ask_for_help__upright_activities": ["falling down"]}, "asks for help, so it cannot show"),
    ({"ask_for_help__ask_again_afer": 3}, "unknown key 'ask_again_afer'"),
    ({"following__lost_timeout": float("nan")}, "following.lost_timeout: must be a finite number"),
    ({"following__require_tracked_person": "yes"}, "must be true or false"),
    ({"speech__timeout": -2}, "speech.timeout: must be > 0"),
    ({"phrases__no": ["no", "yes"]}, "'yes' cannot mean both yes and no"),
    ({"phrases__follow": ["help"]}, "cannot mean both yes and follow"),
    ({"phrases__no": [False]}, "quote yes/no/on/off"),
    ({"phrases__no": []}, "phrases.no: must be a non-empty list"),
    ({"phrases__maybe": ["hm"]}, "phrases: unknown key 'maybe'"),
    ({"unknown_activity__risk_action": "warn"}, "unknown_activity.risk_action: must be monitor or"),
    ({"extra_labels": "brushing teeth"}, "extra_labels: must be a list"),
    ({"version": 2}, "only version 1"),
    ({"speeches": {}}, "did you mean 'speech'"),
])
def test_table_validation_errors(raw_table, changes, message):
    with pytest.raises(ReactionTableError) as info:
        _table(raw_table, **changes)
    assert message in str(info.value)


def test_table_validation_lists_every_error(raw_table):
    with pytest.raises(ReactionTableError) as info:
        _table(raw_table, speech__timeout=0, following__lost_timeout=-1,
               activities__jumping={"action": "warn"})
    text = str(info.value)
    assert "speech.timeout" in text and "following.lost_timeout" in text and "activities.jumping" in text


def test_table_file_errors(tmp_path):
    with pytest.raises(ReactionTableError, match="cannot read"):
        ReactionTable.load(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("activities: [unclosed\n")
    with pytest.raises(ReactionTableError, match="not valid YAML"):
        ReactionTable.load(bad)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    with pytest.raises(ReactionTableError, match="lists no activity"):
        ReactionTable.load(empty)
    scalar = tmp_path / "scalar.yaml"
    scalar.write_text("42\n")
    with pytest.raises(ReactionTableError, match=f"(?s){scalar}.*must be a mapping"):
        ReactionTable.load(scalar)


def test_extra_labels_and_unknown_labels(raw_table):
    t = _table(raw_table, extra_labels=["brushing teeth"],
               **{"activities__brushing teeth": {"action": "warn", "text": "Brush well."}})
    d = Driver(t)
    assert _says(d.activity("brushing teeth", is_risk=False)) == ["Brush well."]
    # not listed: risk -> unknown_activity.risk_action (ask_for_help), else action (monitor)
    d = Driver(t)
    effects = d.activity("cooking", is_risk=False)
    assert d.state == MONITORING and not _says(effects) and _of(effects, Note)
    effects = d.activity("sliding", is_risk=True)
    assert d.state == ASKING and _says(effects) == [t.dialogue.question]
    t2 = _table(raw_table, unknown_activity={"action": "monitor", "risk_action": "monitor"})
    d = Driver(t2)
    d.activity("sliding", is_risk=True)
    assert d.state == MONITORING


def test_min_confidence_only_monitors_weak_decisions(raw_table):
    t = _table(raw_table, **{"activities__falling down": {"action": "ask_for_help", "min_confidence": 0.6}})
    d = Driver(t)
    effects = d.activity("falling down", confidence=0.59)
    assert d.state == MONITORING and "confidence 0.59 < 0.60" in _of(effects, Note)[0].text
    d.activity("falling down", confidence=0.6)
    assert d.state == ASKING


def test_per_entry_question_text(raw_table):
    t = _table(raw_table, **{"activities__falling down": {"action": "ask_for_help", "text": "Are you hurt?"}})
    assert _says(Driver(t).activity("falling down")) == ["Are you hurt?"]


# --- the machine: start and clock ------------------------------------------------------

def test_start_disables_follower_and_listens(table):
    d = Driver(table)
    assert d.start_effects == [StateChange("", MONITORING, "start"), EnableFollower(False), Listen(True)]
    assert d.state == MONITORING


def test_start_with_open_incidents_is_calling_for_help(table):
    d = Driver(table, open_incidents=2)
    assert d.state == CALLING_FOR_HELP
    assert EnableFollower(False) in d.start_effects and Listen(False) in d.start_effects
    assert "2 unacknowledged" in _of(d.start_effects, StateChange)[-1].reason
    d.m.on_acknowledged(1, d.t + 1)
    assert d.state == CALLING_FOR_HELP
    effects = d.m.on_acknowledged(0, d.t + 2)
    assert d.state == MONITORING and Listen(True) in effects


def test_clock_and_order_misuse(table):
    m = ReactionMachine(table)
    with pytest.raises(RuntimeError, match="start"):
        m.tick(0.0)
    m.start(10.0)
    with pytest.raises(RuntimeError, match="twice"):
        m.start(11.0)
    with pytest.raises(ValueError, match="backwards"):
        m.tick(9.0)
    with pytest.raises(ValueError, match="not finite"):
        m.tick(float("nan"))


def test_deterministic(table):
    def run():
        d = Driver(table)
        out = [d.activity("running"), d.speaking(True, 0.1), d.speaking(False, 2.0),
               d.activity("falling down", 1.0), d.tick(30.0), d.hear("yes", 1.0), d.tick(40.0)]
        return out
    assert run() == run()


# --- running or jumping: warnings and their rate limit ---------------------------------

def test_warning_ends_when_spoken_and_is_rate_limited(table):
    d = Driver(table)
    running = table.reactions["running"]
    said = d.activity("running")
    assert d.state == WARNING and _says(said) == [running.text]
    effects = d.done(said, dt=2.0)
    assert d.state == MONITORING and Listen(True) in effects
    # the same warning is not repeated within repeat_after (from when it was said)
    assert _says(d.activity("running", dt=5.0)) == [] and d.state == MONITORING
    d.at(running.repeat_after - 7.0 - 0.01)
    assert _says(d.activity("running")) == []
    assert _says(d.activity("running", dt=0.02)) == [running.text]


def test_rate_limit_is_per_text(table):
    d = Driver(table)
    d.done(d.activity("running"), dt=1.0)
    assert _says(d.activity("jumping", dt=1.0)) == [table.reactions["jumping"].text]


def test_rate_limit_shared_by_entries_with_the_same_text(raw_table):
    t = _table(raw_table, activities__jumping={"action": "warn", "text": "No sport here.", "repeat_after": 30},
               activities__running={"action": "warn", "text": "No sport here.", "repeat_after": 30})
    d = Driver(t)
    d.done(d.activity("running"), dt=1.0)
    assert _says(d.activity("jumping", dt=1.0)) == []


def test_warning_ends_on_say_speaking_edges(table):
    d = Driver(table)
    d.activity("running")
    d.speaking(True, dt=0.2)
    assert d.state == WARNING
    d.speaking(False, dt=2.0)
    assert d.state == MONITORING


def test_speaking_edge_from_an_earlier_utterance_does_not_end_a_later_one(table):
    d = Driver(table)
    d.speaking(True)              # somebody else speaks
    d.activity("running", dt=0.5)  # asked after the rise
    d.speaking(False, dt=0.5)
    assert d.state == WARNING
    d.speaking(True, dt=0.1)
    d.speaking(False, dt=2.0)
    assert d.state == MONITORING


def test_warning_ends_on_speech_timeout_when_say_never_reports(table):
    d = Driver(table)
    d.activity("running")
    d.tick(table.speech.timeout - 0.01)
    assert d.state == WARNING
    effects = d.tick(0.02)
    assert d.state == MONITORING and "no end of speech" in _of(effects, StateChange)[0].reason


def test_warning_ends_when_say_fails(table):
    d = Driver(table)
    effects = d.done(d.activity("running"), ok=False)
    assert d.state == MONITORING and "say failed" in _of(effects, StateChange)[0].reason


def test_fall_while_warning_is_asked_after_the_warning(table):
    d = Driver(table)
    said = d.activity("running")
    effects = d.activity("falling down", dt=0.5)
    assert d.state == WARNING and not _says(effects)
    effects = d.done(said, dt=1.0)
    assert d.state == ASKING and _says(effects) == [table.dialogue.question]


def test_other_activities_while_warning_are_ignored(table):
    d = Driver(table)
    d.activity("running")
    assert _says(d.activity("jumping", dt=0.5)) == [] and d.state == WARNING


def test_empty_warning_text_cannot_hang_the_machine(table):
    t = ReactionTable(dict(table.reactions, running=rx.Reaction("running", rx.WARN, "", 5.0)), table.phrases)
    d = Driver(t)
    d.activity("running")
    assert d.state == MONITORING


# --- falling down: the help dialogue ---------------------------------------------------

def test_fall_asks_then_listens_for_the_configured_time(table):
    d = Driver(table)
    asked = d.activity("falling down")
    assert d.state == ASKING and Listen(False) in asked
    effects = d.done(asked, dt=1.5)
    assert d.state == WAITING_FOR_ANSWER and Listen(True) in effects
    assert d.m.status(d.t).time_left == pytest.approx(table.dialogue.answer_timeout)
    assert d.m.status(d.t + 4).time_left == pytest.approx(table.dialogue.answer_timeout - 4)


@pytest.mark.parametrize("answer", ["yes", "help", "please help me", "Yes please"])
def test_yes_calls_for_help(table, answer):
    d = Driver(table)
    d.to_waiting()
    effects = d.hear(answer)
    assert d.state == CALLING_FOR_HELP
    [call] = _of(effects, CallForHelp)
    assert call.answer == normalise_phrase(answer) and call.activity.label == "falling down"
    assert call.activity.posteriors == (0.9, 0.1)
    assert _says(effects) == [table.dialogue.yes_text] and Listen(False) in effects


def test_the_question_and_a_no_are_reported_for_the_journal(table):
    d = Driver(table)
    asked = d.activity("falling down")
    [help_asked] = _of(asked, rx.HelpAsked)
    assert help_asked.activity.label == "falling down" and help_asked.activity.posteriors == (0.9, 0.1)
    d.done(asked, dt=1.0)
    # the first "no" closes nothing: a crash before the dialogue ends still calls for help
    assert not _of(d.hear("no", dt=1.0), rx.HelpDeclined)


def test_silence_calls_for_help_at_the_timeout(table):
    d = Driver(table)
    asked = d.activity("falling down")
    d.done(asked, dt=1.0)
    assert d.tick(table.dialogue.answer_timeout - 0.01) == [] and d.state == WAITING_FOR_ANSWER
    effects = d.tick(0.02)
    assert d.state == CALLING_FOR_HELP
    [call] = _of(effects, CallForHelp)
    assert call.answer == "" and call.reason == f"no answer within {table.dialogue.answer_timeout:g} s"
    assert _says(effects) == [table.dialogue.no_answer_text]


def test_late_answer_after_the_deadline_does_not_undo_the_call(table):
    d = Driver(table)
    asked = d.activity("falling down")
    d.done(asked, dt=1.0)
    effects = d.hear("no", dt=table.dialogue.answer_timeout + 5)  # no tick ran in between
    assert d.state == CALLING_FOR_HELP and len(_of(effects, CallForHelp)) == 1


def test_question_that_is_never_reported_spoken_still_listens(table):
    d = Driver(table)
    d.activity("falling down")
    d.tick(table.speech.timeout)
    assert d.state == WAITING_FOR_ANSWER
    d.tick(table.dialogue.answer_timeout)
    assert d.state == CALLING_FOR_HELP


def test_other_phrases_and_activities_while_waiting_are_ignored(table):
    d = Driver(table)
    d.to_waiting()
    for effects in (d.hear("follow me"), d.hear("me"), d.activity("running"), d.activity("falling down")):
        assert not _says(effects) and not _of(effects, CallForHelp)
    assert d.state == WAITING_FOR_ANSWER


def test_activities_and_speech_while_asking_are_ignored(table):
    d = Driver(table)
    d.activity("falling down")
    assert not _says(d.activity("running", dt=0.2))
    assert not _of(d.hear("yes", dt=0.2), CallForHelp)  # own speech: the question is being said
    assert d.state == ASKING


# --- a "no" alone never ends a fall (docs/reaction.md) ----------------------------------

def test_a_first_no_asks_again_and_closes_nothing(table):
    d = Driver(table)
    d.to_waiting()
    effects = d.hear("no")
    assert d.state == ASKING and _says(effects) == [table.dialogue.confirm_question]
    assert Listen(False) in effects
    assert not _of(effects, CallForHelp) and not _of(effects, rx.HelpDeclined)
    assert d.m.status(d.t).reason == "answered 'no': asking again"
    d.done(effects, dt=1.5)
    assert d.state == WAITING_FOR_ANSWER
    assert d.m.status(d.t).time_left == pytest.approx(table.dialogue.confirm_timeout)


def test_silence_to_the_second_question_calls_for_help(table):
    d = Driver(table)
    d.to_second_question()
    left = d.m.status(d.t).time_left
    assert left < table.dialogue.confirm_timeout
    assert not _of(d.tick(left - 0.01), CallForHelp) and d.state == WAITING_FOR_ANSWER
    effects = d.tick(0.02)
    [call] = _of(effects, CallForHelp)
    assert d.state == CALLING_FOR_HELP and call.answer == "" and "second question" in call.reason
    assert call.activity.label == "falling down"
    assert _says(effects) == [table.dialogue.no_answer_text]


@pytest.mark.parametrize("answer", ["yes", "help me"])
def test_yes_to_the_second_question_calls_for_help(table, answer):
    d = Driver(table)
    d.to_second_question()
    effects = d.hear(answer)
    [call] = _of(effects, CallForHelp)
    assert d.state == CALLING_FOR_HELP and call.answer == answer
    assert _says(effects) == [table.dialogue.yes_text]


@pytest.mark.parametrize("upright", ["walking", "standing still", "sitting down",
                                     "working on computer", "talking on the phone"])
def test_seen_up_then_a_second_no_ends_without_help(table, upright):
    d = Driver(table)
    d.to_second_question()
    seen = d.activity(upright, dt=WINDOW)   # the window starts after the fall decision's end
    assert d.state == WAITING_FOR_ANSWER and not _says(seen)
    assert any("seen up" in n.text for n in _of(seen, Note))
    effects = d.hear("no")
    assert d.state == MONITORING and not _of(effects, CallForHelp)
    assert _of(effects, rx.HelpDeclined) == [rx.HelpDeclined("no")]
    assert _says(effects) == [table.dialogue.no_text]
    assert d.m.status(d.t).reason == f"answered 'no' twice and seen up ({upright!r})"
    assert not _of(d.tick(table.dialogue.get_up_timeout), CallForHelp)  # no deadline left


def test_a_second_no_then_seen_up_ends_without_help(table):
    d = Driver(table)
    fall_at = d.t
    d.to_second_question()
    effects = d.hear("no")
    assert d.state == WAITING_FOR_ANSWER and _says(effects) == [table.dialogue.get_up_text]
    assert not _of(effects, rx.HelpDeclined) and not _of(effects, CallForHelp)
    d.done(effects, dt=1.0)
    assert d.m.status(d.t).time_left == pytest.approx(fall_at + table.dialogue.get_up_timeout - d.t)
    up = d.activity("walking", dt=3.0)
    assert d.state == MONITORING and _of(up, rx.HelpDeclined) == [rx.HelpDeclined("no")]
    assert _says(up) == [table.dialogue.no_text]


def test_a_person_still_down_gets_help_at_get_up_timeout_whatever_they_said(table):
    d = Driver(table)
    fall_at = d.t
    d.to_second_question()
    d.done(d.hear("no"), dt=1.0)
    d.hear("no", dt=1.0)                       # a third "no" changes nothing
    for _ in range(3):                          # lying: classifica decides falling down again
        assert not _of(d.activity("falling down", dt=5.0), CallForHelp)
    assert d.state == WAITING_FOR_ANSWER
    assert not _of(d.m.tick(fall_at + table.dialogue.get_up_timeout - 0.01), CallForHelp)
    d.t = fall_at + table.dialogue.get_up_timeout
    effects = d.tick()
    [call] = _of(effects, CallForHelp)
    assert d.state == CALLING_FOR_HELP and call.answer == "" and call.activity.label == "falling down"
    assert call.reason == (f"not seen up within {table.dialogue.get_up_timeout:g} s of the fall "
                           "decision (answered 'no' 3 time(s))")
    assert _says(effects) == [table.dialogue.not_up_text]


def test_the_get_up_deadline_runs_through_the_second_question(raw_table):
    t = _table(raw_table, ask_for_help__get_up_timeout=3.0)
    d = Driver(t)
    asked = d.activity("falling down")
    d.done(asked, dt=1.0)
    d.hear("no", dt=1.0)                        # the second question is being said
    assert d.state == ASKING
    [call] = _of(d.tick(1.0), CallForHelp)
    assert d.state == CALLING_FOR_HELP and "not seen up within 3 s" in call.reason


def test_an_upright_decision_over_frames_of_the_fall_does_not_count(table):
    d = Driver(table)
    d.to_second_question()
    # decided now, but over a window that began before the fall decision's window ended
    stale = d.activity("walking", window=60.0)
    assert any("not counted as seen up" in n.text for n in _of(stale, Note))
    d.hear("no", dt=0.5)
    assert d.state == WAITING_FOR_ANSWER
    [call] = _of(d.tick(table.dialogue.get_up_timeout), CallForHelp)
    assert "not seen up" in call.reason


def test_an_upright_decision_without_window_stamps_does_not_count(table):
    d = Driver(table)
    d.to_second_question()
    d.m.on_activity(ev("standing still"), d.t)  # window_start 0: unknown
    d.hear("no", dt=0.5)
    assert d.state == WAITING_FOR_ANSWER


def test_a_fall_decision_after_being_seen_up_must_be_followed_by_getting_up_again(table):
    d = Driver(table)
    d.to_second_question()
    d.activity("standing still", dt=WINDOW)
    fell = d.activity("falling down", dt=1.0)
    assert any("seen up again" in n.text for n in _of(fell, Note)) and not _says(fell)
    d.hear("no", dt=0.5)
    assert d.state == WAITING_FOR_ANSWER
    d.activity("walking", dt=WINDOW)
    assert d.state == MONITORING


@pytest.mark.parametrize("label", ["running", "jumping", "other"])
def test_decisions_that_are_not_upright_do_not_count(table, label):
    d = Driver(table)
    d.to_second_question()
    effects = d.activity(label, dt=WINDOW, is_risk=label != "other")
    assert not _says(effects) and d.state == WAITING_FOR_ANSWER
    d.hear("no", dt=0.5)
    assert d.state == WAITING_FOR_ANSWER


def test_upright_activities_are_configurable(raw_table):
    t = _table(raw_table, ask_for_help__upright_activities=["walking"])
    d = Driver(t)
    d.to_second_question()
    d.activity("sitting down", dt=WINDOW)
    d.hear("no", dt=0.5)
    assert d.state == WAITING_FOR_ANSWER
    d.activity("walking", dt=WINDOW)
    assert d.state == MONITORING


def test_a_real_fall_soon_after_a_false_one_is_asked(table):
    """A false fall answered "no" (and confirmed, the person seen up), then a real fall 10 s
    after that "no": it is asked (the old ask_again_after of 20 s would have dropped it)."""
    d = Driver(table)
    d.to_second_question()
    d.activity("standing still", dt=WINDOW)
    first_no_to_now = WINDOW + 1.0 + table.speech.echo_guard + 0.1
    ended = d.hear("no")
    assert d.state == MONITORING
    d.done(ended, dt=1.0)
    effects = d.activity("falling down", dt=10.0 - first_no_to_now - 1.0)
    assert d.state == ASKING and _says(effects) == [table.dialogue.question]
    assert len(_of(effects, rx.HelpAsked)) == 1


def test_the_removed_ask_again_after_key_is_an_error(raw_table):
    with pytest.raises(ReactionTableError, match="ask_for_help.ask_again_after: removed"):
        _table(raw_table, ask_for_help__ask_again_after=20.0)


# --- the table and the recogniser's grammar --------------------------------------------

def test_the_shipped_table_and_grammar_agree(table):
    from assisted_living.speech.vocabulary import Vocabulary
    grammar = REPO / "config" / "vocabulary" / "thesis.yaml"
    unused = table.check_grammar(Vocabulary.load(grammar).phrases, str(grammar))
    assert unused == ["please"]


def test_a_table_phrase_the_recogniser_cannot_say_is_an_error(raw_table):
    t = _table(raw_table, phrases__stop_following=["no", "stop"])
    with pytest.raises(ReactionTableError) as info:
        t.check_grammar(["yes", "no", "follow me", "help"], "thesis.yaml")
    text = str(info.value)
    assert "phrases.stop_following: 'stop' is not in the recogniser's grammar (thesis.yaml)" in text
    assert "phrases.yes: 'please help me'" in text and "invalid reaction table" in text
    assert "'no'" not in text


# --- the robot's own voice -------------------------------------------------------------

def test_results_while_speaking_or_within_the_echo_guard_are_ignored(table):
    d = Driver(table)
    asked = d.activity("falling down")
    d.done(asked, dt=1.0)
    effects = d.hear("no", dt=table.speech.echo_guard - 0.01)
    assert d.state == WAITING_FOR_ANSWER and "own voice" in _of(effects, Note)[0].text
    d.speaking(True, dt=0.1)  # say reports speech (e.g. another node's utterance)
    d.hear("yes", dt=0.5)
    assert d.state == WAITING_FOR_ANSWER
    d.speaking(False, dt=0.1)
    d.hear("yes", dt=table.speech.echo_guard - 0.01)
    assert d.state == WAITING_FOR_ANSWER
    d.hear("yes", dt=0.02)
    assert d.state == CALLING_FOR_HELP


def test_own_speech_filter_can_be_disabled(raw_table):
    t = _table(raw_table, speech__ignore_own_speech=False)
    d = Driver(t)
    d.done(d.activity("falling down"), dt=1.0)
    d.speaking(True)
    d.hear("yes")
    assert d.state == CALLING_FOR_HELP


# --- calling for help ------------------------------------------------------------------

def test_calling_for_help_holds_until_every_incident_is_acknowledged(table):
    d = Driver(table)
    d.to_waiting()
    d.hear("yes")
    for effects in (d.activity("falling down", dt=1.0), d.activity("running"), d.hear("follow me", dt=5.0),
                    d.tick(600.0)):
        assert not _says(effects) and not _of(effects, CallForHelp) and not _of(effects, EnableFollower)
    assert d.state == CALLING_FOR_HELP
    effects = d.m.on_acknowledged(0, d.t + 1)
    assert d.state == MONITORING and Listen(True) in effects
    assert d.m.on_acknowledged(0, d.t + 2) == []


def _helped_and_acknowledged(d):
    """Fall -> "yes" -> help called -> the caregiver acknowledges: monitoring again."""
    d.to_waiting()
    d.hear("yes")
    d.m.on_acknowledged(0, d.at(30.0).t)
    assert d.state == MONITORING
    return d.t


def test_a_person_still_down_after_help_is_not_asked_again_until_a_long_lie(table):
    d = Driver(table)
    acknowledged = _helped_and_acknowledged(d)
    again_after = table.dialogue.still_down_ask_again_after
    called = acknowledged - 30.0
    for dt in (1.0, 5.0, 40.0):                  # the lying windows still decide "falling down"
        effects = d.activity("falling down", dt=dt)
        assert not _says(effects) and not _of(effects, HelpAsked) and d.state == MONITORING
        assert any("the same incident" in n.text for n in _of(effects, Note))
    effects = d.activity("falling down", dt=called + again_after - d.t)   # a long lie
    assert d.state == ASKING and _says(effects) == [table.dialogue.question]
    assert any("still down" in n.text for n in _of(effects, Note))


def test_seen_up_after_help_a_new_fall_is_asked_at_once(table):
    d = Driver(table)
    _helped_and_acknowledged(d)
    over_the_fall = d.activity("standing still", window=60.0)   # frames from before the call
    assert not any("seen up" in n.text for n in _of(over_the_fall, Note))
    assert not _says(d.activity("falling down", dt=1.0))
    up = d.activity("walking", dt=WINDOW)        # frames after the fall: seen up
    assert any("seen up" in n.text for n in _of(up, Note))
    effects = d.activity("falling down", dt=2.0)
    assert d.state == ASKING and _says(effects) == [table.dialogue.question]


# --- following -------------------------------------------------------------------------

def test_follow_me_enables_the_follower(table):
    d = Driver(table)
    d.tracking(True, user=7)
    effects = d.hear("follow me", dt=0.1)
    assert d.state == FOLLOWING and EnableFollower(True) in effects
    assert _says(effects) == [table.following.start_text]
    assert d.m.status(d.t).following_user == 7


def test_follow_me_with_nobody_tracked_is_refused(table):
    d = Driver(table)
    effects = d.hear("follow me")
    assert d.state == MONITORING and _says(effects) == [table.following.cannot_follow_text]
    assert not _of(effects, EnableFollower)
    d.tracking(True, user=3, dt=20.0)
    d.hear("follow me", dt=table.following.tracking_stale_after)  # stale tracking
    assert d.state == MONITORING


def test_follow_me_without_requiring_a_tracked_person(raw_table):
    t = _table(raw_table, following__require_tracked_person=False)
    d = Driver(t)
    assert EnableFollower(True) in d.hear("follow me") and d.state == FOLLOWING
    d.tick(t.following.lost_timeout - 0.1)
    d.tracking(True, user=4)  # any user counts as the person
    d.tick(t.following.lost_timeout)
    assert d.state == FOLLOWING
    d.tick(t.following.tracking_stale_after)  # silent since the tracking message
    assert d.state == MONITORING


@pytest.mark.parametrize("phrase", ["no", "No!"])
def test_stop_phrases_end_following(table, phrase):
    d = Driver(table)
    d.to_following()
    effects = d.hear(phrase)
    assert d.state == MONITORING and EnableFollower(False) in effects
    assert _says(effects) == [table.following.stop_text]


def test_following_ends_when_the_person_is_lost_for_lost_timeout(table):
    d = Driver(table)
    d.to_following()
    d.tracking(False)
    lost = table.following.lost_timeout
    d.tick(lost - 0.01)
    d.tracking(False)
    assert d.state == FOLLOWING
    assert d.m.status(d.t).time_left == pytest.approx(0.01)
    effects = d.tick(0.02)
    assert d.state == MONITORING and EnableFollower(False) in effects
    assert _says(effects) == [table.following.lost_text]
    assert f"person lost for {lost:g} s" in _of(effects, StateChange)[0].reason


def test_person_found_again_before_the_timeout_keeps_following(table):
    d = Driver(table)
    d.to_following()
    d.tracking(False)
    d.tracking(True, user=7, dt=table.following.lost_timeout - 0.5)
    for _ in range(10):  # tracked at 1 Hz: never lost
        d.tracking(True, user=7, dt=1.0)
    assert d.state == FOLLOWING


def test_another_user_counts_as_the_person_lost(table):
    d = Driver(table)
    d.to_following()
    for _ in range(int(table.following.lost_timeout) + 1):
        d.tracking(True, user=8, dt=1.0)
    assert d.state == MONITORING


def test_silent_tracking_counts_as_lost_after_stale_after(table):
    d = Driver(table)
    d.tracking(True, user=7)
    last_tracked = d.t
    d.hear("follow me", dt=0.1)
    f = table.following
    end = last_tracked + f.tracking_stale_after + f.lost_timeout
    d.tick(end - 0.01 - d.t)  # one late tick: the lost time counts from when it went stale
    assert d.state == FOLLOWING
    d.tick(0.02)
    assert d.state == MONITORING


def test_warning_while_following_keeps_following(table):
    d = Driver(table)
    d.to_following()
    effects = d.activity("running")
    assert d.state == FOLLOWING and _says(effects) == [table.reactions["running"].text]
    assert not _of(effects, EnableFollower)
    assert _says(d.activity("running", dt=1.0)) == []  # still rate-limited


def test_fall_while_following_stops_the_follower_and_asks(table):
    d = Driver(table)
    d.to_following()
    effects = d.activity("falling down")
    assert d.state == ASKING and EnableFollower(False) in effects
    assert _says(effects) == [table.dialogue.question]


def test_follower_failure_ends_following(table):
    d = Driver(table)
    d.to_following()
    effects = d.m.on_follower_result(True, False, d.t)
    assert d.state == MONITORING and EnableFollower(False) in effects
    assert _says(effects) == [table.following.failed_text]
    effects = d.m.on_follower_result(False, False, d.t)
    assert _of(effects, Note) and d.state == MONITORING


def test_follow_me_is_only_heard_while_monitoring(table):
    d = Driver(table)
    d.tracking(True, user=7)
    d.activity("running")
    assert d.hear("follow me", dt=1.0)[0].text.endswith("should be off: ignored")  # warning
    d.tick(table.speech.timeout)  # the warning timed out: monitoring
    d.tracking(True, user=7)
    d.hear("follow me", dt=1.0)
    assert d.state == FOLLOWING
    d2 = Driver(table)
    d2.tracking(True, user=7)
    d2.to_waiting()
    d2.hear("follow me")
    assert d2.state == WAITING_FOR_ANSWER


def test_follow_me_while_already_following_is_ignored(table):
    d = Driver(table)
    d.to_following()
    assert d.hear("follow me") == [Note("debug", "heard 'follow me': nothing to do in state following")]


# --- listening -------------------------------------------------------------------------

def test_recogniser_only_during_the_question_without_listen_while_monitoring(raw_table):
    t = _table(raw_table, speech__listen_while_monitoring=False)
    d = Driver(t)
    assert Listen(False) in d.start_effects
    asked = d.activity("falling down")
    assert not _of(asked, Listen)
    assert Listen(True) in d.done(asked, dt=1.0)
    again = d.hear("no", dt=1.0)
    assert Listen(False) in again                  # while the second question is said
    assert Listen(True) in d.done(again, dt=1.0)
    d.activity("standing still", dt=5.0)
    assert Listen(False) in d.hear("no", dt=1.0)   # the dialogue ended: monitoring
    effects = d.hear("follow me", dt=5.0)
    assert d.state == MONITORING and not _says(effects) and "should be off" in effects[0].text
