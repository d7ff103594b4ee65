"""The companion paper's feature set ``roman2015`` (thesis appendix A, section IV, eq. 5-7):
its count, hand-checked values, the derivative and the accumulation, streaming == batch bit
for bit, the restart of the accumulation where the online stream restarts, and the model
round trip of its parameters."""
import numpy as np
import pytest
from scipy.signal import convolve2d, correlate2d

from assisted_living.features import FEATURE_SETS, FeatureExtractor, StreamingFeatureExtractor
from assisted_living.skeleton import KINECT20, OPENNI15, get_joint_model

from conftest import require_dataset
from test_features import ones, random_motion, standing, stream

MODELS = ("openni15", "kinect20")


def roman(joint_model="openni15", window=10, **params):
    return FeatureExtractor(joint_model, window=window, rate_hz=30.0, feature_set="roman2015",
                            **params)


def column(extractor, features, name):
    return features[..., extractor.feature_names().index(name)]


def kinect_standing():
    """A standing 20-joint skeleton: OpenNI's pose plus the SDK's extra joints."""
    base = standing()
    o = {name: base[i] for i, name in enumerate(OPENNI15.joint_names)}
    extra = {"hip_center": (o["left_hip"] + o["right_hip"]) / 2 + [0.0, 0.0, 0.05],
             "spine": o["torso"], "shoulder_center": o["neck"],
             "left_wrist": o["left_hand"] + [0.0, 0.0, 0.04],
             "right_wrist": o["right_hand"] + [0.0, 0.0, 0.04],
             "left_ankle": o["left_foot"] + [0.0, 0.0, 0.05],
             "right_ankle": o["right_foot"] + [0.0, 0.0, 0.05],
             "left_foot": o["left_foot"] + [-0.1, 0.0, 0.0],
             "right_foot": o["right_foot"] + [-0.1, 0.0, 0.0]}
    return np.array([extra.get(j, o.get(j)) for j in KINECT20.joint_names], dtype=float)


# ----------------------------------------------------------------------------- count
@pytest.mark.parametrize("model", MODELS)
def test_the_papers_51_features(model):
    assert "roman2015" in FEATURE_SETS
    f = roman(model)
    assert f.n_features == 51
    sizes = {k: s.stop - s.start for k, s in f.feature_groups().items()}
    # 3 energies + 7 distances + 1 hand change + 6 angles = 17; + 34 derivatives/sums = 51.
    assert sizes == {"energy": 3, "distance": 7, "hand_change": 1, "angle": 6,
                     "derivative": 17, "accumulated": 17}
    names = f.feature_names()
    assert len(set(names)) == 51
    assert names[17:34] == [f"derivative:{n}" for n in names[:17]]
    assert names[34:] == [f"accumulated:{n}" for n in names[:17]]
    out = f.transform(random_motion(25, f.model.n_joints, 1), ones(25, f.model.n_joints))
    assert out.shape == (25, 51) and np.isfinite(out).all()


# --------------------------------------------------------------- eq. 5-7, by hand
@pytest.mark.parametrize("model", MODELS)
def test_energies_hand_checked(model):
    jm = get_joint_model(model)
    n = jm.n_joints
    frames = random_motion(14, n, 2)
    times = np.cumsum(np.full(14, 0.05))
    f = roman(model, window=3)
    out = f.transform(frames, ones(14, n), times)
    t = 9
    upper = [jm.index(j) for j in ("head", "left_shoulder", "right_shoulder", "left_elbow",
                                   "right_elbow", "left_hand", "right_hand")]
    velocity = (frames[t, upper] - frames[t - 3, upper]) / (times[t] - times[t - 3])
    assert column(f, out, "energy:upper_velocity")[t] == pytest.approx(np.sum(velocity ** 2),
                                                                       rel=1e-12)
    assert column(f, out, "energy:log_pose")[t] == pytest.approx(
        np.sum(np.log(np.maximum(frames[t] ** 2, 1e-6))), rel=1e-12)       # sensor frame
    delta = np.abs(frames[t] - frames[t - 1])
    autocorr = correlate2d(delta, delta, mode="full")
    assert autocorr.shape == (2 * n - 1, 5)                                 # 39 x 5 for 20
    assert column(f, out, "energy:autocorrelation")[t] == pytest.approx(np.sum(autocorr ** 2),
                                                                        rel=1e-9)
    # The paper's "self-convolution" (flipped kernel) has the same energy.
    assert np.sum(convolve2d(delta, delta, mode="full") ** 2) == pytest.approx(
        np.sum(autocorr ** 2), rel=1e-9)
    torso = roman(model, window=3, log_energy_frame="torso").transform(frames, ones(14, n), times)
    rel = frames[t] - frames[t, jm.torso_index]
    assert column(f, torso, "energy:log_pose")[t] == pytest.approx(
        np.sum(np.log(np.maximum(rel ** 2, 1e-6))), rel=1e-12)
    # First frame: no motion yet.
    for name in ("energy:upper_velocity", "energy:autocorrelation", "hand_change:larger"):
        assert column(f, out, name)[0] == 0.0


