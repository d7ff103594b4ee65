"""The reaction module (thesis section 4.5, figures 4.5 and 4.6), without ROS.

* ``ReactionTable``: the look-up table of ``config/reactions.yaml`` (activity -> reaction,
  the help dialogue, following, the phrases that mean yes / no / follow / stop), validated
  at load with every error listed.
* ``ReactionMachine``: the decision tree of figure 4.6 as a pure, deterministic state machine.
  Every input carries ``now`` (seconds of a monotonic clock); it returns a list of effects
  (``Say``, ``Listen``, ``EnableFollower``, ``CallForHelp``, ``StateChange``, ``Note``) for
  the caller to carry out. No threads, no I/O, no rospy.
* ``IncidentJournal``: the JSON-lines journal of incidents and acknowledgements, each line
  flushed and fsynced; a corrupt line is reported and skipped.
* ``AlertBook``: the open incidents, their repeat schedule and acknowledgement, restored
  from the journal at start.
* ``Notifier``: runs the configured caregiver command with the incident as JSON.

docs/reaction.md has the decision tree, the table format and the safety decisions.
"""
import difflib
import json
import math
import os
import re
import signal
import subprocess
import threading
import time
import uuid
from dataclasses import dataclass, field, replace
from typing import Callable, Dict, FrozenSet, List, Optional, Sequence, Tuple

import yaml

from . import activities

# ---------------------------------------------------------------------------------------
# States and actions

MONITORING = "monitoring"
WARNING = "warning"
ASKING = "asking"
WAITING_FOR_ANSWER = "waiting_for_answer"
CALLING_FOR_HELP = "calling_for_help"
FOLLOWING = "following"
STATES = (MONITORING, WARNING, ASKING, WAITING_FOR_ANSWER, CALLING_FOR_HELP, FOLLOWING)

MONITOR = "monitor"
WARN = "warn"
ASK_FOR_HELP = "ask_for_help"
ACTIONS = (MONITOR, WARN, ASK_FOR_HELP)

# Intents a recognised phrase can carry (config key under `phrases`).
YES = "yes"
NO = "no"
FOLLOW = "follow"
STOP_FOLLOWING = "stop_following"
INTENTS = (YES, NO, FOLLOW, STOP_FOLLOWING)


# ---------------------------------------------------------------------------------------
# The table

class ReactionTableError(ValueError):
    """A reaction table that cannot be used; the message lists every problem found."""


@dataclass(frozen=True)
class Reaction:
    """What to do for one activity label."""
    label: str
    action: str
    text: str = ""              # warn: the warning; ask_for_help: the question ("" = default)
    repeat_after: float = 0.0   # warn: the same text is not said again within this time (s)
    min_confidence: float = 0.0  # decisions below this posterior are only monitored


@dataclass(frozen=True)
class HelpDialogue:
    question: str = "Do you need help?"
    answer_timeout: float = 10.0
    yes_text: str = "I am calling for help."
    no_text: str = "OK, I will keep monitoring."
    no_answer_text: str = "I did not hear an answer. I am calling for help."
    ask_again_after: float = 20.0


@dataclass(frozen=True)
class FollowingRules:
    start_text: str = "OK, I will follow you."
    stop_text: str = "OK, I will stop following you."
    lost_text: str = "I cannot see you any more. I will stop following."
    cannot_follow_text: str = "Sorry, I cannot see you, so I cannot follow you."
    failed_text: str = "Sorry, I cannot follow you now."
    lost_timeout: float = 5.0
    tracking_stale_after: float = 2.5
    require_tracked_person: bool = True


@dataclass(frozen=True)
class SpeechRules:
    timeout: float = 10.0
    echo_guard: float = 0.5
    ignore_own_speech: bool = True
    listen_while_monitoring: bool = True


@dataclass(frozen=True)
class UnknownActivity:
    action: str = MONITOR
    risk_action: str = ASK_FOR_HELP


def normalize_phrase(text: str) -> str:
    """Lower case, letters, apostrophes and single spaces: ``" Please, HELP me! "`` ->
    ``"please help me"`` (the form the recogniser publishes on recognizer/output)."""
    return " ".join(re.sub(r"[^a-z' ]+", " ", str(text).lower()).split())


_TOP_KEYS = ("version", "activities", "extra_labels", "unknown_activity", "ask_for_help",
             "following", "phrases", "speech")
_REACTION_KEYS = {MONITOR: ("action", "min_confidence"),
                  WARN: ("action", "text", "repeat_after", "min_confidence"),
                  ASK_FOR_HELP: ("action", "text", "min_confidence")}


class _Checker:
    """Collects validation errors so one load reports all of them."""

    def __init__(self):
        self.errors: List[str] = []

    def error(self, where, message):
        self.errors.append(f"{where}: {message}")

    def mapping(self, value, where) -> dict:
        if value is None:
            return {}
        if not isinstance(value, dict):
            self.error(where, f"must be a mapping, got {type(value).__name__}")
            return {}
        return value

    def keys(self, mapping, allowed, where):
        for key in mapping:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                self.error(where, f"unknown key {key!r}{hint}; allowed: {', '.join(allowed)}")

    def number(self, mapping, key, default, where, minimum=0.0, strict=False, maximum=None):
        value = mapping.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.error(f"{where}.{key}", f"must be a finite number, got {value!r}")
            return default
        if value < minimum or (strict and value == minimum) or (maximum is not None and value > maximum):
            bound = f"> {minimum:g}" if strict else f">= {minimum:g}"
            if maximum is not None:
                bound += f" and <= {maximum:g}"
            self.error(f"{where}.{key}", f"must be {bound}, got {value!r}")
            return default
        return float(value)

    def text(self, mapping, key, default, where, required=False):
        value = mapping.get(key, default)
        if not isinstance(value, str):
            self.error(f"{where}.{key}", f"must be a string, got {value!r}")
            return default
        if required and not value.strip():
            self.error(f"{where}.{key}", "must not be empty")
        return value.strip()

    def flag(self, mapping, key, default, where):
        value = mapping.get(key, default)
        if not isinstance(value, bool):
            self.error(f"{where}.{key}", f"must be true or false, got {value!r}")
            return default
        return value


