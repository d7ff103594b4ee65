"""The streaming decision rule: one activity decision per time window, early for risks.

Shared by the offline streaming evaluator and the online classifica node. Feed it one
``(timestamp, posterior)`` per frame, the posterior being the DBMM's (``DBMMFilter.update``).
The thesis decides "after N frames, the activity for which the DBMM returned the highest
posterior" (section 3.3); the robot decides every ``window_s`` seconds (chapter 4), and a
risk situation (a fall) must not wait up to a whole window.

Rules, all in :meth:`WindowDecider.update`:

1. **Windows.** The first frame after a reset opens a window at its time stamp
   ``window_start``. A window closes with the first frame whose time stamp is
   ``>= window_start + window_s``; that frame is its last one, its time stamp is
   ``window_end`` and the next window's ``window_start`` (so decisions come every
   ``window_s`` seconds, without drift). The decision's label is, by ``rule``:
   ``"final"`` (default, the thesis): argmax of the window's last posterior, which for a
   recursive DBMM already accumulates the whole window; ``"mean"``: argmax of the mean
   posterior of the window's frames; ``"vote"``: the most frequent per-frame argmax (ties
   to the larger mean posterior). ``posterior`` in the decision is the last posterior
   (``"final"``) or the window mean (otherwise).
2. **Early risk decisions.** For each risk class r, when its posterior has stayed
   ``>= risk_threshold[r]`` on every frame for at least ``risk_min_s[r]`` seconds
   (measured from the first frame of the run to the current one; 0 fires on the first
   frame), a decision with ``early=True`` and label r is emitted at once, once per run:
   the posterior must fall below the threshold before r can fire again. The window goes
   on and still closes normally.
3. **Discontinuities.** A time stamp earlier than the previous one, or later by more than
   ``max_gap_s``, means the stream broke (tracking lost, bag looped, clock jump). The
   partial window is dropped, a :class:`Discontinuity` is reported (the caller should
   also reset its ``DBMMFilter`` and ``StreamingFeatureExtractor``), and the frame opens
   a new window. A repeated time stamp is accepted as a frame.

4. **Kinematic evidence** (optional, ``supported`` in :meth:`WindowDecider.update`: the
   risk classes whose physical signature is present at the frame,
   :class:`~.risk_check.KinematicRiskCheck`). An early decision of risk class r needs r
   supported at the frame it fires; a window decision of r needs r supported at some frame
   of the window, else the window decides the best class that is supported, and the
   decision's ``overruled`` names r. ``supported=None`` means every class is.
   :meth:`WindowDecider.evidence_posterior` applies the same evidence to each frame's
   posterior, which the recogniser reports (classifica's ``activity_posterior``).

5. **Lost person.** ``lost(supported)`` when the tracker loses the person: a risk class
   with kinematic evidence at the loss (a fast descent: a falling person often leaves the
   Kinect's view) and a posterior above its threshold is decided at once.

``flush()`` returns the decision of the partial window (end of an offline sequence), if any.
The settings of rules 1-3 are one :class:`DecisionSettings`.
"""
import dataclasses
import math
from dataclasses import dataclass
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Union

import numpy as np

from .params import check_number, reject_unknown
from .preprocessing import stream_break

RULES = ("final", "mean", "vote")


@dataclass(frozen=True)
class DecisionSettings:
    """The decision rule's settings: ``window_s`` (s, rule 1), ``risk_threshold`` and
    ``risk_min_s`` (posterior level and seconds above it, rule 2; one value, or a mapping
    risk class -> value), ``max_gap_s`` (s, rule 3), ``rule`` (``"final"``, ``"mean"`` or
    ``"vote"``, rule 1). Validated here, once.

    A model stores its own (model.json ``"decision"``); classifica's parameters
    (config/classifica.yaml) override them through ``ClassificaConfig.decision``, which the
    node and the offline streaming evaluation both call."""

    window_s: float = 5.0
    risk_threshold: Union[float, Mapping[str, float]] = 0.7
    risk_min_s: Union[float, Mapping[str, float]] = 0.5
    max_gap_s: float = 1.0
    rule: str = "final"

    def __post_init__(self):
        bounds = {"window_s": dict(minimum=0, strict=True), "max_gap_s": dict(minimum=0, strict=True),
                  "risk_threshold": dict(minimum=0, maximum=1, strict=True),
                  "risk_min_s": dict(minimum=0)}
        for name, limits in bounds.items():
            value = getattr(self, name)
            if isinstance(value, Mapping):
                for risk, v in value.items():
                    check_number(f"{name}/{risk}", v, **limits)
                value = {str(k): float(v) for k, v in value.items()}
            else:
                check_number(name, value, **limits)
                value = float(value)
            object.__setattr__(self, name, value)
        if self.rule not in RULES:
            raise ValueError(f"~rule must be one of {RULES}, not {self.rule!r}")

    def replace(self, **changes) -> "DecisionSettings":
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> Dict[str, object]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, values: Mapping[str, object]) -> "DecisionSettings":
        """From a mapping such as model.json's ``"decision"``; unknown keys are an error."""
        reject_unknown(values, [f.name for f in dataclasses.fields(cls)], "decision setting(s)")
        return cls(**dict(values))


