"""Body model: anthropometric proportions, joint angles (DOFs) and forward kinematics.

A pose is a vector of joint angles (radians) in the order of :data:`DOF_NAMES`; the root is
the pelvis centre (midpoint of the hip joints). :func:`forward_kinematics` turns poses into
landmark positions relative to the root, so every bone length is a constant of the
subject by construction.

Proportions: segment lengths as fractions of the stature H after Drillis and Contini
(1966) as tabulated by Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed.
(2009), figure 4.1 and table 4.1 (upper arm 0.186 H, forearm 0.146 H, hand 0.108 H,
thigh 0.245 H, shank 0.246 H, shoulder width 0.259 H, hip width 0.191 H, shoulder height
0.818 H, hip height 0.530 H, chin 0.870 H, ankle height 0.039 H, foot length 0.152 H);
segment masses from Winter table 4.1 (Dempster's data). Skeleton trackers do not put their
joints on anatomical joint centres, so each joint model has a *tracker profile*: the
same list of lengths as fractions of H, fitted to the median bone lengths of real tracker
output (docs/synthesis.md, "Calibration"); :data:`WINTER_PROFILE` is the uncalibrated prior.

Axes of the body frame at zero angles: x forward, y to the person's left, z up (REP 103).
Angle signs: flexion positive (trunk/neck forward, shoulder/hip moving the limb forward,
elbow/knee bending), abduction positive away from the midline, rotation positive internal,
ankle positive = dorsiflexion (toes up), trunk/neck lateral positive toward the left,
twist positive toward the left, root pitch positive = leaning forward, root roll positive
= the top of the body toward the person's left, root spin = rotation about the body's own
long axis after pitch and roll (positive turns the front toward the left).
"""
from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np

# --- degrees of freedom ------------------------------------------------------------------
_ROOT = ("root_yaw", "root_pitch", "root_roll", "root_spin")
_AXIAL = ("trunk_flex", "trunk_lat", "trunk_twist", "neck_flex", "neck_lat", "neck_twist")
_ARM = ("shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow", "wrist")
_LEG = ("hip_flex", "hip_abd", "hip_rot", "knee", "ankle")
DOF_NAMES: Tuple[str, ...] = (_ROOT + _AXIAL
                              + tuple(f"{s}_{d}" for s in ("left", "right") for d in _ARM)
                              + tuple(f"{s}_{d}" for s in ("left", "right") for d in _LEG))
DOF = {name: i for i, name in enumerate(DOF_NAMES)}
N_DOF = len(DOF_NAMES)

# --- landmarks (the union of the OpenNI and Kinect SDK joints, plus toes) ----------------
LANDMARKS: Tuple[str, ...] = (
    "pelvis", "spine", "torso", "neck", "head",
    "left_shoulder", "left_elbow", "left_wrist", "left_hand",
    "right_shoulder", "right_elbow", "right_wrist", "right_hand",
    "left_hip", "left_knee", "left_ankle", "left_foot",
    "right_hip", "right_knee", "right_ankle", "right_foot",
    "left_heel", "right_heel",
)
LM = {name: i for i, name in enumerate(LANDMARKS)}
N_LANDMARKS = len(LANDMARKS)

# Tracker joint -> landmark. OpenNI's "foot" is at ankle height (skeleton.KINECT20_TO_OPENNI15).
TRACKER_JOINTS: Dict[str, Dict[str, str]] = {
    "openni15": {
        "head": "head", "neck": "neck", "torso": "torso",
        "left_shoulder": "left_shoulder", "left_elbow": "left_elbow", "left_hand": "left_hand",
        "right_shoulder": "right_shoulder", "right_elbow": "right_elbow",
        "right_hand": "right_hand",
        "left_hip": "left_hip", "left_knee": "left_knee", "left_foot": "left_ankle",
        "right_hip": "right_hip", "right_knee": "right_knee", "right_foot": "right_ankle",
    },
    "kinect20": {
        "hip_center": "pelvis", "spine": "spine", "shoulder_center": "neck", "head": "head",
        "left_shoulder": "left_shoulder", "left_elbow": "left_elbow",
        "left_wrist": "left_wrist", "left_hand": "left_hand",
        "right_shoulder": "right_shoulder", "right_elbow": "right_elbow",
        "right_wrist": "right_wrist", "right_hand": "right_hand",
        "left_hip": "left_hip", "left_knee": "left_knee", "left_ankle": "left_ankle",
        "left_foot": "left_foot",
        "right_hip": "right_hip", "right_knee": "right_knee", "right_ankle": "right_ankle",
        "right_foot": "right_foot",
    },
}

