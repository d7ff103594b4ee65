"""The simulated home: a room, its furniture, a person living a scripted scenario in it, and
what the robot's Kinect sees of them from wherever the robot is (docs/home-sim.md).

No ROS here; ``nodes/home_sim`` reads the Kinect's pose from tf, calls
:meth:`HomeSimulator.step` at the tracker's rate and broadcasts what it returns.

* **The person** (:class:`SimulatedPerson`) is a scenario of the motion synthesiser
  (``synthesis.scenarios``, config/scenarios/*.yaml) placed in the home. The noise-free world
  joints decide what is in view; the tracker's errors (depth noise, jitter, inferred and
  invalid joints, dropouts) are those the synthesiser's sensor model gave the scenario's own
  Kinect, carried into the world frame, so they keep their temporal structure. Frames that
  Kinect lost only because the person left *its* view are observed again from the same place,
  turned towards the person.
* **The Kinect** (:class:`KinectSpec`, :class:`SensorView`): 57 x 43 degrees, depth 0.8-4.5 m,
  as seen from the sensor's current pose. As in the synthesiser's sensor model, the person is
  tracked while the torso and at least a third of the joints are in view; here the line of
  sight to the torso must also be clear of furniture, and the person must have been in view
  for ``acquire_delay`` s (NiTE needs a moment to pick up a new user).
* **The tracker output** goes through :class:`~assisted_living.mock.fake_tracker.FakeTracker`:
  the person's sequence is in the world frame and the tracker's sensor pose is moved to the
  Kinect's every tick, so the frames are exactly what openni_tracker would broadcast.
* **The person's answers** (:class:`AnswerScript`, :class:`Conversation`): when the robot has
  finished saying its question, the scripted reply is due ``delay`` s later.
The demo's bookkeeping and checks are in :mod:`assisted_living.sim.run_report`.
"""
import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from ..navigation import RoomBounds
from ..params import check_number, reject_unknown
from ..sequence_io import Sequence
from ..skeleton import OPENNI15
from ..speech.vocabulary import normalise_phrase
from ..synthesis.sensor import FOV_H_DEG, FOV_V_DEG
from ..tracking import DEFAULT_SENSOR_FRAME, SIDES, quaternion_matrix
from ..mock.fake_tracker import FakeTracker, SimulatedUser, TfTransform
from .clock import ClockConfig

KINECT_FOV_H_DEG = FOV_H_DEG      # 57 degrees
KINECT_FOV_V_DEG = FOV_V_DEG      # 43 degrees
KINECT_RANGE_M = (0.8, 4.5)
START_MODES = ("when_found", "at_start")
ANSWER_INPUTS = ("audio", "wav")


# -- the Kinect ---------------------------------------------------------------------------
@dataclass(frozen=True)
class SensorView:
    """Where the Kinect is in the world: ``rotation`` world-from-sensor (3x3, columns are the
    sensor's x forward, y left, z up) and ``translation``, its origin in the world (m)."""

    rotation: np.ndarray
    translation: np.ndarray

    def __post_init__(self):
        r = np.asarray(self.rotation, dtype=float)
        t = np.asarray(self.translation, dtype=float).reshape(-1)
        if r.shape != (3, 3) or t.shape != (3,) or not (np.isfinite(r).all() and np.isfinite(t).all()):
            raise ValueError("a sensor view needs a finite 3x3 rotation and a 3-vector")
        if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0:
            raise ValueError("the sensor rotation is not a rotation matrix")
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "translation", t)

    @classmethod
    def from_transform(cls, translation, quaternion_xyzw) -> "SensorView":
        """From a tf transform world -> sensor (translation, quaternion x, y, z, w)."""
        q = np.asarray(quaternion_xyzw, dtype=float)
        if q.shape != (4,) or not np.isfinite(q).all() or abs(np.linalg.norm(q) - 1.0) > 1e-3:
            raise ValueError(f"not a unit quaternion: {quaternion_xyzw}")
        return cls(quaternion_matrix(q), translation)

    @classmethod
    def from_sensor_pose(cls, pose) -> "SensorView":
        """From a synthesiser ``SensorPose`` (x, y, height, yaw, tilt)."""
        return cls(pose.rotation(), pose.origin)

    def to_sensor(self, points) -> np.ndarray:
        """World points ``(..., 3)`` in the sensor frame."""
        return (np.asarray(points, dtype=float) - self.translation) @ self.rotation

    @property
    def yaw(self) -> float:
        """Heading of the optical axis in the world (rad)."""
        return math.atan2(self.rotation[1, 0], self.rotation[0, 0])


