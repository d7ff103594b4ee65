"""Base classifiers, AV and the DBMM (eq. 2.21-2.26)."""
import warnings

import numpy as np
import pytest
from sklearn.calibration import CalibratedClassifierCV
from sklearn.datasets import make_classification
from sklearn.naive_bayes import GaussianNB
from sklearn.neighbors import KNeighborsClassifier

from assisted_living.dbmm import (PAPER_BASE, AverageEnsemble, DBMMEnsemble, DBMMFilter,
                                  NeuralNetClassifier, entropy_weights, make_base_classifier,
                                  out_of_fold_scores, platt_fit, posterior_entropy,
                                  training_folds)


@pytest.fixture(scope="module")
def data():
    x, y = make_classification(n_samples=900, n_features=12, n_informative=6, n_classes=3,
                               n_clusters_per_class=1, random_state=0)
    labels = np.array(["sit", "stand", "walk"])[y]
    groups = np.arange(len(y)) // 30                   # 30 "sequences" of 30 frames
    return x, labels, groups


@pytest.fixture(scope="module")
def fitted(data):
    x, y, g = data
    return {cal: DBMMEnsemble(calibrate=cal).fit(x, y, groups=g) for cal in (False, True)}


# ------------------------------------------------------------ base classifiers
def test_factory_builds_the_thesis_classifiers():
    assert isinstance(make_base_classifier("NBC"), GaussianNB)
    knn = make_base_classifier("kNN")
    assert isinstance(knn, KNeighborsClassifier) and knn.n_neighbors == 20
    svm = make_base_classifier("SVM")
    assert isinstance(svm, CalibratedClassifierCV) and svm.ensemble is False
    assert svm.estimator.kernel == "linear" and svm.estimator.C == 1.0
    assert isinstance(make_base_classifier("NBC", calibrate=True), CalibratedClassifierCV)
    ann = make_base_classifier("ANN", random_state=3)
    assert isinstance(ann, NeuralNetClassifier) and ann.hidden_units == 40 and ann.random_state == 3
    with pytest.raises(ValueError):
        make_base_classifier("RF")


def test_no_deprecation_warning_when_fitting(data):
    x, y, g = data
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_base_classifier("SVM").fit(x[:200], y[:200]).predict_proba(x[:5])
        DBMMEnsemble().fit(x[:300], y[:300], groups=g[:300]).predict_proba(x[:5])


@pytest.mark.parametrize("calibrate", [False, True])
def test_members_equal_scikit_learn(data, fitted, calibrate):
    """The compiled members compute exactly what the scikit-learn estimators compute."""
    x, y, g = data
    ens = fitted[calibrate]
    folds = training_folds(np.unique(y, return_inverse=True)[1], g, 5)
    ours = ens.base_predict_proba(x[:200])
    for i, name in enumerate(ens.base_names_):
        reference = make_base_classifier(name, calibrate=calibrate, cv=folds).fit(x, y)
        np.testing.assert_allclose(ours[i], reference.predict_proba(x[:200]), atol=1e-9,
                                   err_msg=name)


def test_single_row_path_equals_batch(fitted, data):
    x = data[0]
    ens = fitted[True]
    batch = ens.base_predict_proba(x[:40])
    rows = np.stack([ens.base_predict_proba_row(r) for r in x[:40]], axis=1)
    np.testing.assert_allclose(rows, batch, atol=1e-12)
    with pytest.raises(ValueError):
        ens.base_predict_proba_row(x[0, :5])


def test_platt_fit_matches_its_definition():
    rng = np.random.default_rng(0)
    s = rng.normal(size=400)
    pos = rng.random(400) < 1 / (1 + np.exp(-3 * s))               # P(pos) = sigmoid(3 s)
    a, b = platt_fit(s, pos)
    assert a == pytest.approx(-3, abs=0.8) and abs(b) < 0.5


def test_training_folds_never_split_a_group(data):
    _x, y, g = data
    for train, test in training_folds(y, g, 5):
        assert not set(g[train]) & set(g[test])
    assert len(training_folds(y, None, 5)) == 5


# --------------------------------------------------------------- weights (fit)
def test_initial_weights_sum_to_one_and_follow_eq_2_25(fitted):
    for ens in fitted.values():
        assert ens.weights_.sum() == pytest.approx(1.0)
        np.testing.assert_allclose(ens.weights_, entropy_weights(ens.oof_entropy_))


