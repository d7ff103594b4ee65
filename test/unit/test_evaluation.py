"""Evaluation: protocols, metrics, outputs, the fixed-model mode, smoke runs on real slices."""
import json

import numpy as np
import pytest

from assisted_living import cli, datasets, evaluation
from assisted_living.classifica_config import node_decision
from assisted_living.evaluation import report
from assisted_living.model import ActivityModel, StreamingRecognizer

from conftest import require_dataset
from test_model import synthetic_dataset, synthetic_sequence


class _Stub:
    def __init__(self, subject, recording):
        self.subject = subject
        self.extra = {"recording": recording}


def test_protocol_folds():
    seqs = [_Stub(f"s{s:02d}", f"s{s:02d}_e{e}") for s in range(1, 11) for e in (1, 2)]
    loso = evaluation.make_folds(seqs, "loso")
    assert len(loso) == 20 and all(len(f.test) == 1 for f in loso)
    person = evaluation.make_folds(seqs, "new-person")
    assert len(person) == 10 and all(len(f.test) == 2 and len(f.train) == 18 for f in person)
    (cross,) = evaluation.make_folds(seqs, "cross-subject")
    assert {seqs[i].subject for i in cross.train} == {"s01", "s03", "s05", "s07", "s09"}
    assert {seqs[i].subject for i in cross.test} == {"s02", "s04", "s06", "s08", "s10"}
    splits = evaluation.make_folds(seqs, "cross-subject-all")
    assert len(splits) == 252
    assert len({tuple(f.train) for f in splits}) == 252
    assert all(len(f.train) == len(f.test) == 10 for f in splits)
    sample = evaluation.make_folds(seqs, "cross-subject-all", max_splits=20)
    assert len(sample) == 20 and {f.name for f in sample} <= {f.name for f in splits}
    assert [f.name for f in sample] == [f.name for f in evaluation.make_folds(seqs, "cross-subject-all", max_splits=20)]
    with pytest.raises(ValueError, match="unknown protocol"):
        evaluation.make_folds(seqs, "random")
    with pytest.raises(ValueError, match="at least two subjects"):
        evaluation.make_folds(seqs[:2], "new-person")


def test_metrics_by_hand():
    classes = ["a", "b", "c"]
    y_true = [0, 0, 0, 1, 1, 2]
    y_pred = [0, 0, 1, 1, 1, 0]
    m = evaluation.compute_metrics(y_true, y_pred, classes, seq_true=[0, 1], seq_pred=[0, 0])
    assert m["accuracy"] == pytest.approx(4 / 6)
    # precision a 2/3, b 2/3, c 0; recall a 2/3, b 1, c 0
    assert m["precision"] == pytest.approx((2 / 3 + 2 / 3 + 0) / 3)
    assert m["recall"] == pytest.approx((2 / 3 + 1 + 0) / 3)
    assert m["confusion"] == [[2, 1, 0], [0, 2, 0], [1, 0, 0]]
    assert m["per_class"]["b"] == {"precision": pytest.approx(2 / 3), "recall": 1.0, "frames": 2}
    assert m["sequence_accuracy"] == 0.5


def test_label_map_parsing():
    assert evaluation.parse_label_map("still=standing still, walk=walking") == {
        "still": "standing still", "walk": "walking"}
    assert evaluation.parse_label_map(None) == {}
    with pytest.raises(ValueError, match="must be 'dataset label=model class'"):
        evaluation.parse_label_map("still")
    with pytest.raises(ValueError, match="twice"):
        evaluation.parse_label_map("a=b,a=c")


def test_default_windows():
    assert evaluation.default_window("utkinect", 7.5) == 1
    assert evaluation.default_window("cad60", 30.0) == 10
    assert evaluation.default_window("msr_action3d", 15.0) == 5


