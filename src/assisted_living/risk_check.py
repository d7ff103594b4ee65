"""Kinematic evidence for the risk classes: a risk decision needs the body to move like one.

The DBMM's posterior says which activity the skeleton's features resemble most. On people
unlike the training data (docs/results.md, "False alarms on real daily life") it can favour
a risk class while the person stands still. A fall, a jump and a run each have a physical
signature that needs no classifier, so :class:`KinematicRiskCheck` tests it on the torso
joint, and the decision rule (:class:`~.decision.WindowDecider`) only decides a risk class
while its signature is present. The check can only withhold risk decisions, never create one.

Signatures (in a fixed frame such as odom when the sensor's pose is given, else the sensor
frame; REP 103, z up; the torso joint, median of its last 3 valid positions against
single-frame tracker glitches):

- **falling down**: the torso drops by ``fall_drop_m`` or more within ``fall_within_s``
  (falls lose their height in 0.5-1.5 s; an adult's torso is 0.9-1.2 m above the floor
  standing and 0.1-0.3 m lying, but sits 0.3-0.45 m lower when seated). The evidence then
  holds while the torso stays at least half that drop below where it fell from, i.e.
  while the person is down, and ends when they get up. :meth:`KinematicRiskCheck.lost`
  (the tracker lost the person) also supports it when the torso had dropped
  ``lost_drop_m`` within ``fall_within_s`` and was still coming down at ``lost_speed_mps``
  (over its last 0.3 s): a falling person often leaves the Kinect's view mid-fall. And a
  person *found* on the floor (the fall unseen: out of view, before tracking) is supported
  while lying: the head, trunk and legs within ``lying_height_m`` of each other vertically
  (lying, the body's joints are within ~0.3 m; bent over, kneeling or seated on the floor,
  the hips or the head are 0.7 m or more above the feet), but for the highest and the
  lowest joint (a tracker infers a hidden limb, sometimes under the floor). At least
  ``lying_min_joints`` of them must be tracked.
- **found lying on the floor** (a decision, not only evidence; in the fixed frame only,
  whose z = 0 is the floor, REP 105 ``odom`` of a ground robot): lying as above with the
  torso within ``floor_torso_max_m`` of the floor (lying on the floor it is 0.1-0.3 m up;
  on a couch or a bed 0.5 m or more). :attr:`KinematicRiskCheck.on_floor_since` is when
  that began (breaks shorter than ``FLOOR_BREAK_S`` are bridged); the recogniser decides
  "falling down" by itself after ``long_lie_s`` of it when no fall was decided (the fall
  was unseen, or the posterior says something else of a body on the floor).
- **jumping**: a flight phase and its landing: on one frame of the last ``jump_within_s``
  the torso is ``jump_rise_m`` or more above its median height of the last ``baseline_s``
  and both feet are ``jump_feet_rise_m`` or more above theirs (standing up from a bend or
  a chair raises the torso, a step or a kick one foot, only a jump both), and on a later
  frame of that second the torso is back within half of ``jump_rise_m`` of that median
  (a person who stood up stays up; on a seated person a tracker may infer the hidden feet
  tens of cm off, and they then rise with the body). Not supported while a foot is not tracked.
  Frames taken while the sensor tilts, and for ``tilt_settle_s`` after (its up axis in the
  fixed frame turned more than ``tilt_change_deg`` since the frame before), are left out of
  the baseline, the rise and the landing: the skeleton and the sensor's pose reach the node
  by different paths, and while the Kinect's motor moves a frame is placed with a tilt off
  by a degree or two, which lifts or lowers the whole body 4-8 cm at 3 m (docs/features.md).
- **running**: over some ``speed_span_s`` within the last ``run_within_s`` the torso moved
  horizontally at ``run_speed_mps`` or more (faster than the people this robot serves
  walk: 0.6-1.0 m/s at home; running indoors, with turns, is 1.3-2.5 m/s).

The thresholds come from those physical figures and are explained in docs/features.md
("Kinematic evidence"), which also says which were revised after a measurement; the two
``lost_*`` values were chosen on validation fall streams. ``reset()`` on a new person or
a stream break, like the features.
"""
from collections import deque
from typing import Iterable, Optional

import numpy as np

from . import activities
from .skeleton import JointModel