# Half-thickness of the body around each landmark (m): the lowest a landmark's centre can be
# above a supporting surface. Ankles use the subject's ankle height (0.039 H) instead.
LANDMARK_RADIUS = {
    "pelvis": 0.10, "spine": 0.10, "torso": 0.10, "neck": 0.07, "head": 0.09,
    "shoulder": 0.06, "elbow": 0.04, "wrist": 0.03, "hand": 0.025,
    "hip": 0.08, "knee": 0.05, "foot": 0.02, "heel": 0.01,
}

# Winter (2009) table 4.1 segment mass fractions (Dempster): for the centre of mass.
SEGMENT_MASS = (
    # (proximal, distal, mass fraction, centre of mass from proximal as a fraction)
    ("neck", "head", 0.081, 1.0),
    ("pelvis", "neck", 0.497, 0.5),
    ("left_shoulder", "left_elbow", 0.028, 0.436), ("right_shoulder", "right_elbow", 0.028, 0.436),
    ("left_elbow", "left_wrist", 0.016, 0.430), ("right_elbow", "right_wrist", 0.016, 0.430),
    ("left_wrist", "left_hand", 0.006, 0.5), ("right_wrist", "right_hand", 0.006, 0.5),
    ("left_hip", "left_knee", 0.100, 0.433), ("right_hip", "right_knee", 0.100, 0.433),
    ("left_knee", "left_ankle", 0.0465, 0.433), ("right_knee", "right_ankle", 0.0465, 0.433),
    ("left_ankle", "left_foot", 0.0145, 0.5), ("right_ankle", "right_foot", 0.0145, 0.5),
)

LENGTH_KEYS = ("hip_half_width", "hip_drop", "spine_height", "torso_height", "neck_height",
               "head_height", "shoulder_half_width", "shoulder_drop", "upper_arm", "forearm",
               "hand", "thigh", "shank", "ankle_height", "foot_length", "foot_drop", "heel_back")

# Anatomical prior (fractions of H). Joint centres: hips at hip (trochanter) height 0.530 H,
# 55% of the bitrochanteric width apart (the hip joint centres lie medial to the trochanters),
# shoulder joint centres 85% of the biacromial width apart,
# neck base at shoulder height 0.818 H, head centre midway between chin (0.870 H) and the
# top of the head; OpenNI's torso halfway up the trunk, the SDK spine 15% up; the hand
# landmark at the palm centre (half the hand length).
WINTER_PROFILE: Dict[str, float] = {
    "hip_half_width": 0.55 * 0.191 / 2, "hip_drop": 0.0,
    "spine_height": 0.15 * 0.288, "torso_height": 0.5 * 0.288, "neck_height": 0.818 - 0.530,
    "head_height": (0.870 + 1.0) / 2 - 0.818,
    "shoulder_half_width": 0.85 * 0.259 / 2, "shoulder_drop": 0.0,
    "upper_arm": 0.186, "forearm": 0.146, "hand": 0.108 / 2,
    "thigh": 0.245, "shank": 0.246, "ankle_height": 0.039,
    "foot_length": 0.152 / 2, "foot_drop": 0.039 - 0.02, "heel_back": 0.2 * 0.152,
}


@dataclass(frozen=True)
class Body:
    """Segment lengths (m) of one subject as one tracker sees them (:data:`LENGTH_KEYS`)."""

    lengths: Dict[str, float]
    height: float

    def __post_init__(self):
        missing = set(LENGTH_KEYS) - set(self.lengths)
        if missing:
            raise ValueError(f"body lengths miss {sorted(missing)}")

    def __getitem__(self, key):
        return self.lengths[key]

    def radii(self) -> np.ndarray:
        """(N_LANDMARKS,) minimum height of each landmark above a support."""
        out = np.empty(N_LANDMARKS)
        for i, name in enumerate(LANDMARKS):
            short = name.split("_", 1)[-1]
            if short == "ankle":
                out[i] = self.lengths["ankle_height"]
            elif short == "foot":
                out[i] = max(self.lengths["ankle_height"] - self.lengths["foot_drop"],
                             LANDMARK_RADIUS["foot"])
            else:
                out[i] = LANDMARK_RADIUS[short if short in LANDMARK_RADIUS else name]
        return out

    def standing_pelvis_height(self) -> float:
        return (self["ankle_height"] + self["shank"] + self["thigh"] + self["hip_drop"])


def make_body(height: float, profile: Dict[str, float], scale: Dict[str, float] = None) -> Body:
    """Lengths = H x profile fraction x the subject's individual factor (default 1)."""
    scale = scale or {}
    lengths = {k: float(height * profile[k] * scale.get(k, 1.0)) for k in LENGTH_KEYS}
    return Body(lengths=lengths, height=float(height))