def test_feature_cache_reuses_and_keys_on_config(tmp_path):
    seqs = [synthetic_sequence("walking", "s1", n_frames=30, seed=1)]
    config = evaluation.FeatureConfig(window=10)
    first = evaluation.sequence_features(seqs, config, cache_dir=tmp_path, progress=False)
    assert len(list(tmp_path.glob("*.npy"))) == 1
    again = evaluation.sequence_features(seqs, config, cache_dir=tmp_path, progress=False)
    np.testing.assert_array_equal(first[0], again[0])
    other = evaluation.sequence_features(seqs, evaluation.FeatureConfig(window=10, smooth_span=1),
                                         cache_dir=tmp_path, progress=False)
    assert len(list(tmp_path.glob("*.npy"))) == 2 and not np.array_equal(other[0], first[0])


def test_cross_validation_on_separable_synthetic_data():
    seqs = synthetic_dataset(subjects=3, per=1, n_frames=60)
    feats = evaluation.sequence_features(seqs, evaluation.FeatureConfig(window=10), progress=False)
    cv = evaluation.cross_validate(seqs, feats, "new-person", progress=False)
    assert cv.folds == 3 and cv.classes == ["jumping", "standing still", "walking"]
    for name in evaluation.METHODS:
        m = cv.methods[name]
        assert m["frames"] == 9 * 60 and m["sequences"] == 9
        assert np.sum(m["confusion"]) == 9 * 60
        assert m["accuracy"] > 0.7, name  # chance: 1/3
    subset = evaluation.cross_validate(seqs, feats, "new-person", methods=["SVM"],
                                       classes=["walking", "jumping"], progress=False)
    assert list(subset.methods) == ["SVM"] and subset.methods["SVM"]["frames"] == 6 * 60


def test_outputs_json_png_markdown(tmp_path):
    results = {"methods": {"DBMM": {"accuracy": 0.9, "precision": 0.8, "recall": float("nan"),
                                    "sequence_accuracy": 1.0}}, "x": np.int64(3)}
    path = evaluation.write_results(tmp_path, results)
    loaded = json.loads(path.read_text())
    assert loaded["methods"]["DBMM"]["recall"] is None and loaded["x"] == 3
    png = evaluation.plot_confusion(tmp_path / "c.png", [[5, 1], [0, 4]], ["walk", "sit down"], "t")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    table = evaluation.markdown_table(results["methods"], "title")
    assert "| DBMM | 90.00% | 80.00% | n/a | 100.00% |" in table
    cm = evaluation.confusion_markdown([[5, 1], [0, 4]], ["walk", "sit down"])
    assert "| walk | **83.3** | 16.7 |" in cm and "| sit down | 0.0 | **100.0** |" in cm


@pytest.fixture(scope="module")
def risk_model():
    return ActivityModel.fit(synthetic_dataset(subjects=3, per=1, n_frames=90), window=10, cv=3)


def _online(recognizer, seq, lost_timeout=0.3):
    """What tf_listener + classifica do, frame by frame: frames without a torso are not
    delivered; no joint seen for lost_timeout -> lost(); returns (posteriors, events)."""
    posteriors, events, last_seen = [], [], None
    torso = seq.model.torso_index
    for p, v, t in zip(seq.positions, seq.valid, seq.times):
        if v.any():
            if last_seen is not None and t - last_seen > lost_timeout:
                events += recognizer.lost()
            last_seen = t
        if v[torso]:
            posteriors.append(recognizer.push(p, v, t))
            events += recognizer.last_events
    last = recognizer.flush()
    return np.array(posteriors), events + ([last] if last is not None else [])


def _summary(events):
    return [(type(e).__name__, getattr(e, "label", None), getattr(e, "early", None),
             round(getattr(e, "window_end", getattr(e, "time", 0.0)), 6)) for e in events]


