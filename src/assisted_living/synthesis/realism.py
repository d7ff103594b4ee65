"""How real the synthetic skeletons look, and the fit of the synthesiser to real data.

Comparisons (docs/realism.md), each real set against synthetic people of the same activity:

* bone-length distributions (per-sequence medians, and their spread within a sequence);
* per-joint jitter spectra while standing still (Welch amplitude spectral density);
* the ranges of the 206 features;
* a domain classifier: gradient-boosted trees trained to tell real from synthetic frames of
  one activity, scored by the area under the ROC curve on held-out sequences
  (GroupKFold, whole sequences out; 0.5 = indistinguishable).

Calibration (:func:`fit_profiles`, :func:`fit_noise_and_sway`): the tracker profiles are
the real median bone lengths over an assumed 1.70 m mean stature; the sensor-noise and
sway parameters minimise the squared log distance between the band-averaged spectra of
real CAD-60 ``still`` and of simulated standing people at the same distances. Only these
summary statistics leave the real data.
"""
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Sequence as SequenceType, Tuple

import numpy as np
from scipy.signal import welch

from .. import activities as thesis
from ..sequence_io import Sequence
from ..skeleton import get_joint_model
from .body import LENGTH_KEYS, WINTER_PROFILE
from .generate import ViewSampler, make_builder, motion_to_sequence, streams, synthesize_sequence
from .poses import SwayParams
from .sensor import SensorModel, SensorPose
from .subjects import draw_subjects
from . import movements as acts

ASSUMED_MEAN_HEIGHT = 1.70
BANDS_HZ = ((0.1, 0.3), (0.3, 0.6), (0.6, 1.2), (1.2, 2.5), (2.5, 5.0), (5.0, 10.0), (10.0, 15.0))
AXES = ("depth x", "lateral y", "vertical z")


@dataclass(frozen=True)
class Pair:
    """A real activity and its synthetic counterpart."""

    name: str
    dataset: str
    real_label: str
    activity: str


PAIRS = (
    Pair("standing still", "cad60", "still", thesis.STANDING_STILL),
    Pair("talking on the phone", "cad60", "talking on the phone", thesis.TALKING_ON_THE_PHONE),
    Pair("working on computer", "cad60", "working on computer", thesis.WORKING_ON_COMPUTER),
    Pair("walking", "utkinect", "walk", thesis.WALKING),
    Pair("sitting down", "utkinect", "sitDown", thesis.SITTING_DOWN),
)
JOINT_MODEL = {"cad60": "openni15", "utkinect": "kinect20"}


# --- real data ----------------------------------------------------------------------------
def load_real(data_dir=None) -> Dict[str, List[Sequence]]:
    """Real sequences of every pair, keyed by pair name (native joints)."""
    from .. import datasets
    out: Dict[str, List[Sequence]] = {}
    cad = datasets.load_cad60(data_dir, joints=15,
                              activities=[p.real_label for p in PAIRS if p.dataset == "cad60"])
    utk = datasets.load_utkinect(data_dir, joints=20)
    for pair in PAIRS:
        source = cad if pair.dataset == "cad60" else utk
        out[pair.name] = [s for s in source if s.activity == pair.real_label]
        if not out[pair.name]:
            raise ValueError(f"no real {pair.real_label!r} sequences in {pair.dataset}")
    return out


# --- synthetic counterparts ------------------------------------------------------------------
def resample_like(seq: Sequence, steps: np.ndarray, rng: np.random.Generator) -> Sequence:
    """Keep frames of ``seq`` at random frame steps drawn from ``steps`` (a real tracker's
    irregular skeleton rate, e.g. UTKinect's 2-6 video frames between rows)."""
    index = [0]
    while True:
        nxt = index[-1] + int(rng.choice(steps))
        if nxt >= len(seq):
            break
        index.append(nxt)
    index = np.asarray(index)
    rate = 30.0 / float(np.median(steps))
    return Sequence(positions=seq.positions[index], positions_torso=seq.positions_torso[index],
                    valid=seq.valid[index], times=seq.times[index], labels=seq.labels[index],
                    subject=seq.subject, activity=seq.activity, joint_model=seq.joint_model,
                    frame_id=seq.frame_id, rate_hz=rate, source=seq.source, extra=dict(seq.extra))


