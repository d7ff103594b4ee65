"""ActivityModel (fit, save/load without pickle, refusals) and StreamingRecognizer."""
import json

import numpy as np
import pytest

from assisted_living.dbmm import PAPER_BASE
from assisted_living.model import ActivityModel, ModelError, StreamingRecognizer
from assisted_living.sequence_io import Sequence
from assisted_living.skeleton import OPENNI15, get_joint_model

# A rough standing OpenNI-15 pose (sensor frame: x depth, y left, z up), metres.
_POSE = {
    "head": (0.0, 0.0, 1.65), "neck": (0.0, 0.0, 1.45), "torso": (0.0, 0.0, 1.15),
    "left_shoulder": (0.0, 0.18, 1.42), "left_elbow": (0.0, 0.22, 1.15), "left_hand": (0.0, 0.24, 0.90),
    "right_shoulder": (0.0, -0.18, 1.42), "right_elbow": (0.0, -0.22, 1.15),
    "right_hand": (0.0, -0.24, 0.90),
    "left_hip": (0.0, 0.10, 0.95), "left_knee": (0.0, 0.10, 0.52), "left_foot": (0.0, 0.10, 0.08),
    "right_hip": (0.0, -0.10, 0.95), "right_knee": (0.0, -0.10, 0.52), "right_foot": (0.0, -0.10, 0.08),
}


def synthetic_sequence(activity, subject, n_frames=90, rate_hz=30.0, seed=0, joint_model="openni15",
                       start_time=0.0):
    """A crude but separable skeleton stream: 'walking' moves forward with swinging arms,
    'standing still' sways slightly, 'jumping' bobs up and down."""
    rng = np.random.default_rng(seed)
    model = get_joint_model(joint_model)
    if joint_model == "openni15":
        pose = np.array([_POSE[n] for n in OPENNI15.joint_names])
    else:
        pose = rng.normal(scale=0.3, size=(model.n_joints, 3)) + [0, 0, 1.0]
    scale = 0.9 + 0.2 * rng.random()
    t = np.arange(n_frames) / rate_hz
    pos = np.repeat((pose * scale + [2.5, 0.0, 0.0])[None], n_frames, axis=0)
    if activity == "walking":
        pos[:, :, 0] -= 0.8 * t[:, None]
        swing = 0.25 * np.sin(2 * np.pi * 1.0 * t)
        for j, name in enumerate(model.joint_names):
            if "hand" in name or "foot" in name:
                pos[:, j, 0] += swing * (1 if "left" in name else -1)
    elif activity == "jumping":
        pos[:, :, 2] += 0.15 * np.abs(np.sin(np.pi * 1.5 * t))[:, None]
    else:
        pos[:, :, 1] += 0.01 * np.sin(2 * np.pi * 0.3 * t)[:, None]
    pos += rng.normal(scale=0.005, size=pos.shape)
    return Sequence.from_sensor_positions(pos, times=start_time + t, subject=subject, activity=activity,
                                          joint_model=joint_model, rate_hz=rate_hz,
                                          extra={"recording": f"{subject}-{activity}-{seed}"})


def synthetic_dataset(activities=("walking", "standing still", "jumping"), subjects=4, per=2,
                      n_frames=90, joint_model="openni15"):
    seqs = []
    for s in range(subjects):
        for a, activity in enumerate(activities):
            for k in range(per):
                seqs.append(synthetic_sequence(activity, f"s{s + 1}", n_frames=n_frames,
                                               seed=100 * s + 10 * a + k, joint_model=joint_model))
    return seqs


@pytest.fixture(scope="module")
def trained():
    return ActivityModel.fit(synthetic_dataset(), window=10, rate_hz=30.0, cv=3,
                             description="unit test")


def test_fit_model_contents(trained):
    assert trained.classes == ["jumping", "standing still", "walking"]
    assert trained.risk_classes == ["jumping"]
    assert trained.joint_model == "openni15" and trained.extractor().n_features == 206
    assert np.isclose(trained.initial_weights.sum(), 1.0)
    metrics = trained.manifest["training_metrics"]
    assert metrics["DBMM_frame_accuracy"] > 0.9
    assert trained.manifest["training_data"]["frames"] == 4 * 3 * 2 * 90


