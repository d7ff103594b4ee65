"""The companion paper's 51 spatio-temporal skeleton features (feature set ``"roman2015"``).

Vieira, Faria, Nunes, Premebida, RO-MAN 2015, reproduced as the thesis's appendix A,
section IV "Spatio-temporal skeleton-based features". ``features.FeatureExtractor`` and
``features.StreamingFeatureExtractor`` dispatch here for ``feature_set="roman2015"``; this
module holds the frame-wise maths and the column layout, with the same conventions as the
thesis set (a leading batch axis, the same operations for a batch of one frame, fixed-order
reductions), so streaming stays bit-identical to batch.

The 17 base features F of frame t, in column order (s is the extractor's ``window``: the
paper's s = 10 frames is also its temporal window varpi = 10 and the thesis's t_w = 10):

1. ``energy:upper_velocity`` E_uv (eq. 5): sum over the 7 upper joints (head, shoulders,
   elbows, hands) and x, y, z of ``V_jd^2``, ``V_jd = (S_jd^t - S_jd^{t-s}) / dT``, sensor
   frame, m^2/s^2; dT is the elapsed time, as in the thesis set's eq. 3.6.
2. ``energy:log_pose`` log E_s (eq. 6): ``sum_j sum_d log(S_jd^2)`` over all joints, each
   square floored at (1 mm)^2; S in the sensor frame (``log_energy_frame="sensor"``, the
   paper's) or torso-relative (``"torso"``).
3. ``energy:autocorrelation`` E_r (eq. 7): ``delta = |S^t - S^{t-1}|`` (J x 3, per axis,
   sensor frame); its full 2-D self-correlation r, ``(2J-1) x 5`` lags (39 x 5 for the
   20 Kinect joints, as the paper says; 29 x 5 for OpenNI's 15), and ``E_r = sum_i r_i^2``.
4. Seven distances (3-D Euclidean, metres): ``distance:hand_head`` min over the hands;
   ``distance:elbow_head`` min over the elbows; ``distance:hand_centre`` min over the hands
   to the skeleton's centre (the torso joint: OpenNI ``torso``, Kinect ``spine``);
   ``distance:hand_hand``; ``distance:head_hip_centre``; ``distance:knee_centre_hip_centre``
   (knee centre = mean of the two knees); ``distance:foot_head`` min over the feet. The hip
   centre is Kinect's ``hip_center``; OpenNI has none, so it is the mean of its two hips.
5. ``hand_change:larger``: the larger of the two hands' displacements over s frames,
   ``max(|r_lh(t) - r_lh(t-s)|, |r_rh(t) - r_rh(t-s)|)``, torso-relative, metres.
6. Six angles ``angle:<vertex>`` (the paper's triangles shoulder-elbow-hand, shoulder-hip-
   knee, hip-knee-foot, left and right): the thesis set's eq. 3.7 angles.

Then the paper's derivative and accumulation stage (after eq. 7):

- ``derivative:<name>``: ``y = (F^t - F^{t-s}) / dT``, the same reference frame
  ``max(t - s, 0)`` and elapsed time dT as the speeds; 0 at the first frame.
- ``accumulated:<name>``: ``y_cum^t = sum_{k<=t} F_k`` from the first frame since the
  stream (re)started (``reset()``). ``accumulation_half_life`` h (frames) is a bounded
  variant, not the paper's: ``y^t = lambda y^{t-1} + F_t`` with ``lambda = 0.5^(1/h)``;
  its default None is the paper's plain sum.

17 + 17 + 17 = **51**, the paper's count ("more 34 features, and F sums up to a total of
51") for either joint model. Why each open point was settled this way: docs/features.md.
"""
from typing import List, Optional

import numpy as np

from .skeleton import JointModel

UPPER_BODY_JOINTS = ("head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
                     "left_hand", "right_hand")
"""The 7 upper joints of eq. 5."""
LOG_ENERGY_FRAMES = ("sensor", "torso")
LOG_ENERGY_FLOOR = 1e-6
"""(1 mm)^2: floor of each squared coordinate in eq. 6, so a coordinate at 0 stays finite."""
# The hip centre of each joint model: the joints whose mean it is.
_HIP_CENTRE = {"kinect20": ("hip_center",), "openni15": ("left_hip", "right_hip")}
BASE_NAMES = (
    "energy:upper_velocity", "energy:log_pose", "energy:autocorrelation",
    "distance:hand_head", "distance:elbow_head", "distance:hand_centre", "distance:hand_hand",
    "distance:head_hip_centre", "distance:knee_centre_hip_centre", "distance:foot_head",
    "hand_change:larger",
)


