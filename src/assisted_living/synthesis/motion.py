"""From joint angles to a person moving in a room: contacts, support and the root path.

Activity generators only produce joint angles (and say when the body is airborne); the
root (pelvis) position follows from physics-like rules, frame by frame, in
:class:`RootSolver`:

* support: the pelvis height is the lowest that keeps every landmark at least its body
  radius above whatever is under it (the floor at z = 0, or a seat/bed box), so some
  landmark always rests on a support and nothing sinks into it;
* no sliding: landmarks that were in contact at the previous frame keep their horizontal
  position (the root moves by minus their mean displacement), which makes a walking
  gait advance the body with planted feet, a fall pivot about the feet, and a seated
  person stay on the seat;
* flight (running, jumping): the pelvis follows a ballistic parabola (g = 9.81 m/s^2)
  from take-off to landing and keeps its horizontal velocity.

:class:`MotionBuilder` chains segments (each starting from the previous pose, cross-faded),
labels every frame and returns a :class:`SyntheticMotion` in the world (room) frame:
x, y on the floor, z up, metres.
"""
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence as SequenceType, Tuple

import numpy as np

from .body import (DOF, LANDMARKS, LM, N_DOF, Body, centre_of_mass, forward_kinematics,
                   tracker_indices)

GRAVITY = 9.81
CONTACT_EPS = 0.01


