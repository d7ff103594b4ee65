"""Skeleton features (thesis eq. 3.4-3.7): counts, hand-checked values, invariances,
degenerate cases and streaming == batch bit for bit."""
import numpy as np
import pytest
from scipy.signal import correlate2d
from scipy.spatial.transform import Rotation

from assisted_living.features import (UNDEFINED_ANGLE, FeatureExtractor,
                                      StreamingFeatureExtractor)
from assisted_living.skeleton import KINECT20, OPENNI15

from conftest import require_dataset

# A plausible standing OpenNI skeleton (sensor frame: x forward, y left, z up), metres.
STANDING = {
    "head": (2.0, 0.0, 1.70), "neck": (2.0, 0.0, 1.50), "torso": (2.0, 0.0, 1.20),
    "left_shoulder": (2.0, 0.18, 1.45), "left_elbow": (2.0, 0.22, 1.18),
    "left_hand": (2.0, 0.24, 0.92), "right_shoulder": (2.0, -0.18, 1.45),
    "right_elbow": (2.0, -0.22, 1.18), "right_hand": (2.0, -0.24, 0.92),
    "left_hip": (2.0, 0.10, 0.95), "left_knee": (2.0, 0.11, 0.52),
    "left_foot": (2.0, 0.12, 0.08), "right_hip": (2.0, -0.10, 0.95),
    "right_knee": (2.0, -0.11, 0.52), "right_foot": (2.0, -0.12, 0.08),
}


def standing(model=OPENNI15):
    return np.array([STANDING[j] for j in model.joint_names], dtype=float)


def random_motion(n_frames, n_joints, seed):
    rng = np.random.default_rng(seed)
    base = rng.normal(scale=0.4, size=(n_joints, 3)) + np.array([2.5, 0.0, 1.0])
    steps = rng.normal(scale=0.02, size=(n_frames, n_joints, 3))
    return base + np.cumsum(steps, axis=0)


def ones(n_frames, n_joints):
    return np.ones((n_frames, n_joints), dtype=bool)


def group(extractor, features, name):
    return features[..., extractor.feature_groups()[name]]


# ---------------------------------------------------------------------------- counts
def test_feature_counts_match_the_thesis():
    f15 = FeatureExtractor("openni15")
    f20 = FeatureExtractor("kinect20")
    assert f15.n_features == 206
    assert f20.n_features == 322
    sizes15 = {k: s.stop - s.start for k, s in f15.feature_groups().items()}
    assert sizes15 == {"logcov": 120, "speed_torso": 14, "speed_sensor": 15, "velocity": 45,
                       "angle": 6, "angle_change": 6}
    sizes20 = {k: s.stop - s.start for k, s in f20.feature_groups().items()}
    assert sizes20 == {"logcov": 210, "speed_torso": 20, "speed_sensor": 20, "velocity": 60,
                       "angle": 6, "angle_change": 6}
    for f in (f15, f20):
        names = f.feature_names()
        assert len(names) == len(set(names)) == f.n_features
        out = f.transform(random_motion(12, f.model.n_joints, 0), ones(12, f.model.n_joints))
        assert out.shape == (12, f.n_features)


def test_extended_set_adds_energies_posture_and_a_long_window():
    for model, expected in (("openni15", 206 + 3 + 45 + 80), ("kinect20", 322 + 3 + 60 + 106)):
        f = FeatureExtractor(model, feature_set="extended")
        assert f.n_features == expected
        assert f.feature_names()[:FeatureExtractor(model).n_features] == \
            FeatureExtractor(model).feature_names()
        assert f.long_window_frames == 40 and f.params()["long_window"] is None


def test_long_window_speed_and_angle_change():
    v = np.array([0.0, 0.0, -0.5])
    frames = standing()[None] + (np.arange(12) / 30.0)[:, None, None] * v
    frames[6] += np.array([0.3, 0.0, 0.0])                          # one displaced frame
    f = FeatureExtractor("openni15", window=1, feature_set="extended", long_window=4)
    out = f.transform(frames, ones(12, 15))
    short = group(f, out, "speed_sensor")[:, 0]
    long = group(f, out, "speed_sensor_long")[:, 0]
    np.testing.assert_allclose(long[[2, 4, 5, 11]], 0.5, rtol=1e-9)   # frames 2 and 4: lag < 4
    assert short[6] > 5.0 and long[10] == pytest.approx(
        np.linalg.norm(frames[10, 0] - frames[6, 0]) / (4 / 30.0))
    np.testing.assert_allclose(group(f, out, "angle_change_long"), 0.0, atol=1e-12)
    with pytest.raises(ValueError):
        FeatureExtractor(feature_set="extended", long_window=0)