def test_entropy_weights_hand_checked():
    # H = (0, 1, 1): [1 - 0, 1 - 1/2, 1 - 1/2] / 2 = (0.5, 0.25, 0.25)
    np.testing.assert_allclose(entropy_weights([0.0, 1.0, 1.0]), [0.5, 0.25, 0.25])
    np.testing.assert_allclose(entropy_weights([0.0, 0.0]), [0.5, 0.5])
    np.testing.assert_allclose(entropy_weights([3.0]), [1.0])
    assert posterior_entropy([0.5, 0.5]) == pytest.approx(np.log(2))
    assert posterior_entropy([1.0, 0.0]) == 0.0


def test_calibration_takes_weight_from_an_overconfident_naive_bayes():
    """Copies of the same noisy feature make naive Bayes count it many times: posteriors
    near 0/1 that are often wrong. The literal entropy weights reward that; calibration
    (out-of-fold inside the training data) removes the reward."""
    rng = np.random.default_rng(3)
    y = rng.integers(0, 3, size=1200)
    signal = y[:, None] + rng.normal(scale=1.2, size=(1200, 1))
    x = np.hstack([signal + rng.normal(scale=0.05, size=(1200, 30)),
                   rng.normal(size=(1200, 5))])
    g = np.arange(1200) // 40
    raw = DBMMEnsemble(calibrate=False).fit(x, y, groups=g)
    cal = DBMMEnsemble(calibrate=True).fit(x, y, groups=g)
    nbc = raw.base_names_.index("NBC")
    assert raw.weights_[nbc] == raw.weights_.max()
    assert cal.weights_[nbc] < raw.weights_[nbc]