@dataclass(frozen=True, eq=False)
class Decision:
    """One decision: ``label`` with ``posterior`` (C,) over ``class_names``; ``confidence``
    is ``posterior[label]``; ``early`` marks a risk decision before the window's end (its
    ``window_start`` is then the start of the run above the threshold); ``overruled`` is
    the risk class the posterior favoured without kinematic evidence, if any, or the
    activity it gave a body lying on the floor (decided "other": StreamingRecognizer);
    ``found_on_floor`` marks a fall decided by the body alone, the person lying on the
    floor for ``long_lie_s`` (KinematicRiskCheck), whatever the posterior."""

    label: str
    posterior: np.ndarray
    window_start: float
    window_end: float
    frame_count: int
    early: bool
    confidence: float
    overruled: Optional[str] = None
    found_on_floor: bool = False


@dataclass(frozen=True)
class Discontinuity:
    """The stream broke between ``previous_time`` and ``time``; ``reason`` is
    ``"time_backwards"`` or ``"gap"``; ``dropped_frames`` were in the discarded window."""

    reason: str
    previous_time: float
    time: float
    dropped_frames: int


def _per_class(value, risk_classes, what) -> Dict[str, float]:
    if not isinstance(value, Mapping):
        return {k: value for k in risk_classes}
    unknown = set(value) - set(risk_classes)
    if unknown:
        raise ValueError(f"{what} given for non-risk classes {sorted(unknown)}")
    missing = set(risk_classes) - set(value)
    if missing:
        raise ValueError(f"{what} missing for risk classes {sorted(missing)}")
    return dict(value)


