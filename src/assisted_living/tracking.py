"""Skeletons from the openni_tracker tf frames (thesis section 4.4, the ``tf_listener`` node).

openni_tracker broadcasts, 30 times a second and for every tracked user ``<uid>``, one tf
frame per joint, ``<joint>_<uid>`` (``head_1``, ``left_hand_1`` ...), child of the sensor
frame ``openni_depth_frame``: translation in metres on REP 103 axes (x forward, y left, z up)
and the joint's orientation, stamped with the publish time. A lost user's frames simply stop
updating; their last transforms stay in the tf buffer.

This module turns tf into :class:`SkeletonFrame` objects with no ROS dependency. It reads a
*joint source*: ``frame_names()``, every frame id tf knows, and ``latest(parent, child)``, the
newest transform as ``(stamp_ns, translation, rotation)`` or None (``ros.tf.TfJointSource``
wraps a ``tf2_ros.Buffer`` so).

- :class:`TfSkeletonReader` reads one user's joints and assembles a frame in both frames of
  reference: the sensor frame, and the torso frame ``torso_<uid>`` (origin at the torso, axes
  of the tracker's torso orientation).
- :func:`choose_user` is the user policy; :class:`SkeletonTracker` adds the lost-user timeout
  and the tracked/lost state machine that the node publishes.

Person lost: decided here and nowhere else. A user is lost when none of its joint frames is
younger than ``lost_timeout`` (:func:`is_fresh`; ``~lost_timeout`` of config/tf_listener.yaml);
``tf_listener`` publishes the decision on ``tracking_state`` and every other node (classifica,
the follower, the navigation, the reaction) acts on that message.

Validity: a joint is invalid when its frame is missing, not finite, or not from the torso's
tick (stale: older than the torso by more than ``joint_sync_tolerance``). A tick whose torso
is missing or stale is dropped (:attr:`AssembleResult.reason` says why).
"""
import math
import re
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from .params import config_from_params
from .skeleton import OPENNI15, JointModel

DEFAULT_SENSOR_FRAME = "openni_depth_frame"
TRACKED = "tracked"
LOST = "lost"
SIDES = ("as_published", "swapped")
NS_PER_S = 1_000_000_000


def seconds_to_ns(seconds: float) -> int:
    return int(round(float(seconds) * NS_PER_S))


def is_fresh(stamp_ns: int, now_ns: int, lost_timeout_ns: int) -> bool:
    """The person-lost rule: a frame stamped ``stamp_ns`` still shows its user at ``now_ns``
    while it is at most ``lost_timeout_ns`` old."""
    return now_ns - stamp_ns <= lost_timeout_ns


def quaternion_matrix(q) -> np.ndarray:
    """Rotation matrix of the quaternion ``(x, y, z, w)`` (normalised first)."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_quaternion(m) -> np.ndarray:
    """Quaternion ``(x, y, z, w)`` with w >= 0 of a rotation matrix (Shepperd's method)."""
    m = np.asarray(m, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def to_torso_frame(positions, torso_translation, torso_rotation) -> np.ndarray:
    """Sensor-frame points ``(..., 3)`` in the torso frame: ``R^T (p - t)``."""
    rot = quaternion_matrix(torso_rotation)
    return (np.asarray(positions, dtype=float) - np.asarray(torso_translation, dtype=float)) @ rot


def tracker_frame_bases(model: JointModel = OPENNI15, joint_frames: Optional[Mapping[str, str]] = None,
                        sides: str = "as_published") -> Tuple[str, ...]:
    """The tracker's frame base name (before ``_<uid>``) of each joint of ``model``, in order.

    ``joint_frames`` renames frames (joint name -> tracker name; default: the joint names,
    as openni_tracker uses). ``sides`` is the left/right convention of the tracker:
    ``as_published`` when the tracker's ``left_*`` frames are the person's left side,
    ``swapped`` when they are the person's right (forks of openni_tracker, and its later
    master, publish NiTE's LEFT_* joints as ``right_*``). Joint names in the output are
    always the person's own sides.
    """
    if sides not in SIDES:
        raise ValueError(f"sides must be one of {SIDES}, not {sides!r}")
    joint_frames = dict(joint_frames or {})
    unknown = set(joint_frames) - set(model.joint_names)
    if unknown:
        raise ValueError(f"joint_frames names unknown joints {sorted(unknown)}")
    names = [joint_frames.get(j, j) for j in model.joint_names]
    if sides == "swapped":
        names = [names[i] for i in model.mirror_permutation()]
    bad = [n for n in names if not n or not re.fullmatch(r"[A-Za-z0-9_/]+", n)]
    if bad or len(set(names)) != len(names):
        raise ValueError(f"joint frame names must be distinct tf names: {names}")
    return tuple(names)


@dataclass
class JointSample:
    """One joint transform as read from tf: stamp (ns), translation (3,), rotation (x, y, z, w)."""

    stamp_ns: int
    translation: np.ndarray
    rotation: np.ndarray

    @property
    def finite(self) -> bool:
        return bool(np.isfinite(self.translation).all() and np.isfinite(self.rotation).all()
                    and np.linalg.norm(self.rotation) > 1e-6)


@dataclass
class SkeletonFrame:
    """One user's joints at one tf time, in the sensor frame and the torso frame.

    Invalid joints hold 0 in both position arrays (never NaN). ``stamp_ns`` is the tf stamp
    of the torso of the tick; ``torso_rotation`` (x, y, z, w) is the torso frame's
    orientation in ``frame_id``.
    """

    user_id: int
    stamp_ns: int
    positions: np.ndarray
    positions_torso: np.ndarray
    valid: np.ndarray
    frame_id: str = DEFAULT_SENSOR_FRAME
    joint_names: Tuple[str, ...] = OPENNI15.joint_names
    torso_rotation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))

    @property
    def stamp(self) -> float:
        return self.stamp_ns / NS_PER_S