@dataclass(frozen=True)
class KinectSpec:
    """The Kinect's view and the tracker's rule for seeing a person."""

    fov_h_deg: float = KINECT_FOV_H_DEG
    fov_v_deg: float = KINECT_FOV_V_DEG
    min_range: float = KINECT_RANGE_M[0]
    max_range: float = KINECT_RANGE_M[1]
    acquire_delay: float = 0.3

    def __post_init__(self):
        check_number("kinect/fov_h_deg", self.fov_h_deg, 0, 180, strict=True)
        check_number("kinect/fov_v_deg", self.fov_v_deg, 0, 180, strict=True)
        check_number("kinect/min_range", self.min_range, 0)
        check_number("kinect/max_range", self.max_range, self.min_range, strict=True)
        check_number("kinect/acquire_delay", self.acquire_delay, 0)

    def in_view(self, points_sensor) -> np.ndarray:
        """Which sensor-frame points ``(..., 3)`` are inside the field of view and the depth
        range (depth is x, along the optical axis, as the Kinect measures it)."""
        p = np.asarray(points_sensor, dtype=float)
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        with np.errstate(invalid="ignore"):
            return ((x >= self.min_range) & (x <= self.max_range)
                    & (np.abs(np.arctan2(y, x)) <= math.radians(self.fov_h_deg) / 2)
                    & (np.abs(np.arctan2(z, x)) <= math.radians(self.fov_v_deg) / 2))

    def sees(self, joints_world, view: SensorView, occluders: SequenceType = ()) -> bool:
        """Whether the tracker can track a person with these world joints ``(J, 3)``
        (OpenNI order): the torso and at least a third of the joints in view, and no
        ``occluders`` box on the line of sight to the torso."""
        return not self.why_unseen(joints_world, view, occluders)

    def why_unseen(self, joints_world, view: SensorView, occluders: SequenceType = ()) -> str:
        """Why :meth:`sees` is false ("" when it is true): the torso's depth or direction,
        too few joints in view, or the furniture on the line of sight."""
        joints = np.asarray(joints_world, dtype=float)
        sensor = view.to_sensor(joints)
        ok = self.in_view(sensor)
        x, y, z = sensor[OPENNI15.torso_index]
        if not ok[OPENNI15.torso_index]:
            if x < self.min_range:
                return f"the torso {x:.2f} m deep, nearer than {self.min_range} m"
            if x > self.max_range:
                return f"the torso {x:.2f} m deep, farther than {self.max_range} m"
            side = math.degrees(math.atan2(y, x))
            if abs(side) > self.fov_h_deg / 2:
                return f"the torso {side:+.0f} deg to the side, outside the {self.fov_h_deg:g} deg view"
            up = math.degrees(math.atan2(z, x))
            return (f"the torso {abs(up):.0f} deg {'above' if up > 0 else 'below'} the optical axis, "
                    f"outside the {self.fov_v_deg:g} deg view")
        if ok.sum() < len(joints) // 3:
            return f"{int(ok.sum())} of {len(joints)} joints in view"
        torso = joints[OPENNI15.torso_index]
        for box in occluders:
            if segment_hits_box(view.translation, torso, box):
                return f"hidden by the {box.kind}"
        return ""

    def corners(self, distance: float) -> np.ndarray:
        """The four corners ``(4, 3)`` of the view at depth ``distance``, in the sensor frame
        (for drawing the view)."""
        h = distance * math.tan(math.radians(self.fov_h_deg) / 2)
        v = distance * math.tan(math.radians(self.fov_v_deg) / 2)
        return np.array([[distance, h, v], [distance, -h, v], [distance, -h, -v], [distance, h, -v]])


def segment_hits_box(start, end, box, margin: float = 0.05) -> bool:
    """Whether the segment ``start -> end`` (world, m) crosses ``box`` (a furniture
    ``synthesis.motion.Box``) before the last ``margin`` m of the segment (a person sitting
    on a sofa is not hidden by it)."""
    c, s = math.cos(box.yaw), math.sin(box.yaw)

    def local(p):
        dx, dy = p[0] - box.center[0], p[1] - box.center[1]
        return np.array([c * dx + s * dy, -s * dx + c * dy, p[2]])

    o = local(np.asarray(start, dtype=float))
    d = local(np.asarray(end, dtype=float)) - o
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return False
    lo = np.array([-box.size[0] / 2, -box.size[1] / 2, box.bottom])
    hi = np.array([box.size[0] / 2, box.size[1] / 2, box.height])
    t_in, t_out = 0.0, 1.0 - margin / length
    for k in range(3):
        if abs(d[k]) < 1e-12:
            if o[k] < lo[k] or o[k] > hi[k]:
                return False
            continue
        t1, t2 = (lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]
        t_in, t_out = max(t_in, min(t1, t2)), min(t_out, max(t1, t2))
        if t_in > t_out:
            return False
    return True


# -- the home -----------------------------------------------------------------------------
def furniture_from_dicts(items) -> list:
    """``synthesis.motion.Box`` es from ``[{kind, center: [x, y], size: [length, width],
    yaw_deg, height, bottom, occluder}]`` (config/home.yaml)."""
    from ..synthesis.motion import Box
    if not isinstance(items, (list, tuple)):
        raise ValueError(f"~furniture must be a list, not {items!r}")
    out = []
    for i, item in enumerate(items):
        where = f"furniture[{i}]"
        if not isinstance(item, Mapping):
            raise ValueError(f"~{where} must be a mapping")
        unknown = set(item) - {"kind", "center", "size", "yaw_deg", "height", "bottom", "occluder"}
        if unknown:
            raise ValueError(f"~{where} has unknown keys {sorted(unknown)}")
        try:
            center = tuple(float(v) for v in item["center"])
            size = tuple(float(v) for v in item["size"])
            kind = str(item.get("kind", "furniture"))
            height = float(item["height"])
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"~{where} needs center [x, y], size [length, width] and height: {exc}") from None
        bottom = float(item.get("bottom", 0.0))
        yaw = math.radians(float(item.get("yaw_deg", 0.0)))
        if len(center) != 2 or len(size) != 2 or min(size) <= 0 or not 0 <= bottom < height \
                or not all(math.isfinite(v) for v in center + size + (yaw, height)):
            raise ValueError(f"~{where}: bad geometry {dict(item)}")
        out.append(Box(kind, center, size, yaw, height, support=False,
                       occluder=bool(item.get("occluder", True)), bottom=bottom))
    return out