@pytest.mark.parametrize("model", MODELS)
def test_distances_hand_checked(model):
    jm = get_joint_model(model)
    frame = standing() if model == "openni15" else kinect_standing()
    moved = frame.copy()
    moved[jm.index("left_hand")] += [0.0, 0.0, 0.30]                        # left hand up 30 cm
    moved[jm.index("right_hand")] += [0.05, 0.0, 0.0]                       # right hand 5 cm
    f = roman(model, window=1)
    out = f.transform(np.stack([frame, moved]), ones(2, jm.n_joints))[1]
    p = {name: moved[i] for i, name in enumerate(jm.joint_names)}
    d = np.linalg.norm
    hip_centre = p["hip_center"] if model == "kinect20" else (p["left_hip"] + p["right_hip"]) / 2
    centre = p["torso"] if model == "openni15" else p["spine"]
    expected = {
        "distance:hand_head": min(d(p["left_hand"] - p["head"]), d(p["right_hand"] - p["head"])),
        "distance:elbow_head": min(d(p["left_elbow"] - p["head"]),
                                   d(p["right_elbow"] - p["head"])),
        "distance:hand_centre": min(d(p["left_hand"] - centre), d(p["right_hand"] - centre)),
        "distance:hand_hand": d(p["left_hand"] - p["right_hand"]),
        "distance:head_hip_centre": d(p["head"] - hip_centre),
        "distance:knee_centre_hip_centre": d((p["left_knee"] + p["right_knee"]) / 2 - hip_centre),
        "distance:foot_head": min(d(p["left_foot"] - p["head"]), d(p["right_foot"] - p["head"])),
        "hand_change:larger": 0.30,
    }
    for name, value in expected.items():
        assert column(f, out, name) == pytest.approx(value, abs=1e-12), name
    # The six angles are the thesis set's (eq. 3.7).
    thesis = FeatureExtractor(model, window=1).transform(np.stack([frame, moved]),
                                                         ones(2, jm.n_joints))[1]
    np.testing.assert_array_equal(out[f.feature_groups()["angle"]],
                                  thesis[FeatureExtractor(model).feature_groups()["angle"]])


def test_hand_change_is_body_relative():
    """A person walking with still arms moves no hand relative to the body."""
    frames = standing()[None] + (np.arange(20) / 30.0)[:, None, None] * np.array([0.0, 1.0, 0.0])
    f = roman()
    out = f.transform(frames, ones(20, 15))
    np.testing.assert_allclose(column(f, out, "hand_change:larger"), 0.0, atol=1e-12)
    assert column(f, out, "energy:upper_velocity")[5] == pytest.approx(7 * 1.0, rel=1e-9)