def test_bad_parameters_raise():
    with pytest.raises(ValueError):
        FeatureExtractor(window=0)
    with pytest.raises(ValueError):
        FeatureExtractor(rate_hz=0)
    with pytest.raises(ValueError):
        FeatureExtractor(feature_set="nope")
    with pytest.raises(ValueError):
        FeatureExtractor(joint_model="kinect99")
    with pytest.raises(ValueError):
        FeatureExtractor().transform(np.zeros((3, 14, 3)), np.ones((3, 14), bool))
    with pytest.raises(ValueError):
        FeatureExtractor().transform(np.zeros((3, 15, 3)), np.ones((3, 15), bool),
                                     times=np.array([0.0, np.nan, 1.0]))


# ----------------------------------------------------------------- log-covariance
def reference_log_covariance(frame, model, floor=1e-6):
    """Eq. 3.4-3.5 written the slow, obvious way."""
    rel = frame - frame[model.torso_index]
    n = model.n_joints
    dist = np.linalg.norm(rel[:, None] - rel[None], axis=-1)
    m = dist[~np.eye(n, dtype=bool)].reshape(n, n - 1).T          # column j without D[j, j]
    assert m.shape == (n - 1, n)
    cov = np.cov(m, rowvar=False)                                 # J x J, columns as variables
    lam, vec = np.linalg.eigh(cov)
    logm = vec @ np.diag(np.log(np.maximum(lam, floor))) @ vec.T
    return logm[np.triu_indices(n)], lam


@pytest.mark.parametrize("model", [OPENNI15, KINECT20])
def test_log_covariance_equals_the_direct_formula(model):
    frames = random_motion(4, model.n_joints, 1)
    f = FeatureExtractor(model.name)
    out = group(f, f.transform(frames, ones(4, model.n_joints)), "logcov")
    for t in range(4):
        expected, lam = reference_log_covariance(frames[t], model)
        np.testing.assert_allclose(out[t], expected, rtol=1e-9, atol=1e-9)
        # J-1 observations: at least two eigenvalues are (numerically) zero -> the floor.
        assert np.sum(lam < 1e-12) >= 2


def test_log_covariance_floor_is_used_and_documented_value():
    f = FeatureExtractor("openni15", eig_floor=1e-6)
    collapsed = np.repeat(standing()[None], 3, axis=0) * 0.0     # every joint at the origin
    out = group(f, f.transform(collapsed, ones(3, 15)), "logcov")
    # cov = 0: every eigenvalue floored, logm = log(floor) * I.
    expected = np.where(np.triu_indices(15)[0] == np.triu_indices(15)[1], np.log(1e-6), 0.0)
    np.testing.assert_allclose(out[0], expected, atol=1e-9)


# ------------------------------------------------------------------------- angles
def elbow_skeleton(angle):
    """Standing skeleton whose left elbow angle (hand-elbow-shoulder) is ``angle``."""
    frame = standing()
    shoulder = frame[OPENNI15.index("left_shoulder")]
    elbow = shoulder + np.array([0.0, 0.0, -0.28])                 # upper arm straight down
    forearm = 0.26 * np.array([np.sin(angle), 0.0, np.cos(angle)])  # from the elbow
    frame[OPENNI15.index("left_elbow")] = elbow
    frame[OPENNI15.index("left_hand")] = elbow + forearm
    return frame


@pytest.mark.parametrize("angle", [np.pi / 2, np.pi / 3, np.pi])
def test_elbow_angle_hand_checked(angle):
    f = FeatureExtractor("openni15")
    out = group(f, f.transform(elbow_skeleton(angle)[None], ones(1, 15)), "angle")
    assert f.feature_names()[f.feature_groups()["angle"].start] == "angle:left_elbow"
    assert out[0, 0] == pytest.approx(angle, abs=1e-12)


def test_angles_equal_the_law_of_cosines_of_eq_3_7():
    frames = random_motion(20, 15, 2)
    f = FeatureExtractor("openni15")
    out = group(f, f.transform(frames, ones(20, 15)), "angle")
    for k, (a, v, b) in enumerate(OPENNI15.angle_indices()):
        d12 = np.linalg.norm(frames[:, a] - frames[:, v], axis=1)
        d23 = np.linalg.norm(frames[:, v] - frames[:, b], axis=1)
        d13 = np.linalg.norm(frames[:, a] - frames[:, b], axis=1)
        theta = np.arccos((d12 ** 2 + d23 ** 2 - d13 ** 2) / (2 * d12 * d23))
        np.testing.assert_allclose(out[:, k], theta, atol=1e-7)