def _norm3(v: np.ndarray) -> np.ndarray:
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    return np.sqrt(x * x + y * y + z * z)


def _sum_columns(values: np.ndarray) -> np.ndarray:
    """(N, K) -> (N,) sum over K by halving (zero-padded to a power of two): element-wise
    additions only, in an order fixed by K, so a frame's sum does not depend on the batch
    around it (``np.sum`` promises no order), in log2(K) array operations."""
    width = 1
    while width < values.shape[1]:
        width *= 2
    if width > values.shape[1]:
        padding = np.zeros((values.shape[0], width - values.shape[1]))
        values = np.concatenate([values, padding], axis=1)
    while width > 1:
        width //= 2
        values = values[:, :width] + values[:, width:]
    return values[:, 0]


class SpatioTemporalLayout:
    """Joint indices of the paper's distances for one joint model, and the column names."""

    def __init__(self, model: JointModel):
        if model.name not in _HIP_CENTRE:
            raise ValueError(f"no roman2015 layout for joint model {model.name!r}")
        index = model.index
        self.model = model
        self.upper = np.array([index(j) for j in UPPER_BODY_JOINTS])
        self.head = index("head")
        self.hands = (index("left_hand"), index("right_hand"))
        self.elbows = (index("left_elbow"), index("right_elbow"))
        self.knees = (index("left_knee"), index("right_knee"))
        self.feet = (index("left_foot"), index("right_foot"))
        self.hip_centre = tuple(index(j) for j in _HIP_CENTRE[model.name])
        # The distances' point pairs; points past the J joints: the hip centre (J), the
        # knee centre (J + 1) and the skeleton's centre, the torso-relative origin (J + 2).
        n = model.n_joints
        hip_c, knee_c, centre = n, n + 1, n + 2
        pairs = [(self.hands[0], self.head), (self.hands[1], self.head),
                 (self.elbows[0], self.head), (self.elbows[1], self.head),
                 (self.hands[0], centre), (self.hands[1], centre),
                 (self.hands[0], self.hands[1]), (self.head, hip_c), (knee_c, hip_c),
                 (self.feet[0], self.head), (self.feet[1], self.head)]
        self.pair_ends = np.array([a for a, _b in pairs])
        self.pair_starts = np.array([b for _a, b in pairs])
        self.angle_names = [f"angle:{model.joint_names[v]}" for _a, v, _b in model.angle_indices()]

    def base_names(self) -> List[str]:
        """The 17 base features F."""
        return list(BASE_NAMES) + self.angle_names

    def names(self) -> List[str]:
        """All 51 columns: F, its derivatives, its accumulation."""
        base = self.base_names()
        return base + [f"derivative:{n}" for n in base] + [f"accumulated:{n}" for n in base]


def upper_velocity_energy(sensor, sensor_ref, dt, layout: SpatioTemporalLayout):
    """E_uv, eq. 5: (N,) sum of squared sensor-frame velocities of the 7 upper joints over
    the window; 0 where ``dt`` is 0 (the first frame)."""
    moving = dt > 0
    safe_dt = np.where(moving, dt, 1.0)[:, None, None]
    vel = np.where(moving[:, None, None], (sensor - sensor_ref) / safe_dt, 0.0)[:, layout.upper]
    return _sum_columns((vel * vel).reshape(len(dt), -1))


def log_energy(coordinates):
    """log E_s, eq. 6: (N,) ``sum_j sum_d log(max(S_jd^2, (1 mm)^2))`` over all joints."""
    n_frames = coordinates.shape[0]
    squares = np.maximum(coordinates * coordinates, LOG_ENERGY_FLOOR).reshape(n_frames, -1)
    return _sum_columns(np.log(np.ascontiguousarray(squares)))


