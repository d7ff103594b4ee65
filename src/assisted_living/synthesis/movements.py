"""The synthesiser's movements: one generator for each of the 8 thesis activities, the fall
confounders and two transitions.

Each generator ``fn(builder, duration, **options)`` appends ``duration`` seconds labelled
with its class to a :class:`~.motion.MotionBuilder`, starting from wherever the previous
segment left the person. A generator that needs another posture first (a seated activity
after walking, walking after a fall) inserts the transition itself (``sitting down``,
``standing up``, ``getting up``); those frames carry the transition's own label. The
standing that ends a confounder once the person is back up, and the stand after the last
whole jump, are labelled ``standing still``: that is what the person is doing.

Joint-angle shapes follow the normative curves of Winter (2009, chapter on gait) for
walking, of Novacheck (Gait & Posture 1998) for running, and of the fall-kinematics
literature (falls lose their height in 0.5-1.5 s; e.g. Bourke et al. 2007)
for falls; see docs/synthesis.md.
"""
import dataclasses
from dataclasses import dataclass
from typing import Callable, Dict, Optional, Tuple

import numpy as np

from .. import activities as thesis
from .body import DOF, LM, N_DOF, matvec3, tmatvec3
from .motion import EDGE_BEVEL, Box, MotionBuilder, smoothstep
from .poses import (accelerating, add_deg, arm_ik, band_noise, bisect, flat_foot_ankle_deg,
                    keyframes, landmarks_rel, leg_ik_sagittal, lowest_support_gap,
                    ornstein_uhlenbeck, other, set_deg, smooth_noise, sway_offsets)

# --- class names -----------------------------------------------------------------------
BENDING = "bending"
SQUATTING = "squatting"
SITTING_DOWN_FAST = "sitting down fast"
LYING_DOWN = "lying down"
KNEELING = "kneeling"
TYING_A_SHOE = "tying a shoe"
STANDING_UP = "standing up"
GETTING_UP = "getting up"

# Movements that look partly like a fall but are not one: their own classes.
CONFOUNDER_ACTIVITIES = (BENDING, SQUATTING, SITTING_DOWN_FAST, LYING_DOWN, KNEELING,
                         TYING_A_SHOE)
# Inserted automatically between postures (seated -> standing, floor -> standing).
TRANSITION_ACTIVITIES = (STANDING_UP, GETTING_UP)
SYNTHETIC_ACTIVITIES = thesis.THESIS_ACTIVITIES + CONFOUNDER_ACTIVITIES + TRANSITION_ACTIVITIES

OTHER = thesis.OTHER
# How the default model should see every synthetic label: the 8 thesis classes, plus one
# "other" class for everything that is none of them; a fast sit is still sitting down.
DEFAULT_MODEL_LABELS: Dict[str, str] = {
    **{a: a for a in thesis.THESIS_ACTIVITIES},
    SITTING_DOWN_FAST: thesis.SITTING_DOWN,
    BENDING: OTHER, SQUATTING: OTHER, LYING_DOWN: OTHER, KNEELING: OTHER, TYING_A_SHOE: OTHER,
    STANDING_UP: OTHER, GETTING_UP: OTHER,
}