class WindowDecider:
    """Per-window activity decisions with early risk decisions (see the module docstring).

    Parameters: ``class_names`` (the posterior's order, e.g. ``ensemble.classes_``),
    ``risk_classes`` (a subset, e.g. ``activities.RISK_ACTIVITIES`` present in the
    model), ``settings`` (:class:`DecisionSettings`; a mapping of risk thresholds or
    minimum times must name exactly the risk classes).
    """

    def __init__(self, class_names: SequenceType[str], risk_classes: SequenceType[str] = (),
                 settings: DecisionSettings = DecisionSettings()):
        self.class_names = [str(c) for c in class_names]
        if len(self.class_names) < 2 or len(set(self.class_names)) != len(self.class_names):
            raise ValueError("class_names must hold at least two distinct names")
        unknown = [r for r in risk_classes if r not in self.class_names]
        if unknown:
            raise ValueError(f"risk classes {unknown} are not among the class names")
        if not isinstance(settings, DecisionSettings):
            raise TypeError(f"settings must be a DecisionSettings, not {type(settings).__name__}")
        self.risk_classes = list(risk_classes)
        self.settings = settings
        self.risk_threshold = _per_class(settings.risk_threshold, self.risk_classes, "risk_threshold")
        self.risk_min_s = _per_class(settings.risk_min_s, self.risk_classes, "risk_min_s")
        self._risk_index = {r: self.class_names.index(r) for r in self.risk_classes}
        self.reset()

    def reset(self) -> None:
        self._last_time: Optional[float] = None
        self._last_posterior: Optional[np.ndarray] = None  # the last frame's, across windows
        self._window_start: Optional[float] = None
        self._open_window()
        self._run_start: Dict[str, Optional[float]] = {r: None for r in self.risk_classes}
        self._run_fired: Dict[str, bool] = {r: False for r in self.risk_classes}

    def _open_window(self):
        self._frames = 0
        self._sum = np.zeros(len(self.class_names))
        self._votes = np.zeros(len(self.class_names))
        # risk classes with kinematic evidence on some frame of the window (None: no
        # evidence was given, every class is supported)
        self._supported_in_window: Optional[set] = None

    @property
    def frames_in_window(self) -> int:
        return self._frames

    def evidence_posterior(self, posterior, supported=None) -> np.ndarray:
        """The posterior given the kinematic evidence: each risk class not in ``supported``
        gets probability 0 and the rest is renormalised, so a per-frame posterior never
        names a risk the body does not show (the rule 4 of window decisions, per frame).
        ``supported=None`` (no check) returns the posterior unchanged."""
        posterior = np.asarray(posterior, dtype=float)
        if supported is None:
            return posterior
        withheld = [i for r, i in self._risk_index.items() if r not in supported]
        out = posterior.copy()
        if withheld:
            out[withheld] = 0.0
        total = out.sum()
        return out / total if total > 0 else posterior

    def update(self, timestamp: float, posterior, supported=None) -> List[Union[Decision, Discontinuity]]:
        """Add one frame; returns what it triggered, in order (usually nothing).
        ``supported``: the risk classes with kinematic evidence at this frame (rule 4)."""
        t = float(timestamp)
        if not math.isfinite(t):
            raise ValueError(f"timestamp must be finite, got {timestamp!r}")
        p = np.asarray(posterior, dtype=float)
        values = p.tolist() if p.ndim == 1 else None
        if p.shape != (len(self.class_names),) or not all(map(math.isfinite, values)) \
                or min(values) < 0:
            raise ValueError(f"posterior must be {len(self.class_names)} finite non-negative "
                             f"values, got {p!r}")
        events: List[Union[Decision, Discontinuity]] = []
        if self._last_time is not None and stream_break(self._last_time, t, self.settings.max_gap_s):
            reason = "time_backwards" if t < self._last_time else "gap"
            events.append(Discontinuity(reason, self._last_time, t, self._frames))
            self.reset()
        if self._window_start is None:
            self._window_start = t
        self._last_time = t
        self._frames += 1
        self._sum += p
        self._votes[values.index(max(values))] += 1     # np.argmax: the first maximum
        self._last_posterior = p.copy()
        if supported is not None:
            self._supported_in_window = (self._supported_in_window or set()) | set(supported)
        events.extend(self._risk_events(t, p, values, supported))
        if t - self._window_start >= self.settings.window_s:
            events.append(self._decide(t, early=False))
            self._window_start = t
            self._open_window()
        return events

    def lost(self, supported=()) -> List[Decision]:
        """The tracker lost the person after the last frame. Each risk class in
        ``supported`` (kinematic evidence at the loss, e.g. going down fast) whose last
        posterior is >= its threshold and that has not fired in this run is decided at
        once (early; the minimum time is waived: no more frames will come). Then reset."""
        out = []
        if self._last_posterior is not None:
            p = self._last_posterior
            for r, idx in self._risk_index.items():
                if r in supported and p[idx] >= self.risk_threshold[r] and not self._run_fired[r]:
                    start = self._run_start[r] if self._run_start[r] is not None else self._last_time
                    out.append(Decision(label=r, posterior=p.copy(), window_start=start,
                                        window_end=self._last_time, frame_count=self._frames,
                                        early=True, confidence=float(p[idx])))
        self.reset()
        return out

    def flush(self) -> Optional[Decision]:
        """The decision of the open, partial window (None if it has no frame); then reset."""
        decision = None
        if self._frames:
            decision = self._decide(self._last_time, early=False)
        self.reset()
        return decision

    def _risk_events(self, t, p, values, supported):
        out = []
        for r, idx in self._risk_index.items():
            if values[idx] >= self.risk_threshold[r]:
                if self._run_start[r] is None:
                    self._run_start[r] = t
                if not self._run_fired[r] and t - self._run_start[r] >= self.risk_min_s[r] \
                        and (supported is None or r in supported):
                    self._run_fired[r] = True
                    out.append(Decision(label=r, posterior=p.copy(),
                                        window_start=self._run_start[r], window_end=t,
                                        frame_count=self._frames, early=True,
                                        confidence=float(p[idx])))
            else:
                self._run_start[r] = None
                self._run_fired[r] = False
        return out

    def _decide(self, t, early):
        mean = self._sum / self._frames
        if self.settings.rule == "final":
            posterior = self._last_posterior
            idx = int(np.argmax(posterior))
        elif self.settings.rule == "mean":
            posterior = mean
            idx = int(np.argmax(mean))
        else:
            posterior = mean
            best = np.flatnonzero(self._votes == self._votes.max())
            idx = int(best[np.argmax(mean[best])])
        overruled = None
        label = self.class_names[idx]
        supported = self._supported_in_window
        if supported is not None and label in self._risk_index and label not in supported:
            overruled = label
            allowed = np.array([c not in self._risk_index or c in supported
                                for c in self.class_names])
            idx = int(np.flatnonzero(allowed)[np.argmax(posterior[allowed])])
        return Decision(label=self.class_names[idx], posterior=posterior.copy(),
                        window_start=self._window_start, window_end=t,
                        frame_count=self._frames, early=early,
                        confidence=float(posterior[idx]), overruled=overruled)
