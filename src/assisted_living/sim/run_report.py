"""The simulated home's run, judged: what the demo monitor saw, the figures and checks of the
demo's summary, and its report (summary.json, summary.md, timeline.png, map.png).

No ROS here; ``nodes/demo_monitor`` feeds a :class:`RunReport` from the topics, prints its
:meth:`RunReport.status_line` every second and calls :func:`write_report`. Every ``on_*``
takes ``now`` (s, the ROS clock the stamps are on).
"""
import json
import math
import pathlib
import statistics
from dataclasses import dataclass
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

from ..activities import FALLING_DOWN, JUMPING, RISK_ACTIVITIES, THESIS_ACTIVITIES
from ..classifica_config import ClassificaConfig
from ..follower import FACING, FOLLOWING, STEP_ASIDE, FollowerParams
from ..reaction import ASKING, WAITING_FOR_ANSWER, WARNING, IncidentJournal
from ..sequence_io import atomic_write_text
from ..speech.vocabulary import normalise_phrase
from .home import HomeState

FOLLOW_DISTANCE_TOLERANCE_M = 0.3  # around the follower's own follow_distance
MIN_FOLLOW_DISTANCE_M = 1.2
MIN_TRACKED_FRACTION = 0.90
MAX_QUESTION_LATENCY_S = 2.0
MAX_REVERSE_SPEED = 0.01          # m/s of odometry noise allowed before a motion counts as reverse
WARN_GRACE_S = 10.0               # s after the jump during which its warning still counts
APPROACH_SPEED_MPS = 0.2          # a person closing in faster than this sets the distance, not the robot
FOLLOW_MODES = (FOLLOWING, FACING)
# The reaction states of a dialogue under way: the run does not end in one.
DIALOGUE_STATES = (WARNING, ASKING, WAITING_FOR_ANSWER)
UPRIGHT_TRUTH = tuple(a for a in THESIS_ACTIVITIES if a not in RISK_ACTIVITIES)


@dataclass
class DecisionRecord:
    time: float            # when it was received
    label: str
    truth: str             # majority ground truth over its window ("" if unknown)
    comparable: bool       # the truth is one of the model's classes
    early: bool
    confidence: float
    window: Tuple[float, float] = (0.0, 0.0)


@dataclass
class StateSample:
    """One home_sim/state tick with the robot's pose then."""

    time: float
    tracked: bool
    person_xy: Tuple[float, float]
    robot: Optional[Tuple[float, float, float]]    # x, y, yaw in the world frame
    started: bool
    finished: bool