@dataclass(frozen=True)
class Box:
    """Furniture: a box, ``size`` (length along its yaw, width), from ``bottom`` up to ``height``.

    ``support``: landmarks above it rest on its top (seat, sofa, bed); ``occluder``: it hides
    what is behind it from the sensor (a desk top and its front panel, a sofa). It is there
    from ``since`` to ``until`` (s of the motion): the synthesiser puts a seat where the
    person sits down, so in a long scenario a seat is there only from its segment until the
    person has stood up from it (an hour of daily life would otherwise fill the room with
    seats, present before they were sat on, and a later fall could land inside one).
    """

    kind: str
    center: Tuple[float, float]
    size: Tuple[float, float]
    yaw: float
    height: float
    support: bool = True
    occluder: bool = True
    bottom: float = 0.0
    since: float = 0.0
    until: float = math.inf

    def present(self, t) -> np.ndarray:
        """Whether the box is there at motion time(s) ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        return (t >= self.since) & (t < self.until)

    def local(self, xy: np.ndarray) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        d = np.asarray(xy, dtype=float) - np.asarray(self.center)
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], -1)

    def contains_xy(self, xy: np.ndarray) -> np.ndarray:
        loc = self.local(xy)
        return (np.abs(loc[..., 0]) <= self.size[0] / 2) & (np.abs(loc[..., 1]) <= self.size[1] / 2)

    def moved(self, dx: float, dy: float, dyaw: float) -> "Box":
        c, s = np.cos(dyaw), np.sin(dyaw)
        x, y = self.center
        return dataclasses.replace(self, center=(c * x - s * y + dx, s * x + c * y + dy),
                                   yaw=self.yaw + dyaw)

    def as_dict(self) -> Dict:
        return {"kind": self.kind, "center": [float(v) for v in self.center],
                "size": [float(v) for v in self.size], "yaw": float(self.yaw),
                "height": float(self.height), "bottom": float(self.bottom),
                "support": self.support, "occluder": self.occluder}


EDGE_BEVEL = 0.10
# Seats, sofas and beds are solid only near their top: there is room beneath them (feet
# tucked under a bed's edge are not inside it).
FURNITURE_SLAB = 0.25


def smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def support_height(boxes: SequenceType[Box], xy: np.ndarray, eligible=None) -> np.ndarray:
    """Height of the support under each point ``xy`` (..., 2): the floor or a box top.

    Box tops are bevelled over ``EDGE_BEVEL`` m at their edges (a cushion's rounded edge), so
    a body part sliding onto a box from the side is lifted smoothly rather than in one frame.
    ``eligible`` (n_boxes, ...) bool: which points each box may carry (see RootSolver).
    """
    out = np.zeros(np.shape(xy)[:-1])
    for b, box in enumerate(boxes):
        if box.support:
            loc = box.local(xy)
            inside = np.minimum(box.size[0] / 2 - np.abs(loc[..., 0]),
                                box.size[1] / 2 - np.abs(loc[..., 1]))
            top = box.height * smoothstep(inside / EDGE_BEVEL)
            if eligible is not None:
                top = np.where(eligible[b], top, 0.0)
            out = np.maximum(out, top)
    return out


class RootSolver:
    """Stateful pelvis placement (module docstring); feed it chunks of joint angles.

    A run of ``flight`` frames starts a ballistic phase of the centre of mass, with the
    vertical speed the push-off reached (or, if it reached little, the speed that gives a
    flight as long as the run); the body lands when its lowest landmark meets a support.
    """

    HISTORY = 5

    def __init__(self, body: Body, boxes: List[Box], rate_hz: float = 30.0, xy=None):
        self.body = body
        self.boxes = boxes
        self.rate_hz = float(rate_hz)
        self.xy = np.zeros(2) if xy is None else np.asarray(xy, dtype=float).copy()
        self._radii = body.radii()
        self._prev_rel: Optional[np.ndarray] = None
        self._prev_contact: Optional[np.ndarray] = None
        self._steps: List[np.ndarray] = []
        self._z: Optional[float] = None
        self._prev_com: Optional[np.ndarray] = None
        self._com_vz: Optional[float] = None
        self._flight_used = False
        self._on_box: Optional[np.ndarray] = None
        self._air: Optional[Tuple[float, float, float, np.ndarray]] = None  # z0, vz, tau, v_xy

    def _eligible(self) -> Optional[np.ndarray]:
        """(n_boxes, L): a box carries a landmark only if it was above the box's top at the
        previous frame (or already on it); a body part that reaches a box from the side,
        lower than its top, passes under or beside it instead of being lifted onto it."""
        if not self.boxes:
            return None
        if self._prev_rel is None or self._z is None:
            return np.ones((len(self.boxes), len(self._radii)), dtype=bool)
        z_prev = self._z + self._prev_rel[:, 2]
        above = np.stack([z_prev >= box.height + self._radii - 0.02 for box in self.boxes])
        if self._on_box is not None and self._on_box.shape[0] == len(self.boxes):
            above |= self._on_box
        elif self._on_box is not None:
            above[:self._on_box.shape[0]] |= self._on_box
        return above

    def _floor(self, rel: np.ndarray, xy: np.ndarray) -> np.ndarray:
        return support_height(self.boxes, xy + rel[:, :2], self._eligible())

    def _grounded_z(self, rel: np.ndarray, xy: np.ndarray) -> float:
        floor = self._floor(rel, xy)
        return float(np.max(floor + self._radii - rel[:, 2]))

    def _carry_velocity(self) -> np.ndarray:
        return np.mean(self._steps, axis=0) if self._steps else np.zeros(2)

    def solve(self, rel: np.ndarray, flight: np.ndarray, drift: np.ndarray = None,
              takeoff_velocity=None) -> np.ndarray:
        """Root positions (n,3) for landmarks ``rel`` (n,L,3) relative to the root.

        In flight the centre of mass, not the pelvis, follows the ballistic path; its
        horizontal velocity is the measured one at take-off, or ``takeoff_velocity`` (2,).
        """
        n = len(rel)
        flight = np.asarray(flight, dtype=bool)
        drift = np.zeros((n, 2)) if drift is None else np.asarray(drift, dtype=float)
        root = np.zeros((n, 3))
        dt = 1.0 / self.rate_hz
        com_rel = centre_of_mass(rel)
        for t in range(n):
            if not flight[t]:
                self._flight_used = False
            if flight[t] and self._air is None and self._z is not None and not self._flight_used:
                self._flight_used = True   # one take-off per run of flight frames
                run = 1
                while t + run < n and flight[t + run]:
                    run += 1
                vz = 0.5 * GRAVITY * (run + 1) * dt
                if self._com_vz is not None and self._com_vz > 0.2:
                    vz = self._com_vz   # the take-off speed the push-off reached
                com0 = np.array([self.xy[0], self.xy[1], self._z]) + self._prev_com
                v_xy = (self._carry_velocity() if takeoff_velocity is None
                        else np.asarray(takeoff_velocity, dtype=float) * dt)
                self._air = (com0, vz, 0.0, v_xy)
            if self._air is not None:
                com0, vz, tau, v_xy = self._air
                tau += dt
                com_xy = com0[:2] + v_xy * (tau / dt)
                self.xy = com_xy - com_rel[t, :2] + drift[t]
                z_ballistic = com0[2] + vz * tau - 0.5 * GRAVITY * tau * tau - com_rel[t, 2]
                z_ground = self._grounded_z(rel[t], self.xy)
                if z_ballistic > z_ground or (flight[t] and vz - GRAVITY * tau > 0):
                    z = max(z_ballistic, z_ground + 0.002)
                    self._air = (com0, vz, tau, v_xy)
                    contact = np.zeros(len(rel[t]), dtype=bool)
                else:
                    self._air = None
                    z = z_ground
                    floor = self._floor(rel[t], self.xy)
                    contact = (z + rel[t, :, 2] - self._radii - floor) < CONTACT_EPS
                self._steps = (self._steps + [v_xy])[-self.HISTORY:]
            else:
                step = np.zeros(2)
                if self._prev_rel is not None:
                    anchors = self._prev_contact
                    if anchors is not None and anchors.any():
                        # keep only the anchors still touching now (tentative, same place)
                        z_now = self._grounded_z(rel[t], self.xy)
                        floor = self._floor(rel[t], self.xy)
                        still = anchors & ((z_now + rel[t, :, 2] - self._radii - floor) < CONTACT_EPS)
                        if still.any():
                            anchors = still
                        moved = rel[t, anchors, :2] - self._prev_rel[anchors, :2]
                        step = -moved.mean(axis=0)
                    else:
                        step = self._carry_velocity()
                if self._prev_com is not None:
                    com_step = step + com_rel[t, :2] - self._prev_com[:2]
                    self._steps = (self._steps + [com_step])[-self.HISTORY:]
                self.xy = self.xy + step + drift[t]
                floor = self._floor(rel[t], self.xy)
                z = float(np.max(floor + self._radii - rel[t, :, 2]))
                contact = (z + rel[t, :, 2] - self._radii - floor) < CONTACT_EPS
            if self._z is not None and self._prev_com is not None:
                self._com_vz = (z + com_rel[t, 2] - self._z - self._prev_com[2]) / dt
            if self.boxes:
                eligible = self._eligible()
                world = rel[t, :, :2] + self.xy
                self._on_box = np.stack([eligible[b] & box.support & box.contains_xy(world)
                                         for b, box in enumerate(self.boxes)])
            self._prev_contact = contact
            self._prev_rel = rel[t].copy()
            self._prev_com = com_rel[t].copy()
            self._z = z
            root[t] = (self.xy[0], self.xy[1], z)
        return root

    def copy(self) -> "RootSolver":
        other = RootSolver(self.body, list(self.boxes), self.rate_hz, self.xy)
        other._prev_rel = None if self._prev_rel is None else self._prev_rel.copy()
        other._prev_contact = None if self._prev_contact is None else self._prev_contact.copy()
        other._steps = [s.copy() for s in self._steps]
        other._z = self._z
        other._prev_com = None if self._prev_com is None else self._prev_com.copy()
        other._com_vz = self._com_vz
        other._flight_used = self._flight_used
        other._on_box = None if self._on_box is None else self._on_box.copy()
        other._air = self._air
        return other


@dataclass
class SyntheticMotion:
    """A person's motion in the world (room) frame.

    ``root`` (T,3) pelvis centre; ``dofs`` (T, N_DOF) joint angles; ``labels`` (T,) the
    ground truth of every frame; ``events`` (time, name) such as ``fall_onset``; ``boxes``
    the furniture the person used. :meth:`landmarks` and :meth:`joints` give positions.
    """

    times: np.ndarray
    dofs: np.ndarray
    root: np.ndarray
    labels: np.ndarray
    body: Body
    joint_model: str
    boxes: List[Box] = field(default_factory=list)
    events: List[Tuple[float, str]] = field(default_factory=list)
    meta: Dict[str, str] = field(default_factory=dict)
    rate_hz: float = 30.0

    def __len__(self):
        return len(self.times)

    def landmarks(self) -> np.ndarray:
        """(T, N_LANDMARKS, 3) world positions of every landmark (noise-free)."""
        rel, _ = forward_kinematics(self.body, self.dofs)
        return rel + self.root[:, None, :]

    def joints(self, joint_model: str = None) -> np.ndarray:
        """(T, J, 3) world positions of the tracker joints (noise-free)."""
        return self.landmarks()[:, tracker_indices(joint_model or self.joint_model)]

    def centre_of_mass(self) -> np.ndarray:
        return centre_of_mass(self.landmarks())

    def heading(self) -> np.ndarray:
        """(T,) the pelvis yaw in the world frame (radians)."""
        return self.dofs[:, DOF["root_yaw"]].copy()

    def placed(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> "SyntheticMotion":
        """The same motion rotated by ``yaw`` about the world origin, then moved by (x, y)."""
        c, s = np.cos(yaw), np.sin(yaw)
        root = self.root.copy()
        root[:, 0], root[:, 1] = (c * self.root[:, 0] - s * self.root[:, 1] + x,
                                  s * self.root[:, 0] + c * self.root[:, 1] + y)
        dofs = self.dofs.copy()
        dofs[:, DOF["root_yaw"]] += yaw
        return SyntheticMotion(self.times.copy(), dofs, root, self.labels.copy(), self.body,
                               self.joint_model, [b.moved(x, y, yaw) for b in self.boxes],
                               list(self.events), dict(self.meta), self.rate_hz)

    def slice(self, start: int, stop: int) -> "SyntheticMotion":
        t0 = self.times[start]
        return SyntheticMotion(self.times[start:stop] - t0, self.dofs[start:stop],
                               self.root[start:stop], self.labels[start:stop], self.body,
                               self.joint_model, list(self.boxes),
                               [(t - t0, e) for t, e in self.events
                                if self.times[start] <= t < self.times[stop - 1] + 1e-9],
                               dict(self.meta), self.rate_hz)


class MotionBuilder:
    """Chains activity segments for one subject; see the module docstring.

    Generators call :meth:`begin` once per segment and then :meth:`emit` with chunks of
    joint angles; the builder cross-fades the first ``blend_s`` seconds of a segment from
    the pose the previous one ended in, solves the root and stores the labels.
    """

    def __init__(self, subject, body: Body, joint_model: str, rng: np.random.Generator,
                 rate_hz: float = 30.0, start_xy=(0.0, 0.0), start_yaw: float = 0.0,
                 start_pose: np.ndarray = None, boxes: SequenceType[Box] = (),
                 sway=None):
        from .body import neutral_pose
        self.subject = subject
        self.body = body
        self.joint_model = joint_model
        self.rng = rng
        self.rate_hz = float(rate_hz)
        self.boxes: List[Box] = list(boxes)
        self.solver = RootSolver(body, self.boxes, self.rate_hz, np.array(start_xy, dtype=float))
        pose = neutral_pose()[0] if start_pose is None else np.array(start_pose, dtype=float)
        pose[DOF["root_yaw"]] = start_yaw
        self.pose = pose
        self.posture = "standing"
        self.seat: Optional[Box] = None
        self.sway = sway
        self._dofs: List[np.ndarray] = []
        self._root: List[np.ndarray] = []
        self._labels: List[str] = []
        self.events: List[Tuple[float, str]] = []
        self._segment_start = pose.copy()
        self._segment_frames = 0
        self._blend_frames = 0
        self._label = None

    # -- state ------------------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return len(self._labels)

    @property
    def time(self) -> float:
        return self.n_frames / self.rate_hz

    @property
    def xy(self) -> np.ndarray:
        return self.solver.xy.copy()

    @property
    def yaw(self) -> float:
        return float(self.pose[DOF["root_yaw"]])

    def frames(self, seconds: float) -> int:
        return max(1, int(round(seconds * self.rate_hz)))

    def add_box(self, box: Box) -> Box:
        """Add furniture; a box with the default ``since`` is there from now on."""
        if box.since == 0.0:
            box = dataclasses.replace(box, since=self.n_frames / self.rate_hz)
        self.boxes.append(box)
        self.solver.boxes = self.boxes
        return box

    def event(self, name: str, offset_frames: int = 0):
        self.events.append(((self.n_frames + offset_frames) / self.rate_hz, name))

    # -- segments ---------------------------------------------------------------------
    def begin(self, label: str, blend_s: float = 0.4):
        """Start a segment labelled ``label``; its first ``blend_s`` seconds are cross-faded."""
        if not label or "\t" in label or "\n" in label:
            raise ValueError(f"bad label {label!r}")
        self._label = label
        self._segment_start = self.pose.copy()
        self._segment_frames = 0
        self._blend_frames = int(round(blend_s * self.rate_hz))

    def emit(self, dofs: np.ndarray, flight: np.ndarray = None, drift: np.ndarray = None,
             label: str = None, takeoff_velocity=None) -> np.ndarray:
        """Append joint angles (n, N_DOF); returns the solved root (n, 3)."""
        if self._label is None:
            raise RuntimeError("MotionBuilder.emit before begin()")
        dofs = np.array(np.atleast_2d(dofs), dtype=float)
        if dofs.shape[1] != N_DOF or not np.isfinite(dofs).all():
            raise ValueError("joint angles must be finite and (n, N_DOF)")
        n = len(dofs)
        if self._blend_frames > 0 and self._segment_frames < self._blend_frames:
            k = np.arange(self._segment_frames + 1, self._segment_frames + n + 1)
            w = smoothstep(k / self._blend_frames)[:, None]
            dofs = self._segment_start + w * (dofs - self._segment_start)
        self._segment_frames += n
        flight = np.zeros(n, dtype=bool) if flight is None else np.asarray(flight, dtype=bool)
        rel, _ = forward_kinematics(self.body, dofs)
        root = self.solver.solve(rel, flight, drift, takeoff_velocity)
        self._dofs.append(dofs)
        self._root.append(root)
        self._labels += [label or self._label] * n
        self.pose = dofs[-1].copy()
        return root

    def preview_root(self, dofs: np.ndarray, flight: np.ndarray = None) -> np.ndarray:
        """The root path ``dofs`` would produce, without emitting them."""
        dofs = np.atleast_2d(dofs)
        rel, _ = forward_kinematics(self.body, dofs)
        flight = np.zeros(len(dofs), dtype=bool) if flight is None else flight
        return self.solver.copy().solve(rel, flight)

    def landmarks_now(self) -> np.ndarray:
        """World landmarks of the last emitted frame (or the start pose)."""
        rel, _ = forward_kinematics(self.body, self.pose[None])
        z = self._root[-1][-1, 2] if self._root else self.solver._grounded_z(rel[0], self.xy)
        return rel[0] + np.array([self.xy[0], self.xy[1], z])

    def finish(self, meta: Dict[str, str] = None) -> SyntheticMotion:
        if not self._labels:
            raise ValueError("no frames were generated")
        n = self.n_frames
        return SyntheticMotion(times=np.arange(n) / self.rate_hz, dofs=np.vstack(self._dofs),
                               root=np.vstack(self._root),
                               labels=np.asarray(self._labels, dtype=object), body=self.body,
                               joint_model=self.joint_model, boxes=list(self.boxes),
                               events=list(self.events), meta=dict(meta or {}),
                               rate_hz=self.rate_hz)


__all__ = ["Box", "RootSolver", "SyntheticMotion", "MotionBuilder", "support_height",
           "FURNITURE_SLAB", "EDGE_BEVEL",
           "smoothstep", "GRAVITY", "LANDMARKS", "LM"]