def occupancy_grid(room: RoomBounds, boxes: SequenceType, resolution: float = 0.05,
                   border: float = 0.25) -> Tuple[np.ndarray, Tuple[float, float]]:
    """The room as an occupancy grid (0 free, 100 occupied), ``border`` m of wall around it,
    furniture occupied. Returns (cells ``(height, width)`` int8 row-major from the origin,
    origin (x, y) of cell (0, 0))."""
    check_number("map_resolution", resolution, 0, strict=True)
    x0, y0 = room.x_min - border, room.y_min - border
    width = int(math.ceil((room.x_max - room.x_min + 2 * border) / resolution))
    height = int(math.ceil((room.y_max - room.y_min + 2 * border) / resolution))
    xs = x0 + (np.arange(width) + 0.5) * resolution
    ys = y0 + (np.arange(height) + 0.5) * resolution
    gx, gy = np.meshgrid(xs, ys)
    inside = (gx >= room.x_min) & (gx <= room.x_max) & (gy >= room.y_min) & (gy <= room.y_max)
    occupied = ~inside
    for box in boxes:
        occupied |= box.contains_xy(np.stack([gx, gy], -1))
    return np.where(occupied, 100, 0).astype(np.int8), (x0, y0)


# -- the person ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Placement:
    """Where the scenario's room frame is in the home: rotated by ``yaw`` (rad) about its
    origin, then moved by (x, y)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def apply(self, points) -> np.ndarray:
        p = np.array(points, dtype=float)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y = p[..., 0].copy(), p[..., 1].copy()
        p[..., 0], p[..., 1] = c * x - s * y + self.x, s * x + c * y + self.y
        return p


def body_rotations(joints) -> np.ndarray:
    """World-from-torso rotations ``(T, 3, 3)`` of OpenNI joints ``(T, 15, 3)``: x the
    person's right, y up the trunk (hips to neck), z their back, as NiTE orients the torso
    (docs/skeleton-stream.md). Degenerate frames keep the previous frame's rotation."""
    j = np.asarray(joints, dtype=float)
    idx = OPENNI15.index
    right = (j[:, idx("right_shoulder")] - j[:, idx("left_shoulder")]
             + j[:, idx("right_hip")] - j[:, idx("left_hip")])
    up = j[:, idx("neck")] - 0.5 * (j[:, idx("left_hip")] + j[:, idx("right_hip")])
    out = np.tile(np.eye(3), (len(j), 1, 1))
    previous = np.eye(3)
    for i in range(len(j)):
        y_len = np.linalg.norm(up[i])
        if y_len > 1e-6:
            y = up[i] / y_len
            x = right[i] - np.dot(right[i], y) * y
            x_len = np.linalg.norm(x)
            if x_len > 1e-6:
                x = x / x_len
                previous = np.column_stack([x, y, np.cross(x, y)])
        out[i] = previous
    return out


