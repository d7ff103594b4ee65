"""The Kinect on the robot: where it is, what it sees, and how its skeleton tracker errs.

Frames: the world (room) frame has z up and the floor at z = 0. The sensor frame is
``openni_depth_frame`` as openni_tracker publishes it (REP 103: x forward along the optical
axis, y left, z up), at ``height`` above the floor, turned by ``yaw`` and tilted by
``tilt_deg`` (positive looks up, the Kinect motor's convention, +-27 degrees).

Errors (:class:`SensorModel`), all switchable and calibrated in docs/synthesis.md:

* depth noise along the line of sight growing with the square of the distance d
  (thesis section 3.1.1, after Khoshelham and Oude Elberink 2012):
  sigma = a + b d^2, white and a temporally correlated (AR(1)) tracker component;
* lateral noise growing linearly with d (pixel footprint), white and correlated;
* a common-mode jitter of the whole skeleton (the tracker fits one body to the depth
  image, so its joints err together), AR(1), scaled like the above at the torso's distance;
* hands and feet noisier than the trunk by ``extremity_scale``;
* field of view 57 x 43 degrees and a depth range: the whole skeleton is lost when its
  torso, or two thirds of its joints, leave the view;
* joints outside the view, occluded by furniture boxes (desk, sofa) or hidden behind the
  trunk: the tracker *infers* them (keeps each where it last saw it relative to the torso,
  with a drifting error) as NiTE does, or, with ``occlusion_mode="invalid"``, flags them;
* occasional invalid joints (bursts), tracking dropouts (whole frames invalid, or missing
  frames with ``dropout_mode="gap"``) and time-stamp jitter.
"""
from dataclasses import asdict, dataclass, replace
from typing import Dict, Sequence as SequenceType, Tuple

import numpy as np
from scipy.signal import lfilter

from ..skeleton import get_joint_model
from .body import cross3, matmul3, matvec3, tmatvec3
from .motion import Box

FOV_H_DEG = 57.0
FOV_V_DEG = 43.0

# Joints the tracker derives from the trunk itself: never self-occluded.
_TRUNK_JOINTS = {"head", "neck", "torso", "spine", "shoulder_center", "hip_center"}
_EXTREMITIES = {"left_hand", "right_hand", "left_foot", "right_foot", "left_wrist",
                "right_wrist", "left_ankle", "right_ankle"}