def test_model_stream_equals_streaming_recognizer(risk_model):
    seq = synthetic_sequence("walking", "s8", n_frames=400, seed=21)
    seq.times[200:] += 3.0            # a gap of 3 s: the tracker loses the person
    seq.valid[100:104, seq.model.torso_index] = False   # torso not tracked: frames dropped
    seq.valid[300:320] = False        # nothing seen for 0.67 s: lost
    posteriors, events = evaluation.model_stream(risk_model, seq)
    classifica = node_decision(risk_model.decision)  # the node's rule, offline by default
    online, online_events = _online(StreamingRecognizer(risk_model, decision=classifica), seq)
    delivered = seq.valid[:, seq.model.torso_index]
    np.testing.assert_allclose(posteriors[delivered], online, atol=1e-12)
    np.testing.assert_allclose(posteriors[100:104], posteriors[[99] * 4])  # carried over
    assert _summary(events) == _summary(online_events)
    assert sum(1 for e in events if type(e).__name__ == "Decision") >= 2
    two, _ = evaluation.model_stream(risk_model, seq, base=["NBC", "SVM"])
    pushed, _ = _online(StreamingRecognizer(risk_model, base=["NBC", "SVM"], decision=classifica), seq)
    np.testing.assert_allclose(two[delivered], pushed, atol=1e-12)
    assert not np.allclose(two, posteriors)


def test_offline_stream_breaks_where_classifica_does(risk_model):
    """A gap of 0.7 s between delivered frames (the torso unseen, other joints seen, so
    tf_listener does not report a loss) restarts classifica (max_gap_s 0.5 in
    config/classifica.yaml) although the model's own rule (1.0 s) would bridge it."""
    seq = synthetic_sequence("walking", "s8", n_frames=300, seed=22)
    seq.valid[100:121, seq.model.torso_index] = False
    assert risk_model.decision.max_gap_s == 1.0 and node_decision(risk_model.decision).max_gap_s == 0.5
    posteriors, events = evaluation.model_stream(risk_model, seq)
    gaps = [e for e in events if type(e).__name__ == "Discontinuity"]
    assert [(g.reason, round(g.previous_time, 3), round(g.time, 3)) for g in gaps] == \
        [("gap", round(seq.times[99], 3), round(seq.times[121], 3))]
    online, online_events = _online(StreamingRecognizer(
        risk_model, decision=node_decision(risk_model.decision)), seq)
    np.testing.assert_allclose(posteriors[seq.valid[:, seq.model.torso_index]], online, atol=1e-12)
    assert _summary(events) == _summary(online_events)
    _, bridged = evaluation.model_stream(risk_model, seq, risk_model.make_decider())
    assert not [e for e in bridged if type(e).__name__ == "Discontinuity"]
    res = evaluation.evaluate_model(risk_model, [seq], {}, progress=False)
    assert res["parameters"]["decision"]["max_gap_s"] == 0.5


def test_delivered_blocks():
    seq = synthetic_sequence("walking", "s8", n_frames=60, seed=3)
    seq.valid[10:12, seq.model.torso_index] = False
    seq.valid[30:45] = False          # 0.5 s unseen > 0.3 s
    blocks = evaluation.delivered_blocks(seq, 0.3)
    assert [(list(f[[0, -1]]), len(f), lost) for f, lost in blocks] == \
        [([0, 29], 28, True), ([45, 59], 15, False)]


def test_fixed_model_false_alarms_and_mapping(risk_model):
    jumps = [synthetic_sequence("jumping", "s8", n_frames=200, seed=30 + i) for i in range(2)]
    for seq in jumps:  # the dataset calls them "hop", which is not mapped: false alarms
        seq.labels[:] = "hop"
        seq.activity = "hop"
    walks = [synthetic_sequence("walking", "s8", n_frames=200, seed=40)]
    res = evaluation.evaluate_model(risk_model, jumps + walks, {"walk": "walking"}, progress=False)
    # no sequence is labelled 'walk', so nothing is scored except false alarms
    assert res["methods"]["model"]["frames"] == 0
    for seq in walks:
        seq.labels[:] = "walk"
        seq.activity = "walk"
    # the toy "jumps" barely leave the ground: count alarms on the posterior rule alone
    res = evaluation.evaluate_model(risk_model, jumps + walks, {"walk": "walking"}, progress=False,
                                    kinematic_check=None)
    m = res["methods"]["model"]
    assert res["risk_classes"] == ["jumping"]
    assert m["frames"] == 200 and m["sequences"] == 1 and m["per_class"]["walking"]["sequences"] == 1
    assert m["accuracy"] > 0.9
    assert res["hours_scanned"] == pytest.approx(3 * 200 / 30 / 3600)
    alarms = m["per_class"]["jumping"]["false_alarms"]
    assert alarms >= 2  # every hopping sequence raises at least one jumping decision
    assert m["per_class"]["jumping"]["false_alarms_per_hour"] == pytest.approx(alarms / res["hours_scanned"])
    assert res["false_alarms_per_hour"]["jumping"] == m["per_class"]["jumping"]["false_alarms_per_hour"]
    with pytest.raises(ValueError, match="not classes of the model"):
        evaluation.evaluate_model(risk_model, walks, {"walk": "strolling"}, progress=False)