class RunReport:
    """What the demo monitor saw, with the figures of its final summary.

    Ground truth arrives as changes (``on_ground_truth``); a decision is compared with the
    commonest true label over its window [window_start, window_end]; decisions whose truth
    is not a class of the model (transitions such as "standing up") are not comparable.
    ``warnings``: activity -> the reaction table's warning text (the jump's is checked);
    ``follow_phrases``: what the person says to be followed; ``window_s`` and
    ``follow_distance``: classifica's decision window and the follower's distance, as the
    nodes run with them.
    """

    def __init__(self, question: str = "Do you need help?", fall_label: str = FALLING_DOWN,
                 warnings: Optional[Mapping[str, str]] = None,
                 window_s: float = ClassificaConfig.window_s,
                 follow_phrases: SequenceType[str] = ("follow me", "please follow me"),
                 follow_distance: float = FollowerParams.follow_distance):
        self.follow_distance = float(follow_distance)
        self.question = normalise_phrase(question)
        self.fall_label = fall_label
        self.warnings = {k: normalise_phrase(v) for k, v in (warnings or {}).items()}
        self.window_s = float(window_s)
        self.follow_phrases = {normalise_phrase(p) for p in follow_phrases}
        self.start: Optional[float] = None
        self.truth: List[Tuple[float, str]] = []
        self.decisions: List[DecisionRecord] = []
        self.classes: List[str] = []
        self.events: List[Tuple[float, str]] = []
        self.robot_said: List[Tuple[float, str]] = []
        self.person_said: List[Tuple[float, str]] = []
        self.heard: List[Tuple[float, str]] = []
        self.alerts: List[Tuple[float, str, bool]] = []
        self.goals: List[float] = []
        self.tracked_times: List[float] = []
        self.reaction_states: List[Tuple[float, str]] = []
        self.follower_states: List[Tuple[float, str]] = []
        self.navigation_states: List[Tuple[float, str]] = []
        self.samples: List[StateSample] = []
        self.odometry: List[Tuple[float, float, float]] = []
        self.posteriors: List[Tuple[float, Tuple[float, ...]]] = []
        self.home: Optional[HomeState] = None      # the newest home_sim/state
        self.tracking: Optional[bool] = None       # the newest tracking_state: tracked?

    @classmethod
    def from_table(cls, question: str, table, window_s: float = ClassificaConfig.window_s,
                   follow_distance: float = FollowerParams.follow_distance) -> "RunReport":
        """A report checking the warnings and follow phrases of ``table`` (a ReactionTable)."""
        return cls(question, warnings={label: r.text for label, r in table.reactions.items()
                                       if r.action == "warn"},
                   window_s=window_s, follow_phrases=sorted(table.phrases.get("follow", ())),
                   follow_distance=follow_distance)

    # -- inputs -----------------------------------------------------------------------------
    def begin(self, now: float) -> None:
        self.start = now

    def on_ground_truth(self, label: str, now: float) -> None:
        if not self.truth or self.truth[-1][1] != label:
            self.truth.append((now, label))

    def on_event(self, name: str, now: float) -> None:
        self.events.append((now, name))

    def on_tracked(self, now: float) -> None:
        self.tracked_times.append(now)

    def on_goal(self, now: float) -> None:
        self.goals.append(now)

    def on_robot_said(self, text: str, now: float) -> None:
        self.robot_said.append((now, text))

    def on_person_said(self, text: str, now: float) -> None:
        self.person_said.append((now, text))

    def on_heard(self, text: str, now: float) -> None:
        self.heard.append((now, text))

    def on_alert(self, incident_id: str, acknowledged: bool, now: float) -> None:
        self.alerts.append((now, incident_id, acknowledged))

    @staticmethod
    def _change(states: list, state: str, now: float) -> None:
        if not states or states[-1][1] != state:
            states.append((now, state))

    def on_reaction_state(self, state: str, now: float) -> None:
        self._change(self.reaction_states, state, now)

    def on_follower_state(self, state: str, now: float) -> None:
        self._change(self.follower_states, state, now)

    def on_navigation_state(self, state: str, now: float) -> None:
        self._change(self.navigation_states, state, now)

    def on_state(self, sample: StateSample) -> None:
        self.samples.append(sample)

    def on_home_state(self, state: HomeState, robot: Optional[Tuple[float, float, float]],
                      now: float) -> None:
        """A home_sim/state, with the robot's pose (x, y, yaw in the world frame) then."""
        self.home = state
        self.on_state(StateSample(now, state.tracked, state.torso[:2], robot, state.started,
                                  state.finished))

    def on_tracking(self, tracked: bool, now: float) -> None:
        self.tracking = tracked
        if tracked:
            self.on_tracked(now)

    def on_odometry(self, linear: float, angular: float, now: float) -> None:
        self.odometry.append((now, float(linear), float(angular)))

    def on_posterior(self, classes: SequenceType[str], posterior: SequenceType[float],
                     now: float) -> None:
        if list(classes) != self.classes:
            self.classes = list(classes)
            self.posteriors = []
        self.posteriors.append((now, tuple(float(p) for p in posterior)))

    def on_decision(self, label: str, window_start: float, window_end: float, classes,
                    early: bool, confidence: float, now: float) -> DecisionRecord:
        truth = self.truth_over(window_start, window_end)
        record = DecisionRecord(now, label, truth, truth in set(classes), bool(early),
                                float(confidence), (float(window_start), float(window_end)))
        self.decisions.append(record)
        if not self.classes:
            self.classes = list(classes)
        return record

    def on_decided(self, decision, classes: SequenceType[str], now: float) -> DecisionRecord:
        """:meth:`on_decision` of a ``decision.Decision`` over the model's ``classes``."""
        return self.on_decision(decision.label, decision.window_start, decision.window_end,
                                classes, decision.early, decision.confidence, now)

    # -- derived ----------------------------------------------------------------------------
    def scenario_over(self) -> bool:
        """The scenario has played to its end and no dialogue is under way."""
        reaction = self.reaction_states[-1][1] if self.reaction_states else None
        return self.home is not None and self.home.finished and reaction not in DIALOGUE_STATES

    def status_line(self, elapsed: float, robot: Optional[Tuple[float, float, float]]) -> str:
        """One line of the run now: the robot's pose, the exploration, the person, tracking,
        the last decision against the truth, the reaction state and the open alerts."""
        pose = ("robot (unknown)" if robot is None else
                f"robot ({robot[0]:+5.2f}, {robot[1]:+5.2f}, {math.degrees(robot[2]):+4.0f} deg)")
        navigation = self.navigation_states[-1][1] if self.navigation_states else "-"
        s = self.home
        if s is None:
            person = "home_sim not up yet"
        else:
            seen = "tracked" if s.tracked else ("in view" if s.in_view else "not in view")
            where = (f" {s.person_depth:.1f} m {math.degrees(s.person_bearing):+3.0f} deg"
                     if s.kinect is not None and s.in_view else "")
            person = (f"scenario {s.scenario_time:5.1f}/{s.scenario_duration:.0f} s "
                      f"truth '{s.ground_truth}' person {seen}{where}")
        tracking = "-" if self.tracking is None else ("TRACKED" if self.tracking else "LOST")
        if not self.decisions:
            decision = "decision -"
        else:
            d = self.decisions[-1]
            verdict = ("=" if d.label == d.truth else "!=") if d.comparable else "~"
            decision = f"decision '{d.label}' {verdict} '{d.truth}'"
        reaction = self.reaction_states[-1][1] if self.reaction_states else "-"
        alerts = len({i for _, i, ack in self.alerts if not ack})
        return (f"[demo] {elapsed:5.1f}s {pose} {navigation} | {person} | tracking {tracking} | "
                f"{decision} | reaction {reaction} | alerts {alerts}")

    def got_up_after_fall(self) -> bool:
        """The ground truth shows the person up (an activity on their feet or seated) after
        their first fall."""
        labels = [label for _, label in self.truth]
        if FALLING_DOWN not in labels:
            return False
        after = labels[labels.index(FALLING_DOWN) + 1:]
        return any(label in UPRIGHT_TRUTH for label in after)

    def truth_over(self, t0: float, t1: float) -> str:
        """The ground-truth label that covered most of [t0, t1] ("" if none is known)."""
        if not self.truth:
            return ""
        t1 = max(t1, t0)
        cover: Dict[str, float] = {}
        for since, until, label in self.truth_runs(math.inf):
            overlap = min(until, t1) - max(since, t0)
            if overlap > 0 or (t0 == t1 and since <= t0 < until):
                cover[label] = cover.get(label, 0.0) + max(overlap, 0.0)
        return max(cover, key=cover.get) if cover else ""

    def truth_runs(self, end: Optional[float] = None) -> List[Tuple[float, float, str]]:
        """(since, until, label) of every ground-truth run; the last one ends at ``end``
        (default: the last thing seen)."""
        if end is None:
            end = self._last_time()
        return [(since, self.truth[k + 1][0] if k + 1 < len(self.truth) else max(end, since), label)
                for k, (since, label) in enumerate(self.truth)]

    def _last_time(self) -> float:
        times = [t for t, *_ in self.truth] + [s.time for s in self.samples] \
            + [d.time for d in self.decisions] + [t for t, *_ in self.robot_said]
        return max(times) if times else 0.0

    def fall_onset(self) -> Optional[float]:
        """The first fall: the scenario's fall_onset event, else the truth turning to a fall."""
        for t, name in self.events:
            if name == "fall_onset":
                return t
        for t, label in self.truth:
            if label == self.fall_label:
                return t
        return None

    def _losses(self) -> Tuple[Optional[float], List[Tuple[float, Optional[float]]], float]:
        """(first found, [(lost, found again or None)], tracked fraction of the scenario time
        from the first find to the scenario's end)."""
        first = next((s.time for s in self.samples if s.tracked), None)
        if first is None:
            return None, [], 0.0
        end = next((s.time for s in self.samples if s.finished and s.time >= first), None)
        window = [s for s in self.samples if first <= s.time <= (end if end is not None else math.inf)]
        losses, lost_at, previous = [], None, True
        for s in self.samples:
            if s.time < first:
                continue
            if previous and not s.tracked:
                lost_at = s.time
            elif not previous and s.tracked:
                losses.append((lost_at, s.time))
                lost_at = None
            previous = s.tracked
        if lost_at is not None:
            losses.append((lost_at, None))
        fraction = sum(s.tracked for s in window) / len(window) if window else 0.0
        return first, losses, fraction

    def _follow_distances(self) -> Tuple[List[float], List[float], List[float]]:
        """Robot-person distances (true torso, m): while the follower keeps its distance
        (following / facing, person tracked); the same without the samples where the person
        walks towards the robot faster than APPROACH_SPEED_MPS (the robot never reverses, so
        there the person sets the distance); and while it steps aside."""
        keep, held, aside = [], [], []
        previous = None
        for s in self.samples:
            mode = _state_at(self.follower_states, s.time)
            if s.robot is None or not s.tracked:
                previous = None
                continue
            d = math.hypot(s.person_xy[0] - s.robot[0], s.person_xy[1] - s.robot[1])
            if mode in FOLLOW_MODES:
                keep.append(d)
                closing = (previous is not None and s.time > previous[0]
                           and (previous[1] - d) / (s.time - previous[0]) > APPROACH_SPEED_MPS)
                if not closing:
                    held.append(d)
            elif mode == STEP_ASIDE:
                aside.append(d)
            previous = (s.time, d)
        return keep, held, aside

    def summary(self, journal_records: SequenceType[Mapping] = ()) -> Dict:
        comparable = [d for d in self.decisions if d.comparable]
        agree = sum(d.label == d.truth for d in comparable)
        onset = self.fall_onset()
        first, losses, fraction = self._losses()
        closed = [back - lost for lost, back in losses if back is not None]
        keep, held, aside = self._follow_distances()
        out = {
            "goals": len(self.goals),
            "first_goal_s": self._since_start(self.goals[0]) if self.goals else None,
            "found_s": self._since_start(first if first is not None else self.tracked_times[0])
            if (first is not None or self.tracked_times) else None,
            "decisions": len(self.decisions), "comparable_decisions": len(comparable),
            "agreeing_decisions": agree,
            "agreement": agree / len(comparable) if comparable else None,
            "fall_onset_s": self._since_start(onset) if onset is not None else None,
            "fall_decision_latency_s": None, "question_latency_s": None,
            "person_replies": [text for _, text in self.person_said],
            "heard": [text for _, text in self.heard],
            "alerts": len({i for _, i, ack in self.alerts if not ack}),
            "alerts_before_fall": len({i for t, i, ack in self.alerts
                                       if not ack and (onset is None or t < onset)}),
            "false_fall_decisions": sum(1 for d in self.decisions if d.label == self.fall_label
                                        and (onset is None or d.time < onset)),
            "questions_before_fall": sum(1 for t, text in self.robot_said
                                         if normalise_phrase(text) == self.question
                                         and (onset is None or t < onset)),
            "incidents_journaled": sum(1 for r in journal_records if r.get("type") == "incident"
                                       and (self.start is None or r.get("time", 0) >= self.start - 1)),
            "tracked_fraction": fraction if first is not None else None,
            "losses": [{"lost_s": self._since_start(lost),
                        "reacquired_after_s": None if back is None else back - lost}
                       for lost, back in losses],
            "reacquisition_median_s": statistics.median(closed) if closed else None,
            "reacquisition_max_s": max(closed) if closed else None,
            "activities": self._activities(),
            "jump_warned": self._jump_warned(),
            "follow_distance_goal_m": self.follow_distance,
            "follow_requested": any(normalise_phrase(t) in self.follow_phrases for _, t in self.person_said),
            "follow_samples": len(held),
            "follow_distance_mean_m": statistics.fmean(held) if held else None,
            "follow_distance_min_m": min(keep) if keep else None,
            "approach_samples": len(keep) - len(held),
            "step_aside_closest_m": min(aside) if aside else None,
            "step_asides": sum(1 for _, m in self.follower_states if m == STEP_ASIDE),
            "slowest_linear_mps": min((v for _, v, _ in self.odometry), default=None),
        }
        if onset is not None:
            falls = [d.time for d in self.decisions if d.label == self.fall_label and d.time >= onset]
            asked = [t for t, text in self.robot_said
                     if t >= onset and normalise_phrase(text) == self.question]
            out["fall_decision_latency_s"] = falls[0] - onset if falls else None
            out["question_latency_s"] = asked[0] - onset if asked else None
        return out

    def _activities(self) -> Dict[str, Dict]:
        """For each model class the truth shows for a window or longer in one run: its time,
        and whether a decision named it while it was the majority of that decision's window."""
        out: Dict[str, Dict] = {}
        for since, until, label in self.truth_runs():
            if label in self.classes and until - since >= self.window_s - 1e-6:
                entry = out.setdefault(label, {"truth_s": 0.0, "decided": False})
                entry["truth_s"] += until - since
        for d in self.decisions:
            if d.label == d.truth and d.label in out:
                out[d.label]["decided"] = True
        return out

    def _jump_warned(self) -> Optional[bool]:
        """Whether the robot said the jump's warning during a jump or within WARN_GRACE_S of
        it (None: nobody jumped, or the table has no jump warning)."""
        jumps = [(a, b) for a, b, label in self.truth_runs() if label == JUMPING]
        text = self.warnings.get(JUMPING)
        if not jumps or not text:
            return None
        return any(normalise_phrase(said) == text and a <= t <= b + WARN_GRACE_S
                   for t, said in self.robot_said for a, b in jumps)

    def _since_start(self, t: float) -> float:
        return t - (self.start if self.start is not None else 0.0)