def synthetic_set(pair: Pair, kind: str, n_subjects: int, seed: int, duration: float,
                  real: SequenceType[Sequence] = ()) -> List[Sequence]:
    """Synthetic sequences of ``pair.activity`` (noise and calibration ``kind``), at the
    real tracker's frame timing for UTKinect."""
    model = JOINT_MODEL[pair.dataset]
    out = []
    steps = None
    if pair.dataset == "utkinect" and real:
        steps = np.concatenate([np.round(np.diff(s.times) * 30.0) for s in real])
        steps = steps[steps > 0].astype(int)
    rng = np.random.default_rng(seed)
    for subject in draw_subjects(n_subjects, seed=seed):
        seq = synthesize_sequence(subject, pair.activity, seed, duration, model, ViewSampler(),
                                  noise=kind)
        if steps is not None:
            seq = resample_like(seq, steps, rng)
        out.append(seq)
    return out


# --- bone lengths ------------------------------------------------------------------------------
def bone_lengths(seqs: SequenceType[Sequence]) -> Dict[str, np.ndarray]:
    """Per bone name: (n_sequences, 2) per-sequence median length and within-sequence sd."""
    model = get_joint_model(seqs[0].joint_model)
    out = {}
    for a, b in model.bone_indices():
        name = f"{model.joint_names[a]}-{model.joint_names[b]}"
        rows = []
        for s in seqs:
            ok = s.valid[:, a] & s.valid[:, b]
            if ok.sum() < 3:
                continue
            length = np.linalg.norm(s.positions[ok, a] - s.positions[ok, b], axis=1)
            rows.append((np.median(length), length.std()))
        out[name] = np.asarray(rows)
    return out


# --- jitter spectra ------------------------------------------------------------------------------
JOINT_GROUPS = {"trunk": ("head", "neck", "torso", "left_shoulder", "right_shoulder",
                          "left_hip", "right_hip"),
                "elbows, knees": ("left_elbow", "right_elbow", "left_knee", "right_knee"),
                "hands, feet": ("left_hand", "right_hand", "left_foot", "right_foot")}


def spectra(seqs: SequenceType[Sequence], nperseg: int = 128) -> Tuple[np.ndarray, Dict]:
    """Welch ASD (m/sqrt(Hz)) of 15-joint sequences: frequencies and, per (frame, group),
    a (3, F) array (axes x depth, y lateral, z vertical), geometric mean over sequences and
    joints. frame is ``sensor`` (positions) or ``torso`` (relative to the torso)."""
    model = get_joint_model("openni15")
    per: Dict[Tuple[str, str], List[np.ndarray]] = {}
    freqs = None
    for s in seqs:
        run = longest_valid_run(s.valid)
        if run.stop - run.start < 64:
            continue
        pos = s.positions[run]
        rel = pos - pos[:, model.torso_index:model.torso_index + 1]
        for frame, data in (("sensor", pos), ("torso", rel)):
            f, p = welch(data, fs=s.rate_hz, nperseg=min(nperseg, len(data)), detrend="linear",
                         axis=0)
            freqs = f
            for group, names in JOINT_GROUPS.items():
                idx = [model.index(n) for n in names]
                asd = np.sqrt(np.maximum(p[:, idx, :], 1e-16))           # (F, j, 3)
                per.setdefault((frame, group), []).append(np.log(asd).mean(axis=1).T)
    return freqs, {k: np.exp(np.mean(v, axis=0)) for k, v in per.items()}


def longest_valid_run(valid: np.ndarray) -> slice:
    """The longest run of frames with every joint valid (tracking dropouts cut spectra)."""
    ok = np.r_[False, valid.all(axis=1), False]
    edges = np.flatnonzero(np.diff(ok.astype(int)))
    starts, stops = edges[::2], edges[1::2]
    if not len(starts):
        return slice(0, 0)
    i = int(np.argmax(stops - starts))
    return slice(int(starts[i]), int(stops[i]))


def band_values(freqs: np.ndarray, asd: np.ndarray) -> np.ndarray:
    """(3, n_bands) mean log-ASD in each band of :data:`BANDS_HZ`."""
    return np.stack([np.log(asd[:, (freqs >= lo) & (freqs < hi)]).mean(axis=1)
                     for lo, hi in BANDS_HZ], axis=1)