# ---------------------------------------------------------------- smoke runs on real slices

def _smoke(seqs, protocol, window, classes=None):
    feats = evaluation.sequence_features(seqs, evaluation.FeatureConfig(window=window), progress=False)
    return evaluation.cross_validate(seqs, feats, protocol, classes=classes, progress=False)


def test_smoke_utkinect_loso_slice():
    folder = require_dataset("utkinect")
    seqs = datasets.load_utkinect(folder, recordings=["s01_e01", "s02_e01", "s03_e01"])
    seqs = [s for s in seqs if s.activity in ("walk", "sitDown", "waveHands")]
    cv = _smoke(seqs, "loso", window=1)
    assert cv.folds == 3 and cv.methods["DBMM"]["frames"] == sum(len(s) for s in seqs)
    assert cv.methods["SVM"]["accuracy"] > 0.6  # chance is 1/3


def test_smoke_cad60_new_person_slice():
    folder = require_dataset("cad60")
    seqs = datasets.load_cad60(folder, subjects=["s1", "s2"],
                               activities=["still", "working on computer"])
    for s in seqs:  # 300 frames each keeps the test fast
        keep = slice(0, 300)
        s.positions, s.positions_torso, s.valid = s.positions[keep], s.positions_torso[keep], s.valid[keep]
        s.times, s.labels = s.times[keep], s.labels[keep]
    cv = _smoke(seqs, "new-person", window=10)
    assert cv.folds == 2 and cv.methods["DBMM"]["frames"] == 4 * 300
    assert cv.methods["DBMM"]["accuracy"] > 0.6


def test_smoke_msr_cross_subject_slice():
    folder = require_dataset("msr_action3d")
    seqs = datasets.load_msr_action3d(folder, subjects=[1, 2, 3, 4, 5, 6], actions=[1, 10, 16])
    cv = _smoke(seqs, "cross-subject", window=5)
    assert cv.folds == 1 and cv.methods["DBMM"]["sequences"] == sum(s.subject in ("s02", "s04", "s06") for s in seqs)
    print({m: round(v["accuracy"], 3) for m, v in cv.methods.items()})
    assert cv.methods["DBMM"]["accuracy"] > 0.6  # chance: 1/3


def test_features_in_recording_context():
    whole = synthetic_sequence("walking", "s1", n_frames=60, seed=2)
    cut = synthetic_sequence("walking", "s1", n_frames=60, seed=2)
    keep = slice(20, 40)
    cut.positions, cut.positions_torso, cut.valid = cut.positions[keep], cut.positions_torso[keep], cut.valid[keep]
    cut.times, cut.labels = cut.times[keep], cut.labels[keep]
    config = evaluation.FeatureConfig(window=10)
    alone = evaluation.sequence_features([cut], config, progress=False)[0]
    (in_context,) = evaluation.sequence_features([cut], config, progress=False,
                                                 context={cut.extra["recording"]: whole})
    full = evaluation.sequence_features([whole], config, progress=False)[0]
    np.testing.assert_array_equal(in_context, full[20:40])
    speeds = slice(120, 120 + 14)  # torso-frame speeds of the 206 thesis features
    assert np.all(in_context[0, speeds] > 0) and not np.allclose(alone, in_context)
    other = synthetic_sequence("walking", "s1", n_frames=10, seed=3, start_time=100.0)
    other.extra["recording"] = cut.extra["recording"]
    with pytest.raises(ValueError, match="is not a cut of recording"):
        evaluation.sequence_features([other], config, progress=False,
                                     context={cut.extra["recording"]: whole})