def _state_at(states: SequenceType[Tuple[float, str]], t: float) -> str:
    current = ""
    for since, state in states:
        if since > t:
            break
        current = state
    return current


# -- the checks -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Check:
    name: str
    ok: bool
    figure: str


def checks(summary: Mapping, expect_alert: bool = True) -> List[Check]:
    """The demo's checks, each with its figure. A fall or a follow the run does not contain
    has no check of its own; a jump warning is only checked when the person jumped."""
    def sec(value):
        return "-" if value is None else f"{value:.2f} s"

    out = []
    found = summary.get("found_s")
    out.append(Check("the robot finds the person", found is not None, f"found at {sec(found)}"))
    fraction = summary.get("tracked_fraction")
    losses = summary.get("losses", [])
    out.append(Check(f"tracked >= {MIN_TRACKED_FRACTION:.0%} of the scenario after the first find",
                     fraction is not None and fraction >= MIN_TRACKED_FRACTION,
                     f"{'-' if fraction is None else f'{100 * fraction:.1f}%'}; {len(losses)} losses, "
                     f"re-acquired after median {sec(summary.get('reacquisition_median_s'))}, "
                     f"max {sec(summary.get('reacquisition_max_s'))}"
                     + ("" if all(x["reacquired_after_s"] is not None for x in losses)
                        else "; one not re-acquired")))
    activities = summary.get("activities", {})
    missed = sorted(a for a, v in activities.items() if not v["decided"])
    out.append(Check("every scripted activity decided correctly at least once",
                     bool(activities) and not missed,
                     f"{len(activities) - len(missed)}/{len(activities)}"
                     + (f"; never: {', '.join(missed)}" if missed else "")))
    if summary.get("jump_warned") is not None:
        out.append(Check("the jump is warned", bool(summary["jump_warned"]),
                         "warned" if summary["jump_warned"] else "no warning"))
    if summary.get("follow_requested"):
        mean, low = summary.get("follow_distance_mean_m"), summary.get("follow_distance_min_m")
        goal = summary.get("follow_distance_goal_m", FollowerParams.follow_distance)
        ok = (mean is not None and abs(mean - goal) <= FOLLOW_DISTANCE_TOLERANCE_M
              and low >= MIN_FOLLOW_DISTANCE_M)
        out.append(Check(f"following distance {goal:g} +- {FOLLOW_DISTANCE_TOLERANCE_M} m, "
                         f"never under {MIN_FOLLOW_DISTANCE_M} m", ok,
                         "never followed" if mean is None else
                         f"mean {mean:.2f} m over {summary['follow_samples']} samples (without "
                         f"{summary.get('approach_samples', 0)} of the person walking towards the "
                         f"robot), min {low:.2f} m; "
                         f"{summary.get('step_asides', 0)} step asides (closest "
                         f"{'-' if summary.get('step_aside_closest_m') is None else '%.2f m' % summary['step_aside_closest_m']})"))
    slowest = summary.get("slowest_linear_mps")
    out.append(Check("the robot never reverses", slowest is None or slowest >= -MAX_REVERSE_SPEED,
                     "no odometry" if slowest is None else f"slowest forward speed {slowest:+.3f} m/s"))
    if summary.get("fall_onset_s") is not None:
        latency = summary.get("question_latency_s")
        out.append(Check(f"'Do you need help?' <= {MAX_QUESTION_LATENCY_S:g} s after the fall onset",
                         latency is not None and latency <= MAX_QUESTION_LATENCY_S,
                         f"{sec(latency)} (falling down decided after "
                         f"{sec(summary.get('fall_decision_latency_s'))})"))
        raised = summary.get("alerts", 0) - summary.get("alerts_before_fall", 0)
        if expect_alert:
            out.append(Check("the alert is raised and journaled",
                             raised > 0 and summary.get("incidents_journaled", 0) > 0,
                             f"{raised} alerts, {summary.get('incidents_journaled', 0)} incidents journaled"))
        else:
            out.append(Check("no alert after the person got up and said no twice", raised == 0,
                             f"{raised} alerts"))
    out.append(Check("no false 'falling down'",
                     not summary.get("false_fall_decisions") and not summary.get("alerts_before_fall"),
                     f"{summary.get('false_fall_decisions', 0)} decisions, "
                     f"{summary.get('questions_before_fall', 0)} questions and "
                     f"{summary.get('alerts_before_fall', 0)} alerts before any fall"))
    return out