def test_zero_length_bone_gives_the_undefined_angle():
    frame = standing()
    frame[OPENNI15.index("left_hand")] = frame[OPENNI15.index("left_elbow")]
    f = FeatureExtractor("openni15")
    out = f.transform(np.stack([frame, frame]), ones(2, 15))
    assert np.isfinite(out).all()
    assert group(f, out, "angle")[0, 0] == UNDEFINED_ANGLE
    assert group(f, out, "angle")[0, 1] != UNDEFINED_ANGLE


def test_angle_change_over_the_window():
    f = FeatureExtractor("openni15", window=2)
    frames = np.stack([elbow_skeleton(a) for a in (np.pi, np.pi / 2, np.pi / 3, np.pi / 4)])
    change = group(f, f.transform(frames, ones(4, 15)), "angle_change")[:, 0]
    np.testing.assert_allclose(change, [0.0, np.pi / 2 - np.pi, np.pi / 3 - np.pi,
                                        np.pi / 4 - np.pi / 2], atol=1e-12)


# ------------------------------------------------------------------------- speeds
@pytest.mark.parametrize("use_times", [False, True])
def test_translating_skeleton_has_speed_v(use_times):
    v = np.array([0.6, -0.8, 0.0])                                 # |v| = 1.0 m/s
    rate = 30.0
    t = np.arange(25) / rate
    frames = standing()[None] + t[:, None, None] * v
    f = FeatureExtractor("openni15", window=10, rate_hz=rate)
    out = f.transform(frames, ones(25, 15), times=t if use_times else None)
    speeds = group(f, out, "speed_sensor")
    np.testing.assert_allclose(speeds[1:], 1.0, rtol=1e-9)         # every joint, from t = 1 on
    np.testing.assert_allclose(group(f, out, "velocity")[1:].reshape(24, 15, 3),
                               np.broadcast_to(v, (24, 15, 3)), atol=1e-9)
    np.testing.assert_allclose(group(f, out, "speed_torso"), 0.0, atol=1e-9)
    assert np.all(out[0, f.feature_groups()["speed_sensor"]] == 0.0)   # first frame


def test_speed_uses_time_stamps_when_given():
    """UTKinect rows are irregular: the elapsed time, not the nominal rate, divides."""
    times = np.array([0.0, 0.1, 0.3, 0.4])
    frames = standing()[None] + times[:, None, None] * np.array([2.0, 0.0, 0.0])
    f = FeatureExtractor("openni15", window=1, rate_hz=30.0)
    speeds = group(f, f.transform(frames, ones(4, 15), times=times), "speed_sensor")
    np.testing.assert_allclose(speeds[1:], 2.0, rtol=1e-9)
    # A repeated or backwards stamp falls back to the nominal 1/rate_hz, never inf.
    times_bad = np.array([0.0, 0.1, 0.1, 0.05])
    out = f.transform(frames, ones(4, 15), times=times_bad)
    assert np.isfinite(out).all()
    np.testing.assert_allclose(group(f, out, "speed_sensor")[2],
                               np.linalg.norm(frames[2, 0] - frames[1, 0]) * 30.0)


def test_first_window_frames_use_the_oldest_frame():
    v = np.array([0.0, 0.5, 0.0])
    frames = standing()[None] + (np.arange(5) / 30.0)[:, None, None] * v
    frames[3] += np.array([0.0, 0.0, 0.3])                         # a jump at frame 3 only
    f = FeatureExtractor("openni15", window=10)
    speeds = group(f, f.transform(frames, ones(5, 15)), "speed_sensor")[:, 0]
    # Frame 3's reference is frame 0 (t < t_w): displacement / (3 / 30 s).
    expected = np.linalg.norm(frames[3, 0] - frames[0, 0]) / (3 / 30.0)
    assert speeds[3] == pytest.approx(expected, rel=1e-12)
    assert speeds[0] == 0.0