@dataclass
class AssembleResult:
    """What one attempt to read a user's latest tick gave.

    Exactly one of: ``frame`` (a new tick), ``pending`` (the tick is still arriving: retry
    at the next poll), ``dropped`` (a new tick without a usable torso; ``reason`` says why),
    or nothing new (all false/None).
    """

    frame: Optional[SkeletonFrame] = None
    pending: bool = False
    dropped: bool = False
    reason: str = ""
    newest_ns: Optional[int] = None


class TfSkeletonReader:
    """Reads openni_tracker skeletons from tf (a joint source, see the module docstring).

    Parameters: ``sensor_frame`` (the tracker's parent frame), ``model`` (joint model of the
    output), ``joint_frames`` and ``sides`` (see :func:`tracker_frame_bases`), ``frame_prefix``
    (a tf prefix before every joint frame name), ``joint_sync_tolerance`` (s: joints of one
    tick are within this of the torso's stamp; openni_tracker stamps each joint separately,
    microseconds apart, and ticks are 33 ms apart).
    """

    def __init__(self, sensor_frame: str = DEFAULT_SENSOR_FRAME, model: JointModel = OPENNI15,
                 joint_frames: Optional[Mapping[str, str]] = None, sides: str = "as_published",
                 frame_prefix: str = "", joint_sync_tolerance: float = 0.01):
        if not sensor_frame:
            raise ValueError("sensor_frame must not be empty")
        if not joint_sync_tolerance > 0:
            raise ValueError(f"joint_sync_tolerance must be > 0, not {joint_sync_tolerance}")
        self.sensor_frame = sensor_frame
        self.model = model
        self.sides = sides
        self.frame_prefix = frame_prefix
        self.frame_bases = tracker_frame_bases(model, joint_frames, sides)
        self.sync_tolerance_ns = seconds_to_ns(joint_sync_tolerance)
        self._torso = model.torso_index
        bases = "|".join(re.escape(b) for b in sorted(self.frame_bases, key=len, reverse=True))
        self._frame_pattern = re.compile(rf"^/?{re.escape(frame_prefix)}(?:{bases})_(\d+)$")

    def frame_name(self, joint_index: int, user_id: int) -> str:
        return f"{self.frame_prefix}{self.frame_bases[joint_index]}_{int(user_id)}"

    def discover_user_ids(self, source) -> List[int]:
        """Every user id that has at least one joint frame in tf, sorted."""
        ids = set()
        for name in source.frame_names():
            match = self._frame_pattern.match(name)
            if match:
                ids.add(int(match.group(1)))
        return sorted(ids)

    def sample(self, source, joint_index: int, user_id: int) -> Optional[JointSample]:
        """The latest transform of one joint, or None when tf has none."""
        found = source.latest(self.sensor_frame, self.frame_name(joint_index, user_id))
        if found is None:
            return None
        stamp_ns, translation, rotation = found
        return JointSample(int(stamp_ns), np.array(translation, dtype=float),
                           np.array(rotation, dtype=float))

    def sample_torso(self, source, user_id: int) -> Optional[JointSample]:
        return self.sample(source, self._torso, user_id)

    def sample_user(self, source, user_id: int) -> List[Optional[JointSample]]:
        return [self.sample(source, j, user_id) for j in range(self.model.n_joints)]

    @staticmethod
    def newest_stamp(samples: SequenceType[Optional[JointSample]]) -> Optional[int]:
        stamps = [s.stamp_ns for s in samples if s is not None]
        return max(stamps) if stamps else None

    def assemble(self, samples: SequenceType[Optional[JointSample]], user_id: int,
                 after_ns: Optional[int] = None, can_wait: bool = False) -> AssembleResult:
        """Build the frame of the latest tick from one user's joint samples.

        ``after_ns``: the newest stamp already handled (nothing newer -> empty result).
        ``can_wait``: a tick whose torso or some joints have not arrived yet is ``pending``
        (retry later) rather than dropped or marked invalid; openni_tracker sends the 15
        joints one by one, so a read can fall between two of them.
        """
        newest = self.newest_stamp(samples)
        if newest is None:
            return AssembleResult(reason="no joint frames")
        if after_ns is not None and newest <= after_ns:
            return AssembleResult(newest_ns=newest)
        young = can_wait
        torso = samples[self._torso]
        if torso is None or not torso.finite or newest - torso.stamp_ns > self.sync_tolerance_ns:
            if young:
                return AssembleResult(pending=True, newest_ns=newest)
            why = ("missing" if torso is None else "not finite" if not torso.finite
                   else f"{(newest - torso.stamp_ns) / NS_PER_S:.3f} s older than the other joints")
            return AssembleResult(dropped=True, newest_ns=newest,
                                  reason=f"torso of user {user_id} {why}: frame dropped")
        ref = torso.stamp_ns
        n = self.model.n_joints
        positions = np.zeros((n, 3))
        valid = np.zeros(n, dtype=bool)
        waiting = False
        for j, s in enumerate(samples):
            if s is None or not s.finite:
                continue
            if abs(s.stamp_ns - ref) > self.sync_tolerance_ns:
                waiting |= s.stamp_ns < ref
                continue
            positions[j] = s.translation
            valid[j] = True
        if waiting and young:
            return AssembleResult(pending=True, newest_ns=newest)
        torso_t, torso_q = torso.translation, torso.rotation / np.linalg.norm(torso.rotation)
        positions_torso = np.where(valid[:, None], to_torso_frame(positions, torso_t, torso_q), 0.0)
        frame = SkeletonFrame(user_id=int(user_id), stamp_ns=ref, positions=positions,
                              positions_torso=positions_torso, valid=valid,
                              frame_id=self.sensor_frame, joint_names=self.model.joint_names,
                              torso_rotation=torso_q)
        return AssembleResult(frame=frame, newest_ns=newest)

    def read(self, source, user_id: int, **kwargs) -> AssembleResult:
        """:meth:`assemble` on fresh samples of ``user_id``."""
        return self.assemble(self.sample_user(source, user_id), user_id, **kwargs)