class RunEnd:
    """When the demo monitor stops: after ``duration`` s when that is > 0; else once the run
    has been over (:meth:`RunReport.scenario_over`) for ``settle`` s, and at the latest after
    ``max_duration`` s. Times are seconds since the monitor started."""

    def __init__(self, duration: float = 0.0, max_duration: float = 300.0, settle: float = 3.0):
        self.duration, self.max_duration, self.settle = duration, max_duration, settle
        self._over_since: Optional[float] = None

    def check(self, elapsed: float, over: bool) -> Optional[str]:
        """None: go on; else why to stop now ("" when it is the normal end)."""
        if self.duration > 0:
            return "" if elapsed >= self.duration else None
        if not over:
            self._over_since = None
        elif self._over_since is None:
            self._over_since = elapsed
        if self._over_since is not None and elapsed - self._over_since >= self.settle:
            return ""
        if elapsed >= self.max_duration:
            return f"stopping after ~max_duration {self.max_duration:.0f} s"
        return None


def conclude(report: RunReport, journal_records: SequenceType[Mapping], journal_path: str,
             expect_alert: bool = True) -> Dict:
    """The run's summary with its journal and its failed checks (``problems``)."""
    summary = report.summary(journal_records)
    summary["journal"] = journal_path
    summary["problems"] = judge(summary, expect_alert)
    return summary


