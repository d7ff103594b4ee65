"""Tools the activity generators share: poses in degrees, key-frame interpolation,
coloured random processes (postural sway, fidgeting) and inverse kinematics of the arms
and legs, all in terms of :mod:`.body`'s joint angles."""
from dataclasses import dataclass
from typing import Dict, Sequence as SequenceType

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.signal import lfilter

from .body import DOF, LM, N_DOF, Body, cross3, forward_kinematics, tmatvec3

SIDES = ("left", "right")
SIDE_SIGN = {"left": 1.0, "right": -1.0}


def other(side: str) -> str:
    return "right" if side == "left" else "left"


def set_deg(pose: np.ndarray, hand: str = "right", **degrees) -> np.ndarray:
    """A copy of ``pose`` with DOFs set in degrees.

    Keys are DOF names, or a DOF suffix with a prefix: ``both_`` (both sides), ``dom_``
    (the side ``hand``) or ``non_`` (the other side). Example: ``both_knee=40``.
    """
    pose = np.array(pose, dtype=float, copy=True)
    for key, value in degrees.items():
        prefix, _, rest = key.partition("_")
        if prefix == "both":
            names = [f"left_{rest}", f"right_{rest}"]
        elif prefix == "dom":
            names = [f"{hand}_{rest}"]
        elif prefix == "non":
            names = [f"{other(hand)}_{rest}"]
        else:
            names = [key]
        for name in names:
            if name not in DOF:
                raise KeyError(f"unknown joint angle {name!r}")
            pose[..., DOF[name]] = np.radians(value)
    return pose


def add_deg(pose: np.ndarray, hand: str = "right", **degrees) -> np.ndarray:
    """Like :func:`set_deg` but adds to the current angles."""
    current = {}
    for key in degrees:
        prefix, _, rest = key.partition("_")
        name = {"both": f"left_{rest}", "dom": f"{hand}_{rest}",
                "non": f"{other(hand)}_{rest}"}.get(prefix, key)
        current[key] = np.degrees(pose[..., DOF[name]]) + degrees[key]
    return set_deg(pose, hand, **current)


def flat_foot_ankle_deg(pitch: float, hip: float, knee: float) -> float:
    """Ankle angle (deg) that keeps the foot flat on the floor for a leg in the sagittal plane."""
    return knee + pitch - hip


def keyframes(times: SequenceType[float], poses: SequenceType[np.ndarray], n: int,
              rate_hz: float, warp=None) -> np.ndarray:
    """(n, N_DOF) joint angles through ``poses`` at ``times`` (s), shape-preserving (PCHIP).

    Frame k is at time (k + 1) / rate_hz, so a chunk starts one frame after the previous
    pose (which may be ``poses[0]`` at time 0). ``warp`` maps normalised time to normalised
    progress (for accelerating motions such as falls).
    """
    times = np.asarray(times, dtype=float)
    if np.any(np.diff(times) <= 0):
        raise ValueError("key-frame times must increase")
    t = np.arange(1, n + 1) / rate_hz
    t = np.clip(t, times[0], times[-1])
    if warp is not None:
        span = times[-1] - times[0]
        t = times[0] + span * warp((t - times[0]) / span)
    return PchipInterpolator(times, np.asarray(poses, dtype=float), axis=0)(t)