@dataclass(frozen=True)
class ReactionTable:
    """The validated content of ``config/reactions.yaml`` (format in docs/reaction.md)."""
    reactions: Dict[str, Reaction]
    phrases: Dict[str, FrozenSet[str]]
    dialogue: HelpDialogue = field(default_factory=HelpDialogue)
    following: FollowingRules = field(default_factory=FollowingRules)
    speech: SpeechRules = field(default_factory=SpeechRules)
    unknown: UnknownActivity = field(default_factory=UnknownActivity)
    source: str = "<dict>"

    @classmethod
    def load(cls, path) -> "ReactionTable":
        path = os.fspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f)
        except OSError as e:
            raise ReactionTableError(f"{path}: cannot read the reaction table: {e.strerror}") from e
        except yaml.YAMLError as e:
            raise ReactionTableError(f"{path}: not valid YAML: {e}") from e
        return cls.from_dict(data, source=path)

    @classmethod
    def from_dict(cls, data, source="<dict>") -> "ReactionTable":
        c = _Checker()
        data = c.mapping(data, "table")
        c.keys(data, _TOP_KEYS, "table")
        if data.get("version", 1) != 1:
            c.error("version", f"only version 1 is known, got {data.get('version')!r}")

        extra = data.get("extra_labels") or []
        if not isinstance(extra, list) or not all(isinstance(x, str) and x.strip() for x in extra):
            c.error("extra_labels", "must be a list of non-empty label strings")
            extra = []
        known_labels = list(activities.THESIS_ACTIVITIES) + [x.strip() for x in extra]

        reactions = {}
        entries = c.mapping(data.get("activities"), "activities")
        if not entries:
            c.error("activities", "the table lists no activity")
        for label, entry in entries.items():
            where = f"activities.{label}"
            if not isinstance(label, str) or label not in known_labels:
                close = difflib.get_close_matches(str(label), known_labels, n=1)
                hint = f"did you mean {close[0]!r}? " if close else ""
                c.error(where, f"unknown activity label; {hint}known labels: "
                               f"{', '.join(known_labels)} (add others to extra_labels)")
                continue
            entry = c.mapping(entry, where)
            action = entry.get("action")
            if action not in ACTIONS:
                c.error(f"{where}.action", f"must be one of {', '.join(ACTIONS)}, got {action!r}")
                continue
            c.keys(entry, _REACTION_KEYS[action], where)
            text = c.text(entry, "text", "", where, required=(action == WARN))
            repeat_after = c.number(entry, "repeat_after", 30.0, where) if action == WARN else 0.0
            min_confidence = c.number(entry, "min_confidence", 0.0, where, maximum=1.0)
            reactions[label] = Reaction(label, action, text, repeat_after, min_confidence)

        u = c.mapping(data.get("unknown_activity"), "unknown_activity")
        c.keys(u, ("action", "risk_action"), "unknown_activity")
        unknown_actions = {}
        for key, default in (("action", MONITOR), ("risk_action", ASK_FOR_HELP)):
            unknown_actions[key] = u.get(key, default)
            if unknown_actions[key] not in (MONITOR, ASK_FOR_HELP):
                c.error(f"unknown_activity.{key}",
                        f"must be monitor or ask_for_help, got {unknown_actions[key]!r}")
        unknown = UnknownActivity(**unknown_actions)

        d = c.mapping(data.get("ask_for_help"), "ask_for_help")
        c.keys(d, tuple(HelpDialogue.__dataclass_fields__), "ask_for_help")
        base = HelpDialogue()
        dialogue = HelpDialogue(
            question=c.text(d, "question", base.question, "ask_for_help", required=True),
            answer_timeout=c.number(d, "answer_timeout", base.answer_timeout, "ask_for_help", strict=True),
            yes_text=c.text(d, "yes_text", base.yes_text, "ask_for_help"),
            no_text=c.text(d, "no_text", base.no_text, "ask_for_help"),
            no_answer_text=c.text(d, "no_answer_text", base.no_answer_text, "ask_for_help"),
            ask_again_after=c.number(d, "ask_again_after", base.ask_again_after, "ask_for_help"))

        f = c.mapping(data.get("following"), "following")
        c.keys(f, tuple(FollowingRules.__dataclass_fields__), "following")
        fb = FollowingRules()
        following = FollowingRules(
            **{k: c.text(f, k, getattr(fb, k), "following")
               for k in ("start_text", "stop_text", "lost_text", "cannot_follow_text", "failed_text")},
            lost_timeout=c.number(f, "lost_timeout", fb.lost_timeout, "following", strict=True),
            tracking_stale_after=c.number(f, "tracking_stale_after", fb.tracking_stale_after,
                                          "following", strict=True),
            require_tracked_person=c.flag(f, "require_tracked_person", fb.require_tracked_person,
                                          "following"))

        s = c.mapping(data.get("speech"), "speech")
        c.keys(s, tuple(SpeechRules.__dataclass_fields__), "speech")
        sb = SpeechRules()
        speech = SpeechRules(
            timeout=c.number(s, "timeout", sb.timeout, "speech", strict=True),
            echo_guard=c.number(s, "echo_guard", sb.echo_guard, "speech"),
            ignore_own_speech=c.flag(s, "ignore_own_speech", sb.ignore_own_speech, "speech"),
            listen_while_monitoring=c.flag(s, "listen_while_monitoring", sb.listen_while_monitoring,
                                           "speech"))

        p = c.mapping(data.get("phrases"), "phrases")
        # YAML 1.1 reads unquoted yes/no keys as booleans.
        p = {({True: YES, False: NO}.get(k, k) if isinstance(k, bool) else k): v for k, v in p.items()}
        c.keys(p, INTENTS, "phrases")
        phrases = {}
        for intent in INTENTS:
            values = p.get(intent)
            if not isinstance(values, list) or not values:
                c.error(f"phrases.{intent}", "must be a non-empty list of phrases")
                phrases[intent] = frozenset()
                continue
            normalized = []
            for v in values:
                n = normalize_phrase(v) if isinstance(v, str) else ""
                if not n:
                    hint = " (quote yes/no/on/off in YAML)" if isinstance(v, bool) else ""
                    c.error(f"phrases.{intent}", f"{v!r} is not a phrase of letters and spaces{hint}")
                normalized.append(n)
            phrases[intent] = frozenset(x for x in normalized if x)
        for a, b in ((YES, NO), (YES, FOLLOW), (NO, FOLLOW), (YES, STOP_FOLLOWING),
                     (FOLLOW, STOP_FOLLOWING)):
            both = phrases.get(a, frozenset()) & phrases.get(b, frozenset())
            if both:
                c.error("phrases", f"{', '.join(sorted(map(repr, both)))} cannot mean both {a} and {b}")

        if c.errors:
            raise ReactionTableError(f"{source}: invalid reaction table:\n  " + "\n  ".join(c.errors))
        return cls(reactions, phrases, dialogue, following, speech, unknown, source)

    def reaction_for(self, label: str, confidence: float, is_risk: bool) -> Tuple[Reaction, str]:
        """The reaction to one decision and, when it is not the table's own entry, why."""
        reaction = self.reactions.get(label)
        if reaction is None:
            action = self.unknown.risk_action if is_risk else self.unknown.action
            kind = "risk " if is_risk else ""
            return Reaction(label, action), f"{kind}label {label!r} is not in the table: {action}"
        if confidence < reaction.min_confidence:
            return (Reaction(label, MONITOR),
                    f"{label!r} at confidence {confidence:.2f} < {reaction.min_confidence:.2f}: monitor")
        return reaction, ""

    def intents(self, text: str) -> FrozenSet[str]:
        """Every intent whose phrase list holds ``text`` (normalised, exact match)."""
        phrase = normalize_phrase(text)
        return frozenset(i for i in INTENTS if phrase in self.phrases.get(i, ()))