# --- features -------------------------------------------------------------------------------------
def features(seqs: SequenceType[Sequence], dataset: str, every: int = 1) -> List[np.ndarray]:
    """206 features per frame (15 joints; UTKinect mapped to 15 and t_w = 1 as in the thesis)."""
    from ..datasets import to_joints
    from ..features import FeatureExtractor
    out = []
    for s in seqs:
        s15 = to_joints(s, 15) if s.joint_model != "openni15" else s
        window = 1 if dataset == "utkinect" else 10
        fx = FeatureExtractor("openni15", window=window, rate_hz=s15.rate_hz)
        out.append(fx.transform_sequence(s15)[::every])
    return out


def feature_groups() -> Dict[str, slice]:
    from ..features import FeatureExtractor
    return FeatureExtractor("openni15").feature_groups()


def range_agreement(real: np.ndarray, synth: np.ndarray) -> Dict[str, np.ndarray]:
    """Per feature: the fraction of real frames inside the synthetic 1-99% range, and the
    shift of the synthetic median in units of the real inter-quartile range."""
    lo, hi = np.percentile(synth, [1, 99], axis=0)
    coverage = ((real >= lo) & (real <= hi)).mean(axis=0)
    q1, med, q3 = np.percentile(real, [25, 50, 75], axis=0)
    iqr = np.maximum(q3 - q1, 1e-9)
    shift = (np.median(synth, axis=0) - med) / iqr
    return {"coverage": coverage, "shift": shift,
            "real_range": np.percentile(real, [1, 99], axis=0),
            "synthetic_range": np.stack([lo, hi])}