def test_save_load_round_trip_without_pickle(trained, tmp_path):
    trained.save(tmp_path / "m")
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == ["arrays.npz", "manifest.json", "model.json"]
    with np.load(tmp_path / "m" / "arrays.npz", allow_pickle=False) as data:
        assert all(data[k].dtype != object for k in data.files)
    spec = json.loads((tmp_path / "m" / "model.json").read_text())
    assert spec["features"]["joint_model"] == "openni15" and spec["classes"] == trained.classes
    assert set(spec["initial_weights"]) == {"NBC", "SVM", "kNN"}
    manifest = json.loads((tmp_path / "m" / "manifest.json").read_text())
    assert {"created", "library_versions", "training_data", "training_metrics"} <= set(manifest)
    loaded = ActivityModel.load(tmp_path / "m", joint_model="openni15")
    seq = synthetic_sequence("walking", "s9", seed=7)
    np.testing.assert_array_equal(loaded.posteriors(seq), trained.posteriors(seq))
    assert loaded.decision == trained.decision
    assert spec["decision"] == trained.decision.to_dict()


def _edit_spec(path, edit):
    spec = json.loads((path / "model.json").read_text())
    edit(spec)
    (path / "model.json").write_text(json.dumps(spec))


def test_refuses_other_feature_version_layout_and_joint_model(trained, tmp_path):
    trained.save(tmp_path / "m")
    with pytest.raises(ModelError, match="is for joint model 'openni15', not 'kinect20'"):
        ActivityModel.load(tmp_path / "m", joint_model="kinect20")
    _edit_spec(tmp_path / "m", lambda s: s["features"].update(feature_version="0-old"))
    with pytest.raises(ModelError, match="feature version 0-old.*retrain"):
        ActivityModel.load(tmp_path / "m")
    trained.save(tmp_path / "m")
    _edit_spec(tmp_path / "m", lambda s: s["features"].update(feature_set="extended"))
    with pytest.raises(ModelError, match="differ from this library's"):
        ActivityModel.load(tmp_path / "m")


def test_missing_or_corrupt_model_directory(trained, tmp_path):
    with pytest.raises(ModelError, match="does not exist"):
        ActivityModel.load(tmp_path / "nothing")
    trained.save(tmp_path / "m")
    (tmp_path / "m" / "manifest.json").unlink()
    with pytest.raises(ModelError, match="incomplete: missing manifest.json"):
        ActivityModel.load(tmp_path / "m")
    trained.save(tmp_path / "m")
    (tmp_path / "m" / "model.json").write_text("{not json")
    with pytest.raises(ModelError, match="unreadable JSON"):
        ActivityModel.load(tmp_path / "m")
    trained.save(tmp_path / "m")
    with open(tmp_path / "m" / "arrays.npz", "r+b") as f:
        f.seek(200)
        f.write(b"garbage")
    with pytest.raises(ModelError, match="checksum"):
        ActivityModel.load(tmp_path / "m")