def _runs(mask) -> List[Tuple[int, int]]:
    """(start, stop) of every run of True in a 1-D boolean array."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return list(zip(edges[::2], edges[1::2]))


@dataclass(frozen=True)
class _Motion:
    """The parts of a ``SyntheticMotion`` that :meth:`SimulatedPerson.from_result` reads."""

    openni15: np.ndarray
    times: np.ndarray
    labels: np.ndarray
    events: list
    boxes: list
    rate_hz: float

    def joints(self, model: str) -> np.ndarray:
        if model != "openni15":
            raise ValueError(f"the home simulator replays openni15 motions, not {model}")
        return self.openni15

    def __len__(self) -> int:
        return len(self.times)


@dataclass(frozen=True)
class _Observed:
    times: np.ndarray
    positions: np.ndarray
    valid: np.ndarray


@dataclass(frozen=True)
class _Joined:
    name: str
    motion: _Motion
    sensor_pose: object
    sequence: _Observed


def _with_lead_in(standing, script):
    """``script`` (a ``ScenarioResult``) after the standing-still run ``standing`` (the same
    script's subject, start, Kinect and seed, with one standing-still segment), played
    backwards. Both runs start from the builder's same first pose, so the reversed lead-in
    ends where the script begins (a few mm apart, like one frame of standing sway), and the
    script keeps its own random draws: prepending a segment to the script instead would
    draw every later segment and all the sensor noise afresh, a different person from the
    scenario's own sequence."""
    a, b = standing.motion, script.motion
    if standing.sensor_pose != script.sensor_pose or abs(a.rate_hz - b.rate_hz) > 1e-9:
        raise ValueError("the lead-in and the script need the same Kinect and rate")
    rate = float(b.rate_hz)
    lead = len(a) - 1                       # the standing run's first frame is the script's first
    joints = np.concatenate([a.joints("openni15")[1:][::-1], b.joints("openni15")])
    labels = np.concatenate([np.asarray(a.labels, dtype=object)[1:][::-1],
                             np.asarray(b.labels, dtype=object)])
    times = np.arange(len(joints)) / rate
    shift = lead / rate
    events = [(float(t) + shift, e) for t, e in b.events]

    def frames(seq):
        return np.clip(np.round(np.asarray(seq.times) * rate).astype(int), 0, None)

    fa, fb = frames(standing.sequence), frames(script.sequence)
    keep = fa >= 1
    index = np.concatenate([lead - fa[keep], fb + lead])
    order = np.argsort(index, kind="stable")
    positions = np.concatenate([standing.sequence.positions[keep], script.sequence.positions])[order]
    valid = np.concatenate([standing.sequence.valid[keep], script.sequence.valid])[order]
    observed = _Observed(index[order] / rate, positions, valid)
    boxes = [dataclasses.replace(box, since=box.since + shift if box.since > 0 else 0.0,
                                 until=box.until + shift) for box in b.boxes]
    motion = _Motion(joints, times, labels, events, boxes, rate)
    return _Joined(script.name, motion, script.sensor_pose, observed)


class SimulatedPerson:
    """A scenario's person placed in the home.

    ``joints`` ``(T, 15, 3)``: noise-free world joints (what decides visibility, and what rviz
    shows); ``sequence``: what a Kinect reports of them, in the world frame (the tracker's
    errors, invalid joints as invalid), with the torso frame oriented like the body's, for
    :class:`FakeTracker`; ``labels``, ``times``, ``events`` (time, name) and ``boxes`` (the
    furniture the scenario uses: seat, desk, sofa) placed in the home. Built by
    :meth:`from_scenario`.
    """

    def __init__(self, name: str, joints, observed, observed_valid, times, labels, events,
                 boxes, rate_hz: float = 30.0, refilled_frames: int = 0,
                 noise_free_frames: int = 0):
        self.name = name
        self.joints = np.asarray(joints, dtype=float)
        self.times = np.asarray(times, dtype=float)
        self.labels = np.asarray(labels, dtype=object)
        self.events = sorted((float(t), str(e)) for t, e in events)
        self.boxes = list(boxes)
        self.rate_hz = float(rate_hz)
        self.refilled_frames = int(refilled_frames)
        self.noise_free_frames = int(noise_free_frames)
        if self.joints.ndim != 3 or self.joints.shape[1:] != (OPENNI15.n_joints, 3):
            raise ValueError(f"the person needs (T, 15, 3) OpenNI joints, not {self.joints.shape}")
        if len(self.times) != len(self.joints) or len(self.labels) != len(self.joints) or not len(self.times):
            raise ValueError("joints, times and labels need one entry per frame")
        valid = np.asarray(observed_valid, dtype=bool) & np.isfinite(observed).all(axis=-1)
        positions = np.where(valid[..., None], observed, 0.0)
        torso = positions[:, OPENNI15.torso_index:OPENNI15.torso_index + 1]
        rel = positions - torso
        local = np.einsum("tjk,tkl->tjl", rel, body_rotations(self.joints))
        torso_ok = valid[:, OPENNI15.torso_index:OPENNI15.torso_index + 1, None]
        self.sequence = Sequence(positions=positions,
                                 positions_torso=np.where(valid[..., None] & torso_ok, local, 0.0),
                                 valid=valid, times=self.times - self.times[0],
                                 labels=self.labels, subject="home_sim", activity=name,
                                 frame_id="world", rate_hz=self.rate_hz, source="home_sim")

    @property
    def duration(self) -> float:
        """Seconds until the last frame."""
        return float(self.times[-1] - self.times[0])

    def frame_at(self, t: float) -> int:
        """The frame shown ``t`` s into the scenario (the first before it, the last after it)."""
        i = int(np.searchsorted(self.times - self.times[0], t + 1e-9, side="right")) - 1
        return min(max(i, 0), len(self.times) - 1)

    @classmethod
    def from_scenario(cls, path, placement: Placement = Placement(), seed: Optional[int] = None,
                      lead_in_s: float = 0.0) -> "SimulatedPerson":
        """Run the scenario script ``path`` and place its person with ``placement``.

        ``lead_in_s`` > 0 puts that many seconds of standing still before the script: the
        script itself is run unchanged, so after the lead-in the person is exactly the
        scenario's own realisation (``scenarios.run_file(path, seed)``, what offline
        checks of the scenario see); see :func:`_with_lead_in`."""
        from ..synthesis import scenarios
        from ..synthesis.calibration import sensor_model
        from ..synthesis.sensor import SensorModel
        from ..activities import STANDING_STILL
        script = scenarios.load_script(path)
        check_number("person/lead_in_s", lead_in_s, 0)
        if script.get("joint_model", "openni15") != "openni15":
            raise scenarios.ScenarioError(f"{path}: the home simulator replays openni15 scenarios")
        noise = script.get("noise", "calibrated")
        # the sensor model scenarios.run would choose, made here so the re-observation uses it too
        model = (SensorModel.from_dict({**sensor_model("calibrated").as_dict(), **noise})
                 if isinstance(noise, dict) else sensor_model(noise))
        result = scenarios.run(script, seed, where=str(path), noise_model=model)
        if lead_in_s > 0:
            standing = {**script, "segments": [{"activity": STANDING_STILL, "duration": float(lead_in_s)}],
                        "speech": []}
            result = _with_lead_in(scenarios.run(standing, seed, where=str(path), noise_model=model),
                                   result)
        run_seed = int(script.get("seed", 0) if seed is None else seed)
        return cls.from_result(result, placement, model, run_seed)

    @classmethod
    def from_result(cls, result, placement: Placement, model, seed: int = 0) -> "SimulatedPerson":
        """From a ``ScenarioResult``; ``model`` is the sensor model its sequence was made with."""
        from ..synthesis.sensor import SensorPose, observe
        motion, pose, seq = result.motion, result.sensor_pose, result.sequence
        truth = motion.joints("openni15")
        n = len(motion)
        observed = np.zeros_like(truth)
        valid = np.zeros(truth.shape[:2], dtype=bool)
        frames = np.clip(np.round(np.asarray(seq.times) * motion.rate_hz).astype(int), 0, n - 1)
        observed[frames] = pose.sensor_to_world(seq.positions)
        valid[frames] = seq.valid
        # Frames the scenario's Kinect lost only because the person left its view: observe them
        # again from the same place, turned towards the person (the synthesiser's own model).
        native = KinectSpec(KINECT_FOV_H_DEG, KINECT_FOV_V_DEG, model.depth_range[0],
                            model.depth_range[1], 0.0)
        own_view = SensorView.from_sensor_pose(pose)
        torso = OPENNI15.torso_index
        out_of_view = np.array([not native.sees(truth[i], own_view) for i in range(n)])
        refill = out_of_view & ~valid[:, torso]
        rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(7919,)))
        refilled = noise_free = 0
        for start, stop in _runs(refill):
            aim = truth[start:stop, torso].mean(axis=0) - pose.origin
            tilt = float(np.clip(np.degrees(np.arctan2(aim[2], np.hypot(aim[0], aim[1]))), -27, 27))
            turned = SensorPose(pose.x, pose.y, pose.height, float(np.arctan2(aim[1], aim[0])), tilt)
            obs = observe(truth[start:stop], motion.times[start:stop], "openni15", turned,
                          model.with_(dropout_mode="invalid"), rng, motion.boxes, motion.rate_hz)
            world = turned.sensor_to_world(obs.positions)
            view = SensorView.from_sensor_pose(turned)
            for k in range(stop - start):
                i = start + k
                if obs.valid[k, torso]:
                    observed[i], valid[i] = world[k], obs.valid[k]
                    refilled += 1
                elif not native.sees(truth[i], view):
                    observed[i], valid[i] = truth[i], True    # too close even for that view
                    noise_free += 1
        return cls(result.name, placement.apply(truth), placement.apply(observed), valid,
                   motion.times, motion.labels, motion.events,
                   [b.moved(placement.x, placement.y, placement.yaw) for b in motion.boxes],
                   motion.rate_hz, refilled, noise_free)


