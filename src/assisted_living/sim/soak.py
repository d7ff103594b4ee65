"""The soak: hours of simulated home life (docs/home-sim.md, "The soak").

Two pure parts, no ROS:

* :func:`daily_life` composes the motion synthesiser's daily activities (walking, standing
  still, working on the computer, talking on the phone, sitting down) into one scenario
  script (the synthesiser's own YAML format, docs/synthesis.md) of at least ``duration`` s,
  with ``falls`` falls at random (seeded) times and a few genuine runs and jumps. The script
  is run by the synthesiser unchanged (``synthesis.scenarios``); each fall's onset is the
  synthesiser's ``fall_onset`` event, which home_sim publishes on ``home_sim/events``.
* :class:`SoakReport` judges a run: per risk class the false alarms (a decision, warning or
  question of that class with no ground-truth run of that class *near* it: from
  ``NEAR_BEFORE_S`` before the run starts to ``NEAR_AFTER_S`` after it ends, the same rule
  for every class), the missed falls (no question near the fall), the question latency of
  every fall (the first question from the onset on, minus the onset). The resources of
  every node (``assisted_living.ros.processes.resource_table``) are sampled by
  nodes/soak_monitor.
"""
import statistics
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from ..activities import FALLING_DOWN, JUMPING, RISK_ACTIVITIES, RUNNING
from ..params import check_number
from ..speech.vocabulary import normalise_phrase
from .run_report import MAX_QUESTION_LATENCY_S    # the demo's check; the soak counts the falls over it

NEAR_BEFORE_S = 1.0     # an alarm this long before a ground-truth run of its class is near it ...
NEAR_AFTER_S = 10.0     # ... and this long after the run ends (the demo's WARN_GRACE_S)

# the daily activities and their durations (s, uniform), with the synthesiser's options
DAILY = (
    ("walking", (6.0, 14.0), {"speed": (0.4, 0.8)}),
    ("standing still", (5.0, 20.0), {}),
    ("working on computer", (15.0, 40.0), {"posture": "standing"}),
    ("talking on the phone", (10.0, 30.0), {"posture": "standing"}),
    ("sitting down", (10.0, 30.0), {}),
)
DAILY_WEIGHTS = (0.35, 0.25, 0.15, 0.15, 0.10)
FALL_DIRECTIONS = ("forward", "backward", "left", "right")


@dataclass(frozen=True)
class LifeSpec:
    """What :func:`daily_life` makes: ``duration`` s of life at least, ``falls`` falls
    (each lying ``fall_s`` s, at least ``min_fall_gap_s`` apart and none in the first
    ``warm_up_s`` s), ``runs`` and ``jumps`` genuine ones (``risk_s`` s each), all at random
    times drawn from ``seed``; the person, the synthesiser's Kinect and the walking area in
    the scenario's room frame (config/soak.yaml)."""

    duration: float = 3600.0
    seed: int = 1
    falls: int = 12
    runs: int = 2
    jumps: int = 2
    fall_s: Tuple[float, float] = (20.0, 25.0)
    risk_s: Tuple[float, float] = (4.0, 6.0)
    warm_up_s: float = 30.0
    min_fall_gap_s: float = 60.0
    subject: Tuple[int, int] = (910, 0)
    sensor: Mapping = field(default_factory=lambda: {"x": -1.0, "y": 0.0, "height": 1.1,
                                                     "yaw_deg": 0.0, "tilt_deg": -6.0})
    person: Mapping = field(default_factory=lambda: {"x": 2.0, "y": 0.0, "yaw_deg": 180.0})
    area: Mapping = field(default_factory=lambda: {"x": -1.0, "y": 0.0, "yaw_deg": 0.0,
                                                   "r_min": 2.2, "r_max": 4.2, "half_angle_deg": 22.0})

    def __post_init__(self):
        check_number("duration", self.duration, 0, strict=True)
        check_number("seed", self.seed, 0, integer=True)
        for name in ("falls", "runs", "jumps"):
            check_number(name, getattr(self, name), 0, integer=True)
        check_number("warm_up_s", self.warm_up_s, 0)
        check_number("min_fall_gap_s", self.min_fall_gap_s, 0)
        for name in ("fall_s", "risk_s"):
            low, high = getattr(self, name)
            check_number(f"{name}[0]", low, 0, strict=True)
            check_number(f"{name}[1]", high, low)
        room = self.duration - self.warm_up_s - self.fall_s[1]
        if self.falls and room < (self.falls - 1) * self.min_fall_gap_s:
            raise ValueError(f"{self.falls} falls {self.min_fall_gap_s:g} s apart do not fit in "
                             f"{self.duration:g} s after a warm-up of {self.warm_up_s:g} s")

    @classmethod
    def from_dict(cls, d: Mapping) -> "LifeSpec":
        d = dict(d)
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown soak scenario keys {sorted(unknown)}")
        for name in ("fall_s", "risk_s", "subject"):
            if name in d:
                d[name] = tuple(d[name])
        return cls(**d)