# ---------------------------------------------------------------------------------------
# Inputs and effects of the machine

@dataclass(frozen=True)
class ActivityEvent:
    """One activity decision of classifica (assisted_living/Activity)."""
    label: str
    confidence: float = 1.0
    is_risk: bool = False
    user_id: int = 0
    class_names: Tuple[str, ...] = ()
    posteriors: Tuple[float, ...] = ()
    stamp: float = 0.0
    early: bool = False

    @classmethod
    def from_message(cls, msg) -> "ActivityEvent":
        """From an assisted_living/Activity message (duck-typed: no message import here)."""
        return cls(label=str(msg.label), confidence=float(msg.confidence), is_risk=bool(msg.is_risk),
                   user_id=int(msg.user_id), class_names=tuple(msg.class_names),
                   posteriors=tuple(float(p) for p in msg.posteriors),
                   stamp=msg.header.stamp.to_sec(), early=bool(msg.early))


@dataclass(frozen=True)
class Say:
    text: str
    utterance_id: int


@dataclass(frozen=True)
class Listen:
    """Start (True) or stop (False) the speech recogniser."""
    enabled: bool


@dataclass(frozen=True)
class EnableFollower:
    enabled: bool


@dataclass(frozen=True)
class CallForHelp:
    activity: Optional[ActivityEvent]
    answer: str      # the recognised answer, "" when none came
    reason: str


@dataclass(frozen=True)
class HelpAsked:
    """The help question is asked about ``activity``: journal it, so a crash before the
    answer does not lose the fall."""
    activity: ActivityEvent


@dataclass(frozen=True)
class HelpDeclined:
    """The person answered the help question with no (``answer``)."""
    answer: str


@dataclass(frozen=True)
class StateChange:
    previous: str
    state: str
    reason: str


@dataclass(frozen=True)
class Note:
    """Something worth a log line (level: debug, info, warn)."""
    level: str
    text: str


@dataclass(frozen=True)
class ReactionStatus:
    state: str
    previous_state: str
    reason: str
    activity: str
    time_in_state: float
    time_left: float      # s until the pending timeout, -1 when none runs
    listening: bool
    following_user: int