def _median_of_few(values) -> float:
    """The median of 1 to 3 numbers (np.median costs ~25 us a call; this runs per frame)."""
    values = [float(v) for v in values]
    if len(values) == 3:
        return sum(values) - max(values) - min(values)
    return sum(values) / len(values)


def _median(values: np.ndarray) -> float:
    """np.median of a short 1-D array, bit for bit, at a fifth of its per-call cost."""
    ordered = sorted(values.tolist())
    middle = len(ordered) // 2
    return ordered[middle] if len(ordered) % 2 else (ordered[middle - 1] + ordered[middle]) / 2


class KinematicRiskCheck:
    """Streaming physical check of the risk classes; see the module docstring.

    ``push(positions (J, 3), valid (J,), stamp)`` returns the frozenset of the
    ``risk_classes`` whose signature is present at that frame (classes without a
    signature here are always supported).
    """

    SIGNATURES = (activities.FALLING_DOWN, activities.JUMPING, activities.RUNNING)
    FLOOR_BREAK_S = 0.5   # s: a shorter break (tracker noise) does not end a lie on the floor

    def __init__(self, joint_model: JointModel, risk_classes: Iterable[str] = activities.RISK_ACTIVITIES,
                 fall_drop_m: float = 0.5, fall_within_s: float = 2.0,
                 lost_drop_m: float = 0.25, lost_speed_mps: float = 0.6,
                 lying_height_m: float = 0.5, lying_min_joints: int = 8,
                 floor_torso_max_m: float = 0.4, long_lie_s: float = 5.0,
                 jump_rise_m: float = 0.08, jump_feet_rise_m: float = 0.04,
                 jump_within_s: float = 1.0, baseline_s: float = 3.0,
                 tilt_change_deg: float = 0.1, tilt_settle_s: float = 0.5,
                 run_speed_mps: float = 1.0, run_within_s: float = 2.0, speed_span_s: float = 0.5):
        self.joint_model = joint_model
        self.risk_classes = tuple(risk_classes)
        self.fall_drop_m = fall_drop_m
        self.fall_within_s = fall_within_s
        self.lost_drop_m = lost_drop_m
        self.lost_speed_mps = lost_speed_mps
        self.lying_height_m = lying_height_m
        self.lying_min_joints = lying_min_joints
        self.floor_torso_max_m = floor_torso_max_m
        self.long_lie_s = long_lie_s
        self.jump_rise_m = jump_rise_m
        self.jump_feet_rise_m = jump_feet_rise_m
        self.jump_within_s = jump_within_s
        self.baseline_s = baseline_s
        self.tilt_change_deg = tilt_change_deg
        self.tilt_settle_s = tilt_settle_s
        self.run_speed_mps = run_speed_mps
        self.run_within_s = run_within_s
        self.speed_span_s = speed_span_s
        for name in ("fall_drop_m", "fall_within_s", "lost_drop_m", "lost_speed_mps",
                     "lying_height_m", "lying_min_joints", "floor_torso_max_m", "long_lie_s",
                     "jump_rise_m", "jump_feet_rise_m", "jump_within_s", "baseline_s",
                     "tilt_change_deg", "tilt_settle_s", "run_speed_mps", "run_within_s", "speed_span_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a positive number, not {value!r}")
        self._torso = joint_model.torso_index
        self._feet = [joint_model.index("left_foot"), joint_model.index("right_foot")]
        self._body = np.array([joint_model.index(n) for n in joint_model.joint_names
                               if not any(part in n for part in ("hand", "wrist", "elbow"))])
        self._keep_s = max(fall_within_s, baseline_s, run_within_s + speed_span_s)
        # the up axis turned tilt_change_deg: the chord between the two unit vectors
        self._tilt_chord = 2.0 * np.sin(np.radians(tilt_change_deg) / 2.0)
        self.reset()

    def reset(self) -> None:
        self._in_fixed_frame = False
        self._raw = deque(maxlen=3)
        self._raw_feet = [deque(maxlen=3), deque(maxlen=3)]
        # rows (stamp, torso x, y, z, left foot z, right foot z, sensor settled 1/0), filtered;
        # live rows are self._rows[self._start:self._end], the last keep_s seconds
        self._rows = np.empty((256, 7))
        self._start = self._end = 0
        self._fall_from: Optional[float] = None
        self._lying = False
        self.on_floor_since: Optional[float] = None   # lying on the floor from (s)
        self._on_floor_last: Optional[float] = None
        self._up_axis: Optional[np.ndarray] = None   # the sensor's z axis in the fixed frame
        self._tilted_at: Optional[float] = None      # the last frame it turned (s)
        self._last: frozenset = frozenset(r for r in self.risk_classes
                                          if r not in self.SIGNATURES)

    def push(self, positions, valid, stamp: float, sensor_pose=None) -> frozenset:
        """``sensor_pose``: (R (3, 3), t (3,)) taking sensor-frame points to a fixed frame
        (z up, e.g. odom) at this frame, so that the robot's own motion (turning, driving)
        does not look like the person's; None: the sensor frame (a static sensor). A switch
        between the two, or a stamp earlier than the last, restarts the history."""
        positions = np.asarray(positions, dtype=float)
        valid = np.asarray(valid, dtype=bool)
        if self._end > self._start and float(stamp) < self._rows[self._end - 1, 0]:
            self.reset()  # time went back (a replayed bag): the history is of another time
        if (sensor_pose is not None) != self._in_fixed_frame:
            self.reset()
            self._in_fixed_frame = sensor_pose is not None
        if sensor_pose is not None:
            rotation, translation = sensor_pose
            rotation = np.asarray(rotation, dtype=float)
            positions = positions @ rotation.T + np.asarray(translation, dtype=float)
            self._track_tilt(float(stamp), rotation[:, 2])
        torso = positions[self._torso]
        if valid[self._torso] and np.isfinite(torso).all():
            self._raw.append(torso.tolist())
            filtered = [_median_of_few(axis) for axis in zip(*self._raw)]
            feet = []
            for joint, raw in zip(self._feet, self._raw_feet):
                if valid[joint] and np.isfinite(positions[joint]).all():
                    raw.append(float(positions[joint, 2]))
                    feet.append(_median_of_few(raw))
                else:
                    raw.clear()
                    feet.append(np.nan)
            self._append((float(stamp), *filtered, *feet, float(self._sensor_settled(float(stamp)))))
            body = positions[self._body]
            body_z = body[valid[self._body] & np.isfinite(body).all(axis=1), 2]
            if len(body_z) >= self.lying_min_joints:   # one joint off at each end is a tracker's
                body_z.sort()                            # inferred limb (a foot under the floor)
                self._lying = float(body_z[-2] - body_z[1]) <= self.lying_height_m
            else:
                self._lying = False
            self._track_floor(float(stamp), self._lying and self._in_fixed_frame
                              and filtered[2] <= self.floor_torso_max_m)
            self._last = self._evaluate(float(stamp))
        return self._last  # an invalid torso keeps the previous frame's evidence

    def _track_tilt(self, stamp: float, up_axis: np.ndarray) -> None:
        if self._up_axis is not None and np.isfinite(up_axis).all() and \
                float(np.linalg.norm(up_axis - self._up_axis)) > self._tilt_chord:
            self._tilted_at = stamp
        self._up_axis = up_axis.copy()

    def _sensor_settled(self, stamp: float) -> bool:
        """Whether the sensor's tilt has been still for ``tilt_settle_s`` at ``stamp``."""
        return self._tilted_at is None or stamp - self._tilted_at >= self.tilt_settle_s

    def _track_floor(self, stamp: float, on_floor: bool) -> None:
        if on_floor:
            if self.on_floor_since is None:
                self.on_floor_since = stamp
            self._on_floor_last = stamp
        elif self._on_floor_last is not None and stamp - self._on_floor_last > self.FLOOR_BREAK_S:
            self.on_floor_since = self._on_floor_last = None

    @property
    def torso_z(self) -> Optional[float]:
        """The torso's height (m, filtered) in the fixed frame at the last frame; None in the
        sensor frame or before a frame."""
        return float(self._rows[self._end - 1, 3]) if self._in_fixed_frame and self._end > self._start else None

    def lying_on_floor_for(self, now: float) -> float:
        """How long (s) the person has been lying on the floor at ``now`` (0: not)."""
        return 0.0 if self.on_floor_since is None else now - self.on_floor_since

    @property
    def _history(self) -> np.ndarray:
        return self._rows[self._start:self._end]

    def _append(self, row) -> None:
        if self._end == len(self._rows):  # full: move the live rows to the front (or grow)
            live = self._rows[self._start:self._end].copy()
            if len(live) > len(self._rows) // 2:
                self._rows = np.empty((2 * len(self._rows), self._rows.shape[1]))
            self._rows[:len(live)] = live
            self._start, self._end = 0, len(live)
        self._rows[self._end] = row
        self._end += 1
        oldest = row[0] - self._keep_s
        while self._rows[self._start, 0] < oldest:
            self._start += 1

    def descent(self):
        """(drop, speed) at the last frame: how far the torso is below its highest point of
        the last ``fall_within_s`` (m), and how fast it came down over its last 0.3 s (m/s);
        None before two frames."""
        if len(self._history) < 2:
            return None
        h = self._history
        t, z = h[:, 0], h[:, 3]
        top = float(z[t >= t[-1] - self.fall_within_s].max())
        before = np.flatnonzero(t <= t[-1] - 0.3)
        speed = (z[before[-1]] - z[-1]) / (t[-1] - t[before[-1]]) if len(before) else 0.0
        return top - float(z[-1]), float(speed)

    def lost(self) -> frozenset:
        """The risk classes supported when the tracker loses the person after the last
        frame: falling down if it already was, or if the torso was coming down fast."""
        out = set()
        descent = self.descent()
        if activities.FALLING_DOWN in self.risk_classes and descent is not None:
            drop, speed = descent
            if self._fall_from is not None or self._lying or \
                    (drop >= self.lost_drop_m and speed >= self.lost_speed_mps):
                out.add(activities.FALLING_DOWN)
        return frozenset(out)

    def _evaluate(self, now: float) -> frozenset:
        h = self._history
        t, z = h[:, 0], h[:, 3]
        # the stamps are non-decreasing (push restarts on one going back), so every "the
        # last d seconds" is a tail of the history, found by bisection
        def since(seconds: float) -> int:
            return int(np.searchsorted(t, now - seconds, side="left"))
        supported = {r for r in self.risk_classes if r not in self.SIGNATURES}
        # falling down: a fast drop, then staying down
        top = float(z[since(self.fall_within_s):].max())
        if top - z[-1] >= self.fall_drop_m:
            self._fall_from = top if self._fall_from is None else max(self._fall_from, top)
        if self._fall_from is not None and z[-1] > self._fall_from - self.fall_drop_m / 2:
            self._fall_from = None  # back up
        if self._fall_from is not None or self._lying:
            supported.add(activities.FALLING_DOWN)
        # jumping: torso and both feet above their recent baselines on one frame, all of
        # them frames with the sensor's tilt settled
        settled = h[:, 6] > 0.5
        base, last = since(self.baseline_s), since(self.jump_within_s)
        if activities.JUMPING in self.risk_classes and settled[last:].any():
            baseline = _median(z[base:][settled[base:]])
            torso_up = (z[last:] - baseline >= self.jump_rise_m) & settled[last:]
            if torso_up.any():
                feet = h[base:, 4:6][settled[base:]]
                with np.errstate(invalid="ignore"):
                    feet_base = np.nanmedian(feet, axis=0) \
                        if np.isfinite(feet).any(axis=0).all() else np.full(2, np.nan)
                    feet_up = (h[last:, 4:6] - feet_base >= self.jump_feet_rise_m).all(axis=1)
                up = np.flatnonzero(torso_up & feet_up)
                # ... and the landing: the torso back within half the rise of the baseline
                # after it (standing up from a chair raises the body, and inferred feet with
                # it, but it stays up)
                landed = (z[last:] - baseline < self.jump_rise_m / 2) & settled[last:]
                if len(up) and landed[up[0]:].any():
                    supported.add(activities.JUMPING)
        # running: horizontal torso speed over speed_span_s
        if activities.RUNNING in self.risk_classes:
            start = since(self.run_within_s + self.speed_span_s)
            tw, pw = t[start:], h[start:, 1:3]
            if len(tw) > 1 and tw[-1] - tw[0] >= self.speed_span_s:
                ends = np.searchsorted(tw, tw + self.speed_span_s)
                ok = ends < len(tw)
                if ok.any():
                    span = tw[ends[ok]] - tw[ok]
                    speed = np.linalg.norm(pw[ends[ok]] - pw[ok], axis=1) / span
                    if float(speed.max()) >= self.run_speed_mps:
                        supported.add(activities.RUNNING)
        return frozenset(r for r in supported if r in self.risk_classes)