# -- the simulator ------------------------------------------------------------------------
@dataclass
class HomeTick:
    """What happened in one tick of :meth:`HomeSimulator.step`."""

    time: float                       # the simulator's clock (s), as given to step
    scenario_time: float              # s into the scenario (0 until it starts)
    frame: int                        # the scenario frame shown
    label: str                        # its ground-truth activity
    started: bool                     # the scenario clock is running
    finished: bool                    # the scenario has reached its last frame (held)
    in_view: bool                     # the person is inside the Kinect's view now
    tracked: bool                     # the simulated tracker is tracking (and broadcasting) them
    transforms: List[TfTransform]     # openni_tracker's frames for this tick (empty unless tracked)
    joints_world: np.ndarray          # the noise-free joints (15, 3)
    torso_sensor: Optional[np.ndarray]  # the true torso in the sensor frame (None without a view)
    events: List[str] = field(default_factory=list)   # scenario events passed in this tick
    tracking_changed: bool = False    # tracked now and not in the previous tick, or the reverse
    label_changed: bool = False       # the ground truth differs from the previous tick's (or first)
    unseen_because: str = ""          # why not in view (KinectSpec.why_unseen; "" in view)


@dataclass(frozen=True)
class HomeState:
    """The simulated home's ground truth at one tick (assisted_living/HomeSimState)."""

    scenario: str                     # the scenario's name
    scenario_time: float              # s into the scenario (0 until it starts)
    scenario_duration: float          # s until its last frame
    started: bool
    finished: bool
    ground_truth: str                 # the person's true activity now
    user_id: int                      # the person's openni_tracker user id
    torso: Tuple[float, float, float]  # the true (noise-free) torso, world frame
    in_view: bool
    tracked: bool
    kinect: Optional[Tuple[float, float, float, float]] = None  # x, y, z, yaw; None: pose unknown
    person_depth: float = 0.0         # the true torso in the Kinect's frame: depth (m) ...
    person_bearing: float = 0.0       # ... and bearing (rad, left positive), when the pose is known


class HomeSimulator:
    """The person, the Kinect and the fake tracker, stepped by the node's clock.

    ``start``: ``when_found`` holds the person at the scenario's first frame until the robot
    first tracks them, then runs the scenario (so a demo always shows its whole script);
    ``at_start`` runs it from the first step, whatever the robot does. After the last frame
    the person stays as they are (the last frame is held). ``occluders``: home furniture
    that hides the person (the scenario's own furniture is added). Tracker naming options
    are :class:`FakeTracker`'s.
    """

    def __init__(self, person: SimulatedPerson, kinect: KinectSpec = KinectSpec(),
                 start: str = "when_found", user_id: int = 1, occluders: SequenceType = (),
                 rate_hz: float = 30.0, sensor_frame: str = DEFAULT_SENSOR_FRAME,
                 sides: str = "as_published", joint_frames: Optional[Mapping[str, str]] = None,
                 frame_prefix: str = ""):
        if start not in START_MODES:
            raise ValueError(f"~person/start must be one of {START_MODES}, not {start!r}")
        self.person = person
        self.kinect = kinect
        self.start = start
        self.user_id = int(user_id)
        self.occluders = [b for b in list(occluders) + person.boxes if b.occluder]
        self.tracker = FakeTracker([SimulatedUser(self.user_id, person.sequence, loop=False)],
                                   rate_hz, sensor_frame, sides, joint_frames, frame_prefix)
        self.first_time: Optional[float] = None
        self.found_time: Optional[float] = None
        self._in_view_since: Optional[float] = None
        self._last_scenario_time = -math.inf
        self._last_tick: Optional[HomeTick] = None

    @property
    def started(self) -> bool:
        return self.start == "at_start" or self.found_time is not None

    def furniture_at(self, now: float, furniture: SequenceType = ()) -> list:
        """``furniture`` (the home's own) and the scenario's pieces there at ``now``."""
        t = self.scenario_time(now)
        return list(furniture) + [b for b in self.person.boxes if b.present(t)]

    @property
    def person_fallen(self) -> bool:
        """The person's true activity, as of the last step, is falling down."""
        from ..activities import FALLING_DOWN
        return self._last_tick is not None and self._last_tick.label == FALLING_DOWN

    def scenario_time(self, now: float) -> float:
        if self.first_time is None:
            return 0.0
        origin = self.first_time if self.start == "at_start" else self.found_time
        return 0.0 if origin is None else max(0.0, now - origin)

    def step(self, now: float, view: Optional[SensorView]) -> HomeTick:
        """Advance to ``now`` (s, monotonic) with the Kinect at ``view`` (None: its pose is
        unknown, so nothing is tracked)."""
        if self.first_time is None:
            self.first_time = now
        t = self.scenario_time(now)
        frame = self.person.frame_at(t)
        joints = self.person.joints[frame]
        unseen = "no Kinect pose" if view is None else self.kinect.why_unseen(
            joints, view, [b for b in self.occluders if b.present(t)])
        in_view = not unseen
        if not in_view:
            self._in_view_since = None
        elif self._in_view_since is None:
            self._in_view_since = now
        tracked = in_view and now - self._in_view_since >= self.kinect.acquire_delay - 1e-9
        if tracked and self.found_time is None:
            self.found_time = now
            t = self.scenario_time(now)
            frame = self.person.frame_at(t)
            joints = self.person.joints[frame]
        transforms = []
        if tracked:
            self.tracker.set_sensor_pose(view.rotation, view.translation)
            transforms = self.tracker.transforms(float(self.person.sequence.times[frame]))
        passed = [name for te, name in self.person.events
                  if self.started and self._last_scenario_time < te <= t]
        if self.started:
            self._last_scenario_time = t
        label, last = str(self.person.labels[frame]), self._last_tick
        self._last_tick = HomeTick(
            now, t, frame, label, self.started, self.started and t >= self.person.duration,
            in_view, tracked, transforms, joints,
            None if view is None else view.to_sensor(joints[OPENNI15.torso_index]), passed,
            tracked != (last is not None and last.tracked), last is None or label != last.label,
            unseen)
        return self._last_tick

    def state(self, tick: HomeTick, view: Optional[SensorView]) -> HomeState:
        """The ground truth of ``tick``, with the Kinect at ``view``."""
        kinect, depth, bearing = None, 0.0, 0.0
        if view is not None:
            kinect = (*map(float, view.translation), view.yaw)
            depth = float(tick.torso_sensor[0])
            bearing = float(np.arctan2(tick.torso_sensor[1], tick.torso_sensor[0]))
        return HomeState(self.person.name, tick.scenario_time, self.person.duration, tick.started,
                         tick.finished, tick.label, self.user_id,
                         tuple(map(float, tick.joints_world[OPENNI15.torso_index])),
                         tick.in_view, tick.tracked, kinect, depth, bearing)