def event_times(spec: LifeSpec, rng: np.random.Generator) -> List[Tuple[float, str]]:
    """The planned start times (s into the life) of the falls, runs and jumps, sorted: the
    falls uniform in [warm_up_s, duration - fall_s max] at least min_fall_gap_s apart (by
    rejection), the runs and jumps uniform, none inside a fall's lying time."""
    end = spec.duration - spec.fall_s[1]
    for _ in range(10000):
        falls = np.sort(rng.uniform(spec.warm_up_s, end, spec.falls))
        if spec.falls < 2 or np.diff(falls).min() >= spec.min_fall_gap_s:
            break
    else:
        raise ValueError("could not place the falls apart (lower falls or min_fall_gap_s)")
    planned = [(float(t), FALLING_DOWN) for t in falls]
    for label, count in ((RUNNING, spec.runs), (JUMPING, spec.jumps)):
        placed = 0
        while placed < count:
            t = float(rng.uniform(spec.warm_up_s, end))
            if all(abs(t - s) > spec.fall_s[1] + spec.risk_s[1] for s, _ in planned):
                planned.append((t, label))
                placed += 1
    return sorted(planned)


def daily_life(spec: LifeSpec) -> Dict:
    """A scenario script (synthesis.scenarios format) of ``spec``: daily activities drawn in
    turn (DAILY, DAILY_WEIGHTS), each risk event of :func:`event_times` put in at the first
    segment boundary after its planned time (a fall no sooner than ``min_fall_gap_s`` after
    the previous fall; the life goes on until every event is in), a standing still after
    each fall (the synthesiser inserts the getting up) and after each run and jump. The script's
    ``soak`` key lists the planned events, for the record (the true onsets are the
    synthesiser's events)."""
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(4242,)))
    planned = event_times(spec, rng)
    segments: List[Dict] = []
    t, k = 0.0, 0
    record = []

    def add(activity, duration, **options):
        nonlocal t
        segments.append({"activity": activity, "duration": round(float(duration), 1), **options})
        t += round(float(duration), 1)

    last_fall = -float("inf")
    while t < spec.duration or k < len(planned):
        if k < len(planned) and t >= planned[k][0] and (
                planned[k][1] != FALLING_DOWN or t - last_fall >= spec.min_fall_gap_s):
            label = planned[k][1]
            if label == FALLING_DOWN:
                last_fall = t
            record.append({"activity": label, "planned_s": round(planned[k][0], 1),
                           "segment": len(segments), "script_s": round(t, 1)})
            if label == FALLING_DOWN:
                add(label, rng.uniform(*spec.fall_s), direction=str(rng.choice(FALL_DIRECTIONS)))
            else:
                add(label, rng.uniform(*spec.risk_s))
            add("standing still", rng.uniform(5.0, 10.0))
            k += 1
            continue
        i = int(rng.choice(len(DAILY), p=DAILY_WEIGHTS))
        activity, (low, high), options = DAILY[i]
        opts = {key: (round(float(rng.uniform(*v)), 2) if isinstance(v, tuple) else v)
                for key, v in options.items()}
        if segments and segments[-1]["activity"] == activity:
            continue      # no two segments of one activity in a row
        add(activity, rng.uniform(low, high), **opts)
    return {"name": f"soak_{int(spec.duration)}s_seed{spec.seed}",
            "description": f"{spec.duration:g} s of daily life, {spec.falls} falls, {spec.runs} runs, "
                           f"{spec.jumps} jumps at seeded random times (assisted_living.sim.soak)",
            "seed": int(spec.seed), "subject": {"seed": int(spec.subject[0]), "index": int(spec.subject[1])},
            "sensor": dict(spec.sensor), "person": dict(spec.person), "area": dict(spec.area),
            "segments": segments, "soak": record}


def script_duration(script: Mapping) -> float:
    """The sum of the script's segment durations (s; the synthesiser adds its transitions)."""
    return float(sum(s["duration"] for s in script["segments"]))


def scenario_script(script: Mapping) -> Dict:
    """``script`` without its ``soak`` record: what synthesis.scenarios reads."""
    return {k: v for k, v in script.items() if k != "soak"}


# -- the judge ----------------------------------------------------------------------------
def truth_runs(changes: SequenceType[Tuple[float, str]], end: float) -> List[Tuple[float, float, str]]:
    """(start, end, label) of each run of the ground truth from its changes (time, label),
    the last run ending at ``end``."""
    out = []
    for k, (since, label) in enumerate(changes):
        until = changes[k + 1][0] if k + 1 < len(changes) else max(end, since)
        out.append((float(since), float(until), label))
    return out