class ReactionMachine:
    """The decision tree of thesis figure 4.6 (section 4.5) as a deterministic state machine.

    Call ``start(now)`` first, then ``on_*`` for each input and ``tick(now)`` periodically
    (every call also runs the timers that expired). ``now`` is seconds of a monotonic clock
    and must never decrease. Each call returns the effects to carry out, in order.
    """

    def __init__(self, table: ReactionTable):
        self.table = table
        self._now: Optional[float] = None
        self._out: List[object] = []
        self._state = MONITORING
        self._previous = ""
        self._reason = "not started"
        self._entered_at = 0.0
        self._last_activity = ""
        self._next_utterance = 1
        self._pending: Dict[int, float] = {}     # utterance id -> when it was asked for
        self._awaiting: Optional[int] = None     # the utterance WARNING/ASKING waits for
        self._say_speaking = False
        self._speaking_rose_at = -math.inf
        self._speech_ended_at = -math.inf
        self._warned_at: Dict[str, float] = {}   # warning text -> when it was last said
        self._deferred: Optional[Tuple[Reaction, ActivityEvent]] = None
        self._trigger: Optional[ActivityEvent] = None
        self._deadline: Optional[float] = None
        self._no_answer_at = -math.inf           # when the last "no" was heard
        self._listening: Optional[bool] = None
        self._tracked_user: Optional[int] = None
        self._tracked_at = -math.inf
        self._follow_user: Optional[int] = None
        self._follow_started = -math.inf
        self._unseen_since: Optional[float] = None

    # --- public inputs -----------------------------------------------------------------
    @property
    def state(self) -> str:
        return self._state

    def start(self, now: float, open_incidents: int = 0) -> List[object]:
        """Initial effects: the follower off (a restart never leaves the robot following),
        the recogniser as the state wants, and calling_for_help if incidents are still open."""
        if self._now is not None:
            raise RuntimeError("ReactionMachine.start called twice")
        self._now = float(now)
        self._out = []
        self._entered_at = self._now
        self._emit(StateChange("", MONITORING, "start"))
        self._previous, self._reason = "", "start"
        self._out.append(EnableFollower(False))
        if open_incidents > 0:
            self._set_state(CALLING_FOR_HELP,
                            f"{open_incidents} unacknowledged incident(s) restored from the journal")
        return self._finish()

    def tick(self, now: float) -> List[object]:
        self._begin(now)
        return self._finish()

    def on_activity(self, event: ActivityEvent, now: float) -> List[object]:
        self._begin(now)
        self._handle_activity(event)
        return self._finish()

    def on_speech(self, text: str, now: float) -> List[object]:
        """A recogniser result (recognizer/output)."""
        self._begin(now)
        self._handle_speech(text)
        return self._finish()

    def on_speech_done(self, utterance_id: int, now: float, ok: bool = True) -> List[object]:
        """The say service returned for ``utterance_id`` (ok=False: say failed or is down)."""
        self._begin(now)
        self._finish_utterance(utterance_id, "spoken" if ok else "say failed, continuing")
        return self._finish()

    def on_speaking(self, speaking: bool, now: float) -> List[object]:
        """say/speaking: a falling edge ends every utterance asked for before it rose."""
        self._begin(now)
        if speaking and not self._say_speaking:
            self._speaking_rose_at = self._now
        if not speaking and self._say_speaking:
            self._speech_ended_at = self._now
            for uid, asked_at in sorted(self._pending.items()):
                if asked_at <= self._speaking_rose_at:
                    self._finish_utterance(uid, "spoken")
        self._say_speaking = bool(speaking)
        return self._finish()

    def on_tracking(self, tracked: bool, user_id: int, now: float) -> List[object]:
        """tracking_state: TRACKED (with its user) or LOST."""
        self._begin(now)
        if tracked:
            self._tracked_user, self._tracked_at = int(user_id), self._now
        else:
            self._tracked_user = None
        if self._state == FOLLOWING:
            self._check_person_seen()
        return self._finish()

    def on_follower_result(self, enabled: bool, ok: bool, now: float) -> List[object]:
        """The follower/enable call came back; a failed enable ends following."""
        self._begin(now)
        if not ok:
            self._note("warn", f"the follower could not be {'enabled' if enabled else 'disabled'}")
            if enabled and self._state == FOLLOWING:
                self._stop_following("the follower could not be enabled", self.table.following.failed_text)
        return self._finish()

    def on_acknowledged(self, open_incidents: int, now: float) -> List[object]:
        """Incidents were acknowledged; with none left open, back to monitoring."""
        self._begin(now)
        if open_incidents <= 0 and self._state == CALLING_FOR_HELP:
            self._set_state(MONITORING, "every incident acknowledged")
        return self._finish()

    def status(self, now: float) -> ReactionStatus:
        now = float(now)
        time_left = -1.0
        if self._state == WAITING_FOR_ANSWER and self._deadline is not None:
            time_left = max(0.0, self._deadline - now)
        elif self._state in (WARNING, ASKING) and self._awaiting in self._pending:
            time_left = max(0.0, self._pending[self._awaiting] + self.table.speech.timeout - now)
        elif self._state == FOLLOWING and self._unseen_since is not None:
            time_left = max(0.0, self._unseen_since + self.table.following.lost_timeout - now)
        follow_user = self._follow_user if self._follow_user is not None else 0
        return ReactionStatus(self._state, self._previous, self._reason, self._last_activity,
                              max(0.0, now - self._entered_at), time_left, bool(self._listening),
                              follow_user if self._state == FOLLOWING else 0)

    # --- internals ---------------------------------------------------------------------
    def _begin(self, now):
        if self._now is None:
            raise RuntimeError("ReactionMachine.start must be called first")
        now = float(now)
        if not math.isfinite(now) or now < self._now:
            raise ValueError(f"the clock went backwards or is not finite: {now} after {self._now}")
        self._now = now
        self._out = []
        self._run_timers()

    def _finish(self) -> List[object]:
        self._sync_listening()
        out, self._out = self._out, []
        return out

    def _emit(self, effect):
        self._out.append(effect)

    def _note(self, level, text):
        self._out.append(Note(level, text))

    def _set_state(self, state, reason):
        if state == self._state:
            return
        self._out.append(StateChange(self._state, state, reason))
        self._previous, self._state, self._reason = self._state, state, reason
        self._entered_at = self._now
        if state != WAITING_FOR_ANSWER:
            self._deadline = None
        self._sync_listening()

    def _wants_listening(self) -> bool:
        if self._state == WAITING_FOR_ANSWER:
            return True
        if self._state in (MONITORING, FOLLOWING):
            return self.table.speech.listen_while_monitoring
        return False

    def _sync_listening(self):
        wanted = self._wants_listening()
        if wanted != self._listening:
            self._listening = wanted
            self._out.append(Listen(wanted))

    def _say(self, text) -> Optional[int]:
        if not text:
            return None
        uid = self._next_utterance
        self._next_utterance += 1
        self._pending[uid] = self._now
        self._out.append(Say(text, uid))
        return uid

    def _own_speech_active(self) -> bool:
        return bool(self._pending) or self._say_speaking or \
            self._now < self._speech_ended_at + self.table.speech.echo_guard

    def _run_timers(self):
        timeout = self.table.speech.timeout
        for uid, asked_at in sorted(self._pending.items()):
            if self._now - asked_at >= timeout:
                self._finish_utterance(uid, f"no end of speech reported within {timeout:g} s")
        if self._state == WAITING_FOR_ANSWER and self._deadline is not None and self._now >= self._deadline:
            self._call_for_help("", f"no answer within {self.table.dialogue.answer_timeout:g} s")
        if self._state == FOLLOWING:
            self._check_person_seen()

    def _finish_utterance(self, uid, how):
        if uid not in self._pending:
            return
        del self._pending[uid]
        self._speech_ended_at = max(self._speech_ended_at, self._now)
        if uid == self._awaiting:
            self._awaiting = None
            self._after_awaited_speech(how)

    def _after_awaited_speech(self, how):
        if self._state == WARNING:
            self._set_state(MONITORING, f"warning {how}")
            if self._deferred is not None:
                reaction, event = self._deferred
                self._deferred = None
                self._ask(reaction, event)
        elif self._state == ASKING:
            self._set_state(WAITING_FOR_ANSWER, f"question {how}")
            self._deadline = self._now + self.table.dialogue.answer_timeout

    def _handle_activity(self, event: ActivityEvent):
        reaction, why = self.table.reaction_for(event.label, event.confidence, event.is_risk)
        if why:
            self._note("info", why)
        if reaction.action == MONITOR:
            return
        if self._state in (MONITORING, FOLLOWING):
            self._last_activity = event.label
            if reaction.action == WARN:
                self._warn(reaction)
            else:
                self._ask(reaction, event)
        elif self._state == WARNING and reaction.action == ASK_FOR_HELP:
            self._deferred = (reaction, event)
            self._note("info", f"{event.label!r} while warning: asking once the warning is spoken")
        else:
            self._note("info", f"{event.label!r} ignored in state {self._state}")

    def _warn(self, reaction: Reaction):
        last = self._warned_at.get(reaction.text)
        if last is not None and self._now - last < reaction.repeat_after:
            self._note("debug", f"{reaction.label!r}: warning said {self._now - last:.1f} s ago, "
                                f"not repeated within {reaction.repeat_after:g} s")
            return
        self._warned_at[reaction.text] = self._now
        if self._state == FOLLOWING:
            self._say(reaction.text)  # warned while following: keep following
            return
        self._set_state(WARNING, f"{reaction.label}: warning")
        self._await(self._say(reaction.text))

    def _ask(self, reaction: Reaction, event: ActivityEvent):
        since_no = self._now - self._no_answer_at
        if since_no < self.table.dialogue.ask_again_after:
            self._note("info", f"{event.label!r}: answered 'no' {since_no:.1f} s ago, not asked again "
                               f"within {self.table.dialogue.ask_again_after:g} s")
            return
        self._last_activity = event.label
        if self._state == FOLLOWING:
            self._stop_following(f"{event.label}: following interrupted", "", next_state=None)
        self._trigger = event
        self._set_state(ASKING, f"{event.label}: asking")
        self._emit(HelpAsked(event))
        self._await(self._say(reaction.text or self.table.dialogue.question))

    def _await(self, uid):
        """WARNING and ASKING move on when utterance ``uid`` ends."""
        self._awaiting = uid
        if uid is None:
            self._after_awaited_speech("skipped (no text)")

    def _handle_speech(self, text):
        phrase = normalize_phrase(text)
        intents = self.table.intents(phrase)
        if not self._listening:
            self._note("info", f"heard {phrase!r} while the recogniser should be off: ignored")
            return
        if self.table.speech.ignore_own_speech and self._own_speech_active():
            self._note("info", f"heard {phrase!r} while the robot speaks: ignored as its own voice")
            return
        if self._state == WAITING_FOR_ANSWER and YES in intents:
            self._call_for_help(phrase, f"answered {phrase!r}")
        elif self._state == WAITING_FOR_ANSWER and NO in intents:
            self._no_answer_at = self._now
            self._trigger = None
            self._set_state(MONITORING, f"answered {phrase!r}")
            self._emit(HelpDeclined(phrase))
            self._say(self.table.dialogue.no_text)
        elif self._state == MONITORING and FOLLOW in intents:
            self._start_following(phrase)
        elif self._state == FOLLOWING and STOP_FOLLOWING in intents:
            self._stop_following(f"heard {phrase!r}", self.table.following.stop_text)
        else:
            self._note("debug", f"heard {phrase!r}: nothing to do in state {self._state}")

    def _call_for_help(self, answer, reason):
        self._set_state(CALLING_FOR_HELP, reason)
        self._emit(CallForHelp(self._trigger, answer, reason))
        self._trigger = None
        self._say(self.table.dialogue.yes_text if answer else self.table.dialogue.no_answer_text)

    def _person_seen(self) -> bool:
        if self._tracked_user is None:
            return False
        if self._now - self._tracked_at >= self.table.following.tracking_stale_after:
            return False
        return self._follow_user is None or self._tracked_user == self._follow_user

    def _check_person_seen(self):
        if self._person_seen():
            self._unseen_since = None
            return
        if self._unseen_since is None:
            stale_at = self._tracked_at + self.table.following.tracking_stale_after
            silent = self._tracked_user is not None and self._now >= stale_at and \
                (self._follow_user is None or self._tracked_user == self._follow_user)
            self._unseen_since = max(stale_at, self._follow_started) if silent else self._now
        lost_timeout = self.table.following.lost_timeout
        if self._now - self._unseen_since >= lost_timeout:
            self._stop_following(f"person lost for {lost_timeout:g} s", self.table.following.lost_text)

    def _start_following(self, phrase):
        rules = self.table.following
        seen = self._person_seen()
        if rules.require_tracked_person and not seen:
            self._note("info", f"heard {phrase!r} but nobody is tracked: not following")
            self._say(rules.cannot_follow_text)
            return
        self._follow_user = self._tracked_user if seen else None
        self._follow_started = self._now
        self._unseen_since = None
        self._set_state(FOLLOWING, f"heard {phrase!r}")
        self._emit(EnableFollower(True))
        self._say(rules.start_text)

    def _stop_following(self, reason, text, next_state=MONITORING):
        self._emit(EnableFollower(False))
        self._follow_user = None
        self._unseen_since = None
        if next_state is not None:
            self._set_state(next_state, reason)
        self._say(text)