# -- the person's answers -----------------------------------------------------------------
@dataclass(frozen=True)
class AnswerScript:
    """What the person says: ``replies[k]`` to the (k+1)-th time the robot says ``question``
    (or a sentence ending in it, as the reaction's second question after a "no" does)
    while the person is down after a fall (the last reply repeats; "" is silence), and
    ``replies_when_fine`` the same way when it asks although they did not fall (a false
    alarm), ``delay`` s after the robot has finished speaking; and ``when_found`` ("" nothing; e.g. "follow me") ``when_found_delay`` s after
    the robot has found them, again whenever it finds them after losing them for
    ``when_found_again_after`` s, and up to ``when_found_retries`` times more, every
    ``when_found_retry`` s while they are tracked, until the robot says ``when_found_until``
    (e.g. "OK, I will follow you."; "" = no repeats), as a person repeats a request nobody
    answered. Spoken by espeak-ng with
    ``voice`` at ``speed`` words per
    minute. ``input``: ``audio`` streams the WAV on the recogniser's audio topic like a
    microphone; ``wav`` hands the file to its recognizer/decode_wav service."""

    question: str = "Do you need help?"
    replies: Tuple[str, ...] = ("yes",)
    replies_when_fine: Tuple[str, ...] = ("no",)
    delay: float = 1.0
    when_found: str = ""
    when_found_delay: float = 1.0
    when_found_again_after: float = 6.0
    when_found_until: str = ""
    when_found_retry: float = 6.0
    when_found_retries: int = 2
    voice: str = "en-us"
    speed: int = 150
    input: str = "audio"

    def __post_init__(self):
        for name in ("replies", "replies_when_fine"):
            value = getattr(self, name)
            replies = (value,) if isinstance(value, str) else tuple(value)
            if not replies or not all(isinstance(r, str) for r in replies):
                raise ValueError(f"~answers/{name} must be a non-empty list of strings (\"\" = "
                                 f"silence), not {value!r}")
            object.__setattr__(self, name, replies)
        if not isinstance(self.question, str) or not normalise_phrase(self.question):
            raise ValueError(f"~answers/question must be a sentence, not {self.question!r}")
        check_number("answers/delay", self.delay, 0)
        if not isinstance(self.when_found, str):
            raise ValueError(f"~answers/when_found must be a phrase or \"\", not {self.when_found!r}")
        check_number("answers/when_found_delay", self.when_found_delay, 0)
        check_number("answers/when_found_again_after", self.when_found_again_after, 0)
        if not isinstance(self.when_found_until, str):
            raise ValueError(f"~answers/when_found_until must be a sentence or \"\", "
                             f"not {self.when_found_until!r}")
        check_number("answers/when_found_retry", self.when_found_retry, 0, strict=True)
        check_number("answers/when_found_retries", self.when_found_retries, 0, integer=True)
        check_number("answers/speed", self.speed, 80, 450, integer=True)
        if self.input not in ANSWER_INPUTS:
            raise ValueError(f"~answers/input must be one of {ANSWER_INPUTS}, not {self.input!r}")

    def reply(self, index: int, fallen: bool = True) -> str:
        replies = self.replies if fallen else self.replies_when_fine
        return replies[min(index, len(replies) - 1)]


