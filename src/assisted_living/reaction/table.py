"""The reaction table: the look-up table of ``config/reactions.yaml`` (activity -> reaction,
the help dialogue, following, the phrases that mean yes / no / follow / stop), validated at
load with every error listed (format in docs/reaction.md)."""
import difflib
import math
import os
from dataclasses import dataclass, field
from typing import Dict, FrozenSet, Iterable, List, Tuple

import yaml

from .. import activities
from ..speech.vocabulary import normalise_phrase

# Actions of the table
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


#: Activities that show the person up on their feet (or seated) by default: a "no" ends a
#: fall's dialogue only once classifica has decided one of them from frames after the fall.
UPRIGHT_ACTIVITIES = (activities.WALKING, activities.STANDING_STILL, activities.SITTING_DOWN,
                      activities.WORKING_ON_COMPUTER, activities.TALKING_ON_THE_PHONE)


@dataclass(frozen=True)
class HelpDialogue:
    """The help dialogue after a fall (thesis figure 4.6, made safe against a spurious "no":
    docs/reaction.md, "A "no" alone never ends a fall")."""
    question: str = "Do you need help?"
    answer_timeout: float = 10.0
    yes_text: str = "I am calling for help."
    no_text: str = "OK, I will keep monitoring."
    no_answer_text: str = "I did not hear an answer. I am calling for help."
    confirm_question: str = "I want to be sure. Do you need help?"
    confirm_timeout: float = 10.0
    get_up_text: str = "OK. I will call for help if I do not see you get up."
    get_up_timeout: float = 30.0
    not_up_text: str = "I cannot see you get up. I am calling for help."
    upright_activities: Tuple[str, ...] = UPRIGHT_ACTIVITIES
    still_down_ask_again_after: float = 120.0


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


def _upright_activities(c: _Checker, d: dict, default, known_labels, reactions) -> Tuple[str, ...]:
    where = "ask_for_help.upright_activities"
    value = d.get("upright_activities", list(default))
    if not isinstance(value, list) or not value or not all(isinstance(x, str) for x in value):
        c.error(where, f"must be a non-empty list of activity labels, got {value!r}")
        return tuple(default)
    labels = []
    for label in value:
        if label not in known_labels:
            close = difflib.get_close_matches(label, known_labels, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            c.error(where, f"unknown activity label {label!r}; {hint}known labels: "
                           f"{', '.join(known_labels)}")
        elif label in reactions and reactions[label].action == ASK_FOR_HELP:
            c.error(where, f"{label!r} asks for help, so it cannot show the person up")
        elif label not in labels:
            labels.append(label)
    return tuple(labels)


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
        if "ask_again_after" in d:
            c.error("ask_for_help.ask_again_after",
                    "removed: a \"no\" no longer ends a fall on its own, so every new fall decision "
                    "is asked (docs/reaction.md); delete the key")
            d = {k: v for k, v in d.items() if k != "ask_again_after"}
        c.keys(d, tuple(HelpDialogue.__dataclass_fields__), "ask_for_help")
        base = HelpDialogue()
        dialogue = HelpDialogue(
            question=c.text(d, "question", base.question, "ask_for_help", required=True),
            answer_timeout=c.number(d, "answer_timeout", base.answer_timeout, "ask_for_help", strict=True),
            yes_text=c.text(d, "yes_text", base.yes_text, "ask_for_help"),
            no_text=c.text(d, "no_text", base.no_text, "ask_for_help"),
            no_answer_text=c.text(d, "no_answer_text", base.no_answer_text, "ask_for_help"),
            confirm_question=c.text(d, "confirm_question", base.confirm_question, "ask_for_help",
                                    required=True),
            confirm_timeout=c.number(d, "confirm_timeout", base.confirm_timeout, "ask_for_help",
                                     strict=True),
            get_up_text=c.text(d, "get_up_text", base.get_up_text, "ask_for_help"),
            get_up_timeout=c.number(d, "get_up_timeout", base.get_up_timeout, "ask_for_help",
                                    strict=True),
            not_up_text=c.text(d, "not_up_text", base.not_up_text, "ask_for_help"),
            still_down_ask_again_after=c.number(d, "still_down_ask_again_after",
                                                base.still_down_ask_again_after, "ask_for_help",
                                                strict=True),
            upright_activities=_upright_activities(c, d, base.upright_activities, known_labels,
                                                   reactions))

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
                n = normalise_phrase(v) if isinstance(v, str) else ""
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

    def check_grammar(self, grammar_phrases: Iterable[str], grammar_source: str) -> List[str]:
        """Check the table's phrases against the recogniser's grammar (the phrases of its
        vocabulary file ``grammar_source``): a table phrase the recogniser can never produce
        raises ReactionTableError, in the table's error format. Returns the grammar's
        phrases that the table gives no meaning (they are heard and ignored)."""
        grammar = {normalise_phrase(p) for p in grammar_phrases}
        errors = [f"phrases.{intent}: {phrase!r} is not in the recogniser's grammar "
                  f"({grammar_source}), so it can never be heard"
                  for intent in INTENTS for phrase in sorted(self.phrases.get(intent, ()))
                  if phrase not in grammar]
        if errors:
            raise ReactionTableError(f"{self.source}: invalid reaction table:\n  " + "\n  ".join(errors))
        meant = set().union(*self.phrases.values())
        return sorted(grammar - meant)

    def is_upright(self, label: str) -> bool:
        """Whether a decision ``label`` shows the person up (``ask_for_help.upright_activities``)."""
        return label in self.dialogue.upright_activities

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
        phrase = normalise_phrase(text)
        return frozenset(i for i in INTENTS if phrase in self.phrases.get(i, ()))