# ---------------------------------------------------------------------------------------
# The journal

class JournalError(OSError):
    """The journal cannot be opened or written."""


INCIDENT = "incident"
ACKNOWLEDGEMENT = "acknowledgement"
NOTIFICATION = "notification"
QUESTION = "question"
ANSWER = "answer"
_RECORD_FIELDS = {
    INCIDENT: ("id", "time", "activity", "answer", "reason"),
    ACKNOWLEDGEMENT: ("id", "time", "by"),
    NOTIFICATION: ("id", "time", "ok"),
    QUESTION: ("id", "time", "activity"),
    ANSWER: ("id", "time", "answer"),
}
RESTARTED_DURING_DIALOGUE = "the reaction node restarted during the help dialogue, no answer recorded"


class IncidentJournal:
    """Append-only JSON-lines file: one record per line, each flushed and fsynced.

    Records have a ``type`` (question, answer, incident, acknowledgement, notification) and an
    ``id`` (of the question or the incident).
    Reading reports each unreadable line (with its number) and keeps every other one.
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        self._lock = threading.Lock()

    def check_writable(self) -> None:
        """Create the journal (and its folder) if needed; raise JournalError if it cannot be written."""
        try:
            self._open_for_append().close()
        except OSError as e:
            raise JournalError(e.errno, f"journal {self.path} is not writable: {e.strerror}") from e

    def _open_for_append(self):
        folder = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(folder, exist_ok=True)
        created = not os.path.exists(self.path)
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        f = os.fdopen(fd, "ab")
        if created:
            os.fsync(fd)
            dir_fd = os.open(folder, os.O_RDONLY)
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)
        return f

    def append(self, record: dict) -> None:
        """Write ``record`` as one line, flush and fsync before returning."""
        line = json.dumps(record, sort_keys=True, ensure_ascii=False, allow_nan=False)
        with self._lock, self._open_for_append() as f:
            # A crash mid-write can leave a last line without its newline: start a new one.
            if f.tell() > 0 and not self._ends_with_newline():
                f.write(b"\n")
            f.write(line.encode("utf-8") + b"\n")
            f.flush()
            os.fsync(f.fileno())

    def _ends_with_newline(self) -> bool:
        with open(self.path, "rb") as r:
            r.seek(-1, os.SEEK_END)
            return r.read(1) == b"\n"

    def read(self) -> Tuple[List[dict], List[str]]:
        """Every valid record in file order, and one error string per line skipped."""
        records, errors = [], []
        try:
            with open(self.path, "rb") as f:
                raw_lines = f.read().split(b"\n")
        except FileNotFoundError:
            return records, errors
        for number, raw in enumerate(raw_lines, start=1):
            if not raw.strip():
                continue
            try:
                record = json.loads(raw.decode("utf-8"))
            except (UnicodeDecodeError, ValueError) as e:
                errors.append(f"{self.path}:{number}: not a JSON record ({e}), skipped")
                continue
            problem = _record_problem(record)
            if problem:
                errors.append(f"{self.path}:{number}: {problem}, skipped")
                continue
            records.append(record)
        return records, errors


def _record_problem(record) -> str:
    if not isinstance(record, dict):
        return "not a JSON object"
    kind = record.get("type")
    if kind not in _RECORD_FIELDS:
        return f"unknown record type {kind!r}"
    missing = [k for k in _RECORD_FIELDS[kind] if k not in record]
    if missing:
        return f"{kind} record without {', '.join(missing)}"
    if not isinstance(record["id"], str) or not record["id"]:
        return f"{kind} record with a bad id {record['id']!r}"
    if not isinstance(record["time"], (int, float)) or isinstance(record["time"], bool):
        return f"{kind} record with a bad time {record['time']!r}"
    return ""


def unresolved_question_records(records: Sequence[dict]) -> List[dict]:
    """The help questions with neither an answer record nor an incident that names them."""
    resolved = {r["id"] for r in records if r["type"] == ANSWER}
    resolved |= {r.get("question_id") for r in records if r["type"] == INCIDENT}
    return [r for r in records if r["type"] == QUESTION and r["id"] not in resolved]


def open_incident_records(records: Sequence[dict]) -> List[dict]:
    """The incident records with no acknowledgement after them, oldest first."""
    acknowledged = {r["id"] for r in records if r["type"] == ACKNOWLEDGEMENT}
    seen, result = set(), []
    for r in records:
        if r["type"] == INCIDENT and r["id"] not in acknowledged and r["id"] not in seen:
            seen.add(r["id"])
            result.append(r)
    return result


# ---------------------------------------------------------------------------------------
# Incidents and their alerts

def _iso_utc(t: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int((t % 1) * 1000):03d}Z"


def new_incident_id(wall_time: float) -> str:
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(wall_time)) + "-" + uuid.uuid4().hex[:8]


@dataclass
class Incident:
    """One call for help. ``time`` is wall-clock Unix seconds; the rest is the journal record."""
    id: str
    time: float
    activity: str
    answer: str
    reason: str
    user_id: int = 0
    confidence: float = 0.0
    class_names: List[str] = field(default_factory=list)
    posteriors: List[float] = field(default_factory=list)
    decision_stamp: float = 0.0
    question_id: str = ""             # the journaled help question that led to it
    restored: bool = False            # read back from the journal at start
    repeat: int = 0                   # alerts sent so far for this incident
    last_sent: Optional[float] = None  # machine clock of the last alert

    def to_record(self) -> dict:
        return {"type": INCIDENT, "id": self.id, "time": self.time, "time_iso": _iso_utc(self.time),
                "activity": self.activity, "answer": self.answer, "reason": self.reason,
                "user_id": self.user_id, "confidence": self.confidence,
                "class_names": list(self.class_names), "posteriors": list(self.posteriors),
                "decision_stamp": self.decision_stamp, "question_id": self.question_id}

    @classmethod
    def from_record(cls, r: dict) -> "Incident":
        return cls(id=r["id"], time=float(r["time"]), activity=str(r["activity"]),
                   answer=str(r["answer"]), reason=str(r["reason"]), user_id=int(r.get("user_id", 0)),
                   confidence=float(r.get("confidence", 0.0)),
                   class_names=[str(x) for x in r.get("class_names", [])],
                   posteriors=[float(x) for x in r.get("posteriors", [])],
                   decision_stamp=float(r.get("decision_stamp", 0.0)),
                   question_id=str(r.get("question_id", "")), restored=True)

    def payload(self) -> dict:
        """What the notifier gets: the record plus the alert's repeat count."""
        data = self.to_record()
        del data["type"]
        data.update(repeat=self.repeat, restored=self.restored)
        return data