FALL_DIRECTIONS = ("forward", "backward", "left", "right")
ARM_DOFS = [DOF[f"{side}_{d}"] for side in ("left", "right")
            for d in ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow", "wrist")]
MAX_JOINT_RATE = 3.5   # rad/s for unhurried re-positioning between activities


@dataclass(frozen=True)
class WalkArea:
    """Where locomotion may go: an annular sector (the sensor's view) or a disc."""

    apex: Tuple[float, float]
    yaw: float
    r_min: float
    r_max: float
    half_angle: float = np.pi

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        r = rng.uniform(self.r_min, self.r_max)
        a = self.yaw + rng.uniform(-self.half_angle, self.half_angle)
        return np.array([self.apex[0] + r * np.cos(a), self.apex[1] + r * np.sin(a)])


# --- helpers ----------------------------------------------------------------------------
def base_stance(b: MotionBuilder, yaw: float = None) -> np.ndarray:
    """The subject's relaxed upright stance at the current heading."""
    s = b.subject.style
    pose = np.zeros(N_DOF)
    pose[DOF["root_yaw"]] = b.yaw if yaw is None else yaw
    return set_deg(pose, trunk_flex=s.trunk_lean_deg, both_shoulder_abd=6,
                   both_elbow=s.elbow_carry_deg, both_knee=3, neck_flex=2)


def _standing_sway(b: MotionBuilder, n: int, scale: float = 1.0, micro: float = 1.0):
    return sway_offsets(n, b.rng, b.sway, b.rate_hz, scale * b.subject.style.sway,
                        standing=True, micro_scale=micro * b.subject.style.fidget)


def _seated_sway(b: MotionBuilder, n: int, micro: float = 1.0):
    return sway_offsets(n, b.rng, b.sway, b.rate_hz, b.subject.style.sway, standing=False,
                        micro_scale=micro * b.subject.style.fidget)


def _hold(b: MotionBuilder, pose: np.ndarray, n: int) -> np.ndarray:
    return np.repeat(np.asarray(pose, dtype=float)[None], n, axis=0)


def _episodes(b: MotionBuilder, n: int, rate_per_s: float, length_s: Tuple[float, float]):
    """Random (start, length) frame intervals of idle gestures starting within n frames
    (the last one may run past the end; :func:`_bump` cuts it)."""
    rng = b.rng
    out, t = [], int(rng.exponential(1.0 / max(rate_per_s, 1e-6)) * b.rate_hz)
    while t < n:
        length = b.frames(rng.uniform(*length_s))
        out.append((t, length))
        t += length + int(rng.exponential(1.0 / max(rate_per_s, 1e-6)) * b.rate_hz)
    return out


def _bump(n: int, start: int, length: int) -> np.ndarray:
    """(n,) 0 -> 1 -> 0 smooth bump over [start, start+length)."""
    w = np.zeros(n)
    if length <= 1:
        return w
    k = np.arange(length)
    shape = np.sin(np.pi * k / (length - 1)) ** 2
    stop = min(start + length, n)
    w[start:stop] = shape[:stop - start]
    return w


def _gestures(b: MotionBuilder, n: int, dofs_deg: Dict[str, Tuple[float, float]],
              rate_per_s: float, length_s=(1.0, 2.5), keep_support: np.ndarray = None) -> np.ndarray:
    """Occasional smooth idle gestures: each episode moves the given DOFs by random amounts.

    With ``keep_support`` (the resting pose), an episode that would push a limb into the
    floor (and so lift the body) is reversed, halved, or dropped.
    """
    out = np.zeros((n, N_DOF))
    for start, length in _episodes(b, n, rate_per_s * b.subject.style.fidget, length_s):
        w = _bump(n, start, length)
        amount = np.zeros(N_DOF)
        for name, (lo, hi) in dofs_deg.items():
            amount[DOF[name]] += np.radians(b.rng.uniform(lo, hi))
        if keep_support is not None:
            peak = start + length // 2
            amount = next((a for a in (amount, -amount, 0.5 * amount, -0.5 * amount)
                           if _lift(b, keep_support, keep_support + a) < 0.01), np.zeros(N_DOF))
            del peak
        out += w[:, None] * amount[None]
    return out


def _lift(b: MotionBuilder, rest: np.ndarray, moved: np.ndarray) -> float:
    """How much higher the body rests in pose ``moved`` than in ``rest`` (same place)."""
    rel, _ = _fk(b, np.vstack([rest, moved]))
    z = [b.solver._grounded_z(r, b.xy) for r in rel]
    return z[1] - z[0]


def settle(b: MotionBuilder, target: np.ndarray, min_s: float = 0.25):
    """Move from the current pose to ``target`` at an unhurried joint speed."""
    change = np.abs(np.angle(np.exp(1j * (target - b.pose))))
    change[DOF["root_yaw"]] = 0.0
    seconds = max(min_s, float(change.max()) / MAX_JOINT_RATE)
    goal = target.copy()
    goal[DOF["root_yaw"]] = b.pose[DOF["root_yaw"]]
    b.emit(keyframes([0.0, seconds], [b.pose, goal], b.frames(seconds), b.rate_hz, warp=smoothstep))
    return b.frames(seconds)


def ensure_posture(b: MotionBuilder, posture: str):
    """Insert the transition that brings the person to ``posture`` ("standing"/"seated")."""
    if b.posture == posture:
        return
    if posture == "standing":
        if b.posture == "seated":
            standing_up(b)
        elif b.posture in ("lying_floor", "lying_surface", "kneeling"):
            getting_up(b)
        else:
            raise ValueError(f"cannot stand up from posture {b.posture!r}")
    elif posture == "seated":
        ensure_posture(b, "standing")
        sitting_down(b, duration=0.0, _label=thesis.SITTING_DOWN)
    else:
        raise ValueError(f"unknown posture {posture!r}")


# --- standing still ---------------------------------------------------------------------
def standing_still(b: MotionBuilder, duration: float, arms: str = None):
    """Quiet standing: postural sway, weight shifts, head turns, idle arm positions."""
    ensure_posture(b, "standing")
    rng = b.rng
    b.begin(thesis.STANDING_STILL, blend_s=0.8)
    n = b.frames(duration)
    pose = base_stance(b)
    hand = b.subject.dominant
    arms = arms or rng.choice(["hanging", "hanging", "clasped", "crossed", "on hips"])
    pose = _arms_idle(b, pose, arms, hand)
    dofs = _hold(b, pose, n) + _standing_sway(b, n)
    dofs += _gestures(b, n, {"neck_twist": (-30, 30), "neck_flex": (-5, 10)}, 0.08, (1.5, 4.0))
    # weight shifts: one knee relaxes while the pelvis shifts over the other leg
    for start, length in _episodes(b, n, 0.05 * b.subject.style.fidget, (2.0, 6.0)):
        w = _bump(n, start, length)
        side = rng.choice(["left", "right"])
        shift = rng.uniform(2.0, 4.0) * (1 if side == "left" else -1)
        dofs[:, DOF["left_hip_abd"]] -= np.radians(shift) * w
        dofs[:, DOF["right_hip_abd"]] += np.radians(shift) * w
        dofs[:, DOF[f"{other(side)}_knee"]] += np.radians(rng.uniform(5, 12)) * w
    b.emit(dofs)


def _arms_idle(b: MotionBuilder, pose: np.ndarray, arms: str, hand: str) -> np.ndarray:
    if arms == "clasped":
        return set_deg(pose, both_shoulder_flex=18, both_shoulder_abd=12, both_shoulder_rot=45,
                       both_elbow=65)
    if arms == "crossed":
        return set_deg(pose, both_shoulder_flex=25, both_shoulder_abd=15, both_shoulder_rot=75,
                       both_elbow=105)
    if arms == "on hips":
        return set_deg(pose, both_shoulder_flex=-15, both_shoulder_abd=38, both_shoulder_rot=10,
                       both_elbow=95)
    if arms == "hanging":
        return pose
    raise ValueError(f"unknown arm posture {arms!r}")


# --- locomotion -------------------------------------------------------------------------
@dataclass(frozen=True)
class GaitSpec:
    """Timing and geometry of a gait (per subject): steps/s, m/s, stance fraction of a cycle."""

    run: bool
    cadence: float
    speed: float
    duty: float
    foot_offset: float
    clearance: float
    bob: float
    arm_swing_deg: float


def gait_spec(b: MotionBuilder, run: bool, speed_factor: float = 1.0) -> GaitSpec:
    """Cadence ~1.85 steps/s and step length ~0.38 H when walking (Winter 2009); ~2.8 steps/s
    and ~0.55 H when jogging indoors; both scaled by the subject's tempo and stride style."""
    h, s = b.subject.height, b.subject.style
    tempo = b.subject.tempo
    if run:
        cadence = 2.8 * tempo * np.sqrt(1.70 / h) * speed_factor ** 0.3
        step = 0.55 * h * s.stride * speed_factor ** 0.7
        return GaitSpec(True, cadence, cadence * step, 0.36, 0.45 * b.body["hip_half_width"],
                        b.rng.uniform(0.22, 0.32), 0.035, 28 * s.arm_swing)
    cadence = 1.85 * tempo * np.sqrt(1.70 / h) * speed_factor ** 0.4
    step = 0.38 * h * s.stride * speed_factor ** 0.6
    return GaitSpec(False, cadence, cadence * step, 0.62, 0.85 * b.body["hip_half_width"],
                    b.rng.uniform(0.09, 0.13), 0.02, 17 * s.arm_swing)


def _plan_path(b: MotionBuilder, n: int, spec: GaitSpec, waypoints, ramp_s: float):
    """Pelvis path (n,2), heading (n,) and speed (n,) through the waypoints, then random ones."""
    rng = b.rng
    area = getattr(b, "area", None)
    dt = 1.0 / b.rate_hz
    targets = [np.asarray(w, dtype=float) for w in (waypoints or [])]
    target = targets.pop(0) if targets else None
    max_rate = np.radians(70 if spec.run else 120)   # no turning in the air while running
    reach = 0.8 if spec.run else 0.45
    pos, heading = b.xy, b.yaw
    path, headings, speeds = np.zeros((n, 2)), np.zeros(n), np.zeros(n)
    for k in range(n):
        if target is None or np.linalg.norm(target - pos) < reach:
            # the given waypoints first, then random places in the walking area
            target = (targets.pop(0) if targets else
                      _next_target(rng, area, pos, min_dist=1.5 if spec.run else 1.0))
        error = 0.0
        if target is not None:
            delta = target - pos
            error = float(np.angle(np.exp(1j * (np.arctan2(delta[1], delta[0]) - heading))))
        heading += float(np.clip(error, -max_rate * dt, max_rate * dt))
        # slower in sharp turns, as people do
        v = spec.speed * (1.0 - 0.7 * min(abs(error) / (np.pi / 2), 1.0) ** 2)
        v *= smoothstep((k + 1) * dt / ramp_s) if ramp_s > 0 else 1.0
        pos = pos + v * dt * np.array([np.cos(heading), np.sin(heading)])
        path[k], headings[k], speeds[k] = pos, heading, v
    return path, headings, speeds


def _leg_ik(body, hip_local: np.ndarray, side: str):
    """Hip->ankle vectors in the pelvis frame (n,3) -> hip flexion, abduction, knee (rad)."""
    sign = 1.0 if side == "left" else -1.0
    a, c = body["thigh"], body["shank"]
    d = np.linalg.norm(hip_local, axis=1)
    d = np.clip(d, abs(a - c) + 1e-4, (a + c) * 0.9995)
    knee = np.pi - np.arccos(np.clip((a * a + c * c - d * d) / (2 * a * c), -1, 1))
    reach = a + c * np.cos(knee)
    abd = sign * np.arcsin(np.clip(hip_local[:, 1] / np.maximum(reach, 1e-6), -1, 1))
    qx = -c * np.sin(knee)
    qz = -reach * np.cos(abd)
    flex = np.arctan2(hip_local[:, 2], hip_local[:, 0]) - np.arctan2(qz, qx)
    flex = np.angle(np.exp(1j * flex))
    return flex, abd, knee


def _leg_to_target(body, dofs: np.ndarray, pelvis: np.ndarray, side: str, ankle: np.ndarray):
    """Set ``side``'s hip and knee angles in ``dofs`` (in place) so that, with the pelvis
    centre at ``pelvis`` (n,3, world), the ankle reaches ``ankle`` (n,3, world)."""
    from .body import root_rotation
    sign = 1.0 if side == "left" else -1.0
    rot = root_rotation(dofs)
    offset = np.broadcast_to([0.0, sign * body["hip_half_width"], -body["hip_drop"]], pelvis.shape)
    hip = pelvis + matvec3(rot, offset)
    local = tmatvec3(rot, ankle - hip)
    flex, abd, knee = _leg_ik(body, local, side)
    dofs[:, DOF[f"{side}_hip_flex"]] = flex
    dofs[:, DOF[f"{side}_hip_abd"]] = abd
    dofs[:, DOF[f"{side}_knee"]] = knee


def _locomotion(b: MotionBuilder, duration: float, label: str, run: bool,
                waypoints=None, speed: float = 1.0):
    """Foot-planted gait: the pelvis follows a planned path, each foot rests on its footstep
    during stance and swings to the next one, and the legs reach them by inverse kinematics."""
    ensure_posture(b, "standing")
    was_moving = b._label in (thesis.WALKING, thesis.RUNNING)
    b.begin(label, blend_s=0.25)
    spec = gait_spec(b, run, speed)
    body, s = b.body, b.subject.style
    n = b.frames(duration)
    fs = b.rate_hz
    t = np.arange(1, n + 1) / fs
    path, heading, v = _plan_path(b, n, spec, waypoints, 0.0 if was_moving else 0.8)
    phase = spec.cadence / 2.0 * t          # gait cycles; left toe-off at 0
    beta = spec.duty
    mid_left = 1.0 - beta / 2.0
    frac = {"left": phase % 1.0, "right": (phase - 0.5) % 1.0}
    swing = {side: frac[side] < (1.0 - beta) for side in frac}
    swing["right"] &= phase >= 0.5
    flight = swing["left"] & swing["right"] if run else np.zeros(n, dtype=bool)
    fwd = np.stack([np.cos(heading), np.sin(heading)], 1)
    left_dir = np.stack([-np.sin(heading), np.cos(heading)], 1)
    # pelvis: lateral shift over the stance foot, vertical bob
    lateral = (0.008 if run else 0.022) * np.cos(2 * np.pi * (phase - mid_left))
    pelvis_xy = path + lateral[:, None] * left_dir
    step_len = float(np.max(v)) / spec.cadence if len(v) else 0.0
    leg = body["thigh"] + body["shank"]
    stand_z = body.standing_pelvis_height()
    if run:
        z_mean = stand_z - 0.07
        pelvis_z = z_mean - spec.bob * np.cos(4 * np.pi * (phase - mid_left))
    else:
        low = min(stand_z - 0.015, np.sqrt(max((0.985 * leg) ** 2 - (step_len / 2) ** 2, 0.0))
                  + body["ankle_height"] + body["hip_drop"] + body["heel_back"] * np.radians(10))
        bob = min(spec.bob, max(stand_z - 0.006 - low, 0.0) / 2)
        pelvis_z = low + bob + bob * np.cos(4 * np.pi * (phase - mid_left))
    ramp = smoothstep(t / 0.5) if not was_moving else np.ones(n)
    pelvis_z = stand_z + ramp * (pelvis_z - stand_z)
    # pelvis and trunk orientation, arms: shapes of the normative curves
    dofs = np.zeros((n, N_DOF))
    c_left = np.cos(2 * np.pi * (phase - (1.0 - beta)))
    rot_amp = np.radians(4 if run else 5) * ramp
    dofs[:, DOF["root_yaw"]] = heading - rot_amp * c_left
    dofs[:, DOF["trunk_twist"]] = 1.1 * rot_amp * c_left
    dofs[:, DOF["root_roll"]] = -np.radians(3) * ramp * np.cos(2 * np.pi * (phase - mid_left))
    dofs[:, DOF["trunk_lat"]] = -dofs[:, DOF["root_roll"]]
    dofs[:, DOF["root_pitch"]] = np.radians(6 if run else 2)
    dofs[:, DOF["trunk_flex"]] = np.radians(s.trunk_lean_deg + (4 if run else 1)
                                            + 1.5 * np.cos(4 * np.pi * phase))
    dofs[:, DOF["neck_flex"]] = np.radians(-2 if run else 3)
    for side in ("left", "right"):
        # the arm swings forward with the opposite leg
        ph = frac[side]
        arm = -spec.arm_swing_deg * ramp * np.cos(2 * np.pi * (ph - (1.0 - beta)))
        dofs[:, DOF[f"{side}_shoulder_flex"]] = np.radians((10 if run else 4) + arm)
        dofs[:, DOF[f"{side}_shoulder_abd"]] = np.radians(10 if run else 7)
        base_elbow = 85 if run else s.elbow_carry_deg + 6
        dofs[:, DOF[f"{side}_elbow"]] = np.radians(base_elbow + 0.4 * np.maximum(arm, 0))
    # feet: footsteps and swing trajectories
    now = b.landmarks_now()
    radius = body.radii()
    for side, sign in (("left", 1.0), ("right", -1.0)):
        target = np.zeros((n, 3))
        strike = np.zeros(n)
        sw = swing[side]
        edges = np.flatnonzero(np.diff(np.r_[0, sw.astype(int), 0]))
        swings = list(zip(edges[::2], edges[1::2]))          # [start, stop) frame ranges
        stance_starts = [0] + [stop for _, stop in swings]
        stance_stops = [start for start, _ in swings] + [n]
        steps = []
        for i, (a, z) in enumerate(zip(stance_starts, stance_stops)):
            if i == 0:
                steps.append(now[LM[f"{side}_ankle"], :2].copy())
            else:
                m = min((a + z) // 2, n - 1) if z > a else min(a, n - 1)
                steps.append(path[m] + sign * spec.foot_offset * left_dir[m])
            if z > a:
                target[a:z, :2] = steps[-1]
                target[a:z, 2] = radius[LM[f"{side}_ankle"]]
                # heel strike (toes up) and heel rise in late stance (the toe stays down)
                u = (np.arange(a, z) - a + 1) / max(z - a, 1)
                if i < len(swings):
                    target[a:z, 2] += (0.05 if run else 0.04) * smoothstep((u - 0.6) / 0.4)
                if i > 0 and not run:
                    strike[a:z] = np.radians(12) * (1 - smoothstep(u / 0.15))
                    target[a:z, 2] += body["heel_back"] * strike[a:z]
        ankle = np.zeros(n)
        swing_frames = (1.0 - beta) * fs / (spec.cadence / 2.0)
        for i, (a, z) in enumerate(swings):
            # a swing cut by the end of the segment stays unfinished (no rushed last step)
            length = z - a if z < n else max(z - a, swing_frames)
            u = (np.arange(a, z) - a + 1) / length
            start_xy, end_xy = steps[i], steps[i + 1]
            z0 = target[a - 1, 2] if a > 0 else radius[LM[f"{side}_ankle"]]
            target[a:z, :2] = start_xy + smoothstep(u)[:, None] * (end_xy - start_xy)
            target[a:z, 2] = (z0 + (radius[LM[f"{side}_ankle"]] - z0) * u
                              + spec.clearance * np.sin(np.pi * u ** 0.75))
            ankle[a:z] = np.radians(-18 + 22 * smoothstep(u / 0.5))
        _leg_to_target(body, dofs, np.column_stack([pelvis_xy, pelvis_z]), side, target)
        flex, knee = dofs[:, DOF[f"{side}_hip_flex"]], dofs[:, DOF[f"{side}_knee"]]
        flat = knee + dofs[:, DOF["root_pitch"]] - flex
        stance = ~sw
        heel = np.clip((target[:, 2] - radius[LM[f"{side}_ankle"]]
                        - body["heel_back"] * strike) / 0.05, 0, 1)
        dofs[:, DOF[f"{side}_ankle"]] = np.where(stance, flat - np.radians(22) * heel + strike,
                                                 flat + ankle)
    b.emit(dofs, flight=flight)


def _next_target(rng, area: Optional[WalkArea], here: np.ndarray, min_dist: float):
    for _ in range(50):
        candidate = area.sample(rng) if area is not None else here + rng.uniform(-2.5, 2.5, 2)
        if np.linalg.norm(candidate - here) >= min_dist:
            return candidate
    return candidate


def walking(b: MotionBuilder, duration: float, waypoints=None, speed: float = 1.0):
    """Walking gait with arm swing, turning towards successive waypoints (or random ones)."""
    _locomotion(b, duration, thesis.WALKING, run=False, waypoints=waypoints, speed=speed)


def running(b: MotionBuilder, duration: float, waypoints=None, speed: float = 1.0):
    """Running: faster cadence, longer strides, a flight phase every step."""
    _locomotion(b, duration, thesis.RUNNING, run=True, waypoints=waypoints, speed=speed)


# --- jumping ----------------------------------------------------------------------------
def jumping(b: MotionBuilder, duration: float, height: Tuple[float, float] = (0.08, 0.35)):
    """Repeated vertical jumps: counter-movement, push-off, flight, landing, pause."""
    ensure_posture(b, "standing")
    rng = b.rng
    b.begin(thesis.JUMPING, blend_s=0.0)
    n_total = b.frames(duration)
    done = settle(b, base_stance(b))
    fs = b.rate_hz
    tempo = b.subject.tempo
    while done < n_total:
        stand = base_stance(b)
        if n_total - done < b.frames(1.6):   # no time left for a whole jump: stand
            rest = n_total - done
            b.begin(thesis.STANDING_STILL, blend_s=0.0)
            b.emit(keyframes([0.0, 0.3], [b.pose, stand], rest, fs, warp=smoothstep) + _standing_sway(b, rest))
            break
        arms_swing = rng.random() < 0.75
        h = rng.uniform(*height)
        t_flight = 2.0 * np.sqrt(2.0 * h / 9.81)
        crouch_depth = rng.uniform(0.7, 1.2)
        t_crouch = rng.uniform(0.30, 0.50) / tempo
        t_push = rng.uniform(0.26, 0.34)
        t_absorb = rng.uniform(0.20, 0.35)
        t_recover = rng.uniform(0.30, 0.50) / tempo
        t_pause = rng.uniform(0.15, 1.0)
        hip_c, knee_c = 55 * crouch_depth, 75 * crouch_depth
        crouch = set_deg(stand, root_pitch=15, both_hip_flex=15 + hip_c, both_knee=knee_c,
                         both_ankle=flat_foot_ankle_deg(15, 15 + hip_c, knee_c),
                         trunk_flex=20)
        # take-off with the knees still a little bent: their extension is what lifts the body
        takeoff = set_deg(stand, root_pitch=4, both_hip_flex=12, both_knee=18, both_ankle=-30,
                          trunk_flex=4)
        air = set_deg(stand, root_pitch=2, both_hip_flex=8, both_knee=14, both_ankle=-20,
                      trunk_flex=3)
        land = set_deg(stand, root_pitch=10, both_hip_flex=40, both_knee=55,
                       both_ankle=flat_foot_ankle_deg(10, 40, 55), trunk_flex=15)
        if arms_swing:
            crouch = set_deg(crouch, both_shoulder_flex=-15, both_elbow=15)
            takeoff = set_deg(takeoff, both_shoulder_flex=30, both_shoulder_abd=15, both_elbow=15)
            air = set_deg(air, both_shoulder_flex=50, both_shoulder_abd=20, both_elbow=20)
            land = set_deg(land, both_shoulder_flex=45, both_elbow=30)
        else:
            for p in (crouch, takeoff, air, land):
                p[:] = _arms_idle(b, p, "on hips", "right")
        n_crouch = b.frames(t_crouch)
        b.emit(keyframes([0.0, t_crouch], [b.pose, crouch], n_crouch, fs, warp=smoothstep))
        push = _push_off(b, crouch, takeoff, np.sqrt(2 * 9.81 * h))
        b.emit(push)
        n_up = n_crouch + len(push)
        n_air = max(3, b.frames(t_flight))
        air_frames = keyframes([0.0, t_flight / 2, t_flight], [takeoff, air, set_deg(
            air, both_ankle=-15, both_knee=12)], n_air, fs)
        b.emit(air_frames, flight=np.ones(n_air, dtype=bool), takeoff_velocity=(0.0, 0.0))
        # landing: the knees give way at once, then the body comes back up
        n_absorb, n_recover = b.frames(t_absorb), b.frames(t_recover)
        absorb = keyframes([0.0, t_absorb], [b.pose, land], n_absorb, fs,
                           warp=lambda x: 1.0 - (1.0 - x) ** 2)
        absorb[:, ARM_DOFS] = keyframes([0.0, t_absorb], [b.pose, land], n_absorb, fs,
                                        warp=smoothstep)[:, ARM_DOFS]
        b.emit(absorb)
        b.emit(keyframes([0.0, t_recover], [land, stand], n_recover, fs, warp=smoothstep))
        n_down = n_absorb + n_recover
        done += n_up + n_air + n_down
        n_pause = max(1, min(b.frames(t_pause), n_total - done))
        b.emit(_hold(b, stand, n_pause) + _standing_sway(b, n_pause))
        done += n_pause


# --- sitting -----------------------------------------------------------------------------
def _seated_pose(b: MotionBuilder, seat_height: float, recline_deg: float,
                 hands: str = "thighs") -> Tuple[np.ndarray, float]:
    """Seated pose for a seat top at ``seat_height``; returns (pose, knee angle)."""
    body = b.body
    pelvis_z = seat_height + max(0.10, 0.08 + body["hip_drop"])
    down = pelvis_z - body["hip_drop"] - body["ankle_height"]
    forward = body["thigh"] * 0.95 + max(0.0, body["shank"] - down) * 0.5
    thigh_incl, knee = leg_ik_sagittal(body, forward, down)
    pitch = -abs(recline_deg) * 0.5
    pose = base_stance(b)
    hip = thigh_incl + pitch
    pose = set_deg(pose, root_pitch=pitch, both_hip_flex=hip, both_knee=knee,
                   both_ankle=flat_foot_ankle_deg(pitch, hip, knee),
                   trunk_flex=b.subject.style.trunk_lean_deg - recline_deg * 0.5)
    if hands == "thighs":
        pose = set_deg(pose, both_shoulder_flex=30, both_shoulder_abd=10, both_elbow=55,
                       both_shoulder_rot=15)
    return pose, knee


def sitting_down(b: MotionBuilder, duration: float, fast: bool = False,
                 seat_height: float = None, _label: str = None):
    """Sit down onto a seat behind the person and stay seated for the rest of ``duration``."""
    ensure_posture(b, "standing")
    rng = b.rng
    label = _label or (SITTING_DOWN_FAST if fast else thesis.SITTING_DOWN)
    b.begin(label, blend_s=0.3)
    body = b.body
    limit = body["shank"] + body["ankle_height"] + body["hip_drop"] - 0.10
    h_seat = float(seat_height if seat_height is not None else limit * rng.uniform(0.86, 1.0))
    recline = rng.uniform(-5.0, 15.0)
    seated, knee = _seated_pose(b, h_seat, recline)
    t_motion = (rng.uniform(0.45, 0.8) if fast else rng.uniform(1.4, 2.6) / b.subject.tempo)
    stand = b.pose
    mid1 = set_deg(base_stance(b), root_pitch=12, both_hip_flex=50, both_knee=38,
                   both_ankle=flat_foot_ankle_deg(12, 50, 38), trunk_flex=28,
                   both_shoulder_flex=25, both_elbow=30)
    mid2 = set_deg(base_stance(b), root_pitch=12, both_hip_flex=88, both_knee=min(knee + 5, 95),
                   both_ankle=flat_foot_ankle_deg(12, 88, min(knee + 5, 95)), trunk_flex=30,
                   both_shoulder_flex=30, both_elbow=40)
    times = [0.0, 0.35 * t_motion, 0.75 * t_motion, t_motion]
    n = b.frames(t_motion)
    dofs = keyframes(times, [stand, mid1, mid2, seated], n, b.rate_hz, warp=smoothstep)
    yaw = b.yaw
    forward = np.array([np.cos(yaw), np.sin(yaw)])
    edge = _seat_edge(b, dofs, h_seat)
    centre = edge - forward * 0.45 / 2
    seat = b.add_box(Box("seat", (float(centre[0]), float(centre[1])), (0.45, 0.48), yaw,
                         h_seat, support=True, occluder=True))
    b.emit(dofs)
    b.posture, b.seat = "seated", seat
    remaining = b.frames(duration) - n
    if remaining > 0:
        _seated_idle(b, seated, remaining)


def _seat_edge(b: MotionBuilder, dofs: np.ndarray, height: float) -> np.ndarray:
    """Where the front edge of a seat of ``height`` must be for a sitting motion ``dofs``:
    just in front of the pelvis when it comes down to the seat's level, so it lands on the
    seat from above (never through its front)."""
    path = b.preview_root(dofs)
    level = height + max(0.10, 0.08 + b.body["hip_drop"])
    low = np.flatnonzero(path[:, 2] <= level + 0.01)
    k = int(low[0]) if len(low) else len(path) - 1
    yaw = b.yaw
    return path[k, :2] + np.array([np.cos(yaw), np.sin(yaw)]) * (0.06 + EDGE_BEVEL)


def start_seated(b: MotionBuilder, seat_height: float = None):
    """Begin seated on a seat under the person (no sitting-down motion)."""
    rng = b.rng
    body = b.body
    limit = body["shank"] + body["ankle_height"] + body["hip_drop"] - 0.10
    h_seat = float(seat_height if seat_height is not None else limit * rng.uniform(0.86, 1.0))
    seated, _ = _seated_pose(b, h_seat, rng.uniform(-5.0, 15.0))
    yaw = b.yaw
    centre = b.xy - np.array([np.cos(yaw), np.sin(yaw)]) * 0.08
    seat = b.add_box(Box("seat", (float(centre[0]), float(centre[1])), (0.45, 0.48), yaw,
                         h_seat, support=True, occluder=True))
    b.pose = seated
    b.posture, b.seat = "seated", seat


def _seated_idle(b: MotionBuilder, pose: np.ndarray, n: int):
    dofs = _hold(b, pose, n) + _seated_sway(b, n)
    dofs += _gestures(b, n, {"neck_twist": (-35, 35), "trunk_flex": (-6, 10),
                             "trunk_twist": (-10, 10)}, 0.08, (1.5, 4.0))
    hand = b.rng.choice(["left", "right"])
    dofs += _gestures(b, n, {f"{hand}_shoulder_flex": (20, 60), f"{hand}_elbow": (20, 70)},
                      0.05, (1.0, 3.0))
    b.emit(dofs)


def standing_up(b: MotionBuilder, duration: float = None):
    """Rise from a seat (inserted automatically before standing activities)."""
    if b.posture != "seated":
        raise ValueError("standing up needs a seated person")
    rng = b.rng
    b.begin(STANDING_UP, blend_s=0.3)
    t_motion = duration or rng.uniform(1.2, 2.2) / b.subject.tempo
    seated = b.pose
    knee = np.degrees(seated[DOF["left_knee"]])
    lean = set_deg(seated, root_pitch=15, both_hip_flex=105, both_knee=knee + 8,
                   both_ankle=flat_foot_ankle_deg(15, 105, knee + 8), trunk_flex=35,
                   both_shoulder_flex=30, both_elbow=35)
    rise = set_deg(base_stance(b), root_pitch=12, both_hip_flex=55, both_knee=45,
                   both_ankle=flat_foot_ankle_deg(12, 55, 45), trunk_flex=25)
    stand = base_stance(b)
    times = [0.0, 0.35 * t_motion, 0.7 * t_motion, t_motion]
    b.emit(keyframes(times, [seated, lean, rise, stand], b.frames(t_motion), b.rate_hz, warp=smoothstep))
    _release_seat(b)
    b.posture = "standing"


def _release_seat(b: MotionBuilder):
    """Once standing, the seat no longer supports the person, and is gone: the synthesiser
    makes a seat wherever the person sits (Box, ``until``)."""
    if b.seat is not None:
        i = b.boxes.index(b.seat)
        b.boxes[i] = dataclasses.replace(b.seat, support=False, until=b.n_frames / b.rate_hz)
        b.solver.boxes = b.boxes
        b.seat = None


# --- talking on the phone ---------------------------------------------------------------
def talking_on_the_phone(b: MotionBuilder, duration: float, hand: str = None,
                         posture: str = None):
    """Hand at the ear (either hand), standing or seated, with head tilt and idle gestures."""
    rng = b.rng
    posture = posture or ("seated" if b.posture == "seated" else
                          rng.choice(["standing", "standing", "seated"]))
    ensure_posture(b, posture)
    hand = hand or (b.subject.dominant if rng.random() < 0.7 else b.subject.non_dominant)
    b.begin(thesis.TALKING_ON_THE_PHONE, blend_s=0.8)
    n = b.frames(duration)
    base = b.pose.copy() if posture == "seated" else base_stance(b)
    if posture == "standing":
        base = _arms_idle(b, base, rng.choice(["hanging", "hanging", "on hips", "crossed"]), hand)
    tilt = rng.uniform(3, 15) * (1 if hand == "left" else -1)
    base = add_deg(base, neck_lat=tilt, neck_flex=rng.uniform(-3, 12))
    if posture == "standing":
        dofs = _hold(b, base, n) + _standing_sway(b, n)
    else:
        dofs = _hold(b, base, n) + _seated_sway(b, n)
    dofs += _gestures(b, n, {"neck_twist": (-25, 25), "trunk_twist": (-8, 8)}, 0.08, (1.5, 4))
    free = other(hand)
    dofs += _gestures(b, n, {f"{free}_shoulder_flex": (15, 45), f"{free}_elbow": (30, 80),
                             f"{free}_shoulder_rot": (0, 30)}, 0.10, (1.0, 3.0))
    # the phone hand: at the ear, small movements
    rel, frames = _fk(b, dofs)
    head = rel[:, LM["head"]]
    r_head = frames["head"]
    sign = 1.0 if hand == "left" else -1.0
    ear = head + matvec3(r_head, np.broadcast_to([0.03, sign * 0.085, -0.01], head.shape))
    ear += smooth_noise(n, rng, 0.008, 0.5, b.rate_hz, 3)
    dofs = arm_ik(b.body, dofs, hand, ear, swivel_deg=rng.uniform(25, 60))
    b.emit(dofs)


def _fk(b, dofs):
    from .body import forward_kinematics
    return forward_kinematics(b.body, dofs)


# --- working on a computer ----------------------------------------------------------------
def working_on_computer(b: MotionBuilder, duration: float, posture: str = None):
    """Hands forward on a keyboard (seated at a desk, or standing), small typing motions,
    occasional mouse use by the dominant hand and glances away from the screen."""
    rng = b.rng
    posture = posture or ("seated" if b.posture == "seated" else
                          rng.choice(["seated", "seated", "seated", "standing"]))
    ensure_posture(b, posture)
    b.begin(thesis.WORKING_ON_COMPUTER, blend_s=0.8)
    n = b.frames(duration)
    hand = b.subject.dominant
    base = b.pose.copy() if posture == "seated" else base_stance(b)
    base = add_deg(base, trunk_flex=rng.uniform(0, 12), neck_flex=rng.uniform(-5, 18))
    if posture == "seated":
        dofs = _hold(b, base, n) + _seated_sway(b, n, micro=0.6)
    else:
        dofs = _hold(b, base, n) + _standing_sway(b, n, micro=0.6)
    dofs += _gestures(b, n, {"neck_twist": (-25, 25), "neck_flex": (-8, 8)}, 0.06, (1.0, 3.0))
    rel, frames = _fk(b, dofs)
    r_up = frames["upper_trunk"]
    neck = rel[:, LM["neck"]]
    scale = b.subject.height / 1.70
    # Keyboard posture from the arm's own segments, after the ergonomics of computer work
    # (ANSI/HFES 100-2007: upper arm 0-20 deg forward of vertical when neutral, up to ~45
    # deg reaching for a keyboard or mouse on a desk; forearms near horizontal, elbow
    # 70-135 deg), so that the hands sit where this body's arms put them.
    body = b.body
    upper_flex = np.radians(rng.uniform(10.0, 45.0))
    forearm_pitch = np.radians(rng.uniform(-10.0, 20.0))     # above the horizontal
    forearm = body["forearm"] + 0.5 * body["hand"]
    fwd = body["upper_arm"] * np.sin(upper_flex) + forearm * np.cos(forearm_pitch)
    drop = body["shoulder_drop"] + body["upper_arm"] * np.cos(upper_flex) - forearm * np.sin(forearm_pitch)
    spread = rng.uniform(0.11, 0.17) * scale
    mouse = np.zeros(n)
    for start, length in _episodes(b, n, 0.12, (2.0, 7.0)):
        mouse = np.maximum(mouse, _bump(n, start, length) ** 0.3)
    for side, sign in (("left", 1.0), ("right", -1.0)):
        local = np.tile([fwd, sign * spread, -drop], (n, 1))
        typing = band_noise(n, rng, 0.008, 1.5, 6.0, b.rate_hz, 3)
        typing[:, 2] *= 0.6
        local += typing + smooth_noise(n, rng, 0.012, 1.0, b.rate_hz, 3)
        if side == hand:
            mouse_pos = np.array([fwd * 0.95, sign * (spread + 0.17 * scale), -drop])
            local += mouse[:, None] * (mouse_pos - local[0])[None]
            local[:, :2] += mouse[:, None] * smooth_noise(n, rng, 0.025, 0.4, b.rate_hz, 2)
        target = neck + matvec3(r_up, local)
        dofs = arm_ik(b.body, dofs, side, target, swivel_deg=rng.uniform(10, 35))
        dofs[:, DOF[f"{side}_wrist"]] = np.radians(rng.uniform(-20, 0))
    if posture == "seated" and b.seat is not None:
        _place_desk(b, dofs[-1])
    b.emit(dofs)


def _place_desk(b: MotionBuilder, pose: np.ndarray):
    if any(box.kind == "desk" for box in b.boxes):
        return
    rel = landmarks_rel(b.body, pose)
    yaw = b.yaw
    forward = np.array([np.cos(yaw), np.sin(yaw)])
    hands = 0.5 * (rel[LM["left_hand"], :2] + rel[LM["right_hand"], :2])
    reach = float(hands[0] * forward[0] + hands[1] * forward[1])
    pelvis_z = b.landmarks_now()[LM["pelvis"], 2]
    height = float(np.clip(rel[LM["left_hand"], 2] + pelvis_z - 0.03, 0.6, 0.8))
    # the top (the knees go under it) and a front panel at its far edge
    centre = b.xy + forward * (reach + 0.2)
    b.add_box(Box("desk", (float(centre[0]), float(centre[1])), (0.7, 1.2), yaw, height,
                  support=False, occluder=True, bottom=height - 0.04))
    panel = b.xy + forward * (reach + 0.53)
    b.add_box(Box("desk panel", (float(panel[0]), float(panel[1])), (0.03, 1.2), yaw, height,
                  support=False, occluder=True, bottom=0.12))


# --- falling down -------------------------------------------------------------------------
def falling_down(b: MotionBuilder, duration: float, direction: str = None,
                 descent_s: float = None, movements: bool = None):
    """A fall forward, backward or sideways: height lost in 0.5-1.5 s, then lying on the floor,
    sometimes with small movements. Events ``fall_onset`` and ``fall_impact`` are recorded."""
    ensure_posture(b, "standing")
    rng = b.rng
    direction = direction or rng.choice(FALL_DIRECTIONS)
    if direction not in FALL_DIRECTIONS:
        raise ValueError(f"fall direction must be one of {FALL_DIRECTIONS}")
    descent = float(descent_s if descent_s is not None else rng.uniform(0.6, 1.4))
    if not 0.5 <= descent <= 1.5:
        raise ValueError("a fall's descent takes 0.5-1.5 s")
    b.begin(thesis.FALLING_DOWN, blend_s=0.15)
    b.event("fall_onset")
    start = b.pose.copy()
    start[DOF["root_yaw"]] = b.yaw
    hand = b.subject.dominant
    # of a few random end poses, the one lying flattest (trunk lowest) on the floor
    candidates = [_fall_keys(b, start, direction, hand) for _ in range(8)]
    mid1, mid2, end = min(candidates, key=lambda keys: _rest_height(b, keys[2], "torso")
                          + _rest_height(b, keys[2], None))
    n = b.frames(descent)
    key_times = [0.0, 0.3 * descent, 0.65 * descent, descent]
    keys = [start, mid1, mid2, end]
    dofs = keyframes(key_times, keys, n, b.rate_hz, warp=_fall_warp(b, key_times, keys))
    # protective arm movements run ahead of the body and are in place before the impact
    arms = keyframes(key_times, keys, n, b.rate_hz, warp=lambda x: smoothstep(x / 0.85))
    dofs[:, ARM_DOFS] = arms[:, ARM_DOFS]
    b.emit(dofs)
    b.event("fall_impact")
    # settle after the impact
    settle = b.frames(rng.uniform(0.2, 0.4))
    rebound = set_deg(end, hand)
    rebound += np.radians(rng.normal(0, 3, N_DOF)) * (np.arange(N_DOF) >= DOF["trunk_flex"])
    b.emit(keyframes([0.0, settle / b.rate_hz * 0.4, settle / b.rate_hz], [end, rebound, end],
                     settle, b.rate_hz))
    b.posture = "lying_floor"
    remaining = b.frames(duration) - n - settle
    if remaining > 0:
        movements = (rng.random() < 0.6) if movements is None else movements
        _lying_idle(b, b.pose, remaining, movements)


def _push_off(b: MotionBuilder, crouch: np.ndarray, takeoff: np.ndarray, speed: float):
    """Push-off from ``crouch``: the pelvis rises with constant acceleration to ``speed`` while
    the feet stay planted (legs by inverse kinematics) and the heels rise at the end."""
    body = b.body
    now = b.landmarks_now()
    z0 = now[LM["pelvis"], 2]
    heel_max = body["foot_length"] * np.sin(np.radians(28))
    leg = body["thigh"] + body["shank"]
    z1 = body["ankle_height"] + heel_max + 0.985 * leg * np.cos(np.radians(6)) + body["hip_drop"]
    t_push = float(np.clip(2.0 * max(z1 - z0, 0.05) / speed, 0.18, 0.45))
    n = b.frames(t_push)
    tau = np.arange(1, n + 1) / n
    dofs = keyframes([0.0, t_push], [crouch, takeoff], n, b.rate_hz, warp=smoothstep)
    pelvis = np.tile([now[LM["pelvis"], 0], now[LM["pelvis"], 1], 0.0], (n, 1))
    pelvis[:, 2] = z0 + (z1 - z0) * tau ** 2
    heel = heel_max * smoothstep((tau - 0.35) / 0.65)
    for side in ("left", "right"):
        ankle = np.tile(now[LM[f"{side}_ankle"]], (n, 1))
        ankle[:, 2] = body["ankle_height"] + heel
        _leg_to_target(body, dofs, pelvis, side, ankle)
        flat = (dofs[:, DOF[f"{side}_knee"]] + dofs[:, DOF["root_pitch"]]
                - dofs[:, DOF[f"{side}_hip_flex"]])
        dofs[:, DOF[f"{side}_ankle"]] = flat - np.arcsin(np.clip(heel / body["foot_length"], 0, 1))
    return dofs


def _rest_com(b: MotionBuilder, pose: np.ndarray) -> float:
    """Height of the centre of mass when ``pose`` stands on the floor."""
    from .body import centre_of_mass
    rel = landmarks_rel(b.body, pose)
    return float(np.max(b.body.radii() - rel[:, 2]) + centre_of_mass(rel[None])[0, 2])


def _rest_height(b: MotionBuilder, pose: np.ndarray, landmark: str) -> float:
    """Height of ``landmark`` (None: the mean of all) when ``pose`` rests on the floor."""
    rel = landmarks_rel(b.body, pose)
    z = np.max(b.body.radii() - rel[:, 2]) + rel[:, 2]
    return float(z.mean() if landmark is None else z[LM[landmark]])


def _fall_warp(b: MotionBuilder, key_times, keys):
    """Time warp making the centre of mass descend like ``accelerating`` (at most ~g/1.5)."""
    from .body import centre_of_mass
    fine = 200
    span = key_times[-1]
    path = keyframes(key_times, keys, fine, fine / span)
    path = np.vstack([keys[0][None], path])
    rel, _ = _fk(b, path)
    root = b.preview_root(path)
    com_z = centre_of_mass(rel + root[:, None, :])[:, 2]
    envelope = np.minimum.accumulate(com_z)
    progress = np.linspace(0.0, 1.0, fine + 1)
    tau = np.linspace(0.0, 1.0, fine + 1)
    target = envelope[0] - (envelope[0] - envelope[-1]) * accelerating(tau)
    u_of_tau = np.interp(-target, -envelope, progress)
    # bounded progress speed (at most 2.5x the average) so no pose changes abruptly
    u = np.maximum.accumulate(u_of_tau)
    limit = 2.5 * (tau[1] - tau[0])
    for i in range(1, len(u)):
        u[i] = min(u[i], u[i - 1] + limit)
    u[-1] = 1.0
    for i in range(len(u) - 2, -1, -1):
        u[i] = max(u[i], u[i + 1] - limit)
    return lambda x: np.interp(x, tau, u)


def _fall_keys(b: MotionBuilder, start: np.ndarray, direction: str, hand: str):
    rng = b.rng
    k = lambda base, **deg: set_deg(base, hand, **deg)  # noqa: E731
    if direction == "forward":
        knees_first = rng.random() < 0.35
        mid1 = k(start, root_pitch=15, trunk_flex=10, both_hip_flex=18, both_knee=15,
                 both_ankle=5, both_shoulder_flex=60, both_elbow=20, neck_flex=-10)
        if knees_first:
            mid2 = k(start, root_pitch=30, trunk_flex=15, both_hip_flex=70, both_knee=95,
                     both_ankle=-10, both_shoulder_flex=100, both_elbow=20, neck_flex=-20)
        else:
            mid2 = k(start, root_pitch=45, trunk_flex=10, both_hip_flex=40, both_knee=35,
                     both_ankle=-5, both_shoulder_flex=110, both_elbow=20, neck_flex=-25)
        end = k(start, root_pitch=88, trunk_flex=0, both_hip_flex=rng.uniform(0, 25),
                both_knee=rng.uniform(5, 45), both_ankle=-30, neck_flex=-rng.uniform(15, 40),
                neck_twist=rng.choice([-1, 1]) * rng.uniform(0, 70))
        for side in ("left", "right"):   # prone arms: by the sides, overhead, or bent flat
            style = rng.choice(["sides", "overhead", "flat"])
            arm = {"sides": dict(shoulder_flex=rng.uniform(-5, 20), shoulder_abd=rng.uniform(5, 40),
                                 shoulder_rot=0, elbow=rng.uniform(0, 30)),
                   "overhead": dict(shoulder_flex=rng.uniform(150, 175),
                                    shoulder_abd=rng.uniform(5, 35), shoulder_rot=0,
                                    elbow=rng.uniform(0, 30)),
                   "flat": dict(shoulder_flex=rng.uniform(0, 20), shoulder_abd=rng.uniform(70, 100),
                                shoulder_rot=90, elbow=rng.uniform(50, 110))}[style]
            end = set_deg(end, **{f"{side}_{d}": v for d, v in arm.items()})
    elif direction == "backward":
        mid1 = k(start, root_pitch=-8, trunk_flex=20, both_hip_flex=30, both_knee=45,
                 both_ankle=flat_foot_ankle_deg(-8, 30, 45), both_shoulder_flex=35,
                 both_shoulder_abd=25, both_elbow=25, neck_flex=15)
        mid2 = k(start, root_pitch=-30, trunk_flex=25, both_hip_flex=75, both_knee=80,
                 both_ankle=5, both_shoulder_flex=10, both_shoulder_abd=40, both_elbow=30,
                 neck_flex=25)
        end = k(start, root_pitch=-86, trunk_flex=rng.uniform(0, 10),
                both_hip_flex=rng.uniform(10, 50), both_knee=rng.uniform(10, 70), both_ankle=10,
                both_shoulder_flex=rng.uniform(0, 40), both_shoulder_abd=rng.uniform(40, 90),
                both_elbow=rng.uniform(10, 60), neck_flex=rng.uniform(0, 25),
                neck_twist=rng.uniform(-40, 40))
    else:
        sign = 1.0 if direction == "left" else -1.0
        near, far = direction, other(direction)
        mid1 = k(start, root_roll=12 * sign, trunk_lat=-8 * sign,
                 **{f"{near}_knee": 25, f"{near}_hip_flex": 15, f"{far}_hip_abd": 12,
                    f"{near}_shoulder_abd": 35, f"{far}_shoulder_abd": 20})
        mid2 = k(start, root_roll=45 * sign, trunk_lat=-10 * sign, both_hip_flex=30,
                 **{f"{near}_knee": 55, f"{far}_knee": 30, f"{near}_shoulder_abd": 70,
                    f"{near}_shoulder_flex": 20, f"{far}_shoulder_abd": 30, "neck_lat": -15 * sign})
        end = k(start, root_roll=88 * sign, trunk_lat=0, both_hip_flex=rng.uniform(10, 45),
                both_knee=rng.uniform(10, 60),
                **{f"{near}_shoulder_flex": rng.uniform(60, 160),
                   f"{near}_shoulder_abd": rng.uniform(0, 30), f"{near}_elbow": rng.uniform(10, 80),
                   f"{far}_shoulder_flex": rng.uniform(0, 60),
                   f"{far}_shoulder_abd": rng.uniform(0, 30),
                   f"{far}_elbow": rng.uniform(10, 80), "neck_lat": -rng.uniform(0, 20) * sign})
        if rng.random() < 0.4:   # rolled a little onto the back or the front
            end = add_deg(end, root_spin=rng.choice([-1, 1]) * rng.uniform(15, 45) * sign)
    return mid1, mid2, end


def _lying_idle(b: MotionBuilder, pose: np.ndarray, n: int, movements: bool):
    """Lying: breathing and, sometimes, small movements of an arm, a leg or the head."""
    rng = b.rng
    dofs = _hold(b, pose, n)
    t = np.arange(n) / b.rate_hz
    breathing = np.radians(0.8) * np.sin(2 * np.pi * rng.uniform(0.2, 0.33) * t
                                         + rng.uniform(0, 2 * np.pi))
    dofs[:, DOF["trunk_flex"]] += breathing
    if movements:
        side = rng.choice(["left", "right"])
        dofs += _gestures(b, n, {f"{side}_shoulder_flex": (-25, 25), f"{side}_elbow": (-20, 40),
                                 "neck_flex": (-15, 15), "neck_twist": (-25, 25),
                                 f"{other(side)}_knee": (0, 35), f"{other(side)}_hip_flex": (0, 20)},
                          0.2, (1.0, 3.0), keep_support=pose)
    b.emit(dofs)


# --- getting up from the floor --------------------------------------------------------------
def getting_up(b: MotionBuilder, duration: float = None):
    """From lying (floor or bed) or kneeling back to standing."""
    rng = b.rng
    b.begin(GETTING_UP, blend_s=0.4)
    tempo = b.subject.tempo
    pose = b.pose
    stand = base_stance(b)
    pitch = np.degrees(pose[DOF["root_pitch"]])
    keys = [pose]
    if b.posture in ("lying_floor", "lying_surface") and pitch > 45:  # prone: hands and knees
        keys += [set_deg(stand, root_pitch=80, both_hip_flex=95, both_knee=100, both_ankle=-30,
                         both_shoulder_flex=85, both_elbow=10, neck_flex=-20),
                 set_deg(stand, root_pitch=5, both_hip_flex=5, both_knee=95, both_ankle=-35,
                         trunk_flex=10)]
    elif b.posture in ("lying_floor", "lying_surface"):   # supine or side: sit up, then squat
        keys += [set_deg(stand, root_pitch=-25, root_roll=0, root_spin=0, both_hip_flex=95,
                         both_knee=110, both_ankle=flat_foot_ankle_deg(-25, 95, 110),
                         trunk_flex=35, both_shoulder_flex=-20, both_shoulder_abd=25,
                         both_elbow=10),
                 set_deg(stand, root_pitch=20, both_hip_flex=115, both_knee=125,
                         both_ankle=flat_foot_ankle_deg(20, 115, 125), trunk_flex=30,
                         both_shoulder_flex=60, both_elbow=20)]
    keys += [set_deg(stand, root_pitch=12, both_hip_flex=55, both_knee=45,
                     both_ankle=flat_foot_ankle_deg(12, 55, 45), trunk_flex=25), stand]
    step = (duration or rng.uniform(3.0, 5.0) / tempo) / (len(keys) - 1)
    times = step * np.arange(len(keys))
    b.emit(keyframes(times, keys, b.frames(times[-1]), b.rate_hz, warp=smoothstep))
    _release_seat(b)
    b.posture = "standing"


# --- confounders ---------------------------------------------------------------------------
def _down_hold_up(b: MotionBuilder, label: str, low: np.ndarray, hold: np.ndarray,
                  duration: float, t_down: float, t_up: float, via: np.ndarray = None):
    """Go down to ``low`` in t_down, hold (``hold`` frames given), come back up, then stand."""
    b.begin(label, blend_s=0.0)
    fs = b.rate_hz
    t_down = max(t_down, float(np.abs(low - b.pose)[DOF["trunk_flex"]:].max()) / MAX_JOINT_RATE)
    start = b.pose
    if via is None:
        b.emit(keyframes([0.0, t_down], [start, low], b.frames(t_down), fs, warp=smoothstep))
    else:
        b.emit(keyframes([0.0, t_down / 2, t_down], [start, via, low], b.frames(t_down), fs, warp=smoothstep))
    b.emit(hold)
    stand = base_stance(b)
    if via is None:
        b.emit(keyframes([0.0, t_up], [b.pose, stand], b.frames(t_up), fs, warp=smoothstep))
    else:
        b.emit(keyframes([0.0, t_up / 2, t_up], [b.pose, via, stand], b.frames(t_up), fs, warp=smoothstep))
    rest = b.frames(duration) - b.frames(t_down) - len(hold) - b.frames(t_up)
    if rest > 0:  # back up: what follows is plain standing, and labelled so
        b.begin(thesis.STANDING_STILL, blend_s=0.0)
        b.emit(_hold(b, stand, rest) + _standing_sway(b, rest))


def _hold_frames(b: MotionBuilder, duration, t_down, t_up, hold_range):
    rng = b.rng
    hold = rng.uniform(*hold_range)
    hold = min(hold, max(0.3, duration - t_down - t_up))
    return b.frames(hold)


def bending(b: MotionBuilder, duration: float):
    """Stoop to pick something up from the floor with one hand, and straighten up."""
    ensure_posture(b, "standing")
    rng = b.rng
    hand = b.subject.dominant if rng.random() < 0.8 else b.subject.non_dominant
    t_down = rng.uniform(0.8, 1.5) / b.subject.tempo
    t_up = rng.uniform(0.8, 1.5) / b.subject.tempo
    pitch = rng.uniform(40, 60)
    thigh = rng.uniform(-8, 5)
    incline = rng.uniform(80, 100)

    def pose_for(knee):
        p = set_deg(base_stance(b), hand, root_pitch=pitch, both_hip_flex=pitch + thigh,
                    both_knee=knee, both_ankle=flat_foot_ankle_deg(pitch, pitch + thigh, knee),
                    trunk_flex=incline - pitch, neck_flex=-30,
                    dom_shoulder_flex=incline + 5, dom_elbow=8, dom_shoulder_abd=5,
                    non_shoulder_flex=incline - 35, non_elbow=40)
        return p

    # bend the knees just enough for the hand to reach 3-10 cm above the floor
    reach = rng.uniform(0.03, 0.10)
    knee = bisect(lambda kn: lowest_support_gap(b.body, pose_for(kn), f"{hand}_hand") - reach,
                  5.0, 90.0)
    low = pose_for(knee)
    n_hold = _hold_frames(b, duration, t_down, t_up, (0.3, 1.2))
    hold = _hold(b, low, n_hold) + _gestures(b, n_hold, {f"{hand}_shoulder_flex": (-8, 8),
                                                         f"{hand}_elbow": (0, 20)}, 1.0, (0.3, 0.8))
    _down_hold_up(b, BENDING, low, hold, duration, t_down, t_up)


def squatting(b: MotionBuilder, duration: float):
    """A deep squat with the heels down, held for a while."""
    ensure_posture(b, "standing")
    rng = b.rng
    t_down = rng.uniform(1.0, 2.0) / b.subject.tempo
    t_up = rng.uniform(1.0, 2.0) / b.subject.tempo
    pitch, hip, knee = rng.uniform(15, 30), rng.uniform(100, 115), rng.uniform(115, 135)
    hip += pitch - 20
    low = set_deg(base_stance(b), root_pitch=pitch, both_hip_flex=hip, both_knee=knee,
                  both_ankle=flat_foot_ankle_deg(pitch, hip, knee),
                  trunk_flex=rng.uniform(30, 45) - pitch, both_shoulder_flex=rng.uniform(30, 70),
                  both_elbow=rng.uniform(20, 70), neck_flex=-10)
    n_hold = _hold_frames(b, duration, t_down, t_up, (1.5, 5.0))
    hold = _hold(b, low, n_hold) + _seated_sway(b, n_hold)
    _down_hold_up(b, SQUATTING, low, hold, duration, t_down, t_up)


def _half_kneel(b: MotionBuilder, kneel_side: str, trunk_flex: float = 0.0) -> np.ndarray:
    """One knee on the floor, the other foot flat in front."""
    body = b.body
    kneel_thigh = 5.0
    pelvis_z = 0.05 + body["thigh"] * np.cos(np.radians(kneel_thigh)) + body["hip_drop"]
    down = pelvis_z - body["hip_drop"] - body["ankle_height"]
    front_incl, front_knee = leg_ik_sagittal(body, body["thigh"] * 0.85, down)
    front = other(kneel_side)
    pose = set_deg(base_stance(b), root_pitch=0, trunk_flex=trunk_flex,
                   **{f"{kneel_side}_hip_flex": kneel_thigh, f"{kneel_side}_knee": 95,
                      f"{kneel_side}_ankle": -35, f"{front}_hip_flex": front_incl,
                      f"{front}_knee": front_knee,
                      f"{front}_ankle": flat_foot_ankle_deg(0, front_incl, front_knee)})
    return pose


def kneeling(b: MotionBuilder, duration: float):
    """Kneel on one knee or both, stay a while, get up."""
    ensure_posture(b, "standing")
    rng = b.rng
    t_down = rng.uniform(1.6, 2.6) / b.subject.tempo
    t_up = rng.uniform(1.6, 2.6) / b.subject.tempo
    if rng.random() < 0.6:
        side = rng.choice(["left", "right"])
        low = _half_kneel(b, side, trunk_flex=rng.uniform(0, 15))
        via = set_deg(base_stance(b), root_pitch=10, both_hip_flex=60, both_knee=70,
                      both_ankle=flat_foot_ankle_deg(10, 60, 70), trunk_flex=15)
    else:
        low = set_deg(base_stance(b), both_hip_flex=rng.uniform(0, 15), both_knee=95,
                      both_ankle=-35, trunk_flex=rng.uniform(0, 15))
        via = set_deg(base_stance(b), root_pitch=10, both_hip_flex=50, both_knee=60,
                      both_ankle=flat_foot_ankle_deg(10, 50, 60), trunk_flex=15)
    n_hold = _hold_frames(b, duration, t_down, t_up, (1.5, 5.0))
    hold = _hold(b, low, n_hold) + _seated_sway(b, n_hold)
    free = rng.choice(["left", "right"])
    hold += _gestures(b, n_hold, {f"{free}_shoulder_flex": (0, 40), f"{free}_elbow": (0, 60)},
                      0.2, (1.0, 2.5))
    _down_hold_up(b, KNEELING, low, hold, duration, t_down, t_up, via=via)


def tying_a_shoe(b: MotionBuilder, duration: float):
    """Half-kneel, bend over the front foot and work at it with both hands."""
    ensure_posture(b, "standing")
    rng = b.rng
    t_down = rng.uniform(1.6, 2.6) / b.subject.tempo
    t_up = rng.uniform(1.6, 2.6) / b.subject.tempo
    kneel_side = rng.choice(["left", "right"])
    front = other(kneel_side)
    low = _half_kneel(b, kneel_side, trunk_flex=rng.uniform(40, 60))
    low = set_deg(low, neck_flex=25)
    via = set_deg(base_stance(b), root_pitch=10, both_hip_flex=60, both_knee=70,
                  both_ankle=flat_foot_ankle_deg(10, 60, 70), trunk_flex=25)
    n_hold = _hold_frames(b, duration, t_down, t_up, (3.0, 8.0))
    hold = _hold(b, low, n_hold) + _seated_sway(b, n_hold, micro=0.5)
    rel, _ = _fk(b, hold)
    shoe = rel[:, LM[f"{front}_foot"]] * 0.6 + rel[:, LM[f"{front}_ankle"]] * 0.4
    for side, offset in (("left", 0.04), ("right", -0.04)):
        target = shoe + np.array([0.0, offset, 0.06])
        target = target + band_noise(n_hold, rng, 0.012, 1.5, 5.0, b.rate_hz, 3)
        hold = arm_ik(b.body, hold, side, target, swivel_deg=rng.uniform(20, 50))
    low = hold[0]
    _down_hold_up(b, TYING_A_SHOE, low, hold, duration, t_down, t_up, via=via)


def lying_down(b: MotionBuilder, duration: float, furniture: str = None):
    """Lie down deliberately on a sofa or a bed: sit on its edge, lie back, stay."""
    ensure_posture(b, "standing")
    rng = b.rng
    furniture = furniture or rng.choice(["sofa", "bed"])
    body = b.body
    limit = body["shank"] + body["ankle_height"] + body["hip_drop"] - 0.10
    height = limit * (rng.uniform(0.85, 1.0) if furniture == "sofa" else rng.uniform(0.92, 1.04))
    b.begin(LYING_DOWN, blend_s=0.3)
    # sit on the edge (same motion as sitting down), on a long surface across the person
    seated, knee = _seated_pose(b, height, 0.0)
    t_sit = rng.uniform(1.2, 2.0) / b.subject.tempo
    mid = set_deg(base_stance(b), root_pitch=12, both_hip_flex=70, both_knee=60,
                  both_ankle=flat_foot_ankle_deg(12, 70, 60), trunk_flex=28)
    n_sit = b.frames(t_sit)
    dofs = keyframes([0.0, 0.5 * t_sit, t_sit], [b.pose, mid, seated], n_sit, b.rate_hz, warp=smoothstep)
    yaw = b.yaw
    forward = np.array([np.cos(yaw), np.sin(yaw)])
    head_side = rng.choice([-1.0, 1.0])
    left = np.array([-forward[1], forward[0]])
    depth = 0.8 if furniture == "sofa" else 1.4
    length = 2.0
    centre = _seat_edge(b, dofs, height) - forward * depth / 2 + left * head_side * 0.1
    box = b.add_box(Box(furniture, (float(centre[0]), float(centre[1])), (depth, length), yaw,
                        float(height), support=True, occluder=True))
    b.emit(dofs)
    # lie back to the head side: roll 90 degrees, legs come up onto the surface
    t_lie = rng.uniform(1.5, 3.0) / b.subject.tempo
    supine = rng.random() < 0.6
    lift = set_deg(seated, root_roll=45 * head_side, both_hip_flex=95, both_knee=80,
                   both_ankle=0, trunk_flex=10)
    lying = set_deg(seated, root_roll=88 * head_side, root_pitch=0,
                    root_spin=(-80 * head_side if supine else 0.0),
                    both_hip_flex=rng.uniform(5, 40), both_knee=rng.uniform(5, 60),
                    both_ankle=-10, trunk_flex=5, neck_flex=rng.uniform(0, 20) if supine else 0,
                    neck_lat=-15 * head_side if not supine else 0,
                    both_shoulder_flex=rng.uniform(0, 40), both_elbow=rng.uniform(20, 90))
    n_lie = b.frames(t_lie)
    b.emit(keyframes([0.0, 0.45 * t_lie, t_lie], [b.pose, lift, lying], n_lie, b.rate_hz, warp=smoothstep))
    b.posture, b.seat = "lying_surface", box
    remaining = b.frames(duration) - n_sit - n_lie
    if remaining > 0:
        _lying_idle(b, b.pose, remaining, movements=rng.random() < 0.7)


def _rise(b: MotionBuilder, duration: float = None):
    """An explicit 'standing up' / 'getting up' segment: whichever the posture needs."""
    if b.posture == "seated":
        standing_up(b, duration)
    elif b.posture in ("lying_floor", "lying_surface", "kneeling"):
        getting_up(b, duration)
    else:
        raise ValueError(f"the person is already {b.posture}: nothing to stand up from")


GENERATORS: Dict[str, Callable] = {
    thesis.WALKING: walking,
    thesis.STANDING_STILL: standing_still,
    thesis.WORKING_ON_COMPUTER: working_on_computer,
    thesis.TALKING_ON_THE_PHONE: talking_on_the_phone,
    thesis.SITTING_DOWN: sitting_down,
    thesis.JUMPING: jumping,
    thesis.FALLING_DOWN: falling_down,
    thesis.RUNNING: running,
    BENDING: bending,
    SQUATTING: squatting,
    SITTING_DOWN_FAST: lambda b, duration, **kw: sitting_down(b, duration, fast=True, **kw),
    LYING_DOWN: lying_down,
    KNEELING: kneeling,
    TYING_A_SHOE: tying_a_shoe,
    STANDING_UP: lambda b, duration=None: _rise(b, duration),
    GETTING_UP: lambda b, duration=None: _rise(b, duration),
}


def generate(b: MotionBuilder, activity: str, duration: float, **options):
    """Append ``duration`` seconds of ``activity`` (any of :data:`SYNTHETIC_ACTIVITIES`)."""
    try:
        fn = GENERATORS[activity]
    except KeyError:
        raise ValueError(f"unknown activity {activity!r}; known: {list(GENERATORS)}") from None
    if duration is not None and duration <= 0:
        raise ValueError("duration must be positive")
    fn(b, duration, **options)