def near(t: float, runs: SequenceType[Tuple[float, float, str]], label: str) -> bool:
    """Whether time ``t`` is near a ground-truth run of ``label``: from NEAR_BEFORE_S before
    it starts to NEAR_AFTER_S after it ends."""
    return any(lab == label and s - NEAR_BEFORE_S <= t <= e + NEAR_AFTER_S for s, e, lab in runs)


@dataclass
class FallOutcome:
    onset: float
    question: Optional[float]      # the first question from the onset on (near the fall), or None
    decision: Optional[float]      # the first "falling down" decision from the onset on, or None

    @property
    def missed(self) -> bool:
        return self.question is None

    @property
    def question_latency(self) -> Optional[float]:
        return None if self.question is None else self.question - self.onset

    @property
    def decision_latency(self) -> Optional[float]:
        return None if self.decision is None else self.decision - self.onset


class SoakReport:
    """What the soak monitor saw, in ROS time (s). ``warnings``: risk class -> the reaction
    table's warning text; ``question``: the help question (a sentence ending in it counts,
    as the second question after a "no" does)."""

    def __init__(self, question: str = "Do you need help?", warnings: Optional[Mapping[str, str]] = None):
        self.question = normalise_phrase(question)
        self.warnings = {k: normalise_phrase(v) for k, v in (warnings or {}).items()}
        self.truth: List[Tuple[float, str]] = []
        self.onsets: List[float] = []
        self.decisions: List[Tuple[float, str]] = []
        self.said: List[Tuple[float, str]] = []

    def on_ground_truth(self, label: str, now: float) -> None:
        if not self.truth or self.truth[-1][1] != label:
            self.truth.append((now, label))

    def on_event(self, name: str, now: float) -> None:
        if name == "fall_onset":
            self.onsets.append(now)

    def on_decision(self, label: str, now: float) -> None:
        self.decisions.append((now, label))

    def on_robot_said(self, text: str, now: float) -> None:
        self.said.append((now, text))

    def is_question(self, text: str) -> bool:
        return normalise_phrase(text).endswith(self.question)

    def alarms(self, label: str) -> List[Tuple[float, str, str]]:
        """(time, kind, what) of every alarm of risk class ``label``: its decisions, the
        warning of its reaction, and for a fall the questions."""
        out = [(t, "decision", lab) for t, lab in self.decisions if lab == label]
        warning = self.warnings.get(label)
        for t, text in self.said:
            if warning and normalise_phrase(text) == warning:
                out.append((t, "warning", text))
            elif label == FALLING_DOWN and self.is_question(text):
                out.append((t, "question", text))
        return sorted(out)

    def false_alarms(self, end: float) -> Dict[str, List[Tuple[float, str, str]]]:
        """Risk class -> its alarms that are not near a ground-truth run of that class."""
        runs = truth_runs(self.truth, end)
        return {label: [a for a in self.alarms(label) if not near(a[0], runs, label)]
                for label in RISK_ACTIVITIES}

    def caught(self, label: str, end: float) -> List[bool]:
        """For each ground-truth run of ``label``: whether an alarm of that class is near it."""
        alarms = [a[0] for a in self.alarms(label)]
        return [any(near(t, [run], label) for t in alarms)
                for run in truth_runs(self.truth, end) if run[2] == label]

    def falls(self, end: float) -> List[FallOutcome]:
        """Each fall onset with its first question and decision near the fall from the onset
        on (a question before the onset, inside NEAR_BEFORE_S, counts at latency 0 or less)."""
        runs = [r for r in truth_runs(self.truth, end) if r[2] == FALLING_DOWN]
        out = []
        for onset in self.onsets:
            run = next((r for r in runs if r[0] - NEAR_BEFORE_S <= onset <= r[1]), (onset, onset, FALLING_DOWN))
            lo, hi = onset - NEAR_BEFORE_S, run[1] + NEAR_AFTER_S
            questions = [t for t, text in self.said if lo <= t <= hi and self.is_question(text)]
            decisions = [t for t, lab in self.decisions if lo <= t <= hi and lab == FALLING_DOWN]
            out.append(FallOutcome(onset, min(questions) if questions else None,
                                   min(decisions) if decisions else None))
        return out

    def summary(self, start: float, end: float) -> Dict:
        """The figures over [start, end] (ROS time): the hours, false alarms per class (by
        kind, and per hour), every fall, the question latencies (median, max)."""
        hours = max(end - start, 0.0) / 3600.0
        false = self.false_alarms(end)
        falls = self.falls(end)
        latencies = [f.question_latency for f in falls if f.question_latency is not None]
        per_class = {}
        for label in RISK_ACTIVITIES:
            kinds = {kind: sum(1 for a in false[label] if a[1] == kind)
                     for kind in ("decision", "warning", "question")}
            total = len(false[label])
            per_class[label] = {"false_alarms": total, "by_kind": kinds,
                                "per_hour": total / hours if hours > 0 else None,
                                "list": [{"time_s": round(a[0] - start, 2), "kind": a[1], "what": a[2]}
                                         for a in false[label]],
                                "true_runs": len(self.caught(label, end)),
                                "true_runs_alarmed": sum(self.caught(label, end))}
        return {"sim_hours": hours, "false_alarms": per_class,
                "falls": [{"onset_s": round(f.onset - start, 2),
                           "question_latency_s": None if f.missed else round(f.question_latency, 3),
                           "decision_latency_s": None if f.decision is None else round(f.decision_latency, 3),
                           "missed": f.missed} for f in falls],
                "falls_missed": sum(f.missed for f in falls),
                "question_latency_s": {"median": statistics.median(latencies) if latencies else None,
                                       "max": max(latencies) if latencies else None,
                                       "over_limit": sum(1 for x in latencies if x > MAX_QUESTION_LATENCY_S)}}