# -------------------------------------------------------- derivative, accumulation
def test_derivative_over_s_frames_and_elapsed_time():
    frames = random_motion(30, 15, 3)
    times = np.cumsum(np.random.default_rng(4).uniform(0.02, 0.08, size=30))
    f = roman(window=10)
    out = f.transform(frames, ones(30, 15), times)
    base, deriv = out[:, :17], out[:, 17:34]
    np.testing.assert_allclose(deriv[25], (base[25] - base[15]) / (times[25] - times[15]),
                               rtol=1e-12)
    np.testing.assert_allclose(deriv[4], (base[4] - base[0]) / (times[4] - times[0]), rtol=1e-12)
    assert np.all(deriv[0] == 0.0)
    nominal = f.transform(frames, ones(30, 15))                             # no stamps: s / rate
    np.testing.assert_allclose(nominal[25, 17:34],
                               (nominal[25, :17] - nominal[15, :17]) / (10 / 30.0), rtol=1e-12)


def test_accumulation_sums_from_the_start():
    frames = random_motion(40, 20, 5)
    f = roman("kinect20")
    out = f.transform(frames, ones(40, 20))
    np.testing.assert_allclose(out[:, 34:], np.cumsum(out[:, :17], axis=0), rtol=1e-12)
    assert np.array_equal(out[0, 34:], out[0, :17])


def test_bounded_accumulation_is_a_named_variant():
    assert roman().params()["accumulation_half_life"] is None              # the paper's sum
    frames = np.repeat(standing()[None], 400, axis=0)                       # constant F
    f = roman(accumulation_half_life=20)
    out = f.transform(frames, ones(400, 15))
    decay = 0.5 ** (1 / 20)
    np.testing.assert_allclose(out[1, 34:], decay * out[0, :17] + out[0, :17], rtol=1e-12)
    np.testing.assert_allclose(out[-1, 34:], out[0, :17] / (1 - decay), rtol=1e-6)  # bounded
    paper = roman().transform(frames, ones(400, 15))
    np.testing.assert_allclose(paper[-1, 34:], 400 * paper[0, :17], rtol=1e-9)       # grows
    with pytest.raises(ValueError):
        roman(accumulation_half_life=0)
    with pytest.raises(ValueError):
        roman(log_energy_frame="world")


# ---------------------------------------------------------------- streaming
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("window", [1, 10])
@pytest.mark.parametrize("params", [{}, {"log_energy_frame": "torso",
                                         "accumulation_half_life": 15.0}])
def test_streaming_is_bit_identical_to_batch(model, window, params):
    n = get_joint_model(model).n_joints
    rng = np.random.default_rng(window + 7)
    pos = random_motion(41, n, 6)
    valid = rng.random((41, n)) > 0.15
    valid[:4, get_joint_model(model).torso_index] = False                   # torso missing early
    pos[~valid] = 0.0
    pos[30, 3] = np.nan                                                     # NaN marked valid
    times = np.cumsum(rng.uniform(0.02, 0.2, size=41))
    times[20] = times[19]                                                   # a repeated stamp
    batch = roman(model, window, **params)
    streaming = StreamingFeatureExtractor(model, window, 30.0, "roman2015", **params)
    for t in (None, times):
        expected = batch.transform(pos, valid, t)
        assert np.isfinite(expected).all()
        assert np.array_equal(expected, stream(streaming, pos, valid, t))


def test_reset_restarts_the_accumulation():
    frames = random_motion(30, 15, 8)
    s = StreamingFeatureExtractor("openni15", feature_set="roman2015")
    for t in range(20):
        s.push(frames[t], np.ones(15, bool))
    s.reset()
    rows = np.array([s.push(frames[t], np.ones(15, bool)) for t in range(20, 30)])
    assert np.array_equal(rows, roman().transform(frames[20:], ones(10, 15)))


def test_invalid_joints_are_handled_as_in_the_thesis_set():
    """An invalid hand keeps its last torso-relative offset: the features equal those of
    the same sequence with the hand put there and marked valid."""
    frames = random_motion(25, 15, 9)
    hand = OPENNI15.index("left_hand")
    torso = OPENNI15.torso_index
    valid = ones(25, 15)
    valid[12:, hand] = False
    lost = frames.copy()
    lost[12:, hand] = 0.0
    placed = frames.copy()
    placed[12:, hand] = frames[11, hand] - frames[11, torso] + frames[12:, torso]
    f = roman()
    np.testing.assert_allclose(f.transform(lost, valid), f.transform(placed, ones(25, 15)),
                               rtol=1e-12, atol=1e-12)