def accelerating(tau):
    """Progress of a fall: starts slowly, ends with velocity (impact), monotone on [0, 1]."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau * tau * (1.5 - 0.5 * tau) / 1.0


def ornstein_uhlenbeck(n: int, rng: np.random.Generator, sigma: float, tau_s: float,
                       rate_hz: float, size: int = 1) -> np.ndarray:
    """(n, size) stationary OU process (exponential correlation, time constant tau_s)."""
    if sigma <= 0 or n <= 0:
        return np.zeros((max(n, 0), size))
    rho = float(np.exp(-1.0 / (max(tau_s, 1e-3) * rate_hz)))
    white = rng.normal(size=(n, size))
    start = rng.normal(size=size) * sigma
    out = lfilter([np.sqrt(1.0 - rho ** 2) * sigma], [1.0, -rho], white, axis=0,
                  zi=(rho * start)[None, :])[0]
    return out


def smooth_noise(n: int, rng: np.random.Generator, sigma: float, tau_s: float,
                 rate_hz: float, size: int = 1) -> np.ndarray:
    """(n, size) stationary second-order (critically damped) noise: like an OU process of
    time constant ``tau_s`` but with a smooth derivative, as postural sway has."""
    if sigma <= 0 or n <= 0:
        return np.zeros((max(n, 0), size))
    rho = float(np.exp(-1.0 / (max(tau_s, 1e-3) * rate_hz)))
    burn = int(min(10.0 / (1.0 - rho), 20 * rate_hz))
    white = rng.normal(size=(n + burn, size))
    y = lfilter([1.0], [1.0, -rho], lfilter([1.0], [1.0, -rho], white, axis=0), axis=0)[burn:]
    return y * sigma / np.sqrt((1 + rho * rho) / (1 - rho * rho) ** 3)


def band_noise(n: int, rng: np.random.Generator, sigma: float, low_hz: float, high_hz: float,
               rate_hz: float, size: int = 1) -> np.ndarray:
    """(n, size) noise band-limited to [low_hz, high_hz] with standard deviation ``sigma``."""
    if sigma <= 0 or n <= 0:
        return np.zeros((max(n, 0), size))
    from scipy.signal import butter, sosfiltfilt
    pad = int(rate_hz * 2)
    white = rng.normal(size=(n + 2 * pad, size))
    sos = butter(2, [low_hz, min(high_hz, 0.45 * rate_hz)], btype="band", fs=rate_hz,
                 output="sos")
    out = sosfiltfilt(sos, white, axis=0)[pad:pad + n]
    std = out.std(axis=0)
    return out / np.where(std > 0, std, 1.0) * sigma


@dataclass(frozen=True)
class SwayParams:
    """Postural sway and idle micro-movements (fitted, see calibration)."""

    ap_deg: float = 0.25       # whole-body inclination about the ankles (sd)
    ml_deg: float = 0.20       # leg inclination in the frontal plane (sd)
    tau_s: float = 1.0         # time constant of the sway
    micro_deg: float = 0.0     # trunk, neck and arm idle movements (sd)
    micro_tau_s: float = 1.0

    @classmethod
    def from_dict(cls, values: Dict[str, float]) -> "SwayParams":
        return cls(**{k: float(v) for k, v in values.items() if k in cls.__dataclass_fields__})


MICRO_DOFS = ("trunk_flex", "trunk_lat", "trunk_twist", "neck_flex", "neck_lat", "neck_twist",
              "left_shoulder_flex", "left_shoulder_abd", "left_elbow",
              "right_shoulder_flex", "right_shoulder_abd", "right_elbow")


def sway_offsets(n: int, rng: np.random.Generator, params: SwayParams, rate_hz: float,
                 scale: float = 1.0, standing: bool = True, micro_scale: float = 1.0) -> np.ndarray:
    """(n, N_DOF) additive joint angles of postural sway (standing) and micro-movements."""
    out = np.zeros((n, N_DOF))
    if standing:
        ap = smooth_noise(n, rng, np.radians(params.ap_deg) * scale, params.tau_s, rate_hz)[:, 0]
        ml = smooth_noise(n, rng, np.radians(params.ml_deg) * scale, params.tau_s, rate_hz)[:, 0]
        # Inverted pendulum about the ankles; frontal plane: both legs incline together.
        out[:, DOF["root_pitch"]] += ap
        out[:, DOF["left_ankle"]] += ap
        out[:, DOF["right_ankle"]] += ap
        out[:, DOF["left_hip_abd"]] -= ml
        out[:, DOF["right_hip_abd"]] += ml
    micro = smooth_noise(n, rng, np.radians(params.micro_deg) * scale * micro_scale,
                         params.micro_tau_s, rate_hz, size=len(MICRO_DOFS))
    for i, name in enumerate(MICRO_DOFS):
        out[:, DOF[name]] += micro[:, i]
    return out


# --- inverse kinematics -------------------------------------------------------------------
def arm_ik(body: Body, poses: np.ndarray, side: str, target_rel: np.ndarray,
           swivel_deg=20.0) -> np.ndarray:
    """Copy of ``poses`` (n, N_DOF) with ``side``'s arm reaching the hand to ``target_rel``.

    ``target_rel`` (n,3) or (3,) is the hand landmark relative to the root in world axes (as
    :func:`forward_kinematics` returns). The wrist is kept straight; ``swivel_deg`` turns the
    elbow outward from its lowest position about the shoulder-hand line. Unreachable
    targets are approached along the line.
    """
    poses = np.array(np.atleast_2d(poses), dtype=float, copy=True)
    n = len(poses)
    sign = SIDE_SIGN[side]
    rel, frames = forward_kinematics(body, poses)
    rot = frames["upper_trunk"]
    target = np.broadcast_to(np.asarray(target_rel, dtype=float), (n, 3))
    v = tmatvec3(rot, target - rel[:, LM[f"{side}_shoulder"]])
    a, b = body["upper_arm"], body["forearm"] + body["hand"]
    dist = np.linalg.norm(v, axis=1)
    u = v / np.maximum(dist, 1e-9)[:, None]
    dist = np.clip(dist, abs(a - b) + 1e-3, a + b - 1e-3)
    cos_shoulder = np.clip((a * a + dist * dist - b * b) / (2 * a * dist), -1.0, 1.0)
    sin_shoulder = np.sqrt(1.0 - cos_shoulder ** 2)
    down = np.array([0.0, 0.0, -1.0])
    ref = down - (-u[:, 2])[:, None] * u
    norm = np.linalg.norm(ref, axis=1)
    fallback = np.array([1.0, 0.0, 0.0]) - u[:, :1] * u
    ref = np.where(norm[:, None] > 1e-6, ref, fallback)
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    out_dir = cross3(u, ref) * sign
    # make "out" point away from the body midline
    flip = out_dir[:, 1] * sign < 0
    out_dir[flip] *= -1
    sw = np.radians(np.broadcast_to(np.asarray(swivel_deg, dtype=float), (n,)))
    elbow_dir = np.cos(sw)[:, None] * ref + np.sin(sw)[:, None] * out_dir
    elbow = a * (cos_shoulder[:, None] * u + sin_shoulder[:, None] * elbow_dir)
    hand = u * dist[:, None]
    ua = elbow / a
    fa = (hand - elbow) / b
    abd = np.arcsin(np.clip(sign * ua[:, 1], -1.0, 1.0))
    flex = np.arctan2(ua[:, 0], -ua[:, 2])
    # forearm direction in the frame of the upper arm before its axial rotation
    cf, sf = np.cos(-flex), np.sin(-flex)
    ca, sa = np.cos(sign * abd), np.sin(sign * abd)
    r1 = np.zeros((n, 3, 3))
    # Ry(-flex) @ Rx(sign*abd)
    r1[:, 0, 0], r1[:, 0, 1], r1[:, 0, 2] = cf, sf * sa, sf * ca
    r1[:, 1, 0], r1[:, 1, 1], r1[:, 1, 2] = 0.0, ca, -sa
    r1[:, 2, 0], r1[:, 2, 1], r1[:, 2, 2] = -sf, cf * sa, cf * ca
    w = tmatvec3(r1, fa)
    elbow_flex = np.arccos(np.clip(-w[:, 2], -1.0, 1.0))
    rotation = np.arctan2(-sign * w[:, 1], w[:, 0])
    poses[:, DOF[f"{side}_shoulder_flex"]] = flex
    poses[:, DOF[f"{side}_shoulder_abd"]] = abd
    poses[:, DOF[f"{side}_shoulder_rot"]] = rotation
    poses[:, DOF[f"{side}_elbow"]] = elbow_flex
    poses[:, DOF[f"{side}_wrist"]] = 0.0
    return poses


def leg_ik_sagittal(body: Body, forward: float, down: float):
    """Hip->ankle vector in the sagittal plane -> (thigh inclination, knee flexion), degrees.

    The thigh inclination is forward from the downward vertical, in the pelvis frame.
    """
    a, b = body["thigh"], body["shank"]
    dist = float(np.clip(np.hypot(forward, down), abs(a - b) + 1e-4, a + b - 1e-4))
    knee = np.pi - np.arccos(np.clip((a * a + b * b - dist * dist) / (2 * a * b), -1, 1))
    toward = np.arctan2(forward, down)
    inner = np.arccos(np.clip((a * a + dist * dist - b * b) / (2 * a * dist), -1, 1))
    return float(np.degrees(toward + inner)), float(np.degrees(knee))


def landmarks_rel(body: Body, pose: np.ndarray) -> np.ndarray:
    """(N_LANDMARKS, 3) landmarks of one pose relative to the root."""
    return forward_kinematics(body, np.atleast_2d(pose))[0][0]


def lowest_support_gap(body: Body, pose: np.ndarray, landmark: str) -> float:
    """How far ``landmark`` is above the floor when ``pose`` rests on its lowest point."""
    rel = landmarks_rel(body, pose)
    radii = body.radii()
    z_root = np.max(radii - rel[:, 2])
    return float(z_root + rel[LM[landmark], 2] - radii[LM[landmark]])


def bisect(fn, lo: float, hi: float, iterations: int = 30) -> float:
    """Root of a monotone ``fn`` on [lo, hi] (the nearest end if it has none)."""
    f_lo, f_hi = fn(lo), fn(hi)
    if f_lo * f_hi > 0:
        return lo if abs(f_lo) < abs(f_hi) else hi
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        f_mid = fn(mid)
        if f_lo * f_mid <= 0:
            hi, f_hi = mid, f_mid
        else:
            lo, f_lo = mid, f_mid
    return 0.5 * (lo + hi)