@dataclass(frozen=True)
class SoakMonitorConfig:
    """soak_monitor's parameters (config/soak.yaml, section soak_monitor): ``warm_up_s`` ROS s
    before the first sample of the nodes, ``settle_s`` ROS s after the scenario (and any
    dialogue) before the end, ``acknowledge_after`` ROS s from an alert to the caregiver's
    acknowledgement, at most ``max_wall_s`` wall s, ``out_dir`` for summary.json."""

    warm_up_s: float = 60.0
    settle_s: float = 15.0
    acknowledge_after: float = 5.0
    max_wall_s: float = 7200.0
    out_dir: str = ""

    def __post_init__(self):
        check_number("warm_up_s", self.warm_up_s, 0)
        check_number("settle_s", self.settle_s, 0)
        check_number("acknowledge_after", self.acknowledge_after, 0)
        check_number("max_wall_s", self.max_wall_s, 0, strict=True)
        if not isinstance(self.out_dir, str):
            raise ValueError("~out_dir must be a folder or \"\"")

    @classmethod
    def from_params(cls, params: Mapping) -> "SoakMonitorConfig":
        from ..params import config_from_params
        return config_from_params(cls, params)


def summary_lines(summary: Mapping) -> List[str]:
    """The soak's figures as lines of text (the monitor prints them; docs/results.md)."""
    lines = [f"sim {summary['sim_s']:.0f} s, wall {summary['wall_s']:.0f} s, factor achieved "
             f"{summary['factor_achieved']:.2f} (asked {summary['factor_asked']:g})",
             f"tracker ticks {summary['ticks']['home_sim_state']} state samples of "
             f"{summary['ticks']['expected_state']} expected ({summary['ticks']['ratio']:.3f}); skeletons "
             f"{summary['ticks']['skeletons']} while tracked {summary['ticks']['tracked_ticks']} ticks"]
    for label, row in summary["false_alarms"].items():
        per_hour = row["per_hour"]
        lines.append(f"false alarms '{label}': {row['false_alarms']} ({per_hour:.2f}/h; "
                     + ", ".join(f"{k} {v}" for k, v in row["by_kind"].items())
                     + f"); true runs {row['true_runs']}, alarmed {row['true_runs_alarmed']}")
        for a in row["list"]:
            lines.append(f"    at {a['time_s']:.1f} s: {a['kind']} {a['what']!r}")
    q = summary["question_latency_s"]
    lines.append(f"falls {len(summary['falls'])}, missed {summary['falls_missed']}; question latency "
                 + ("-" if q["median"] is None else f"median {q['median']:.2f} s, max {q['max']:.2f} s, "
                    f"over {MAX_QUESTION_LATENCY_S:g} s: {q['over_limit']}"))
    for f in summary["falls"]:
        lines.append(f"    fall at {f['onset_s']:.1f} s: " + ("MISSED" if f["missed"] else
                     f"question after {f['question_latency_s']:.2f} s")
                     + ("" if f["decision_latency_s"] is None else f", decision after {f['decision_latency_s']:.2f} s"))
    for name, row in summary["nodes"].items():
        lines.append(f"node {name}: pid {row['pid']} " + ("DIED" if row["died"] else
                     f"RSS {row['rss_start_mb']:.1f} -> {row['rss_end_mb']:.1f} MB "
                     f"({row['rss_growth_mb']:+.2f}), CPU {row['cpu_percent']}%"))
    return lines


__all__ = ["NEAR_BEFORE_S", "NEAR_AFTER_S", "MAX_QUESTION_LATENCY_S", "LifeSpec", "event_times",
           "daily_life", "script_duration", "scenario_script", "truth_runs", "near", "FallOutcome",
           "SoakReport", "SoakMonitorConfig", "summary_lines"]