# --- domain classifier ------------------------------------------------------------------------------
def domain_auc(real: SequenceType[np.ndarray], synth: SequenceType[np.ndarray],
               seed: int = 0, max_frames: int = 3000) -> float:
    """Out-of-fold ROC AUC of a classifier telling real (1) from synthetic (0) frames;
    folds leave whole sequences out, so a sequence's own frames never help to score it."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.metrics import roc_auc_score
    rng = np.random.default_rng(seed)

    def stack(parts, label, offset):
        x = np.vstack(parts)
        groups = np.concatenate([np.full(len(p), offset + i) for i, p in enumerate(parts)])
        if len(x) > max_frames:
            keep = np.sort(rng.choice(len(x), max_frames, replace=False))
            x, groups = x[keep], groups[keep]
        return x, np.full(len(x), label), groups
    xr, yr, gr = stack(real, 1, 0)
    xs, ys, gs = stack(synth, 0, 10_000)
    x, y, g = np.vstack([xr, xs]), np.concatenate([yr, ys]), np.concatenate([gr, gs])
    n_folds = int(min(5, len(set(gr)), len(set(gs))))
    if n_folds < 2:
        raise ValueError("the domain classifier needs at least two sequences of each domain")
    score = np.zeros(len(y))
    # real and synthetic groups are spread over the folds separately, so every fold has both
    fold_of = {}
    for groups in (sorted(set(gr)), sorted(set(gs))):
        for i, grp in enumerate(groups):
            fold_of[grp] = i % n_folds
    folds = np.array([fold_of[v] for v in g])
    for k in range(n_folds):
        test = folds == k
        clf = HistGradientBoostingClassifier(max_iter=150, learning_rate=0.1, max_leaf_nodes=15,
                                             class_weight="balanced", random_state=seed)
        clf.fit(x[~test], y[~test])
        score[test] = clf.predict_proba(x[test])[:, 1]
    return float(roc_auc_score(y, score))


# --- calibration ---------------------------------------------------------------------------------------
def _med(table, bone):
    return float(np.median(table[bone][:, 0]))


def fit_profiles(bones_by_model: Dict[str, Dict[str, np.ndarray]]) -> Dict[str, Dict[str, float]]:
    """Tracker profiles (fractions of H) from real median bone lengths, H = 1.70 m."""
    h = ASSUMED_MEAN_HEIGHT
    out = {}
    if "openni15" in bones_by_model:
        b = bones_by_model["openni15"]
        p = dict(WINTER_PROFILE)
        shoulder_half = 0.5 * (_med(b, "neck-left_shoulder") + _med(b, "neck-right_shoulder"))
        hip_dist = 0.5 * (_med(b, "torso-left_hip") + _med(b, "torso-right_hip"))
        neck_torso = _med(b, "neck-torso")
        arm = 0.5 * (_med(b, "left_elbow-left_hand") + _med(b, "right_elbow-right_hand"))
        winter_ratio = WINTER_PROFILE["forearm"] / (WINTER_PROFILE["forearm"] + WINTER_PROFILE["hand"])
        hip_half = p["hip_half_width"] * h
        if "hip_width" in b:
            hip_half = 0.5 * _med(b, "hip_width")
        torso_h = float(np.sqrt(max(hip_dist ** 2 - hip_half ** 2, 1e-4)))
        p.update({
            "head_height": _med(b, "head-neck") / h,
            "torso_height": torso_h / h,
            "neck_height": (torso_h + neck_torso) / h,
            "spine_height": 0.15 * (torso_h + neck_torso) / h,
            "shoulder_half_width": shoulder_half / h, "shoulder_drop": 0.0,
            "hip_half_width": hip_half / h, "hip_drop": 0.0,
            "upper_arm": 0.5 * (_med(b, "left_shoulder-left_elbow") + _med(b, "right_shoulder-right_elbow")) / h,
            "forearm": arm * winter_ratio / h, "hand": arm * (1 - winter_ratio) / h,
            "thigh": 0.5 * (_med(b, "left_hip-left_knee") + _med(b, "right_hip-right_knee")) / h,
            "shank": 0.5 * (_med(b, "left_knee-left_foot") + _med(b, "right_knee-right_foot")) / h,
        })
        out["openni15"] = p
    if "kinect20" in bones_by_model:
        b = bones_by_model["kinect20"]
        p = dict(WINTER_PROFILE)

        def both(a, c):
            return 0.5 * (_med(b, a.format("left", "left")) + _med(b, c.format("right", "right")))
        spine = _med(b, "hip_center-spine")
        neck = spine + _med(b, "spine-shoulder_center")
        hip_half = 0.5 * _med(b, "hip_width") if "hip_width" in b else p["hip_half_width"] * h
        hip_link = both("hip_center-{}_hip", "hip_center-{}_hip")
        shoulder_half = 0.5 * _med(b, "shoulder_width") if "shoulder_width" in b else p["shoulder_half_width"] * h
        shoulder_link = both("shoulder_center-{}_shoulder", "shoulder_center-{}_shoulder")
        foot = both("{}_ankle-{}_foot", "{}_ankle-{}_foot")
        p.update({
            "spine_height": spine / h, "neck_height": neck / h,
            "torso_height": 0.5 * neck / h,
            "head_height": _med(b, "shoulder_center-head") / h,
            "hip_half_width": hip_half / h,
            "hip_drop": float(np.sqrt(max(hip_link ** 2 - hip_half ** 2, 0.0))) / h,
            "shoulder_half_width": shoulder_half / h,
            "shoulder_drop": float(np.sqrt(max(shoulder_link ** 2 - shoulder_half ** 2, 0.0))) / h,
            "upper_arm": both("{}_shoulder-{}_elbow", "{}_shoulder-{}_elbow") / h,
            "forearm": both("{}_elbow-{}_wrist", "{}_elbow-{}_wrist") / h,
            "hand": both("{}_wrist-{}_hand", "{}_wrist-{}_hand") / h,
            "thigh": both("{}_hip-{}_knee", "{}_hip-{}_knee") / h,
            "shank": both("{}_knee-{}_ankle", "{}_knee-{}_ankle") / h,
        })
        ratio = WINTER_PROFILE["foot_drop"] / WINTER_PROFILE["foot_length"]
        p["foot_length"] = foot / np.sqrt(1 + ratio ** 2) / h
        p["foot_drop"] = p["foot_length"] * ratio
        out["kinect20"] = p
    for model, p in out.items():
        bad = [k for k in LENGTH_KEYS if not np.isfinite(p[k]) or p[k] < 0]
        if bad:
            raise ValueError(f"fitted {model} profile has bad lengths {bad}")
    return out


def width_bones(seqs: SequenceType[Sequence]) -> Dict[str, np.ndarray]:
    """Hip and shoulder widths (left-right joint distances), same layout as bone_lengths."""
    model = get_joint_model(seqs[0].joint_model)
    out = {}
    for name, (a, b) in {"hip_width": ("left_hip", "right_hip"),
                         "shoulder_width": ("left_shoulder", "right_shoulder")}.items():
        ia, ib = model.index(a), model.index(b)
        rows = []
        for s in seqs:
            ok = s.valid[:, ia] & s.valid[:, ib]
            if ok.sum() >= 3:
                length = np.linalg.norm(s.positions[ok, ia] - s.positions[ok, ib], axis=1)
                rows.append((np.median(length), length.std()))
        out[name] = np.asarray(rows)
    return out


# Noise and sway parameters fitted (log space), with their prior values and bounds.
FIT_PARAMETERS = (
    # name, where, lower, upper
    ("white_depth_b", "sensor", 1e-5, 0.02),
    ("white_lateral_b", "sensor", 1e-5, 0.02),
    ("corr_depth_b", "sensor", 1e-5, 0.02),
    ("corr_lateral_b", "sensor", 1e-5, 0.02),
    ("corr_tau_s", "sensor", 0.03, 3.0),
    ("common_depth_b", "sensor", 1e-5, 0.02),
    ("common_lateral_b", "sensor", 1e-5, 0.02),
    ("common_tau_s", "sensor", 0.03, 3.0),
    ("extremity_scale", "sensor", 0.5, 4.0),
    ("ap_deg", "sway", 0.01, 3.0),
    ("ml_deg", "sway", 0.01, 3.0),
    ("tau_s", "sway", 0.1, 10.0),
    ("micro_deg", "sway", 0.01, 10.0),
    ("micro_tau_s", "sway", 0.1, 10.0),
)
FIT_START = {"corr_depth_b": 5e-4, "corr_lateral_b": 5e-4, "common_depth_b": 5e-4,
             "common_lateral_b": 5e-4, "micro_deg": 0.5}


@dataclass
class StillSetup:
    """Simulated counterparts of the real 'still' recordings: same distances and facing
    (``facings``: the person's yaw minus pi, 0 = facing the sensor)."""

    distances: List[float]
    facings: List[float]
    seconds: float = 30.0
    seed: int = 2024
    subjects: List = field(default_factory=list)


def still_setup(real_still: SequenceType[Sequence], per_sequence: int = 1, seed: int = 2024) -> StillSetup:
    """Distances (torso depth) and facing angles (from the shoulder line) of real 'still'."""
    model = get_joint_model("openni15")
    ls, rs, t = model.index("left_shoulder"), model.index("right_shoulder"), model.torso_index
    distances, facings = [], []
    for s in real_still:
        distances += [float(np.median(s.positions[:, t, 0]))] * per_sequence
        d = np.median(s.positions[:, ls] - s.positions[:, rs], axis=0)
        # the left shoulder lies to the person's left, (-sin yaw, cos yaw); facing the
        # sensor is yaw = pi, stored as the offset from it
        facings += [float(np.arctan2(-d[0], d[1]) - np.pi)] * per_sequence
    setup = StillSetup(distances, facings, seed=seed)
    setup.subjects = draw_subjects(len(distances), seed=seed)
    return setup


def simulate_still(setup: StillSetup, sensor: SensorModel, sway: SwayParams,
                   profile: Dict[str, float]) -> List[Sequence]:
    """Standing-still sequences under ``setup`` (fixed seeds: common random numbers)."""
    out = []
    for i, subject in enumerate(setup.subjects):
        rng, sensor_rng = streams(setup.seed, subject, "calibration still", i)
        pose = SensorPose(0.0, 0.0, 1.0, 0.0, 0.0)
        x = setup.distances[i]
        b = make_builder(subject, "openni15", rng, "prior", (x, 0.0), np.pi + setup.facings[i])
        b.body = subject.body(profile)
        b.solver.body = b.body
        b.solver._radii = b.body.radii()
        b.sway = sway
        b.pose = acts.base_stance(b)
        acts.generate(b, thesis.STANDING_STILL, setup.seconds)
        motion = b.finish({"activity": thesis.STANDING_STILL})
        out.append(motion_to_sequence(motion, pose, sensor, sensor_rng, subject))
    return out


def spectral_targets(seqs: SequenceType[Sequence]) -> np.ndarray:
    """Band log-ASDs of (frame, group, axis, band) flattened: what the fit matches."""
    freqs, asd = spectra(seqs)
    return np.concatenate([band_values(freqs, asd[key]).ravel() for key in sorted(asd)])


def fit_noise_and_sway(real_still: SequenceType[Sequence], profile: Dict[str, float],
                       start_sensor: SensorModel, start_sway: SwayParams,
                       max_evaluations: int = 300, progress: Callable = None) -> Dict:
    """Least-squares fit of :data:`FIT_PARAMETERS` to the spectra of real 'still'."""
    from scipy.optimize import minimize
    target = spectral_targets(real_still)
    setup = still_setup(real_still)
    names = [p[0] for p in FIT_PARAMETERS]
    lower = np.log([p[2] for p in FIT_PARAMETERS])
    upper = np.log([p[3] for p in FIT_PARAMETERS])

    def values_of(theta):
        v = dict(zip(names, np.exp(np.clip(theta, lower, upper))))
        sensor = start_sensor.with_(**{k: v[k] for k, w, *_ in FIT_PARAMETERS if w == "sensor"})
        sway = SwayParams(**{k: v[k] for k, w, *_ in FIT_PARAMETERS if w == "sway"})
        return sensor, sway

    history = []

    def loss(theta):
        sensor, sway = values_of(theta)
        sim = simulate_still(setup, sensor, sway, profile)
        err = float(np.mean((spectral_targets(sim) - target) ** 2))
        history.append(err)
        if progress:
            progress(len(history), err)
        return err

    start = []
    for name, where, lo, hi in FIT_PARAMETERS:
        value = FIT_START.get(name, getattr(start_sensor if where == "sensor" else start_sway, name))
        start.append(np.log(np.clip(value, lo, hi)))
    start = np.asarray(start)
    initial = loss(start)
    result = minimize(loss, start, method="Nelder-Mead",
                      options={"maxfev": max_evaluations, "xatol": 0.02, "fatol": 1e-4,
                               "initial_simplex": np.vstack([start] + [start + 0.7 * np.eye(len(start))[i]
                                                                       for i in range(len(start))])})
    sensor, sway = values_of(result.x)
    return {"sensor": {k: float(getattr(sensor, k)) for k, w, *_ in FIT_PARAMETERS if w == "sensor"},
            "sway": {k: float(getattr(sway, k)) for k, w, *_ in FIT_PARAMETERS if w == "sway"},
            "loss_start": initial, "loss_end": float(result.fun), "evaluations": int(result.nfev),
            "distances_m": setup.distances}


def bone_noise(seqs: SequenceType[Sequence]) -> float:
    """Median over bones of the median within-sequence sd of bone length (m)."""
    table = bone_lengths(seqs)
    return float(np.median([np.median(rows[:, 1]) for rows in table.values() if len(rows)]))


def fit_noise_scale(real: SequenceType[Sequence], pairs: SequenceType[Pair], n_subjects: int = 4, seed: int = 5, iterations: int = 3,
                    calibration: Dict = None) -> float:
    """Scale of the (NiTE-fitted) noise for the Kinect SDK: matches the within-sequence
    bone-length spread of the real UTKinect sequences (a rigid synthetic body's bones vary
    only by tracker noise)."""
    from .calibration import sensor_model
    target = bone_noise(real)
    scale = 1.0
    for _ in range(iterations):
        sims = []
        for i, pair in enumerate(pairs):
            model = sensor_model("calibrated", calibration, "kinect20").scaled(scale)
            for subject in draw_subjects(n_subjects, seed=seed + i):
                seq = synthesize_sequence(subject, pair.activity, seed, 6.0, "kinect20",
                                          ViewSampler(), noise="calibrated", model=model)
                sims.append(seq)
        scale *= target / max(bone_noise(sims), 1e-6)
        scale = float(np.clip(scale, 0.2, 20.0))
    return scale


__all__ = ["PAIRS", "Pair", "load_real", "synthetic_set", "bone_lengths", "width_bones",
           "spectra", "band_values", "features", "feature_groups", "range_agreement",
           "domain_auc", "fit_profiles", "fit_noise_and_sway", "still_setup",
           "simulate_still"]