def choose_user(current: Optional[int], candidates: Mapping[int, float],
                pinned: Optional[int] = None) -> Optional[int]:
    """The user policy: which visible user the skeleton stream follows.

    ``candidates`` maps each visible (fresh) user id to its torso's distance from the sensor.
    A pinned id is followed when visible and no one else ever is. Otherwise the current user
    is kept while visible; when it is not, the closest visible user is taken (ties: lowest id).
    """
    if pinned:
        return pinned if pinned in candidates else None
    if current is not None and current in candidates:
        return current
    if not candidates:
        return None
    return min(candidates, key=lambda uid: (candidates[uid], uid))


@dataclass
class TrackingStatus:
    """The published tracking state: ``state`` is TRACKED or LOST."""

    state: str
    user_id: int
    visible_user_ids: Tuple[int, ...]
    reason: str
    stamp_ns: int

    @property
    def tracked(self) -> bool:
        return self.state == TRACKED


@dataclass
class TrackerUpdate:
    """The outcome of one :meth:`SkeletonTracker.update`: a new frame, state changes, warnings."""

    frame: Optional[SkeletonFrame] = None
    changes: List[TrackingStatus] = field(default_factory=list)
    warnings: List[str] = field(default_factory=list)


class SkeletonTracker:
    """Follows one user through tf: user choice, the person-lost rule, new ticks.

    Call :meth:`update` often (faster than the tracker's rate); each new tick of the followed
    user comes out once. A user is visible while its torso frame is fresh (:func:`is_fresh`
    with ``lost_timeout`` seconds); the followed user stays tracked while any of its joints is
    (ticks without a fresh torso are dropped with a warning) and is lost when none is.
    ``pinned_user_id`` (0 = none) restricts the stream to one openni_tracker user id.
    ``settle_time`` (s) is how long a half-arrived tick may wait for its other joints,
    counted from when the tracker first sees it (not from its stamp: transport delays vary).
    """

    def __init__(self, reader: TfSkeletonReader, lost_timeout: float = 0.3,
                 pinned_user_id: int = 0, settle_time: float = 0.01):
        if not lost_timeout > 0:
            raise ValueError(f"lost_timeout must be > 0 s, not {lost_timeout}")
        if settle_time < 0:
            raise ValueError(f"settle_time must be >= 0 s, not {settle_time}")
        if int(pinned_user_id) < 0:
            raise ValueError(f"pinned_user_id must be >= 0 (0: none), not {pinned_user_id}")
        self.reader = reader
        self.lost_timeout_ns = seconds_to_ns(lost_timeout)
        self.pinned_user_id = int(pinned_user_id)
        self.settle_ns = seconds_to_ns(settle_time)
        self.reset()

    def reset(self) -> None:
        self.user_id: Optional[int] = None
        self.state = LOST
        self.last_user_id = 0
        self.visible_user_ids: Tuple[int, ...] = ()
        self._handled_ns: Optional[int] = None
        self._pending_newest: Optional[int] = None
        self._pending_since = 0
        self.status = TrackingStatus(LOST, 0, (), "no user yet", 0)

    def visible_users(self, source, now_ns: int) -> Dict[int, float]:
        """Fresh user ids -> torso distance from the sensor (m)."""
        visible = {}
        for uid in self.reader.discover_user_ids(source):
            torso = self.reader.sample_torso(source, uid)
            if (torso is not None and torso.finite
                    and is_fresh(torso.stamp_ns, now_ns, self.lost_timeout_ns)):
                visible[uid] = float(np.linalg.norm(torso.translation))
        return visible

    def _change(self, update: TrackerUpdate, state: str, user_id: int, reason: str, now_ns: int):
        self.state = state
        self.status = TrackingStatus(state, int(user_id), self.visible_user_ids, reason, now_ns)
        update.changes.append(self.status)

    def update(self, source, now_ns: int) -> TrackerUpdate:
        """One poll of the joint ``source`` (see the module docstring) at ``now_ns``."""
        out = TrackerUpdate()
        visible = self.visible_users(source, now_ns)
        samples = None
        if self.user_id is not None and self.user_id not in visible:
            # torso stale or gone: the followed user stays tracked while any joint is fresh
            # (its ticks are dropped with a warning), and is lost when all are stale
            samples = self.reader.sample_user(source, self.user_id)
            newest = self.reader.newest_stamp(samples)
            if newest is not None and is_fresh(newest, now_ns, self.lost_timeout_ns):
                visible[self.user_id] = math.inf
        visible_ids = tuple(sorted(visible))
        chosen = choose_user(self.user_id, visible, self.pinned_user_id)
        chosen_before = self.user_id
        seconds = self.lost_timeout_ns / NS_PER_S
        if self.user_id is not None and chosen != self.user_id:
            self.visible_user_ids = visible_ids
            self._change(out, LOST, self.user_id, f"user {self.user_id}: frames older than "
                         f"{seconds:.2f} s", now_ns)
            self.last_user_id, self.user_id, self._handled_ns = self.user_id, None, None
        if chosen is not None and self.user_id is None:
            self.user_id = chosen
            self._handled_ns = None
            self.visible_user_ids = visible_ids
            why = (f"pinned user {chosen}" if self.pinned_user_id else
                   f"user {chosen}, closest of {list(visible_ids)}" if len(visible_ids) > 1
                   else f"new user {chosen}")
            self._change(out, TRACKED, chosen, why, now_ns)
        if visible_ids != self.visible_user_ids:
            self.visible_user_ids = visible_ids
            reason = "visible users changed"
            if self.user_id is None and self.pinned_user_id:
                reason = f"pinned user {self.pinned_user_id} not visible"
            self._change(out, self.state, self.user_id or self.last_user_id, reason, now_ns)
        if self.user_id is None:
            return out
        if samples is None or self.user_id != chosen_before:
            samples = self.reader.sample_user(source, self.user_id)
        newest = self.reader.newest_stamp(samples)
        if newest is None or (self._handled_ns is not None and newest <= self._handled_ns):
            return out
        if newest != self._pending_newest:    # first sight of this tick: it may wait a little
            self._pending_newest, self._pending_since = newest, now_ns
        result = self.reader.assemble(samples, self.user_id, after_ns=self._handled_ns,
                                      can_wait=now_ns - self._pending_since < self.settle_ns)
        if result.pending:
            return out
        self._handled_ns = result.newest_ns
        if result.dropped:
            out.warnings.append(result.reason)
        out.frame = result.frame
        return out