class Conversation:
    """Turns what happens into the person's words.

    ``robot_said(text)`` comes from the say node's ``say/utterance`` (or the ``say`` topic;
    the same question within ``dedupe_s`` s counts once), ``robot_speaking(flag)`` from
    ``say/speaking``; ``fallen`` says whether the person is down after a fall when they hear
    the question (which reply list answers it; each list counts its own questions). A reply
    is due ``delay`` s after the robot stopped speaking following
    the question; if no end of speech is reported within ``estimate(question) +
    end_timeout`` s, the question is taken to have ended ``estimate(question)`` s after it
    was heard. ``person_tracked(flag)`` (the simulated tracker's state, each tick) schedules
    the ``when_found`` phrase, which waits until the robot has been silent for ``quiet_s``
    s (a person does not talk over the robot, and the recogniser ignores audio while the
    robot speaks). ``scripted(text)`` queues a phrase of the scenario's ``speech`` (its
    ``say:`` events), due under the same quiet rule. ``due(now)`` returns each phrase once
    ("" replies are silence and are not returned); a reply goes before a scripted phrase,
    and that before a pending ``when_found``.
    """

    def __init__(self, script: AnswerScript, dedupe_s: float = 2.0, end_timeout: float = 3.0,
                 estimate=None, quiet_s: float = 0.8):
        from ..speech.tts import estimate_speech_duration
        self.script = script
        self.dedupe_s = float(dedupe_s)
        self.end_timeout = float(end_timeout)
        self.estimate = float((estimate or estimate_speech_duration)(script.question))
        self.questions = 0
        self._asked = {True: 0, False: 0}
        self._question = normalise_phrase(script.question)
        self._heard_at: Optional[float] = None
        self._ended_at: Optional[float] = None
        self._pending: Optional[int] = None
        self._tracked = False
        self._lost_at: Optional[float] = None     # None: never found yet
        self._found_phrase_at: Optional[float] = None
        self._found_repeats_left = 0
        self.quiet_s = float(quiet_s)
        self._scripted: List[str] = []
        self._robot_speaking = False
        self._robot_quiet_since = -math.inf

    def robot_said(self, text: str, now: float, fallen: bool = True) -> bool:
        """The robot said ``text``; True when it is the question (a new one)."""
        if self.script.when_found_until and normalise_phrase(text) == normalise_phrase(self.script.when_found_until):
            self._found_phrase_at = None       # the request was answered
            return False
        if not normalise_phrase(text).endswith(self._question):
            return False  # the question, or one ending in it ("I want to be sure. Do you need help?")
        if self._heard_at is not None and now - self._heard_at < self.dedupe_s:
            return False
        self._heard_at, self._ended_at = now, None
        self._pending = (self._asked[bool(fallen)], bool(fallen))
        self._asked[bool(fallen)] += 1
        self.questions += 1
        return True

    def robot_speaking(self, speaking: bool, now: float) -> None:
        if not speaking and self._pending is not None and self._ended_at is None:
            self._ended_at = now
        if not speaking and self._robot_speaking:
            self._robot_quiet_since = now
        self._robot_speaking = bool(speaking)

    def person_tracked(self, tracked: bool, now: float) -> None:
        if tracked and not self._tracked and self.script.when_found:
            first = self._lost_at is None
            if first or now - self._lost_at >= self.script.when_found_again_after:
                self._found_phrase_at = now + self.script.when_found_delay
                self._found_repeats_left = self.script.when_found_retries if self.script.when_found_until else 0
        if not tracked and self._tracked:
            self._lost_at = now
            self._found_phrase_at = None
        self._tracked = tracked

    def scripted(self, text: str) -> None:
        """The scenario has the person say ``text`` now (a ``say:`` event, e.g. "follow me");
        it is due once the robot is quiet."""
        self._scripted.append(text)

    def step(self, events: SequenceType[str], tracked: bool, now: float) -> Optional[str]:
        """One simulator tick: its scenario ``events`` (``say:`` ones are scripted speech),
        whether the person is tracked; returns what the person says now, if anything."""
        from ..synthesis.scenarios import SPEECH_EVENT
        for name in events:
            if name.startswith(SPEECH_EVENT):
                self.scripted(name[len(SPEECH_EVENT):])
        self.person_tracked(tracked, now)
        return self.due(now)

    def due(self, now: float) -> Optional[str]:
        reply = self._due_reply(now)
        if reply is not None or self._pending is not None:
            return reply or None
        quiet = not self._robot_speaking and now - self._robot_quiet_since >= self.quiet_s
        if self._scripted and quiet:
            return self._scripted.pop(0)
        if self._found_phrase_at is not None and now >= self._found_phrase_at and quiet:
            retry = self._found_repeats_left > 0 and self._tracked
            self._found_repeats_left -= 1
            self._found_phrase_at = now + self.script.when_found_retry if retry else None
            return self.script.when_found
        return None

    def _due_reply(self, now: float) -> Optional[str]:
        """The reply ("" for silence) once due, else None."""
        if self._pending is None:
            return None
        ended = self._ended_at
        if ended is None and now - self._heard_at >= self.estimate + self.end_timeout:
            ended = self._ended_at = self._heard_at + self.estimate
        if ended is None or now < ended + self.script.delay:
            return None
        reply = self.script.reply(*self._pending)
        self._pending = None
        return reply


# -- configuration ------------------------------------------------------------------------
def _sub(params: Mapping, key: str, allowed) -> dict:
    value = params.get(key, {}) or {}
    if not isinstance(value, Mapping):
        raise ValueError(f"~{key} must be a mapping, not {value!r}")
    reject_unknown(value, allowed, f"keys of ~{key}:")
    return dict(value)


@dataclass(frozen=True)
class PersonConfig:
    scenario_file: str
    placement: Placement = Placement()
    seed: Optional[int] = None
    start: str = "when_found"
    user_id: int = 1
    lead_in_s: float = 0.0