def journal_records(path: str) -> Tuple[List[dict], List[str]]:
    """The reaction node's journal at ``path``: (records, problems); none if it is missing."""
    if not pathlib.Path(path).exists():
        return [], []
    return IncidentJournal(path).read()


def expects_alert(replies: SequenceType[str], got_up: bool = False) -> bool:
    """Whether the run calls for an alert after the fall: always for a person who stays
    down (no "no" ends a fall's dialogue before the person is seen up, docs/reaction.md);
    for one who got up, unless they answered "no" (to both questions: the last reply
    repeats)."""
    if not got_up:
        return True
    replies = [normalise_phrase(str(r)) for r in (list(replies) or [""])]
    return not (replies[0] == "no" and replies[min(1, len(replies) - 1)] == "no")


def judge(summary: Mapping, expect_alert: bool = True) -> List[str]:
    """The checks that failed, as "name: figure" (empty: success)."""
    return [f"{c.name}: {c.figure}" for c in checks(summary, expect_alert) if not c.ok]


def format_summary(summary: Mapping, expect_alert: bool = True) -> List[str]:
    """The final summary as lines of text: the run's figures, then every check."""
    agreement = summary.get("agreement")
    lines = [
        f"exploration goals: {summary.get('goals', 0)}; decisions: {summary.get('decisions', 0)}, "
        + (f"{summary['agreeing_decisions']}/{summary['comparable_decisions']} agree with the "
           f"ground truth ({100 * agreement:.1f}%)" if agreement is not None else "none comparable"),
        f"dialogue: the person said {summary.get('person_replies', [])}, the recogniser heard "
        f"{summary.get('heard', [])}",
    ]
    for c in checks(summary, expect_alert):
        lines.append(f"{'PASS' if c.ok else 'FAIL'}  {c.name}: {c.figure}")
    return lines