def sides_look_swapped(frame: SkeletonFrame) -> Optional[bool]:
    """A hint for the ``sides`` parameter, assuming the person faces the sensor.

    Facing the sensor (looking towards -x), a person's left is the sensor's right (-y), so
    the left shoulder and hip lie at lower y than the right ones. True when both pairs say
    the opposite, False when both agree, None when unsure (joints invalid, or mixed).
    """
    votes = []
    for a, b in (("left_shoulder", "right_shoulder"), ("left_hip", "right_hip")):
        ia, ib = frame.joint_names.index(a), frame.joint_names.index(b)
        if frame.valid[ia] and frame.valid[ib]:
            votes.append(frame.positions[ia, 1] > frame.positions[ib, 1])
    if len(votes) < 2 or votes[0] != votes[1]:
        return None
    return bool(votes[0])


@dataclass
class ListenerConfig:
    """Validated ``tf_listener`` parameters (see config/tf_listener.yaml)."""

    sensor_frame: str = DEFAULT_SENSOR_FRAME
    joint_frames: Dict[str, str] = field(default_factory=dict)
    frame_prefix: str = ""
    sides: str = "as_published"
    tracker_rate: float = 30.0
    poll_rate: float = 100.0
    lost_timeout: float = 0.3
    joint_sync_tolerance: float = 0.01
    settle_time: float = 0.01
    pinned_user_id: int = 0
    state_period: float = 1.0
    publish_markers: bool = True
    warning_period: float = 5.0

    @classmethod
    def from_params(cls, params: Mapping) -> "ListenerConfig":
        """From a ``~`` parameter dict; unknown or bad values raise ValueError with the name."""
        cfg = config_from_params(cls, params)
        for name in ("tracker_rate", "poll_rate", "lost_timeout", "joint_sync_tolerance",
                     "state_period", "warning_period"):
            value = getattr(cfg, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"~{name} must be a number > 0, not {value!r}")
        if not isinstance(cfg.settle_time, (int, float)) or cfg.settle_time < 0:
            raise ValueError(f"~settle_time must be a number >= 0, not {cfg.settle_time!r}")
        if isinstance(cfg.pinned_user_id, bool) or not isinstance(cfg.pinned_user_id, int) \
                or cfg.pinned_user_id < 0:
            raise ValueError(f"~pinned_user_id must be an integer >= 0 (0: none), "
                             f"not {cfg.pinned_user_id!r}")
        if not isinstance(cfg.joint_frames, dict):
            raise ValueError(f"~joint_frames must be a mapping joint -> frame name")
        if cfg.poll_rate < cfg.tracker_rate:
            raise ValueError(f"~poll_rate ({cfg.poll_rate}) must be >= ~tracker_rate "
                             f"({cfg.tracker_rate}) or ticks are missed")
        if cfg.lost_timeout <= 1.0 / cfg.tracker_rate:
            raise ValueError(f"~lost_timeout ({cfg.lost_timeout} s) must exceed one tracker "
                             f"period ({1.0 / cfg.tracker_rate:.3f} s)")
        try:
            cfg.make_tracker()
        except ValueError as exc:
            raise ValueError(f"bad frame parameters: {exc}") from None
        return cfg

    def make_tracker(self) -> SkeletonTracker:
        reader = TfSkeletonReader(self.sensor_frame, OPENNI15, self.joint_frames, self.sides,
                                  self.frame_prefix, self.joint_sync_tolerance)
        return SkeletonTracker(reader, self.lost_timeout, self.pinned_user_id, self.settle_time)