def _stand_then_jump(seed):
    from assisted_living.sequence_io import Sequence
    stand = synthetic_sequence("standing still", "s9", n_frames=90, seed=seed)
    jump = synthetic_sequence("jumping", "s9", n_frames=120, seed=seed + 1, start_time=3.0)
    return Sequence.from_sensor_positions(
        np.concatenate([stand.positions, jump.positions]),
        times=np.concatenate([stand.times, jump.times]),
        labels=["standing still"] * 90 + ["jumping"] * 120, subject="s9", activity="jumping")


def test_detection_latency_and_tracking_loss(risk_model):
    from assisted_living.detection import detection_latencies
    seq = _stand_then_jump(50)
    res = detection_latencies(risk_model, [seq], "jumping", kinematic_check=None)
    (row,) = res["rows"]
    assert res["episodes"] == 1 and res["detected"] == 1 and row["early_false"] == 0
    assert 0.0 <= row["latency_s"] <= 2.0 and row["decided_before_loss"]
    assert row["tracking_lost_after_s"] is None
    # the person vanishes 2 frames after the onset: nothing reaches classifica after that
    lost = _stand_then_jump(50)
    lost.valid[92:] = False
    res = detection_latencies(risk_model, [lost], "jumping", kinematic_check=None)
    (row,) = res["rows"]
    assert res["detected"] == 0 and not row["decided_before_loss"]
    assert row["tracking_lost_after_s"] == pytest.approx(1 / 30.0)