def _activity_fields(a: Optional[ActivityEvent]) -> dict:
    if a is None:
        return dict(activity="", user_id=0, confidence=0.0, class_names=[], posteriors=[],
                    decision_stamp=0.0)
    return dict(activity=a.label, user_id=a.user_id, confidence=a.confidence,
                class_names=list(a.class_names), posteriors=list(a.posteriors), decision_stamp=a.stamp)


class AlertBook:
    """The open incidents: journaled when raised, re-alerted every ``repeat_period`` s until
    acknowledged, restored from the journal by ``restore()``.

    ``now`` is the caller's monotonic clock (the repeat schedule); journal times come from
    ``wall_clock``. A journal that cannot be written never stops an alert: the error is
    returned for logging and the incident stays open in memory.
    """

    def __init__(self, journal: IncidentJournal, repeat_period: float,
                 wall_clock: Callable[[], float] = time.time,
                 id_factory: Callable[[float], str] = new_incident_id):
        if not (isinstance(repeat_period, (int, float)) and repeat_period > 0):
            raise ValueError(f"repeat_period must be > 0 s, got {repeat_period!r}")
        self.journal = journal
        self.repeat_period = float(repeat_period)
        self.wall_clock = wall_clock
        self.id_factory = id_factory
        self._open: Dict[str, Incident] = {}
        self._question = ""  # id of the help question asked and not yet resolved

    @property
    def open_incidents(self) -> List[Incident]:
        return list(self._open.values())

    def restore(self) -> List[str]:
        """Load every unacknowledged incident of the journal, and turn every help question left
        without answer or incident (the node died mid-dialogue) into a new incident, as silence
        would have. Returns the skipped-line and journal errors."""
        records, errors = self.journal.read()
        for r in open_incident_records(records):
            try:
                incident = Incident.from_record(r)
            except (TypeError, ValueError) as e:
                errors.append(f"{self.journal.path}: incident {r['id']}: unusable record ({e}), skipped")
                continue
            self._open.setdefault(incident.id, incident)
        for q in unresolved_question_records(records):
            try:
                fields = dict(activity=str(q["activity"]), user_id=int(q.get("user_id", 0)),
                              confidence=float(q.get("confidence", 0.0)),
                              class_names=[str(x) for x in q.get("class_names", [])],
                              posteriors=[float(x) for x in q.get("posteriors", [])],
                              decision_stamp=float(q.get("decision_stamp", 0.0)))
            except (TypeError, ValueError) as e:
                fields = dict(activity=str(q.get("activity", "")))
                errors.append(f"{self.journal.path}: question {q['id']}: partly unusable ({e})")
            wall = float(self.wall_clock())
            incident = Incident(id=self.id_factory(wall), time=wall, answer="",
                                reason=RESTARTED_DURING_DIALOGUE, question_id=q["id"], restored=True,
                                **fields)
            self._open[incident.id] = incident
            error = self._append(incident.to_record())
            if error:
                errors.append(error)
        return errors

    def open_question(self, activity: ActivityEvent) -> Tuple[str, str]:
        """Journal that the help question is asked about ``activity``; returns its id and a
        journal error ("" when written). The next incident or ``close_question`` resolves it."""
        wall = float(self.wall_clock())
        self._question = self.id_factory(wall)
        record = {"type": QUESTION, "id": self._question, "time": wall, "time_iso": _iso_utc(wall),
                  **_activity_fields(activity)}
        return self._question, self._append(record)

    def close_question(self, answer: str) -> str:
        """Journal the 'no' answer to the open question (nothing if none is open)."""
        if not self._question:
            return ""
        wall = float(self.wall_clock())
        record = {"type": ANSWER, "id": self._question, "time": wall, "time_iso": _iso_utc(wall),
                  "answer": answer}
        self._question = ""
        return self._append(record)

    def raise_incident(self, call: CallForHelp) -> Tuple[Incident, str]:
        """Journal a new incident (resolving the open question); returns it and a journal error
        ("" when written)."""
        wall = float(self.wall_clock())
        incident = Incident(id=self.id_factory(wall), time=wall, answer=call.answer, reason=call.reason,
                            question_id=self._question, **_activity_fields(call.activity))
        self._question = ""
        self._open[incident.id] = incident
        return incident, self._append(incident.to_record())

    def due(self, now: float) -> List[Incident]:
        """The incidents whose alert must be sent now (never sent, or sent ``repeat_period`` ago);
        marks them sent."""
        result = []
        for incident in self._open.values():
            if incident.last_sent is None or now - incident.last_sent >= self.repeat_period:
                incident.last_sent = float(now)
                result.append(replace(incident))
                incident.repeat += 1
        return result

    def acknowledge(self, incident_id: str = "", by: str = "") -> Tuple[List[Incident], str]:
        """Close one incident (or every open one when ``incident_id`` is empty) and journal it.
        Returns the closed incidents and a journal error ("" when written); an unknown id closes
        nothing."""
        ids = [incident_id] if incident_id else list(self._open)
        closed, errors = [], []
        for i in ids:
            incident = self._open.pop(i, None)
            if incident is None:
                continue
            wall = float(self.wall_clock())
            error = self._append({"type": ACKNOWLEDGEMENT, "id": i, "time": wall,
                                  "time_iso": _iso_utc(wall), "by": by or "unknown"})
            if error:
                errors.append(error)
            closed.append(incident)
        return closed, "; ".join(errors)

    def record_notification(self, incident: Incident, result: "NotifierResult") -> str:
        wall = float(self.wall_clock())
        return self._append({"type": NOTIFICATION, "id": incident.id, "time": wall,
                             "time_iso": _iso_utc(wall), "repeat": incident.repeat,
                             "ok": result.ok, "returncode": result.returncode,
                             "message": result.message})

    def _append(self, record) -> str:
        try:
            self.journal.append(record)
            return ""
        except (OSError, ValueError) as e:
            return f"journal {self.journal.path}: could not write a {record['type']} record: {e}"