@dataclass(frozen=True)
class HomeSimConfig:
    """``nodes/home_sim``'s parameters (config/home.yaml, section home_sim)."""

    room: RoomBounds
    furniture: tuple
    person: PersonConfig
    kinect: KinectSpec = KinectSpec()
    answers: AnswerScript = AnswerScript()
    world_frame: str = "odom"
    map_frame: str = "map"
    sensor_frame: str = DEFAULT_SENSOR_FRAME
    rate: float = 30.0
    state_rate: float = 10.0
    marker_rate: float = 5.0
    max_pose_age: float = 0.5
    publish_map: bool = True
    map_resolution: float = 0.05
    output_dir: str = ""
    sides: str = "as_published"
    clock: ClockConfig = ClockConfig()   # ~clock: ROS time faster than the wall clock (sim.clock)

    FLAT = ("world_frame", "map_frame", "sensor_frame", "rate", "state_rate", "marker_rate",
            "max_pose_age", "publish_map", "map_resolution", "output_dir", "sides")

    def simulator(self, package_dir: str = "") -> "HomeSimulator":
        """The simulator of this configuration; a relative ``person.scenario_file`` is
        relative to ``package_dir`` (config/scenarios/...)."""
        p = self.person
        path = os.path.join(package_dir, p.scenario_file) if package_dir else p.scenario_file
        person = SimulatedPerson.from_scenario(path, p.placement, p.seed, p.lead_in_s)
        return HomeSimulator(person, self.kinect, p.start, p.user_id, self.furniture, self.rate,
                             self.sensor_frame, self.sides)

    def describe(self, person: "SimulatedPerson") -> Tuple[str, Optional[str]]:
        """What the simulator runs, and a warning when the scenario's own Kinect lost the
        person (frames re-observed or left noise-free), else None."""
        room = self.room
        text = (f"scenario {person.name} ({person.duration:.1f} s, start {self.person.start}), "
                f"room x [{room.x_min}, {room.x_max}] y [{room.y_min}, {room.y_max}], "
                f"{len(self.furniture)} pieces of furniture, replies {list(self.answers.replies)}")
        lost = person.refilled_frames + person.noise_free_frames
        warning = (f"the scenario's Kinect lost the person for {lost} frames; re-observed "
                   f"{person.refilled_frames}, noise-free {person.noise_free_frames}") if lost else None
        return text, warning

    def outputs_due(self, tick: int) -> Tuple[bool, bool]:
        """Whether tick number ``tick`` (0, 1, ... at ``rate``) sends the state (at about
        ``state_rate``) and the markers (``marker_rate``)."""
        return (tick % max(1, int(round(self.rate / self.state_rate))) == 0,
                tick % max(1, int(round(self.rate / self.marker_rate))) == 0)

    @classmethod
    def from_params(cls, params: Mapping) -> "HomeSimConfig":
        """From the ``~`` dict; unknown keys and bad values raise ValueError naming them."""
        nested = ("room", "furniture", "person", "kinect", "answers", "clock")
        reject_unknown(params, cls.FLAT + nested)
        if "room" not in params:
            raise ValueError("~room {x_min, x_max, y_min, y_max} is required")
        room = RoomBounds.from_dict(_sub(params, "room", ("x_min", "x_max", "y_min", "y_max")))
        p = _sub(params, "person", ("scenario_file", "placement", "seed", "start", "user_id",
                                    "lead_in_s"))
        if not isinstance(p.get("scenario_file"), str) or not p.get("scenario_file"):
            raise ValueError("~person/scenario_file is required (a config/scenarios/*.yaml script)")
        place = _sub(p, "placement", ("x", "y", "yaw_deg"))
        for key, value in place.items():
            check_number(f"person/placement/{key}", value)
        seed = p.get("seed", -1)
        check_number("person/seed", seed, integer=True)
        user_id = p.get("user_id", 1)
        check_number("person/user_id", user_id, 1, integer=True)
        person = PersonConfig(p["scenario_file"],
                              Placement(float(place.get("x", 0.0)), float(place.get("y", 0.0)),
                                        math.radians(float(place.get("yaw_deg", 0.0)))),
                              None if seed < 0 else int(seed), p.get("start", "when_found"),
                              int(user_id), p.get("lead_in_s", 0.0))
        check_number("person/lead_in_s", person.lead_in_s, 0)
        if person.start not in START_MODES:
            raise ValueError(f"~person/start must be one of {START_MODES}, not {person.start!r}")
        kinect = KinectSpec(**_sub(params, "kinect", KinectSpec.__dataclass_fields__))
        answers = AnswerScript(**_sub(params, "answers", AnswerScript.__dataclass_fields__))
        flat = {k: params[k] for k in cls.FLAT if k in params}
        clock = ClockConfig.from_params(params.get("clock"))
        clock.check_step(float(flat.get("rate", cls.rate)))
        cfg = cls(room, tuple(furniture_from_dicts(params.get("furniture", []) or [])), person,
                  kinect, answers, clock=clock, **flat)
        for name in ("world_frame", "map_frame", "sensor_frame"):
            if not isinstance(getattr(cfg, name), str) or not getattr(cfg, name):
                raise ValueError(f"~{name} must be a frame name")
        check_number("rate", cfg.rate, 0, 200, strict=True)
        check_number("state_rate", cfg.state_rate, 0, strict=True)
        check_number("marker_rate", cfg.marker_rate, 0, strict=True)
        check_number("max_pose_age", cfg.max_pose_age, 0, strict=True)
        check_number("map_resolution", cfg.map_resolution, 0.005, 1.0)
        if not isinstance(cfg.publish_map, bool):
            raise ValueError(f"~publish_map must be true or false, not {cfg.publish_map!r}")
        if not isinstance(cfg.output_dir, str):
            raise ValueError("~output_dir must be a path or \"\"")
        if cfg.sides not in SIDES:
            raise ValueError(f"~sides must be one of {SIDES}, not {cfg.sides!r}")
        return cfg


__all__ = ["KINECT_FOV_H_DEG", "KINECT_FOV_V_DEG", "KINECT_RANGE_M", "SensorView", "KinectSpec",
           "segment_hits_box", "furniture_from_dicts", "occupancy_grid", "Placement",
           "body_rotations", "SimulatedPerson", "HomeTick", "HomeState", "HomeSimulator", "AnswerScript",
           "Conversation", "PersonConfig", "HomeSimConfig"]
