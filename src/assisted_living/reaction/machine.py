"""The decision tree of thesis figure 4.6 (section 4.5) as a pure, deterministic state machine.

Every input carries ``now`` (seconds of a monotonic clock); each call returns the effects
(``Say``, ``Listen``, ``EnableFollower``, ``CallForHelp``, ``HelpAsked``, ``HelpDeclined``,
``StateChange``, ``Note``) for the caller to carry out. No threads, no I/O.
"""
import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

from ..speech.vocabulary import normalise_phrase
from .table import (ASK_FOR_HELP, FOLLOW, MONITOR, NO, STOP_FOLLOWING, WARN, YES, Reaction,
                    ReactionTable)

# The machine's states (assisted_living/ReactionState.state)
MONITORING = "monitoring"
WARNING = "warning"
ASKING = "asking"
WAITING_FOR_ANSWER = "waiting_for_answer"
CALLING_FOR_HELP = "calling_for_help"
FOLLOWING = "following"
STATES = (MONITORING, WARNING, ASKING, WAITING_FOR_ANSWER, CALLING_FOR_HELP, FOLLOWING)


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
    window_start: float = 0.0   # stamps of the first and last frames decided on (0 = unknown)
    window_end: float = 0.0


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
        self._trigger: Optional[ActivityEvent] = None  # the fall whose dialogue runs
        self._deadline: Optional[float] = None   # of the answer being waited for
        self._noes = 0                           # "no" answers heard in this dialogue
        self._no_phrase = ""                     # the last of them
        self._seen_up_as = ""                    # the upright decision seen since the fall
        self._up_deadline: Optional[float] = None  # not seen up by then: call for help
        # (when, the fall decision's window end) of the last call for help, until seen up after it
        self._helped: Optional[Tuple[float, float]] = None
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
        if self._state == WAITING_FOR_ANSWER:
            running = [t for t in (self._deadline, self._up_deadline) if t is not None]
            time_left = max(0.0, min(running) - now) if running else -1.0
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
        dialogue = self.table.dialogue
        if self._state == WAITING_FOR_ANSWER and self._deadline is not None and self._now >= self._deadline:
            if self._noes == 0:
                self._call_for_help("", f"no answer within {dialogue.answer_timeout:g} s")
            else:
                self._call_for_help("", f"answered 'no', then no answer to the second question "
                                        f"within {dialogue.confirm_timeout:g} s")
        if self._state in (ASKING, WAITING_FOR_ANSWER) and self._up_deadline is not None \
                and self._now >= self._up_deadline:
            self._call_for_help("", f"not seen up within {dialogue.get_up_timeout:g} s of the "
                                    f"fall decision (answered 'no' {self._noes} time(s))",
                                dialogue.not_up_text)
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
            dialogue = self.table.dialogue
            self._set_state(WAITING_FOR_ANSWER, f"{'second ' if self._noes else ''}question {how}")
            self._deadline = self._now + (dialogue.confirm_timeout if self._noes else dialogue.answer_timeout)

    def _handle_activity(self, event: ActivityEvent):
        reaction, why = self.table.reaction_for(event.label, event.confidence, event.is_risk)
        if why:
            self._note("info", why)
        if self._trigger is not None and self._state in (ASKING, WAITING_FOR_ANSWER):
            self._dialogue_activity(event, reaction)
            return
        if self._still_down_after_help(event, reaction):
            return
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

    def _dialogue_activity(self, event: ActivityEvent, reaction: Reaction):
        """A decision during a fall's dialogue: an upright one from frames after the fall
        shows the person up; another fall decision means they must be seen up again."""
        if reaction.action == ASK_FOR_HELP:
            if self._seen_up_as:
                self._note("info", f"{event.label!r} during the help dialogue: the person must be "
                                   "seen up again")
            self._seen_up_as = ""
            return
        if not self.table.is_upright(event.label):
            self._note("info", f"{event.label!r} ignored in state {self._state}")
            return
        if not (event.window_start > 0 and event.window_start >= self._trigger.window_end):
            self._note("info", f"{event.label!r} decided from frames before the end of the fall "
                               "decision's: not counted as seen up")
            return
        self._seen_up_as = event.label
        self._note("info", f"seen up ({event.label!r}) after the fall")
        if self._noes >= 2 and self._state == WAITING_FOR_ANSWER:
            self._end_dialogue_well()

    def _still_down_after_help(self, event: ActivityEvent, reaction: Reaction) -> bool:
        """After a call for help, until the person is seen up (an upright decision from frames
        after the fall), a fall decision is the same incident: not asked again, unless
        ``still_down_ask_again_after`` s have passed since the call (a long lie). Whether
        ``event`` is such a repeat."""
        if self._helped is None:
            return False
        called_at, fall_end = self._helped
        if self.table.is_upright(event.label) and 0 < event.window_start and fall_end <= event.window_start:
            self._helped = None
            self._note("info", f"seen up ({event.label!r}) after the fall that help was called for")
            return False
        if reaction.action != ASK_FOR_HELP or self._state not in (MONITORING, FOLLOWING):
            return False
        since = self._now - called_at
        if since >= self.table.dialogue.still_down_ask_again_after:
            self._helped = None
            self._note("info", f"{event.label!r}: still down {since:.0f} s after the call for "
                               "help: asking again")
            return False
        self._note("info", f"{event.label!r}: not seen up since help was called {since:.0f} s "
                           "ago: the same incident, not asked again")
        return True

    def _ask(self, reaction: Reaction, event: ActivityEvent):
        """Ask for help: the dialogue of docs/reaction.md. The person must be seen up within
        ``get_up_timeout`` s of this decision, or help is called whatever they answer."""
        self._last_activity = event.label
        if self._state == FOLLOWING:
            self._stop_following(f"{event.label}: following interrupted", "", next_state=None)
        self._trigger = event
        self._noes, self._seen_up_as = 0, ""
        self._up_deadline = self._now + self.table.dialogue.get_up_timeout
        self._set_state(ASKING, f"{event.label}: asking")
        self._emit(HelpAsked(event))
        self._await(self._say(reaction.text or self.table.dialogue.question))

    def _await(self, uid):
        """WARNING and ASKING move on when utterance ``uid`` ends."""
        self._awaiting = uid
        if uid is None:
            self._after_awaited_speech("skipped (no text)")

    def _handle_speech(self, text):
        phrase = normalise_phrase(text)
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
            self._answered_no(phrase)
        elif self._state == MONITORING and FOLLOW in intents:
            self._start_following(phrase)
        elif self._state == FOLLOWING and STOP_FOLLOWING in intents:
            self._stop_following(f"heard {phrase!r}", self.table.following.stop_text)
        else:
            self._note("debug", f"heard {phrase!r}: nothing to do in state {self._state}")

    def _answered_no(self, phrase):
        """A "no" never ends the dialogue alone: the first one is asked again, the second
        ends it only once the person has been seen up (else the get-up deadline runs on)."""
        dialogue = self.table.dialogue
        self._noes, self._no_phrase = self._noes + 1, phrase
        if self._noes == 1:
            self._set_state(ASKING, f"answered {phrase!r}: asking again")
            self._await(self._say(dialogue.confirm_question))
        elif self._noes == 2 and self._seen_up_as:
            self._end_dialogue_well()
        elif self._noes == 2:
            self._deadline = None  # only the get-up deadline runs now
            self._reason = f"answered {phrase!r} twice, not seen up yet"
            self._note("info", f"answered {phrase!r} twice: waiting up to "
                               f"{max(0.0, self._up_deadline - self._now):.1f} s more to see the person up")
            self._say(dialogue.get_up_text)
        else:
            self._note("debug", f"heard {phrase!r} again: still waiting to see the person up")

    def _end_dialogue_well(self):
        self._set_state(MONITORING, f"answered {self._no_phrase!r} twice and seen up "
                                    f"({self._seen_up_as!r})")
        self._trigger, self._up_deadline = None, None
        self._emit(HelpDeclined(self._no_phrase))
        self._say(self.table.dialogue.no_text)

    def _call_for_help(self, answer, reason, text=None):
        self._set_state(CALLING_FOR_HELP, reason)
        self._emit(CallForHelp(self._trigger, answer, reason))
        self._helped = (self._now, self._trigger.window_end if self._trigger is not None else 0.0)
        self._trigger, self._up_deadline = None, None
        if text is None:
            text = self.table.dialogue.yes_text if answer else self.table.dialogue.no_answer_text
        self._say(text)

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