# -- the report folder --------------------------------------------------------------------
def summary_markdown(summary: Mapping, expect_alert: bool = True) -> str:
    rows = ["| check | result | figure |", "|---|---|---|"]
    rows += [f"| {c.name} | {'pass' if c.ok else '**FAIL**'} | {c.figure} |"
             for c in checks(summary, expect_alert)]
    acts = ["| activity | shown (s) | decided correctly |", "|---|---|---|"]
    acts += [f"| {a} | {v['truth_s']:.1f} | {'yes' if v['decided'] else '**no**'} |"
             for a, v in sorted(summary.get("activities", {}).items())]
    losses = ["| lost at (s) | re-acquired after (s) |", "|---|---|"]
    losses += [f"| {x['lost_s']:.1f} | {'-' if x['reacquired_after_s'] is None else '%.2f' % x['reacquired_after_s']} |"
               for x in summary.get("losses", [])]
    verdict = "SUCCESS" if not judge(summary, expect_alert) else "FAILED"
    return "\n".join([f"# The simulated home: {verdict}", "", *rows, "", "## Activities", "",
                      *acts, "", "## Losses of the person", "", *losses, ""]) + "\n"


def write_report(out_dir, report: RunReport, summary: Mapping, expect_alert: bool = True,
                 room=None, furniture: SequenceType = (), journal_path: Optional[str] = None) -> Dict[str, str]:
    """timeline.png, map.png, a copy of the journal, summary.md and, last, summary.json in
    ``out_dir`` (so a reader that sees summary.json sees the whole report); returns
    {what: path}."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"timeline": str(plot_timeline(out / "timeline.png", report)),
             "map": str(plot_map(out / "map.png", report, room, furniture))}
    if journal_path and pathlib.Path(journal_path).exists():
        atomic_write_text(out / "incidents.jsonl", pathlib.Path(journal_path).read_text(encoding="utf-8"))
        files["journal"] = str(out / "incidents.jsonl")
    atomic_write_text(out / "summary.md", summary_markdown(summary, expect_alert))
    full = dict(summary, checks=[c.__dict__ for c in checks(summary, expect_alert)])
    atomic_write_text(out / "summary.json", json.dumps(full, indent=1, sort_keys=True) + "\n")
    files["summary"] = str(out / "summary.json")
    return files


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _lane(ax, y, runs, colours, end, label_runs=True):
    """Draw ``runs`` [(since, state)] as coloured bars on lane ``y`` up to ``end``."""
    for k, (since, state) in enumerate(runs):
        until = runs[k + 1][0] if k + 1 < len(runs) else end
        if until <= since:
            continue
        ax.broken_barh([(since, until - since)], (y - 0.4, 0.8), color=colours(state), lw=0)
        if label_runs and until - since > 4.0:
            ax.text(since + 0.2, y, state, va="center", fontsize=6, clip_on=True)


def plot_timeline(path, report: RunReport) -> pathlib.Path:
    """The activity posteriors against the ground truth, the decisions, and the reaction,
    follower and tracking states over the run."""
    plt = _pyplot()
    t0 = report.start or 0.0
    end = report._last_time() - t0
    classes = report.classes or sorted({label for _, label in report.truth})
    cmap = plt.get_cmap("tab10")
    colour = {c: cmap(i % 10) for i, c in enumerate(classes)}
    fig, (top, lanes) = plt.subplots(2, 1, figsize=(13, 7), sharex=True,
                                     gridspec_kw={"height_ratios": [2.2, 1.6]})
    if report.posteriors:
        times, rows = [], []
        for t, p in report.posteriors:       # a gap (nobody tracked) breaks the lines
            if times and t - t0 - times[-1] > 0.5:
                times.append(math.nan)
                rows.append([math.nan] * len(classes))
            times.append(t - t0)
            rows.append(p)
        for i, c in enumerate(classes):
            top.plot(times, [p[i] for p in rows], color=colour[c], lw=1, label=c)
    for since, until, label in report.truth_runs():
        if label in colour:
            top.axvspan(since - t0, until - t0, ymin=0.97, ymax=1.0, color=colour[label], lw=0)
    for d in report.decisions:
        ok = d.label == d.truth
        top.plot(d.time - t0, 1.06, marker="v" if d.early else "o", ms=5,
                 color=colour.get(d.label, "k"), mec="k" if ok else "r", mew=0.8 if ok else 1.6,
                 clip_on=False)
    top.set_ylim(0, 1.1)
    top.set_ylabel("posterior")
    top.set_title("activity posteriors; top band: ground truth; dots: decisions "
                  "(red edge: wrong; triangles: early risk decisions)", fontsize=9)
    top.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7)
    state_colour = lambda s: cmap(abs(hash(s)) % 10)   # noqa: E731
    truth = [(t - t0, label) for t, label in report.truth]
    _lane(lanes, 5, truth, lambda s: colour.get(s, (0.8, 0.8, 0.8)), end)
    decided = [(d.window[0] - t0, d.label) for d in report.decisions if not d.early]
    _lane(lanes, 4, decided, lambda s: colour.get(s, (0.8, 0.8, 0.8)), end)
    _lane(lanes, 3, [(t - t0, s) for t, s in report.reaction_states], state_colour, end)
    _lane(lanes, 2, [(t - t0, s) for t, s in report.follower_states], state_colour, end)
    _lane(lanes, 1, [(t - t0, s) for t, s in report.navigation_states], state_colour, end)
    tracked = []
    for s in report.samples:
        state = "tracked" if s.tracked else "not tracked"
        if not tracked or tracked[-1][1] != state:
            tracked.append((s.time - t0, state))
    _lane(lanes, 0, tracked, lambda s: (0.3, 0.7, 0.3) if s == "tracked" else (0.85, 0.3, 0.3), end)
    onset = report.fall_onset()
    for ax in (top, lanes):
        if onset is not None:
            ax.axvline(onset - t0, color="k", ls="--", lw=0.8)
        for t, text in report.person_said:
            ax.axvline(t - t0, color="0.5", ls=":", lw=0.8)
    for t, text in report.person_said:
        lanes.text(t - t0, 5.6, f'"{text}"', fontsize=6, rotation=0)
    lanes.set_yticks(range(6))
    lanes.set_yticklabels(["tracking", "navigation", "follower", "reaction", "decisions (windows)",
                           "ground truth"], fontsize=7)
    lanes.set_ylim(-0.6, 6.0)
    lanes.set_xlabel("time since the monitor started (s); dashed: fall onset; dotted: the person speaks")
    fig.tight_layout()
    path = pathlib.Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_map(path, report: RunReport, room=None, furniture: SequenceType = ()) -> pathlib.Path:
    """The room from above: furniture, the robot's and the person's trajectories, where the
    person was lost (x) and found again (o), and the fall."""
    plt = _pyplot()
    import numpy as np
    fig, ax = plt.subplots(figsize=(8, 6.5))
    if room is not None:
        ax.add_patch(plt.Rectangle((room.x_min, room.y_min), room.x_max - room.x_min,
                                   room.y_max - room.y_min, fill=False, lw=2, color="0.3"))
    for box in furniture:
        c, s = math.cos(box.yaw), math.sin(box.yaw)
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array(box.size) / 2
        xy = corners @ np.array([[c, s], [-s, c]]) + np.array(box.center)
        ax.add_patch(plt.Polygon(xy, color=(0.6, 0.45, 0.3, 0.5)))
        ax.text(box.center[0], box.center[1], box.kind, fontsize=7, ha="center", va="center")
    robot = [(s.robot[0], s.robot[1]) for s in report.samples if s.robot is not None]
    person = [s.person_xy for s in report.samples if s.started]
    if person:
        ax.plot(*zip(*person), color="tab:blue", lw=1.2, label="person (true torso)")
    if robot:
        ax.plot(*zip(*robot), color="tab:orange", lw=1.5, label="robot")
        ax.plot(*robot[0], "s", color="tab:orange", ms=7, label="robot when the monitor started")
    by_time = {s.time: s for s in report.samples}
    _, losses, _ = report._losses()
    for k, (lost, back) in enumerate(losses):
        s = by_time.get(lost)
        if s is not None and s.robot is not None:
            ax.plot(s.robot[0], s.robot[1], "x", color="r", ms=9, mew=2,
                    label="robot where the person was lost" if k == 0 else None)
            ax.plot(*s.person_xy, "x", color="darkred", ms=7,
                    label="person when lost" if k == 0 else None)
        s = by_time.get(back) if back is not None else None
        if s is not None and s.robot is not None:
            ax.plot(s.robot[0], s.robot[1], "o", mfc="none", color="g", ms=9, mew=1.5,
                    label="robot where they were found again" if k == 0 else None)
    onset = report.fall_onset()
    if onset is not None:
        at = min(report.samples, key=lambda s: abs(s.time - onset), default=None)
        if at is not None:
            ax.plot(*at.person_xy, "*", color="k", ms=14, label="fall")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, map)")
    ax.set_ylabel("y (m, map)")
    ax.legend(loc="upper left", fontsize=7, bbox_to_anchor=(1.0, 1.0))
    ax.set_title("the simulated home from above", fontsize=10)
    fig.tight_layout()
    path = pathlib.Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["DecisionRecord", "StateSample", "RunReport", "Check", "checks", "RunEnd", "conclude",
           "journal_records", "expects_alert", "judge",
           "format_summary", "summary_markdown", "write_report", "plot_timeline", "plot_map"]