# --- rotations (vectorised over frames) --------------------------------------------------
def _rx(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, -s], -1),
                     np.stack([z, s, c], -1)], -2)


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, z, s], -1), np.stack([z, o, z], -1),
                     np.stack([-s, z, c], -1)], -2)


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1),
                     np.stack([z, z, o], -1)], -2)


# Products of 3x3 rotations written out element by element: numpy's matmul/einsum may pick
# BLAS or SIMD paths by memory alignment, which changes the last bits from run to run and
# would break "same command, same bytes".
def matmul3(a, b):
    """(...,3,3) x (...,3,3) -> (...,3,3), deterministic."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    for i in range(3):
        for k in range(3):
            out[..., i, k] = (a[..., i, 0] * b[..., 0, k] + a[..., i, 1] * b[..., 1, k]
                              + a[..., i, 2] * b[..., 2, k])
    return out


def matvec3(rot, vec):
    """(...,3,3) x (...,3) -> (...,3), deterministic."""
    rot, vec = np.asarray(rot, dtype=float), np.asarray(vec, dtype=float)
    return np.stack([rot[..., i, 0] * vec[..., 0] + rot[..., i, 1] * vec[..., 1]
                     + rot[..., i, 2] * vec[..., 2] for i in range(3)], -1)


def tmatvec3(rot, vec):
    """(...,3,3)^T x (...,3) -> (...,3), deterministic."""
    rot, vec = np.asarray(rot, dtype=float), np.asarray(vec, dtype=float)
    return np.stack([rot[..., 0, i] * vec[..., 0] + rot[..., 1, i] * vec[..., 1]
                     + rot[..., 2, i] * vec[..., 2] for i in range(3)], -1)


def cross3(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], -1)


def _apply(rot, vec):
    """rot (T,3,3) @ vec (3,) or (T,3) -> (T,3)."""
    vec = np.broadcast_to(np.asarray(vec, dtype=float), rot.shape[:-2] + (3,))
    return matvec3(rot, vec)


def _chain(*rotations):
    out = rotations[0]
    for r in rotations[1:]:
        out = matmul3(out, r)
    return out


def root_rotation(dofs: np.ndarray) -> np.ndarray:
    """(T,3,3) pelvis orientation: Rz(yaw) Ry(pitch) Rx(-roll) Rz(spin)."""
    d = np.atleast_2d(dofs)
    return _chain(_rz(d[:, DOF["root_yaw"]]), _ry(d[:, DOF["root_pitch"]]),
                  _rx(-d[:, DOF["root_roll"]]), _rz(d[:, DOF["root_spin"]]))


def forward_kinematics(body: Body, dofs: np.ndarray) -> Tuple[np.ndarray, Dict[str, np.ndarray]]:
    """Landmarks relative to the root (pelvis centre), in world axes.

    ``dofs`` (T, N_DOF) radians. Returns ``(positions (T, N_LANDMARKS, 3), frames)`` where
    ``frames`` holds the (T,3,3) orientations of the upper trunk and head (for targets).
    """
    d = np.atleast_2d(np.asarray(dofs, dtype=float))
    n = d.shape[0]
    L = body.lengths
    out = np.zeros((n, N_LANDMARKS, 3))
    r_root = root_rotation(d)

    half = 0.5
    r_trunk_step = _chain(_ry(half * d[:, DOF["trunk_flex"]]), _rx(-half * d[:, DOF["trunk_lat"]]),
                          _rz(half * d[:, DOF["trunk_twist"]]))
    r_lower = matmul3(r_root, r_trunk_step)
    spine = _apply(r_lower, (0.0, 0.0, L["spine_height"]))
    r_upper = matmul3(r_lower, r_trunk_step)
    # The torso landmark is on the upper trunk segment when above the spine landmark.
    if L["torso_height"] >= L["spine_height"]:
        torso = spine + _apply(r_upper, (0.0, 0.0, L["torso_height"] - L["spine_height"]))
    else:
        torso = _apply(r_lower, (0.0, 0.0, L["torso_height"]))
    neck = spine + _apply(r_upper, (0.0, 0.0, L["neck_height"] - L["spine_height"]))
    r_head = _chain(r_upper, _ry(d[:, DOF["neck_flex"]]), _rx(-d[:, DOF["neck_lat"]]),
                    _rz(d[:, DOF["neck_twist"]]))
    head = neck + _apply(r_head, (0.0, 0.0, L["head_height"]))
    out[:, LM["spine"]] = spine
    out[:, LM["torso"]] = torso
    out[:, LM["neck"]] = neck
    out[:, LM["head"]] = head

    for side, sign in (("left", 1.0), ("right", -1.0)):
        g = lambda name: d[:, DOF[f"{side}_{name}"]]  # noqa: E731
        shoulder = neck + _apply(r_upper, (0.0, sign * L["shoulder_half_width"],
                                           -L["shoulder_drop"]))
        r_arm = _chain(r_upper, _ry(-g("shoulder_flex")), _rx(sign * g("shoulder_abd")),
                       _rz(-sign * g("shoulder_rot")))
        elbow = shoulder + _apply(r_arm, (0.0, 0.0, -L["upper_arm"]))
        r_fore = matmul3(r_arm, _ry(-g("elbow")))
        wrist = elbow + _apply(r_fore, (0.0, 0.0, -L["forearm"]))
        hand = wrist + _apply(matmul3(r_fore, _ry(-g("wrist"))), (0.0, 0.0, -L["hand"]))
        hip = _apply(r_root, (0.0, sign * L["hip_half_width"], -L["hip_drop"]))
        r_thigh = _chain(r_root, _ry(-g("hip_flex")), _rx(sign * g("hip_abd")),
                         _rz(-sign * g("hip_rot")))
        knee = hip + _apply(r_thigh, (0.0, 0.0, -L["thigh"]))
        r_shank = matmul3(r_thigh, _ry(g("knee")))
        ankle = knee + _apply(r_shank, (0.0, 0.0, -L["shank"]))
        r_foot = matmul3(r_shank, _ry(-g("ankle")))
        foot = ankle + _apply(r_foot, (L["foot_length"], 0.0, -L["foot_drop"]))
        heel = ankle + _apply(r_foot, (-L["heel_back"], 0.0,
                                       -(L["ankle_height"] - LANDMARK_RADIUS["heel"])))
        for name, value in (("shoulder", shoulder), ("elbow", elbow), ("wrist", wrist),
                            ("hand", hand), ("hip", hip), ("knee", knee), ("ankle", ankle),
                            ("foot", foot), ("heel", heel)):
            out[:, LM[f"{side}_{name}"]] = value
    return out, {"root": r_root, "upper_trunk": r_upper, "head": r_head}


def centre_of_mass(positions: np.ndarray) -> np.ndarray:
    """(T,3) whole-body centre of mass of landmark positions (T, N_LANDMARKS, 3), Winter (2009)."""
    total = np.zeros(positions.shape[:-2] + (3,))
    mass = 0.0
    for proximal, distal, fraction, along in SEGMENT_MASS:
        a, b = positions[..., LM[proximal], :], positions[..., LM[distal], :]
        total += fraction * (a + along * (b - a))
        mass += fraction
    return total / mass


def tracker_indices(joint_model: str) -> np.ndarray:
    """Landmark index of each joint of ``joint_model`` in skeleton order."""
    from ..skeleton import get_joint_model
    model = get_joint_model(joint_model)
    mapping = TRACKER_JOINTS[model.name]
    return np.array([LM[mapping[name]] for name in model.joint_names], dtype=int)


def neutral_pose(n: int = 1) -> np.ndarray:
    """(n, N_DOF) upright stance with the arms hanging slightly away from the body."""
    pose = np.zeros((n, N_DOF))
    for side in ("left", "right"):
        pose[:, DOF[f"{side}_shoulder_abd"]] = np.radians(6.0)
        pose[:, DOF[f"{side}_elbow"]] = np.radians(12.0)
        pose[:, DOF[f"{side}_knee"]] = np.radians(3.0)
    return pose


def pose_from_degrees(base: np.ndarray = None, **degrees) -> np.ndarray:
    """A copy of ``base`` (one pose, default neutral) with DOFs set from degrees.

    Names may use ``side_`` as a prefix for both sides (``side_knee=90``) or ``dom_``/``non_``
    are *not* resolved here (see activities).
    """
    pose = (neutral_pose()[0] if base is None else np.array(base, dtype=float)).copy()
    for name, value in degrees.items():
        if name.startswith("side_"):
            for side in ("left", "right"):
                pose[DOF[f"{side}_{name[5:]}"]] = np.radians(value)
        else:
            if name not in DOF:
                raise KeyError(f"unknown DOF {name!r}")
            pose[DOF[name]] = np.radians(value)
    return pose


__all__ = ["DOF_NAMES", "DOF", "N_DOF", "LANDMARKS", "LM", "N_LANDMARKS", "TRACKER_JOINTS",
           "WINTER_PROFILE", "LENGTH_KEYS", "Body", "make_body", "forward_kinematics",
           "root_rotation", "centre_of_mass", "tracker_indices", "neutral_pose",
           "pose_from_degrees"]