def test_rigid_motion_invariance():
    frames = random_motion(30, 15, 3)
    f = FeatureExtractor("openni15", window=5)
    rot = Rotation.from_euler("zyx", [40, 25, -70], degrees=True).as_matrix()
    moved = frames @ rot.T + np.array([1.0, -2.0, 0.5])
    a = f.transform(frames, ones(30, 15))
    b = f.transform(moved, ones(30, 15))
    for name in ("logcov", "speed_torso", "speed_sensor", "angle", "angle_change"):
        np.testing.assert_allclose(group(f, b, name), group(f, a, name), atol=1e-7,
                                   err_msg=name)
    # Per-axis sensor velocities rotate with the skeleton (they are not invariant).
    va = group(f, a, "velocity").reshape(30, 15, 3)
    vb = group(f, b, "velocity").reshape(30, 15, 3)
    np.testing.assert_allclose(vb, va @ rot.T, atol=1e-9)
    assert not np.allclose(vb, va, atol=1e-3)


def test_walking_body_changes_only_sensor_frame_motion():
    """A translation that grows over time (walking) leaves torso-frame features alone."""
    frames = random_motion(20, 15, 4)
    drift = (np.arange(20) / 30.0)[:, None, None] * np.array([0.0, 1.2, 0.0])
    f = FeatureExtractor("openni15", window=10)
    a = f.transform(frames, ones(20, 15))
    b = f.transform(frames + drift, ones(20, 15))
    for name in ("logcov", "speed_torso", "angle", "angle_change"):
        np.testing.assert_allclose(group(f, b, name), group(f, a, name), atol=1e-7)
    assert not np.allclose(group(f, b, "speed_sensor"), group(f, a, "speed_sensor"))


# ----------------------------------------------------------- validity, never NaN
def test_invalid_joint_moves_with_the_body():
    v = np.array([1.0, 0.0, 0.0])
    frames = standing()[None] + (np.arange(12) / 30.0)[:, None, None] * v
    valid = ones(12, 15)
    hand = OPENNI15.index("left_hand")
    valid[5:, hand] = False
    frames[5:, hand] = 0.0                                         # as loaders store them
    f = FeatureExtractor("openni15", window=3)
    out = f.transform(frames, valid)
    names = f.feature_names()
    sensor = out[:, names.index("speed_sensor:left_hand")]
    torso = out[:, names.index("speed_torso:left_hand")]
    np.testing.assert_allclose(sensor[1:], 1.0, rtol=1e-9)        # carried with the torso
    np.testing.assert_allclose(torso, 0.0, atol=1e-9)


def test_degenerate_inputs_are_finite():
    f = FeatureExtractor("openni15", feature_set="extended")
    cases = {
        "all invalid": (np.zeros((6, 15, 3)), np.zeros((6, 15), bool)),
        "all zero": (np.zeros((6, 15, 3)), ones(6, 15)),
        "nan marked valid": (np.full((6, 15, 3), np.nan), ones(6, 15)),
        "torso never valid": (random_motion(6, 15, 5), ones(6, 15) & (np.arange(15) != 2)),
        "single frame": (random_motion(1, 15, 6), ones(1, 15)),
        "huge": (random_motion(6, 15, 7) * 1e6, ones(6, 15)),
    }
    for name, (pos, valid) in cases.items():
        out = f.transform(pos, valid)
        assert out.shape == (len(pos), f.n_features), name
        assert np.isfinite(out).all(), name
    assert f.transform(np.zeros((0, 15, 3)), np.zeros((0, 15), bool)).shape == (0, f.n_features)


def test_torso_missing_at_start_uses_mean_of_valid_joints():
    frame = standing()
    pos = np.stack([frame, frame])
    valid = ones(2, 15)
    valid[0, OPENNI15.torso_index] = False
    pos[0, OPENNI15.torso_index] = 0.0
    f = FeatureExtractor("openni15", window=1)
    out = f.transform(pos, valid)
    assert np.isfinite(out).all()
    # Frame 0's origin is the mean of its 14 valid joints; frame 1's is the real torso, so
    # every joint's torso-relative position jumps by |mean - torso| between the frames.
    others = np.arange(15) != OPENNI15.torso_index
    jump = np.linalg.norm(frame[others].mean(axis=0) - frame[OPENNI15.torso_index])
    np.testing.assert_allclose(group(f, out, "speed_torso")[1], jump * 30.0, rtol=1e-9)