@dataclass(frozen=True)
class SensorPose:
    """Kinect pose in the world frame: position (x, y, height), heading ``yaw`` (rad), tilt."""

    x: float = 0.0
    y: float = 0.0
    height: float = 1.0
    yaw: float = 0.0
    tilt_deg: float = 0.0

    def __post_init__(self):
        if not 0.1 <= self.height <= 3.0:
            raise ValueError(f"sensor height {self.height} m is outside 0.1-3.0 m")
        if abs(self.tilt_deg) > 27.0:
            raise ValueError(f"Kinect tilt {self.tilt_deg} deg is outside +-27 deg")

    def rotation(self) -> np.ndarray:
        """World-from-sensor rotation: Rz(yaw) Ry(-tilt)."""
        cy, sy = np.cos(self.yaw), np.sin(self.yaw)
        t = np.radians(self.tilt_deg)
        ct, st = np.cos(t), np.sin(t)
        rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        ry = np.array([[ct, 0.0, -st], [0.0, 1.0, 0.0], [st, 0.0, ct]])
        return matmul3(rz, ry)

    @property
    def origin(self) -> np.ndarray:
        return np.array([self.x, self.y, self.height])

    def world_to_sensor(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        return tmatvec3(np.broadcast_to(self.rotation(), points.shape + (3,)), points - self.origin)

    def sensor_to_world(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, dtype=float)
        return matvec3(np.broadcast_to(self.rotation(), points.shape + (3,)), points) + self.origin

    def as_dict(self) -> Dict[str, float]:
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class SensorModel:
    """Tracker errors (see the module docstring). Distances in metres, rates per second."""

    white_depth_a: float = 0.0
    white_depth_b: float = 0.0015
    white_lateral_b: float = 0.001
    corr_depth_b: float = 0.0
    corr_lateral_b: float = 0.0
    corr_tau_s: float = 0.3
    common_depth_b: float = 0.0
    common_lateral_b: float = 0.0
    common_tau_s: float = 0.5
    extremity_scale: float = 1.0
    invalid_rate_hz: float = 0.0
    invalid_mean_s: float = 0.2
    dropout_per_min: float = 0.0
    dropout_s: Tuple[float, float] = (0.3, 1.5)
    dropout_mode: str = "invalid"
    occlusion_mode: str = "inferred"
    inferred_error_m: float = 0.03
    self_occlusion: bool = True
    depth_range: Tuple[float, float] = (0.5, 6.0)
    time_jitter_s: float = 0.0

    def __post_init__(self):
        if self.dropout_mode not in ("invalid", "gap"):
            raise ValueError("dropout_mode must be 'invalid' or 'gap'")
        if self.occlusion_mode not in ("inferred", "invalid"):
            raise ValueError("occlusion_mode must be 'inferred' or 'invalid'")
        for name in ("white_depth_a", "white_depth_b", "white_lateral_b", "corr_depth_b",
                     "corr_lateral_b", "common_depth_b", "common_lateral_b", "invalid_rate_hz",
                     "dropout_per_min", "time_jitter_s"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0")

    @classmethod
    def noiseless(cls) -> "SensorModel":
        """Perfect tracking inside the field of view (for physical checks)."""
        return cls(white_depth_b=0.0, white_lateral_b=0.0, self_occlusion=False,
                   occlusion_mode="invalid", depth_range=(0.0, 100.0))

    @classmethod
    def from_dict(cls, values: Dict) -> "SensorModel":
        fields = cls.__dataclass_fields__
        unknown = set(values) - set(fields)
        if unknown:
            raise ValueError(f"unknown sensor parameters {sorted(unknown)}")
        values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in values.items()}
        return cls(**values)

    def with_(self, **changes) -> "SensorModel":
        return replace(self, **changes)

    def scaled(self, factor: float) -> "SensorModel":
        """The same model with every noise amplitude multiplied by ``factor``."""
        return replace(self, white_depth_a=self.white_depth_a * factor,
                       white_depth_b=self.white_depth_b * factor,
                       white_lateral_b=self.white_lateral_b * factor,
                       corr_depth_b=self.corr_depth_b * factor,
                       corr_lateral_b=self.corr_lateral_b * factor,
                       common_depth_b=self.common_depth_b * factor,
                       common_lateral_b=self.common_lateral_b * factor,
                       inferred_error_m=self.inferred_error_m * factor)

    def as_dict(self) -> Dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def _ar1(n: int, size, rho: float, rng) -> np.ndarray:
    """Unit-variance stationary AR(1) noise along axis 0."""
    white = rng.normal(size=(n,) + tuple(size))
    start = rng.normal(size=tuple(size))
    return lfilter([np.sqrt(1 - rho * rho)], [1.0, -rho], white, axis=0,
                   zi=(rho * start)[None])[0]


def _bursts(n: int, size, rate_per_frame: float, mean_frames: float, rng) -> np.ndarray:
    """Boolean (n, *size): random bursts of True (starts ~ Bernoulli, lengths ~ geometric)."""
    out = np.zeros((n,) + tuple(size), dtype=bool)
    if rate_per_frame <= 0:
        return out
    starts = rng.random((n,) + tuple(size)) < rate_per_frame
    for idx in zip(*np.nonzero(starts)):
        length = int(rng.geometric(1.0 / max(mean_frames, 1.0)))
        out[(slice(idx[0], idx[0] + length),) + tuple(idx[1:])] = True
    return out


def _segment_point_distance(p0, p1, q0, q1):
    """Closest distance between segments p0p1 and q0q1 (..., 3), and the parameter on p."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a = np.sum(d1 * d1, -1)
    e = np.sum(d2 * d2, -1)
    f = np.sum(d2 * r, -1)
    c = np.sum(d1 * r, -1)
    b = np.sum(d1 * d2, -1)
    denom = a * e - b * b
    s = np.where(denom > 1e-12, np.clip((b * f - c * e) / np.where(denom > 1e-12, denom, 1), 0, 1), 0)
    t = np.where(e > 1e-12, (b * s + f) / np.where(e > 1e-12, e, 1), 0)
    t_clip = np.clip(t, 0, 1)
    s = np.where(t != t_clip, np.clip((b * t_clip - c) / np.where(a > 1e-12, a, 1), 0, 1), s)
    closest = p0 + s[..., None] * d1 - (q0 + t_clip[..., None] * d2)
    return np.linalg.norm(closest, axis=-1), s


def _ray_hits_box(origin: np.ndarray, points: np.ndarray, box: Box) -> np.ndarray:
    """Whether the segment origin->point passes through ``box`` (slab test), (T,J) bool."""
    c, s = np.cos(box.yaw), np.sin(box.yaw)

    def local(p):
        d = p[..., :2] - np.asarray(box.center)
        return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1], p[..., 2]], -1)

    o = local(np.broadcast_to(origin, points.shape))
    p = local(points)
    d = p - o
    lo = np.array([-box.size[0] / 2, -box.size[1] / 2, box.bottom])
    hi = np.array([box.size[0] / 2, box.size[1] / 2, box.height])
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - o) / d
        t2 = (hi - o) / d
    inside = (o >= lo) & (o <= hi)
    parallel = np.abs(d) < 1e-12
    t_near = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    t_far = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    enter = t_near.max(-1)
    leave = t_far.min(-1)
    length = np.linalg.norm(d, axis=-1)
    margin = 0.05 / np.maximum(length, 1e-6)
    return (enter <= leave) & (leave > 0) & (enter < 1 - margin)


@dataclass
class Observation:
    """What the tracker reports: sensor-frame positions, validity, kept frames and times."""

    positions: np.ndarray
    valid: np.ndarray
    keep: np.ndarray
    times: np.ndarray
    occluded: np.ndarray


def observe(joints_world: np.ndarray, times: np.ndarray, joint_model: str, pose,
            model: SensorModel, rng: np.random.Generator, boxes: SequenceType[Box] = (),
            rate_hz: float = 30.0) -> Observation:
    """Noise-free world joints (T,J,3) -> what the Kinect tracker reports.

    ``pose`` is one :class:`SensorPose`, or one per frame (a Kinect on a moving robot).
    """
    jm = get_joint_model(joint_model)
    names = jm.joint_names
    n, j = joints_world.shape[:2]
    if isinstance(pose, SensorPose):
        rot = np.broadcast_to(pose.rotation(), (n, 1, 3, 3))
        origin = np.broadcast_to(pose.origin, (n, 1, 3))
    else:
        poses = list(pose)
        if len(poses) != n:
            raise ValueError(f"{len(poses)} sensor poses for {n} frames")
        rot = np.stack([p.rotation() for p in poses])[:, None]
        origin = np.stack([p.origin for p in poses])[:, None]
    true = tmatvec3(np.broadcast_to(rot, (n, j, 3, 3)), joints_world - origin)
    dist = np.linalg.norm(true, axis=-1)
    # -- visibility ---------------------------------------------------------------------
    x = true[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        in_view = ((x > 0) & (np.abs(np.arctan2(true[..., 1], x)) <= np.radians(FOV_H_DEG / 2))
                   & (np.abs(np.arctan2(true[..., 2], x)) <= np.radians(FOV_V_DEG / 2))
                   & (x >= model.depth_range[0]) & (x <= model.depth_range[1]))
    occluded = np.zeros((n, j), dtype=bool)
    for box in boxes:
        if box.occluder:
            occluded |= _ray_hits_box(origin, joints_world, box) & box.present(times)[:, None]
    if model.self_occlusion:
        top = joints_world[:, jm.index("neck" if "neck" in names else "shoulder_center")]
        if "hip_center" in names:
            bottom = joints_world[:, jm.index("hip_center")]
        else:
            bottom = 0.5 * (joints_world[:, jm.index("left_hip")] + joints_world[:, jm.index("right_hip")])
        axis_dir = top - bottom
        top_in = top - 0.12 * axis_dir
        bottom_in = bottom + 0.05 * axis_dir
        o = np.broadcast_to(origin, joints_world.shape)
        d, s = _segment_point_distance(o, joints_world, top_in[:, None], bottom_in[:, None])
        ray_len = np.linalg.norm(joints_world - o, axis=-1)
        behind = (d < 0.11) & (s * ray_len < ray_len - 0.15)
        for k, name in enumerate(names):
            if name not in _TRUNK_JOINTS:
                occluded[:, k] |= behind[:, k]
    # -- noise ----------------------------------------------------------------------------
    measured = true.copy()
    scale = np.array([model.extremity_scale if nm in _EXTREMITIES else 1.0 for nm in names])
    u = true / np.maximum(dist, 1e-9)[..., None]
    e1 = cross3(u, np.broadcast_to([0.0, 0.0, 1.0], u.shape))
    e1 /= np.maximum(np.linalg.norm(e1, axis=-1), 1e-9)[..., None]
    e2 = cross3(e1, u)
    sigma_d_white = (model.white_depth_a + model.white_depth_b * dist ** 2) * scale
    sigma_l_white = model.white_lateral_b * dist * scale
    sigma_d_corr = model.corr_depth_b * dist ** 2 * scale
    sigma_l_corr = model.corr_lateral_b * dist * scale
    white = rng.normal(size=(n, j, 3))
    rho = float(np.exp(-1.0 / (max(model.corr_tau_s, 1e-3) * rate_hz)))
    corr = _ar1(n, (j, 3), rho, rng)
    n_depth = sigma_d_white * white[..., 0] + sigma_d_corr * corr[..., 0]
    n_l1 = sigma_l_white * white[..., 1] + sigma_l_corr * corr[..., 1]
    n_l2 = sigma_l_white * white[..., 2] + sigma_l_corr * corr[..., 2]
    measured += n_depth[..., None] * u + n_l1[..., None] * e1 + n_l2[..., None] * e2
    if model.common_depth_b > 0 or model.common_lateral_b > 0:
        # the whole skeleton jitters together (the tracker fits one body to the depth image)
        t_idx = jm.torso_index
        rho_c = float(np.exp(-1.0 / (max(model.common_tau_s, 1e-3) * rate_hz)))
        common = _ar1(n, (3,), rho_c, rng)
        d_t = dist[:, t_idx]
        shift = (model.common_depth_b * d_t ** 2 * common[:, 0])[:, None] * u[:, t_idx] \
            + (model.common_lateral_b * d_t * common[:, 1])[:, None] * e1[:, t_idx] \
            + (model.common_lateral_b * d_t * common[:, 2])[:, None] * e2[:, t_idx]
        measured += shift[:, None, :]
    # -- occluded joints ------------------------------------------------------------------
    # NiTE keeps estimating joints it cannot see (occluded or outside the field of view)
    # and openni_tracker publishes them; with occlusion_mode="invalid" they are flagged.
    torso_seen = in_view[:, jm.torso_index]
    hidden = occluded | ~in_view
    valid = np.ones((n, j), dtype=bool)
    if model.occlusion_mode == "invalid":
        valid &= ~hidden
    elif hidden.any():
        occluded = hidden
        torso = measured[:, jm.torso_index]
        offset = measured - torso[:, None]
        seen = ~occluded
        idx = np.where(seen, np.arange(n)[:, None], -1)
        last = np.maximum.accumulate(idx, axis=0)
        drift = _ar1(n, (j, 3), float(np.exp(-1.0 / (1.0 * rate_hz))), rng) * model.inferred_error_m
        first_guess = rng.normal(0.0, model.inferred_error_m * 1.5, (j, 3))
        cols = np.arange(j)[None, :].repeat(n, 0)
        held = offset[np.maximum(last, 0), cols]
        guess = np.where((last >= 0)[..., None], torso[:, None] + held,
                         measured + first_guess[None]) + drift
        measured = np.where(occluded[..., None], guess, measured)
    # -- random invalid joints and dropouts -------------------------------------------------
    if model.invalid_rate_hz > 0:
        valid &= ~_bursts(n, (j,), model.invalid_rate_hz / rate_hz,
                          model.invalid_mean_s * rate_hz, rng)
    # the tracker loses the person when the torso or most of the body leaves the view
    lost = ~torso_seen | (in_view.sum(1) < j // 3) | ~valid[:, jm.torso_index]
    if model.dropout_per_min > 0:
        t = 0.0
        duration = n / rate_hz
        while True:
            t += rng.exponential(60.0 / model.dropout_per_min)
            if t >= duration:
                break
            length = rng.uniform(*model.dropout_s)
            lost[int(t * rate_hz):int((t + length) * rate_hz)] = True
            t += length
    keep = np.ones(n, dtype=bool)
    if model.dropout_mode == "gap":
        keep = ~lost
    valid[lost] = False
    stamps = np.asarray(times, dtype=float).copy()
    if model.time_jitter_s > 0:
        stamps = stamps + rng.normal(0.0, model.time_jitter_s, n)
        stamps = np.maximum.accumulate(stamps)
    measured = np.where(valid[..., None], measured, 0.0)
    return Observation(positions=measured[keep], valid=valid[keep], keep=keep,
                       times=stamps[keep], occluded=occluded[keep])


def person_in_view(pose: SensorPose, distance: float, bearing_deg: float) -> Tuple[float, float]:
    """World (x, y) of a point ``distance`` m in front of the sensor at ``bearing_deg`` (left +)."""
    a = pose.yaw + np.radians(bearing_deg)
    return pose.x + distance * np.cos(a), pose.y + distance * np.sin(a)


__all__ = ["SensorPose", "SensorModel", "Observation", "observe", "person_in_view",
           "FOV_H_DEG", "FOV_V_DEG"]