def test_degenerate_inputs_are_finite():
    f = roman()
    cases = {"all invalid": (np.zeros((6, 15, 3)), np.zeros((6, 15), bool)),
             "all zero": (np.zeros((6, 15, 3)), ones(6, 15)),
             "nan marked valid": (np.full((6, 15, 3), np.nan), ones(6, 15)),
             "single frame": (random_motion(1, 15, 10), ones(1, 15))}
    for name, (pos, valid) in cases.items():
        out = f.transform(pos, valid)
        assert out.shape == (len(pos), 51) and np.isfinite(out).all(), name
    assert f.transform(np.zeros((0, 15, 3)), np.zeros((0, 15), bool)).shape == (0, 51)


# ------------------------------------------------- the model and the online stream
def _training_sequences():
    from assisted_living.sequence_io import Sequence
    seqs = []
    for i in range(8):
        motion = random_motion(60, 15, 20 + i) * (1.0 + 0.5 * (i % 2))
        seqs.append(Sequence.from_sensor_positions(
            motion, subject=f"s{i % 4}", activity=("walking", "standing still")[i % 2],
            joint_model="openni15", rate_hz=30.0))
    return seqs


@pytest.fixture(scope="module")
def roman_model():
    from assisted_living.model import ActivityModel
    return ActivityModel.fit(_training_sequences(), window=10, feature_set="roman2015")


def test_model_round_trip_keeps_the_parameters(roman_model, tmp_path):
    from assisted_living.model import ActivityModel
    assert roman_model.extractor().params()["feature_set"] == "roman2015"
    params = dict(roman_model.feature_params, log_energy_frame="torso",
                  accumulation_half_life=90.0)
    custom = ActivityModel(params, roman_model.normalizer, roman_model.ensemble)
    loaded = ActivityModel.load(custom.save(tmp_path / "model"))
    assert loaded.feature_params == custom.feature_params
    assert loaded.streaming_extractor().params() == roman(
        log_energy_frame="torso", accumulation_half_life=90.0).params()


def test_time_gap_restarts_the_accumulation_in_the_recogniser(roman_model, monkeypatch):
    from assisted_living.model import StreamingRecognizer

    class Recorded(StreamingFeatureExtractor):
        def push(self, positions, valid, timestamp=None):
            row = super().push(positions, valid, timestamp)
            self.rows.append(row)
            return row

    recorded = Recorded(**roman_model.feature_params)
    recorded.rows = []
    monkeypatch.setattr(roman_model, "streaming_extractor", lambda: recorded)
    recognizer = StreamingRecognizer(roman_model)
    max_gap = recognizer.decider.settings.max_gap_s
    frames = random_motion(50, 15, 30)
    times = np.arange(50) / 30.0
    times[25:] += max_gap + 1.0                                             # a gap in the stream
    for t in range(50):
        recognizer.push(frames[t], np.ones(15, bool), times[t])
    rows = np.array(recorded.rows)
    f = FeatureExtractor(**roman_model.feature_params)
    assert np.array_equal(rows[:25], f.transform(frames[:25], ones(25, 15), times[:25]))
    assert np.array_equal(rows[25:], f.transform(frames[25:], ones(25, 15), times[25:]))
    # Without the restart the sums would carry the first 25 frames on.
    assert not np.allclose(rows[25:, 34:], f.transform(frames, ones(50, 15), times)[25:, 34:])


# ------------------------------------------------------------------- real data
def test_real_msr_action3d_sequences_stream_identically():
    require_dataset("msr_action3d")
    from assisted_living.datasets import load_msr_action3d
    seqs = load_msr_action3d(subjects=[1], actions=[1, 2])[:3]
    assert seqs
    batch = roman("kinect20", window=5)
    streaming = StreamingFeatureExtractor("kinect20", 5, 30.0, "roman2015")
    for seq in seqs:
        expected = batch.transform_sequence(seq)
        assert expected.shape == (len(seq), 51) and np.isfinite(expected).all()
        assert np.array_equal(expected, stream(streaming, seq.positions, seq.valid, seq.times))
