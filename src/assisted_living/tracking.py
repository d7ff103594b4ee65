"""Skeletons from the openni_tracker tf frames (thesis section 4.4, the ``tf_listener`` node).

openni_tracker broadcasts, 30 times a second and for every tracked user ``<uid>``, one tf
frame per joint, ``<joint>_<uid>`` (``head_1``, ``left_hand_1`` ...), child of the sensor
frame ``openni_depth_frame``: translation in metres on REP 103 axes (x forward, y left, z up)
and the joint's orientation, stamped with the publish time. A lost user's frames simply stop
updating; their last transforms stay in the tf buffer.

This module turns tf into :class:`SkeletonFrame` objects with no ROS dependency. It reads a
*joint source*: ``frame_names()``, every frame id tf knows, and ``latest(parent, child)``, the
newest transform as ``(stamp_ns, translation, rotation)`` or None (``ros.tf.TfJointSource``
wraps a ``tf2_ros.Buffer`` so). A source may also have ``ticks(parent, child, after_ns)``:
every transform of ``child`` in ``parent`` received stamped after ``after_ns``, in stamp order, from a :class:`TickLog`
that the tf listener fills with each /tf message (None when it keeps none). With it, every
tick of the followed user comes out, in order, whatever the poll timing; without it, only
the newest tick at each poll (a poll late by more than one tracker period skips ticks).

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
import threading
from collections import deque
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from .params import check_number, config_from_params
from .skeleton import OPENNI15, JointModel

DEFAULT_SENSOR_FRAME = "openni_depth_frame"
TRACKED = "tracked"
LOST = "lost"
SIDES = ("as_published", "swapped")
NS_PER_S = 1_000_000_000


def seconds_to_ns(seconds: float) -> int:
    return int(round(float(seconds) * NS_PER_S))


def repeat_due(last, now, period) -> bool:
    """Whether a message repeated every ``period`` and last sent at ``last`` (None: never)
    is due at ``now``; a clock that went back (a replayed bag's loop) makes it due at once."""
    return last is None or now - last >= period or now < last


def is_fresh(stamp_ns: int, now_ns: int, lost_timeout_ns: int) -> bool:
    """The person-lost rule: a frame stamped ``stamp_ns`` still shows its user at ``now_ns``
    while it is at most ``lost_timeout_ns`` old (and not from the future, :func:`is_future`)."""
    return -lost_timeout_ns <= now_ns - stamp_ns <= lost_timeout_ns


def is_future(stamp_ns: int, now_ns: int, lost_timeout_ns: int) -> bool:
    """A frame stamped more than ``lost_timeout_ns`` after ``now_ns`` is from the future: a
    tracker clock that is off. It is not trusted; and since tf keeps the newest stamp as the
    latest transform, it would hide every later, good tick until the clock catches up."""
    return stamp_ns - now_ns > lost_timeout_ns


class WarningThrottle:
    """Logs each kind of warning at most once per ``period_s``: a kind is the warning's text
    with its figures masked, so that one kind (frames from the future, at every poll) does
    not hide another (a stall) as a throttle per log call would."""

    _FIGURES = re.compile(r"\d+(\.\d+)?")

    def __init__(self, period_s: float):
        self.period_s = period_s
        self._logged_at: Dict[str, float] = {}

    def due(self, warning: str, wall_s: float) -> bool:
        """Whether ``warning`` is to be logged at monotonic time ``wall_s`` (and, if so,
        counts as logged then)."""
        kind = self._FIGURES.sub("#", warning)
        last = self._logged_at.get(kind)
        if last is not None and 0.0 <= wall_s - last < self.period_s:
            return False
        self._logged_at[kind] = wall_s
        return True


def future_warning(user_id: int, stamp_ns: int, now_ns: int) -> str:
    return (f"user {user_id}'s frames are stamped {(stamp_ns - now_ns) / NS_PER_S:.2f} s after "
            "the clock (the tracker's clock is off, or time went back): dropped")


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

    def is_joint_frame(self, name: str) -> bool:
        """Whether ``name`` is one of the tracker's joint frames (of any user)."""
        return self._frame_pattern.match(name) is not None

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


class TickLog:
    """Every transform received of the tracker's joint frames, per frame in stamp order (the
    last ``maxlen`` of each), for :meth:`SkeletonTracker.update` to read each tick exactly
    once. tf's buffer keeps them too, but a lookup at a stamp interpolates between ticks,
    which would hide a joint missing from one tick; this log holds each tick as received.

    ``accept(child)``: which child frames to keep (default all; asked once per name); each is
    kept per parent frame.
    :meth:`add` ignores a transform not newer than the last kept one of its frame; whoever
    restarts the tf buffer on a new timeline (time went back) calls :meth:`clear` first.
    Thread-safe: the tf listener adds from its subscriber thread while the tracker reads.
    """

    def __init__(self, maxlen: int = 100, accept=None):
        if int(maxlen) < 1:
            raise ValueError(f"maxlen must be >= 1, not {maxlen}")
        self.maxlen = int(maxlen)
        self.accept = accept
        self._lock = threading.Lock()
        self._kept: Dict[str, deque] = {}
        self._accepted: Dict[str, bool] = {}

    def add(self, parent: str, child: str, stamp_ns: int, translation, rotation) -> None:
        ok = self._accepted.get(child)
        if ok is None:
            ok = self._accepted[child] = self.accept is None or bool(self.accept(child))
        if not ok:
            return
        key = (parent.lstrip("/"), child.lstrip("/"))
        with self._lock:
            kept = self._kept.get(key)
            if kept is None:
                kept = self._kept[key] = deque(maxlen=self.maxlen)
            elif kept and stamp_ns <= kept[-1][0]:
                return
            kept.append((int(stamp_ns), tuple(translation), tuple(rotation)))

    def ticks(self, parent: str, child: str, after_ns: Optional[int] = None) -> List[tuple]:
        """``(stamp_ns, translation, rotation)`` of ``child`` in ``parent`` stamped after
        ``after_ns`` (None: all kept), oldest first."""
        with self._lock:
            kept = self._kept.get((parent.lstrip("/"), child.lstrip("/")))
            if not kept:
                return []
            if after_ns is None:
                return list(kept)
            out = []
            for item in reversed(kept):
                if item[0] <= after_ns:
                    break
                out.append(item)
        out.reverse()
        return out

    def clear(self) -> None:
        with self._lock:
            self._kept.clear()


def group_ticks(per_joint: SequenceType[SequenceType[tuple]], tolerance_ns: int
                ) -> List[List[Optional[JointSample]]]:
    """Joint transforms (one stamp-ordered list per joint) grouped into ticks, oldest first.

    A tick starts at the oldest stamp not yet grouped and holds every transform up to
    ``tolerance_ns`` later (``joint_sync_tolerance``: openni_tracker stamps each joint
    separately, microseconds apart; its ticks are 33 ms apart). Each tick is one sample per
    joint, None where the joint has no transform in it (the newest in the tick if several).
    """
    stamps = sorted({item[0] for items in per_joint for item in items})
    bounds = []
    for stamp in stamps:
        if bounds and stamp - bounds[-1][0] <= tolerance_ns:
            bounds[-1][1] = stamp
        else:
            bounds.append([stamp, stamp])
    ticks = [[None] * len(per_joint) for _ in bounds]
    for j, items in enumerate(per_joint):
        k = 0
        for stamp_ns, translation, rotation in items:
            while stamp_ns > bounds[k][1]:
                k += 1
            ticks[k][j] = JointSample(stamp_ns, np.array(translation, dtype=float),
                                      np.array(rotation, dtype=float))
    return ticks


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

    frames: List[SkeletonFrame] = field(default_factory=list)
    """The new ticks of the followed user, in stamp order (at most one from a source
    without ``ticks``)."""
    changes: List[TrackingStatus] = field(default_factory=list)
    warnings: List[str] = field(default_factory=list)
    clear_source: bool = False
    """Frames from the future (:func:`is_future`) are in the joint source: the caller must
    clear it (tf_listener clears its tf buffer and tick log); they are ignored meanwhile."""

    @property
    def frame(self) -> Optional[SkeletonFrame]:
        """The newest of :attr:`frames`, or None."""
        return self.frames[-1] if self.frames else None


class SkeletonTracker:
    """Follows one user through tf: user choice, the person-lost rule, new ticks.

    Call :meth:`update` often (faster than the tracker's rate); each new tick of the followed
    user comes out once. From a source with ``ticks`` (a :class:`TickLog`), every tick newer
    than the last one that came out does, in stamp order, however late the poll; a tick
    followed by a newer one is complete, only the newest may wait ``settle_time``. A user
    followed after another one (or after its own loss) starts with its first tick stamped
    over ``lost_timeout`` after the last one that came out (the old user's LOST stands
    between the two streams); the first user, and the user after a time jump, with its first
    logged tick. A user is visible while its torso frame is fresh (:func:`is_fresh`
    with ``lost_timeout`` seconds); the followed user stays tracked while any of its joints is
    (ticks without a fresh torso are dropped with a warning) and is lost when none is.
    ``pinned_user_id`` (0 = none) restricts the stream to one openni_tracker user id.
    ``settle_time`` (s) is how long a half-arrived tick may wait for its other joints,
    counted from when the tracker first sees it (not from its stamp: transport delays vary).
    Frames stamped in the future (:func:`is_future`) are never used: the update asks for the
    source to be cleared (``clear_source``), and the followed user stays tracked meanwhile
    while its last good tick is fresh. When ``now_ns`` goes backwards, the stamps seen so
    far are forgotten: the next tick comes out whatever its stamp, and the followed user
    counts as last seen at the jump (a replayed bag's /clock may come before or after the
    new loop's first /tf message: its frames are judged against the new clock, not the old
    one, and a user whose new timeline shows nothing for ``lost_timeout`` is lost).
    With ``wall_ns`` (a monotonic clock, e.g. ``time.monotonic_ns()``), a poll that comes
    over ``lost_timeout / 2`` after the previous one shows that this process stalled (CPU
    starvation): its clock catches up at once, but the /tf that came meanwhile is still
    queued. The followed user is then not lost for ``lost_timeout`` of that clock (a hold,
    with a warning), so that the backlog's ticks come out instead of a false LOST.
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
        self._published_ns: Optional[int] = None   # newest tick that came out, any user
        self._resume_ns: Optional[int] = None      # a newly followed user's ticks start after
        self._pending_newest: Optional[int] = None
        self._pending_since = 0
        self._last_good_ns: Optional[int] = None   # newest good tick of the followed user
        self._last_now_ns: Optional[int] = None
        self._last_wall_ns: Optional[int] = None
        self._hold_until_wall_ns: Optional[int] = None   # a stall's hold on the loss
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

    def future_frames(self, source, now_ns: int) -> List[str]:
        """Why the source holds frames from the future (one text per user), or []."""
        out = []
        for uid in self.reader.discover_user_ids(source):
            samples = (self.reader.sample_user(source, uid) if uid == self.user_id
                       else [self.reader.sample_torso(source, uid)])
            newest = self.reader.newest_stamp(samples)
            if newest is not None and is_future(newest, now_ns, self.lost_timeout_ns):
                out.append(future_warning(uid, newest, now_ns))
        return out

    def update(self, source, now_ns: int, wall_ns: Optional[int] = None) -> TrackerUpdate:
        """One poll of the joint ``source`` (see the class docstring) at ROS time ``now_ns``
        and monotonic time ``wall_ns`` (None: no stall detection)."""
        out = TrackerUpdate()
        held = self._stall_hold(out, wall_ns)
        if self._last_now_ns is not None and now_ns < self._last_now_ns:
            # the clock went back (a bag looped, a simulation restarted): every stamp seen so
            # far is from the old timeline. The followed user is kept if the new timeline
            # shows it (its frames restart the consumers' streams: their stamps go back), and
            # lost by the usual rule if not. No LOST here: it would race the first new frame
            # to the consumers, on another topic, and make replays differ.
            # Until the new timeline's first tick is in the source (the clock and /tf come on
            # two topics, in either order), the followed user counts as last seen at the
            # jump: lost by the usual rule if no tick of it comes within lost_timeout.
            self._handled_ns = self._pending_newest = None
            self._published_ns = self._resume_ns = None
            self._last_good_ns = now_ns if self.user_id is not None else None
        self._last_now_ns = now_ns
        future = self.future_frames(source, now_ns)
        if future:
            out.warnings += future
            out.clear_source = True
            return out
        visible = self.visible_users(source, now_ns)
        samples = None
        if self.user_id is not None and self.user_id not in visible:
            # torso stale or gone: the followed user stays tracked while any joint is fresh
            # (its ticks are dropped with a warning), or its last good tick is (the source was
            # cleared of frames from the future), and is lost when all are stale
            samples = self.reader.sample_user(source, self.user_id)
            newest = self.reader.newest_stamp(samples)
            if newest is None or (self._last_good_ns is not None and self._last_good_ns > newest):
                newest = self._last_good_ns
            if (newest is not None and is_fresh(newest, now_ns, self.lost_timeout_ns)) or held:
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
            self._last_good_ns = None
        if chosen is not None and self.user_id is None:
            self.user_id = chosen
            self._handled_ns = self._last_good_ns = None
            self._resume_ns = (None if self._published_ns is None   # logged ticks only
                               else self._published_ns + self.lost_timeout_ns)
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
        if getattr(source, "ticks", None) is not None:
            per_joint = self._logged_ticks(source)
            if per_joint is not None:
                self._take_ticks(out, per_joint, now_ns)
                return out
        if samples is None or self.user_id != chosen_before:
            samples = self.reader.sample_user(source, self.user_id)
        newest = self.reader.newest_stamp(samples)
        if newest is None or (self._handled_ns is not None and newest <= self._handled_ns):
            return out
        if self._arrived_from_future(out, newest, now_ns):
            return out
        if newest != self._pending_newest:    # first sight of this tick: it may wait a little
            self._pending_newest, self._pending_since = newest, now_ns
        result = self.reader.assemble(samples, self.user_id, after_ns=self._handled_ns,
                                      can_wait=now_ns - self._pending_since < self.settle_ns)
        if result.pending:
            return out
        self._handled_ns = result.newest_ns
        self._take(out, result)
        return out

    def _stall_hold(self, out: TrackerUpdate, wall_ns: Optional[int]) -> bool:
        """Whether the followed user's loss is on hold after a stall of this process."""
        if wall_ns is None:
            return False
        gap_ns = None if self._last_wall_ns is None else wall_ns - self._last_wall_ns
        self._last_wall_ns = wall_ns
        if gap_ns is not None and gap_ns > self.lost_timeout_ns // 2 and self.user_id is not None:
            self._hold_until_wall_ns = wall_ns + self.lost_timeout_ns
            out.warnings.append(f"polled {gap_ns / NS_PER_S:.2f} s after the previous poll (this "
                                f"process stalled): user {self.user_id} is not lost for "
                                f"{self.lost_timeout_ns / NS_PER_S:.2f} s while the queued /tf "
                                "comes in")
        return self._hold_until_wall_ns is not None and wall_ns < self._hold_until_wall_ns

    def _arrived_from_future(self, out: TrackerUpdate, stamp_ns: int, now_ns: int) -> bool:
        """Whether a tick is from the future (:func:`is_future`). /tf comes in on another
        thread: a tick can arrive after :meth:`future_frames` looked and before the ticks
        are read. Taken, its stamp would hold back every good tick after it; it is dropped,
        and the source is to be cleared, as in :meth:`update`."""
        if not is_future(stamp_ns, now_ns, self.lost_timeout_ns):
            return False
        out.warnings.append(future_warning(self.user_id, stamp_ns, now_ns))
        out.clear_source = True
        return True

    def _take(self, out: TrackerUpdate, result: AssembleResult) -> None:
        if result.dropped:
            out.warnings.append(result.reason)
        if result.frame is not None:
            out.frames.append(result.frame)
            self._last_good_ns = self._published_ns = result.frame.stamp_ns

    def _logged_ticks(self, source) -> Optional[List[List[tuple]]]:
        """The followed user's joint transforms newer than the last handled or published
        tick, one list per joint; None when the source keeps no tick log."""
        floors = [ns for ns in (self._handled_ns, self._published_ns, self._resume_ns)
                  if ns is not None]
        after = max(floors) if floors else None
        per_joint = []
        for j in range(self.reader.model.n_joints):
            items = source.ticks(self.reader.sensor_frame, self.reader.frame_name(j, self.user_id),
                                 after)
            if items is None:
                return None
            per_joint.append(items)
        return per_joint

    def _take_ticks(self, out: TrackerUpdate, per_joint, now_ns: int) -> None:
        """Every logged tick in stamp order; the newest, if joints are missing from it, waits
        up to ``settle_time`` from its first sight (openni_tracker sends joints one by one)."""
        ticks = group_ticks(per_joint, self.reader.sync_tolerance_ns)
        for k, samples in enumerate(ticks):
            newest = self.reader.newest_stamp(samples)
            if self._arrived_from_future(out, newest, now_ns):
                return                   # in stamp order: the rest are from the future too
            if k == len(ticks) - 1 and any(s is None for s in samples):
                first = min(s.stamp_ns for s in samples if s is not None)
                if first != self._pending_newest:
                    self._pending_newest, self._pending_since = first, now_ns
                if now_ns - self._pending_since < self.settle_ns:
                    return
            result = self.reader.assemble(samples, self.user_id)
            self._handled_ns = newest
            self._take(out, result)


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
    tick_history: float = 1.0
    state_period: float = 1.0
    publish_markers: bool = True
    warning_period: float = 5.0

    @classmethod
    def from_params(cls, params: Mapping) -> "ListenerConfig":
        """From a ``~`` parameter dict; unknown or bad values raise ValueError with the name."""
        cfg = config_from_params(cls, params)
        for name in ("tracker_rate", "poll_rate", "lost_timeout", "joint_sync_tolerance",
                     "tick_history", "state_period", "warning_period"):
            check_number(name, getattr(cfg, name), 0, strict=True)
        check_number("settle_time", cfg.settle_time, 0)
        check_number("pinned_user_id", cfg.pinned_user_id, 0, integer=True)   # 0: none
        if not isinstance(cfg.joint_frames, dict):
            raise ValueError(f"~joint_frames must be a mapping joint -> frame name")
        if cfg.poll_rate < cfg.tracker_rate:
            raise ValueError(f"~poll_rate ({cfg.poll_rate}) must be >= ~tracker_rate "
                             f"({cfg.tracker_rate}) or ticks are missed")
        if 1.0 / cfg.poll_rate >= cfg.lost_timeout / 2:
            raise ValueError(f"~poll_rate ({cfg.poll_rate} Hz) must exceed 2 / ~lost_timeout "
                             f"({2 / cfg.lost_timeout:.1f} Hz): a slower poll looks like a stall")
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

    def make_tick_log(self, reader: TfSkeletonReader) -> TickLog:
        """The log of ``reader``'s joint frames: ``tick_history`` s of ticks at
        ``tracker_rate`` per joint (a poll later than that loses the oldest)."""
        return TickLog(int(math.ceil(self.tick_history * self.tracker_rate)) + 1,
                       accept=reader.is_joint_frame)