def test_weights_are_out_of_fold_not_fitted_on():
    """On labels that are pure noise, kNN memorises nothing useful out-of-fold: its
    calibrated posteriors sit near the class prior and its entropy near log(C)."""
    rng = np.random.default_rng(4)
    x = rng.normal(size=(600, 6))
    y = rng.integers(0, 3, size=600)
    ens = DBMMEnsemble(calibrate=True).fit(x, y, groups=np.arange(600) // 20)
    assert np.all(ens.oof_entropy_ > 0.9 * np.log(3))
    np.testing.assert_allclose(ens.weights_, 1 / 3, atol=0.02)


def test_average_ensemble_is_the_mean(data):
    x, y, g = data
    av = AverageEnsemble(calibrate=True).fit(x, y, groups=g)
    np.testing.assert_allclose(av.predict_proba(x[:10]), av.base_predict_proba(x[:10]).mean(0))
    assert set(av.predict(x[:10])) <= set(y)


def test_state_round_trip_without_pickle(fitted, data, tmp_path):
    x = data[0]
    ens = DBMMEnsemble(calibrate=True, knn_max_samples=300).fit(data[0], data[1], data[2])
    assert ens.members_[2].train_x.shape[0] <= 310
    params, arrays = ens.get_state()
    np.savez(tmp_path / "m.npz", **arrays)
    with np.load(tmp_path / "m.npz", allow_pickle=False) as loaded:
        again = DBMMEnsemble.from_state(params, dict(loaded))
    np.testing.assert_array_equal(again.base_predict_proba(x[:50]), ens.base_predict_proba(x[:50]))
    np.testing.assert_array_equal(again.predict(x[:50]), ens.predict(x[:50]))
    broken = dict(arrays, weights=np.array([1.0]))
    with pytest.raises(ValueError):
        DBMMEnsemble.from_state(params, broken)


# ---------------------------------------------------------------------- filter
def one_hot_ish(label, n_classes, confidence):
    p = np.full(n_classes, (1 - confidence) / (n_classes - 1))
    p[label] = confidence
    return p


def test_first_frame_equals_the_weighted_mixture(fitted, data):
    ens = fitted[True]
    base = ens.base_predict_proba(data[0][:1])                    # (n_base, 1, C)
    post = ens.make_filter().update(base[:, 0])
    np.testing.assert_allclose(post, ens.predict_proba(data[0][:1])[0], atol=1e-15)


def test_posteriors_and_weights_sum_to_one(fitted, data):
    ens = fitted[False]
    post, w = ens.make_filter().filter_sequence(ens.base_predict_proba(data[0][:120]),
                                                return_weights=True)
    np.testing.assert_allclose(post.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-12)
    assert (post >= 0).all() and (w > 0).all()


def test_filter_sequence_equals_the_update_loop(fitted, data):
    ens = fitted[True]
    base = ens.base_predict_proba(data[0][:80])
    batch = ens.make_filter().filter_sequence(base)
    f = ens.make_filter()
    loop = np.array([f.update(base[:, t]) for t in range(base.shape[1])])
    assert np.array_equal(batch, loop)


def test_confident_right_classifier_gains_weight_uniform_one_loses():
    n_classes, frames = 4, 30
    f = DBMMFilter([1 / 3, 1 / 3, 1 / 3], memory=5, floor=0.01, weight_mixing=0.1)
    for t in range(frames):
        truth = (t // 10) % n_classes
        confident = one_hot_ish(truth, n_classes, 0.95)
        middling = one_hot_ish(truth, n_classes, 0.5)
        uniform = np.full(n_classes, 1 / n_classes)
        f.update(np.stack([confident, middling, uniform]))
        if t < 5:
            np.testing.assert_allclose(f.weights, 1 / 3)           # t <= s: initial weights
    assert f.weights[0] > 1 / 3 > f.weights[2]
    assert f.weights[0] > f.weights[1] > f.weights[2]
    assert f.weights.sum() == pytest.approx(1.0)
    assert f.weights[2] >= 0.1 / 3 - 1e-12                          # the mixing bound


def test_class_switch_is_followed_within_bounded_frames():
    n_classes = 5
    inputs = [np.stack([one_hot_ish(0, n_classes, 1.0)] * 3)] * 100 \
        + [np.stack([one_hot_ish(3, n_classes, 0.9)] * 3)] * 30
    base = np.stack(inputs, axis=1)                                # (3, T, C)
    guarded = DBMMFilter([0.2, 0.5, 0.3]).filter_sequence(base)
    switch = np.argmax(np.argmax(guarded[100:], axis=1) == 3)
    assert np.argmax(guarded[99]) == 0
    assert 0 <= switch <= 3 and np.all(np.argmax(guarded[100 + switch:], axis=1) == 3)
    literal = DBMMFilter([0.2, 0.5, 0.3], floor=0.0, weight_mixing=0.0).filter_sequence(base)
    assert np.all(np.argmax(literal[100:], axis=1) == 0)          # locked in without the floor


def test_filter_reset_and_bad_input():
    f = DBMMFilter([0.5, 0.5])
    p = np.stack([one_hot_ish(1, 3, 0.8), one_hot_ish(2, 3, 0.6)])
    first = f.update(p)
    f.update(p)
    f.reset()
    assert np.array_equal(f.update(p), first)
    with pytest.raises(ValueError):
        f.update(p[:1])
    with pytest.raises(ValueError):
        f.update(-p)
    with pytest.raises(ValueError):
        f.update(np.full((2, 3), np.nan))
    with pytest.raises(ValueError):
        DBMMFilter([0.5, 0.5], floor=0.5).update(p)               # floor above 1/C
    with pytest.raises(ValueError):
        DBMMFilter([0.0, 0.0])
    zero_rows = f.update(np.zeros((2, 3)))                         # no information: uniform rows
    assert np.isfinite(zero_rows).all() and zero_rows.sum() == pytest.approx(1.0)


def test_member_subset_for_the_online_robot(fitted, data):
    """Section 5.2's robot ran NBC + SVM only: a subset of members and renormalised weights."""
    ens = fitted[True]
    idx = ens.member_indices(["NBC", "SVM"])
    full = ens.base_predict_proba_row(data[0][0])
    np.testing.assert_array_equal(ens.base_predict_proba_row(data[0][0], members=idx), full[idx])
    f = ens.make_filter(members=idx)
    np.testing.assert_allclose(f.initial_weights, ens.weights_[idx] / ens.weights_[idx].sum())
    with pytest.raises(ValueError):
        ens.member_indices(["ANN"])


# ------------------------------------------------------------------ the ANN (paper)
@pytest.fixture(scope="module")
def paper_data():
    """Noisy labels, so that the network can overfit its training groups."""
    x, y = make_classification(n_samples=600, n_features=12, n_informative=6, n_classes=3,
                               n_clusters_per_class=1, flip_y=0.3, random_state=0)
    return x, np.array(["sit", "stand", "walk"])[y], np.arange(len(y)) // 30


@pytest.fixture(scope="module")
def paper_fitted(paper_data):
    x, y, g = paper_data
    return DBMMEnsemble(base=PAPER_BASE, random_state=1).fit(x, y, groups=g)


def test_ann_member_reproduces_mlp_predict_proba(paper_data, paper_fitted):
    """The ANN member's arrays (tanh hidden layer, softmax output) compute exactly what the
    fitted MLPClassifier computes, batch and per row, for several classes and for two."""
    x, y, g = paper_data
    ens = paper_fitted
    i = ens.base_names_.index("ANN")
    net = ens.estimators_[i].network_
    assert net.hidden_layer_sizes == (40,) and net.activation == "tanh"
    assert net.out_activation_ == "softmax"
    ours = ens.members_[i].scores(x[:300])                  # before the Platt sigmoids
    np.testing.assert_allclose(ours, net.predict_proba(x[:300]), rtol=0, atol=1e-12)
    rows = np.stack([ens.base_predict_proba_row(r)[i] for r in x[:20]])
    np.testing.assert_allclose(rows, ens.base_predict_proba(x[:20])[i], rtol=0, atol=1e-12)
    two = np.isin(y, ["sit", "walk"]) & (g < 10)
    binary = DBMMEnsemble(base=("ANN",), calibrate=False).fit(x[two], y[two], groups=g[two])
    net = binary.estimators_[0].network_
    assert net.out_activation_ == "logistic"
    np.testing.assert_allclose(binary.base_predict_proba(x[:100])[0], net.predict_proba(x[:100]),
                               rtol=0, atol=1e-12)


def test_ann_early_stopping_validates_on_held_out_training_groups_only(monkeypatch):
    """Spy on what the network trains on and what it is validated on: the validation rows
    are whole groups of the training data, none of whose groups it ever trains on; the
    weights kept are those of the best validation epoch."""
    from sklearn.neural_network import MLPClassifier
    rng = np.random.default_rng(5)
    n = 600
    groups = np.arange(n) // 40                            # 15 groups ("subjects")
    y = rng.integers(0, 3, size=n)
    x = np.column_stack([np.arange(n), y[:, None] + rng.normal(scale=0.8, size=(n, 4))])
    trained_ids, scored_ids = set(), set()
    fit, proba = MLPClassifier.partial_fit, MLPClassifier.predict_proba

    def spy_fit(self, X, *args, **kwargs):
        trained_ids.update(X[:, 0].astype(int).tolist())
        return fit(self, X, *args, **kwargs)

    def spy_proba(self, X):
        scored_ids.update(X[:, 0].astype(int).tolist())
        return proba(self, X)

    monkeypatch.setattr(MLPClassifier, "partial_fit", spy_fit)
    monkeypatch.setattr(MLPClassifier, "predict_proba", spy_proba)
    training = groups < 10                                 # groups 10-14: the "test" data
    ann = NeuralNetClassifier(max_epochs=30, random_state=2).fit(x[training], y[training],
                                                                 groups=groups[training])
    val_groups = set(groups[training][ann.validation_rows_].tolist())
    assert len(val_groups) == 2                            # 20% of 10 groups
    assert scored_ids == set(np.flatnonzero(np.isin(groups, sorted(val_groups))).tolist())
    assert not {int(groups[i]) for i in trained_ids} & val_groups
    assert {int(groups[i]) for i in trained_ids} | val_groups == set(range(10))
    assert 1 <= ann.best_epoch_ <= len(ann.validation_score_) <= 30
    assert ann.validation_score_[ann.best_epoch_ - 1] == ann.validation_score_.max()
    monkeypatch.undo()
    again = NeuralNetClassifier(max_epochs=30, random_state=2).fit(x[training], y[training],
                                                                   groups=groups[training])
    np.testing.assert_array_equal(again.predict_proba(x[:50]), ann.predict_proba(x[:50]))


def test_given_out_of_fold_scores_equal_the_computed_ones(paper_data, paper_fitted):
    x, y, g = paper_data
    y_idx = np.unique(y, return_inverse=True)[1]
    oof = out_of_fold_scores(PAPER_BASE, x, y_idx, 3, training_folds(y_idx, g, 5), g,
                             random_state=1)
    own = paper_fitted
    given = DBMMEnsemble(base=PAPER_BASE, random_state=1).fit(x, y, groups=g, out_of_fold=oof)
    np.testing.assert_array_equal(given.weights_, own.weights_)
    np.testing.assert_array_equal(given.base_predict_proba(x[:100]), own.base_predict_proba(x[:100]))
    with pytest.raises(ValueError, match="out_of_fold"):
        DBMMEnsemble(base=PAPER_BASE).fit(x, y, groups=g, out_of_fold=oof[:2])


def test_ann_state_round_trip_without_pickle(paper_data, paper_fitted, tmp_path):
    x = paper_data[0]
    ens = paper_fitted
    params, arrays = ens.get_state()
    assert params["base"] == ["NBC", "SVM", "ANN"]
    np.savez(tmp_path / "m.npz", **arrays)
    with np.load(tmp_path / "m.npz", allow_pickle=False) as loaded:
        again = DBMMEnsemble.from_state(params, dict(loaded))
    np.testing.assert_array_equal(again.base_predict_proba(x[:50]), ens.base_predict_proba(x[:50]))
    broken = {k: v for k, v in arrays.items() if k != "member2.w_out"}
    with pytest.raises(KeyError):
        DBMMEnsemble.from_state(params, broken)