def autocorrelation_energy(sensor, sensor_prev):
    """E_r, eq. 7: (N,) energy of the full 2-D self-correlation of ``delta = |S^t - S^{t-1}|``.

    The (2J-1) x 5 correlation ``r = ifft2(|F|^2)`` of the zero-padded delta is never formed:
    by Parseval, ``sum_i r_i^2 = sum |F|^4 / size``. The self-*convolution* the paper's
    text names has the same energy (``|F F|^2 = |F conj(F)|^2`` for a real delta), so the
    flip it discusses does not change E_r.
    """
    n_frames, n_joints = sensor.shape[:2]
    delta = np.abs(sensor - sensor_prev)
    spectrum = np.fft.fft2(delta, s=(2 * n_joints - 1, 5), axes=(1, 2))
    power = (spectrum.real * spectrum.real + spectrum.imag * spectrum.imag).reshape(n_frames, -1)
    return _sum_columns(power * power) / power.shape[1]


def distances(rel, rel_ref, layout: SpatioTemporalLayout):
    """(N, 8) the paper's distances 1-7 and the larger hand change (item 8), metres, from
    torso-relative positions (the centre of the skeleton is the origin)."""
    hip = layout.hip_centre
    hip_centre = rel[:, hip[0]] if len(hip) == 1 else (rel[:, hip[0]] + rel[:, hip[1]]) * 0.5
    knee_centre = (rel[:, layout.knees[0]] + rel[:, layout.knees[1]]) * 0.5
    points = np.concatenate([rel, hip_centre[:, None], knee_centre[:, None],
                             np.zeros_like(hip_centre)[:, None]], axis=1)
    d = _norm3(points[:, layout.pair_ends] - points[:, layout.pair_starts])   # (N, 11)
    hands = list(layout.hands)
    change = _norm3(rel[:, hands] - rel_ref[:, hands])                         # (N, 2)
    columns = [np.minimum(d[:, 0], d[:, 1]), np.minimum(d[:, 2], d[:, 3]),
               np.minimum(d[:, 4], d[:, 5]), d[:, 6], d[:, 7], d[:, 8],
               np.minimum(d[:, 9], d[:, 10]), np.maximum(change[:, 0], change[:, 1])]
    return np.stack(columns, axis=1)


def base_features(rel, sensor, angles, sensor_prev, rel_ref, sensor_ref, dt,
                  layout: SpatioTemporalLayout, log_energy_frame: str = "sensor"):
    """(N, 17) the paper's base features F (eq. 5, 6, 7, the distances, the six angles).

    ``rel``/``sensor``: torso-relative and sensor-frame positions (N, J, 3); ``angles``
    (N, 6) eq. 3.7; ``sensor_prev`` the previous frame's sensor positions; ``rel_ref`` and
    ``sensor_ref`` the frame s back, ``dt`` (N,) its elapsed seconds (0 at the first frame).
    """
    pose = sensor if log_energy_frame == "sensor" else rel
    energies = np.stack([upper_velocity_energy(sensor, sensor_ref, dt, layout),
                         log_energy(pose),
                         autocorrelation_energy(sensor, sensor_prev)], axis=1)
    return np.concatenate([energies, distances(rel, rel_ref, layout), angles], axis=1)


def derivative(base, base_ref, dt):
    """(N, 17) the paper's discrete derivative ``(F^t - F^{t-s}) / dT``; 0 where dT is 0."""
    moving = (dt > 0)[:, None]
    return np.where(moving, (base - base_ref) / np.where(moving, dt[:, None], 1.0), 0.0)


def accumulation_decay(half_life: Optional[float]) -> float:
    """lambda of the accumulation: 1 (the paper's sum) for None, else 0.5^(1/half_life)."""
    return 1.0 if half_life is None else float(0.5 ** (1.0 / half_life))


def accumulate_step(previous: Optional[np.ndarray], base: np.ndarray, decay: float) -> np.ndarray:
    """One step of ``y^t = lambda y^{t-1} + F_t`` (``previous`` None: the first frame, y = F)."""
    if previous is None:
        return base
    if decay == 1.0:
        return previous + base
    return decay * previous + base


def accumulate(base: np.ndarray, decay: float) -> np.ndarray:
    """(N, 17) ``y_cum^t = sum_{k<=t} F_k`` (lambda = 1) or its decaying variant, over a
    whole stream; the same steps as ``accumulate_step`` one frame at a time."""
    out = np.empty_like(base)
    previous = None
    for t in range(base.shape[0]):
        previous = accumulate_step(previous, base[t:t + 1], decay)
        out[t] = previous[0]
    return out


def assemble(base, base_ref, dt, accumulated):
    """(N, 51) F, its derivative, its accumulation."""
    return np.concatenate([base, derivative(base, base_ref, dt), accumulated], axis=1)