# ---------------------------------------------------------------------------------------
# The notifier

@dataclass(frozen=True)
class NotifierResult:
    ok: bool
    returncode: Optional[int]
    message: str


class Notifier:
    """Runs ``command`` (an argv list, no shell) once per alert, with the incident as JSON on
    stdin and in the environment (ASSISTED_LIVING_INCIDENT, ASSISTED_LIVING_INCIDENT_ID,
    ASSISTED_LIVING_ALERT_REPEAT). A command running longer than ``timeout`` s is killed with
    its process group. An empty command only reports that nobody was notified."""

    def __init__(self, command: Sequence[str] = (), timeout: float = 10.0):
        if isinstance(command, str) or not all(isinstance(a, str) and a for a in command):
            raise ValueError(f"notifier command must be a list of non-empty strings, got {command!r}")
        if not (isinstance(timeout, (int, float)) and not isinstance(timeout, bool) and timeout > 0):
            raise ValueError(f"notifier timeout must be > 0 s, got {timeout!r}")
        self.command = list(command)
        self.timeout = float(timeout)

    def notify(self, payload: dict) -> NotifierResult:
        text = json.dumps(payload, sort_keys=True, ensure_ascii=False)
        if not self.command:
            return NotifierResult(True, None, "no notifier command configured: incident only logged")
        env = dict(os.environ, ASSISTED_LIVING_INCIDENT=text,
                   ASSISTED_LIVING_INCIDENT_ID=str(payload.get("id", "")),
                   ASSISTED_LIVING_ALERT_REPEAT=str(payload.get("repeat", 0)))
        try:
            proc = subprocess.Popen(self.command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, env=env, start_new_session=True)
        except OSError as e:
            return NotifierResult(False, None, f"cannot run {self.command[0]}: {e.strerror or e}")
        try:
            out, err = proc.communicate(text.encode("utf-8"), timeout=self.timeout)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.communicate()
            return NotifierResult(False, None, f"{self.command[0]} killed after {self.timeout:g} s")
        tail = (err or out).decode("utf-8", "replace").strip().splitlines()[-3:]
        detail = (": " + " | ".join(tail)) if tail else ""
        if proc.returncode != 0:
            return NotifierResult(False, proc.returncode,
                                  f"{self.command[0]} exited with {proc.returncode}{detail}")
        return NotifierResult(True, 0, f"{self.command[0]} ok{detail}")