def test_default_model_report_tables(tmp_path, risk_model, capsys):
    seq = _stand_then_jump(60)
    res = evaluation.evaluate_model(risk_model, [seq], {}, progress=False)
    for check in ("on", "off"):
        evaluation.write_results(tmp_path / check / "heldout", res)
    heldout = report.heldout_table(tmp_path)
    acc = f"{100 * res['methods']['model']['accuracy']:.2f}%"
    assert heldout.count(acc) == 2 and "| true \\ predicted |" in heldout
    alarms = report.heldout_false_alarm_table(tmp_path)
    assert "| on | held-out synthetic people" in alarms and "| off | **all** |" in alarms
    assert "| hours | falling down | running | jumping |" in alarms
    assert "n/a" in alarms  # falling down and running are not classes of this model
    assert cli.main(["report", "default-model", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out == report.default_model_report(tmp_path) and heldout in out and alarms in out
    with pytest.raises(SystemExit) as usage:  # the folder is required
        cli.main(["report", "default-model"])
    assert usage.value.code == 2


# ------------------------------------------------ base set, shared fits, table I
def _signal_features(seqs, seed=0):
    """Per-frame features: the class plus noise, and a per-subject offset (what makes a
    new subject harder), 8 columns; fast to fit, unlike real skeleton features."""
    rng = np.random.default_rng(seed)
    classes = sorted({s.activity for s in seqs})
    offsets = {s: rng.normal(scale=0.5, size=8) for s in sorted({q.subject for q in seqs})}
    return [classes.index(s.activity) + offsets[s.subject]
            + rng.normal(scale=0.9, size=(len(s), 8)) for s in seqs]


def test_shared_fits_give_exactly_the_unshared_results():
    """Each calibration subject set fitted once for all splits gives the same numbers as
    fitting it inside every split, in one process or two."""
    seqs = synthetic_dataset(subjects=4, per=1, n_frames=40)
    feats = _signal_features(seqs)
    kwargs = dict(protocol="cross-subject-all", base=("NBC", "SVM", "ANN"), progress=False)
    shared = evaluation.cross_validate(seqs, feats, n_jobs=2, **kwargs)
    alone = evaluation.cross_validate(seqs, feats, share_fits=False, n_jobs=1, **kwargs)
    assert shared.folds == alone.folds == 6                 # C(4, 2) splits
    # 2 training subjects -> 2 calibration folds of 1 subject: 4 distinct sets, not 12 fits
    assert shared.timing["shared_fits"] == 4 and shared.timing["unshared_fits"] == 0
    assert alone.timing["shared_fits"] == 0 and alone.timing["unshared_fits"] == 12
    assert shared.per_fold == alone.per_fold
    # the initial weights come straight from the calibration folds' scores (eq. 2.24-2.25)
    assert len(shared.initial_weights) == 6
    assert shared.initial_weights == alone.initial_weights
    for m in ("NBC", "SVM", "ANN", "AV", "DBMM"):
        for key in ("accuracy", "accuracy_std", "sequence_accuracy", "pooled_accuracy"):
            assert shared.methods[m][key] == alone.methods[m][key], (m, key)
        np.testing.assert_array_equal(shared.methods[m]["confusion"], alone.methods[m]["confusion"])


def test_paper_base_set_end_to_end_and_ann_validates_on_training_subjects(monkeypatch):
    """cross_validate with NBC, SVM, ANN reports those methods; every ANN fit sees only
    its fold's training subjects and validates on whole subjects it does not train on."""
    from assisted_living import dbmm
    seqs = synthetic_dataset(subjects=4, per=1, n_frames=40)
    feats = _signal_features(seqs, seed=1)
    calls = []
    fit = dbmm.NeuralNetClassifier.fit

    def spy(self, X, y, groups=None):
        out = fit(self, X, y, groups)
        val = set(np.asarray(groups)[self.validation_rows_].tolist())
        calls.append((set(np.asarray(groups).tolist()), val))
        return out

    monkeypatch.setattr(dbmm.NeuralNetClassifier, "fit", spy)
    cv = evaluation.cross_validate(seqs, feats, "new-person", base=dbmm.PAPER_BASE,
                                   progress=False)
    assert cv.base == ["NBC", "SVM", "ANN"]
    assert list(cv.methods) == ["NBC", "SVM", "ANN", "AV", "DBMM"]
    assert cv.methods["DBMM"]["frames"] == 12 * 40
    # the C(4, 2) = 6 two-subject calibration sets (each shared by 2 folds) + 4 final fits
    assert len(calls) == 10
    assert sum(len(subjects) == 2 for subjects, _ in calls) == 6
    for subjects, validation in calls:
        assert len(subjects) in (2, 3)                      # never the fold's test subject
        assert len(validation) == 1 and validation < subjects
    with pytest.raises(ValueError, match="kNN"):
        evaluation.cross_validate(seqs, feats, "new-person", base=dbmm.PAPER_BASE,
                                  methods=["kNN", "DBMM"], progress=False)


def test_split_table_is_the_papers_table_one():
    per_set = {name: {m: {"accuracy": acc + d, "accuracy_std": 0.01, "sequence_accuracy": 0.5}
                      for m, d in (("NBC", 0.0), ("DBMM", 0.1))}
               for name, acc in (("AS1", 0.8), ("AS2", 0.6))}
    table = report.split_table(per_set, ["NBC", "DBMM"], "table I")
    assert list(table["rows"]) == ["AS1", "AS2", "mean"]
    assert table["rows"]["mean"]["DBMM"]["accuracy"] == pytest.approx(0.8)
    assert table["rows"]["mean"]["NBC"]["accuracy"] == pytest.approx(0.7)
    assert "| AS1 | 80.00 ± 1.00 / 50.00 | 90.00 ± 1.00 / 50.00 |" in table["markdown"]
    assert "| **mean** | 70.00 ± 1.00 / 50.00 | 80.00 ± 1.00 / 50.00 |" in table["markdown"]


def test_offline_smoothing_follows_the_feature_set():
    assert evaluation.default_smooth_span("thesis") == 11
    assert evaluation.default_smooth_span("extended") == 11
    assert evaluation.default_smooth_span("roman2015") == 1     # the paper does not smooth