def test_pickled_arrays_are_never_loaded(trained, tmp_path):
    """An arrays.npz holding a pickled object (which could run code) is refused, even
    with a matching checksum."""
    import hashlib
    trained.save(tmp_path / "m")
    with np.load(tmp_path / "m" / "arrays.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["classes"] = np.array([object()] * 3, dtype=object)
    np.savez(tmp_path / "m" / "arrays.npz", **arrays)
    digest = hashlib.sha256((tmp_path / "m" / "arrays.npz").read_bytes()).hexdigest()
    _edit_spec(tmp_path / "m", lambda s: s.update(arrays_sha256=digest))
    with pytest.raises(ModelError, match="inconsistent contents.*pickle"):
        ActivityModel.load(tmp_path / "m")


def test_streaming_recognizer_matches_batch(trained):
    seq = synthetic_sequence("jumping", "s9", n_frames=60, seed=3)
    raw = StreamingRecognizer(trained, kinematic_check=None)
    dbmm = np.array([raw.push(p, v, t) for p, v, t in zip(seq.positions, seq.valid, seq.times)])
    np.testing.assert_allclose(dbmm, trained.posteriors(seq), atol=1e-12)
    # with the kinematic check, the reported posterior is the DBMM's given the evidence:
    # a risk class the body does not show is 0, the others keep their ratios
    recognizer = StreamingRecognizer(trained)
    streamed, supports = [], []
    for p, v, t in zip(seq.positions, seq.valid, seq.times):
        streamed.append(recognizer.push(p, v, t))
        supports.append(recognizer.risk_check._last)
    streamed = np.array(streamed)
    assert np.allclose(streamed.sum(axis=1), 1.0)
    for risk in trained.risk_classes:
        k = trained.classes.index(risk)
        unsupported = np.array([risk not in s for s in supports])
        assert unsupported.any()
        np.testing.assert_array_equal(streamed[unsupported, k], 0.0)
        np.testing.assert_allclose(streamed[~unsupported, k] / streamed[~unsupported].max(axis=1),
                                   dbmm[~unsupported, k] / dbmm[~unsupported].max(axis=1))
    recognizer.reset()
    again = np.array([recognizer.push(p, v, t) for p, v, t in zip(seq.positions, seq.valid, seq.times)])
    np.testing.assert_array_equal(again, streamed)
    with pytest.raises(ValueError, match=r"expects \(15, 3\)"):
        recognizer.push(np.zeros((20, 3)), np.ones(20, bool), 10.0)


def test_streaming_recognizer_restarts_after_a_gap_and_decides(trained):
    first = synthetic_sequence("walking", "s9", n_frames=40, seed=4)
    second = synthetic_sequence("standing still", "s9", n_frames=40, seed=5, start_time=100.0)
    recognizer = StreamingRecognizer(trained)
    for p, v, t in zip(first.positions, first.valid, first.times):
        recognizer.push(p, v, t)
    after_gap = []
    for i, (p, v, t) in enumerate(zip(second.positions, second.valid, second.times)):
        after_gap.append(recognizer.push(p, v, t))
        if i == 0:
            assert [type(e).__name__ for e in recognizer.last_events] == ["Discontinuity"]
    fresh = StreamingRecognizer(trained)
    alone = [fresh.push(p, v, t) for p, v, t in zip(second.positions, second.valid, second.times)]
    np.testing.assert_array_equal(np.array(after_gap), np.array(alone))
    long = synthetic_sequence("walking", "s9", n_frames=200, seed=6)
    recognizer.reset()
    decisions = []
    for p, v, t in zip(long.positions, long.valid, long.times):
        recognizer.push(p, v, t)
        decisions += [e for e in recognizer.last_events if hasattr(e, "label") and not e.early]
    assert len(decisions) == 1 and decisions[0].label == "walking"  # one 5 s window in 6.6 s
    assert recognizer.flush().label == "walking"


def test_model_rejects_mixed_joint_models_and_missing_classes():
    seqs = synthetic_dataset(subjects=2, per=1, n_frames=30)
    seqs.append(synthetic_sequence("walking", "s3", joint_model="kinect20"))
    with pytest.raises(ValueError, match="mix joint models"):
        ActivityModel.fit(seqs)
    with pytest.raises(ValueError, match="no training frame of the classes"):
        ActivityModel.fit(seqs[:-1], classes=["walking", "running"])


@pytest.fixture(scope="module")
def trained_paper():
    """The companion paper's base set: NBC, SVM and the ANN."""
    return ActivityModel.fit(synthetic_dataset(n_frames=60), window=10, rate_hz=30.0, cv=3,
                             base=PAPER_BASE, description="unit test, paper base")


def test_save_load_round_trip_with_the_ann(trained_paper, tmp_path):
    assert trained_paper.ensemble.base_names_ == ("NBC", "SVM", "ANN")
    trained_paper.save(tmp_path / "m")
    spec = json.loads((tmp_path / "m" / "model.json").read_text())
    assert set(spec["initial_weights"]) == {"NBC", "SVM", "ANN"}
    with np.load(tmp_path / "m" / "arrays.npz", allow_pickle=False) as data:
        assert all(data[k].dtype != object for k in data.files)
        assert data["member2.w_hidden"].shape[1] == 40
    loaded = ActivityModel.load(tmp_path / "m")
    seq = synthetic_sequence("jumping", "s9", seed=8)
    np.testing.assert_array_equal(loaded.posteriors(seq), trained_paper.posteriors(seq))
    online = StreamingRecognizer(loaded, kinematic_check=None)
    first = online.push(seq.positions[0], seq.valid[0], float(seq.times[0]))
    assert first.shape == (3,) and np.isclose(first.sum(), 1.0)


def test_pickled_ann_weights_are_refused(trained_paper, tmp_path):
    import hashlib
    trained_paper.save(tmp_path / "m")
    with np.load(tmp_path / "m" / "arrays.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["member2.w_out"] = np.array([object()], dtype=object)
    np.savez(tmp_path / "m" / "arrays.npz", **arrays)
    digest = hashlib.sha256((tmp_path / "m" / "arrays.npz").read_bytes()).hexdigest()
    _edit_spec(tmp_path / "m", lambda s: s.update(arrays_sha256=digest))
    with pytest.raises(ModelError, match="inconsistent contents.*pickle"):
        ActivityModel.load(tmp_path / "m")