# ---------------------------------------------------------------------------------------
# `assisted-living reactions`: check a table, list a journal (no ROS needed)

def add_arguments(parser):
    parser.add_argument("--check", metavar="TABLE", help="validate a reaction table (reactions.yaml)")
    parser.add_argument("--journal", metavar="PATH", help="list the incidents of a journal")
    parser.add_argument("--open", action="store_true", help="with --journal: only unacknowledged incidents")


def run(args) -> int:
    if not args.check and not args.journal:
        print("nothing to do: give --check TABLE and/or --journal PATH")
        return 2
    status = 0
    if args.check:
        try:
            table = ReactionTable.load(args.check)
        except ReactionTableError as e:
            print(e)
            status = 1
        else:
            for label, r in table.reactions.items():
                detail = f" {r.text!r}" if r.text else ""
                if r.action == WARN:
                    detail += f", not repeated within {r.repeat_after:g} s"
                print(f"{label}: {r.action}{detail}")
            print(f"{args.check}: ok, {len(table.reactions)} activities")
    if args.journal:
        records, errors = IncidentJournal(args.journal).read()
        for error in errors:
            print(f"skipped: {error}")
        acknowledged = {r["id"]: r for r in records if r["type"] == ACKNOWLEDGEMENT}
        shown = open_incident_records(records) if args.open else [r for r in records if r["type"] == INCIDENT]
        for r in shown:
            ack = acknowledged.get(r["id"])
            state = f"acknowledged by {ack['by']} at {_iso_utc(ack['time'])}" if ack else "OPEN"
            answer = repr(r["answer"]) if r["answer"] else "no answer"
            print(f"{r['id']}  {_iso_utc(r['time'])}  {r['activity']}  {answer}  {state}")
        n_open = len(open_incident_records(records))
        print(f"{args.journal}: {len(shown)} incident(s) listed, {n_open} open, {len(errors)} line(s) skipped")
        status = max(status, 1 if errors else 0)
    return status