# --------------------------------------------------------------- extended set
def test_extended_energies_hand_checked():
    f = FeatureExtractor("openni15", window=1, rate_hz=10.0, feature_set="extended")
    frames = random_motion(3, 15, 8)
    out = f.transform(frames, ones(3, 15))
    names = f.feature_names()
    delta = np.abs(frames[2] - frames[1])
    autocorr = correlate2d(delta, delta, mode="full")
    assert autocorr.shape == (29, 5)
    assert out[2, names.index("energy:autocorrelation")] == pytest.approx(
        np.sum(autocorr ** 2), rel=1e-9)
    upper = [OPENNI15.index(j) for j in ("head", "left_shoulder", "right_shoulder",
                                         "left_elbow", "right_elbow", "left_hand", "right_hand")]
    vel = (frames[2, upper] - frames[1, upper]) * 10.0
    assert out[2, names.index("energy:upper_velocity")] == pytest.approx(np.sum(vel ** 2))
    rel = frames[2] - frames[2, OPENNI15.torso_index]
    expected_log = np.sum(np.log(np.maximum(rel ** 2, 1e-6)))
    assert out[2, names.index("energy:log_pose")] == pytest.approx(expected_log)


# ------------------------------------------------------------------ streaming
def stream(extractor, positions, valid, times=None):
    extractor.reset()
    rows = []
    for t in range(len(positions)):
        rows.append(extractor.push(positions[t], valid[t],
                                   None if times is None else times[t]))
    return np.array(rows)


@pytest.mark.parametrize("model", ["openni15", "kinect20"])
@pytest.mark.parametrize("feature_set", ["thesis", "extended"])
@pytest.mark.parametrize("window", [1, 10])
def test_streaming_is_bit_identical_to_batch(model, feature_set, window):
    n = 15 if model == "openni15" else 20
    rng = np.random.default_rng(window)
    pos = random_motion(37, n, 9)
    valid = rng.random((37, n)) > 0.15
    valid[:4, 2 if model == "openni15" else 1] = False             # torso missing early
    pos[~valid] = 0.0
    times = np.cumsum(rng.uniform(0.02, 0.2, size=37))
    times[20] = times[19]                                          # a repeated stamp
    batch = FeatureExtractor(model, window, 30.0, feature_set)
    streaming = StreamingFeatureExtractor(model, window, 30.0, feature_set)
    for t in (None, times):
        expected = batch.transform(pos, valid, t)
        got = stream(streaming, pos, valid, t)
        assert np.array_equal(expected, got)
    assert streaming.frame_count == 37


def test_streaming_reset_and_time_mode():
    s = StreamingFeatureExtractor("openni15")
    frame = standing()
    s.push(frame, np.ones(15, bool))
    with pytest.raises(ValueError):
        s.push(frame, np.ones(15, bool), timestamp=1.0)
    s.reset()
    first = s.push(frame, np.ones(15, bool), timestamp=1.0)
    assert np.array_equal(first, FeatureExtractor("openni15").transform(
        frame[None], np.ones((1, 15), bool), times=np.array([1.0]))[0])
    with pytest.raises(ValueError):
        s.push(frame[:14], np.ones(14, bool), timestamp=2.0)


def test_real_utkinect_recording_streams_identically():
    require_dataset("utkinect")
    from assisted_living.datasets import load_utkinect
    seqs = load_utkinect(recordings=["s01_e01"])[:4]
    batch = FeatureExtractor("kinect20", window=1)
    streaming = StreamingFeatureExtractor("kinect20", window=1)
    for seq in seqs:
        expected = batch.transform_sequence(seq)
        assert expected.shape == (len(seq), 322)
        assert np.isfinite(expected).all()
        assert np.array_equal(expected, stream(streaming, seq.positions, seq.valid, seq.times))


def test_extended_energies_are_the_roman2015_energies():
    """The extended set's three energies and the companion paper's set compute eq. 5-7
    alike (the extended set's log-energy is the torso-relative variant); only their
    summation orders differ."""
    frames = random_motion(30, 20, 12)
    for window in (1, 10):
        ext = FeatureExtractor("kinect20", window, feature_set="extended")
        paper = FeatureExtractor("kinect20", window, feature_set="roman2015",
                                 log_energy_frame="torso")
        a = ext.transform(frames, ones(30, 20))
        b = paper.transform(frames, ones(30, 20))
        for name in ("energy:upper_velocity", "energy:log_pose", "energy:autocorrelation"):
            np.testing.assert_allclose(a[:, ext.feature_names().index(name)],
                                       b[:, paper.feature_names().index(name)], rtol=1e-12,
                                       err_msg=name)
