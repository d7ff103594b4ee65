"""Cross-validation of the base classifiers, AV and the DBMM: thesis chapter 5.1.

Features of every sequence (eq. 3.4-3.7, computed once per sequence and cached), the
moving average of eq. 3.8 per sequence (offline data only), then in every fold a min-max
normaliser (eq. 3.9) and the base classifiers fitted on the training sequences only. One
fit of the base classifiers per fold serves all five methods:

* ``NBC``, ``SVM``, ``kNN``: each base classifier's posterior, frame by frame;
* ``AV``: the plain average of the base posteriors;
* ``DBMM``: the recursive filter (eq. 2.21-2.26) run over each test sequence from a
  uniform prior (reset at every sequence).

Metrics (:mod:`.metrics`) over all test frames of all folds pooled. ``sequence_accuracy``:
the class of the final DBMM posterior for DBMM (the thesis's rule, section 3.3; DBMM also
reports ``sequence_accuracy_majority``), the majority of frame decisions for the other
methods, against the sequence's main label.

Protocols (``make_folds``):

* ``new-person``: leave one subject out (thesis 5.1.1, CAD-60, the project format);
* ``loso``: leave one sequence *file* out (``extra['recording']``): UTKinect's 20 tests
  of 5.1.2, each leaving out one subject/trial file with its ~10 action segments;
* ``cross-subject``: MSR-Action3D, odd subjects train, even subjects test (one fold);
* ``cross-subject-all``: the 252 ways of training on 5 of the 10 subjects and testing on
  the other 5; metrics are the mean over splits (``accuracy_std`` their spread).
"""
import hashlib
import itertools
import os
import pathlib
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from ..features import FeatureExtractor
from ..preprocessing import MinMaxNormalizer, moving_average
from ..sequence_io import Sequence
from .metrics import compute_metrics

METHODS = ("NBC", "SVM", "kNN", "AV", "DBMM")
BASE_METHODS = ("NBC", "SVM", "kNN")
PROTOCOLS = ("new-person", "loso", "cross-subject", "cross-subject-all")
DEFAULT_PROTOCOL = {"cad60": "new-person", "project": "new-person", "utkinect": "loso",
                    "florence3d": "new-person",
                    "msr_action3d": "cross-subject"}
THESIS_WINDOW_S = 10 / 30.0
"""t_w = 10 frames at 30 fps (section 3.2)."""


def default_window(dataset: str, rate_hz: float) -> int:
    """t_w in frames: 1 on UTKinect (thesis 5.1.2: its shortest segment has 5 frames),
    else the thesis's 10 frames at 30 fps kept as 1/3 s (5 frames on MSR-Action3D's 15 fps)."""
    if dataset == "utkinect":
        return 1
    return max(1, int(round(THESIS_WINDOW_S * rate_hz)))


def parse_label_map(text: Optional[str]) -> Dict[str, str]:
    """``'a=b,c=d'`` -> {'a': 'b', 'c': 'd'}; labels may hold spaces, not ``=`` or ``,``."""
    mapping: Dict[str, str] = {}
    if not text:
        return mapping
    for item in text.split(","):
        if not item.strip():
            continue
        source, sep, target = item.partition("=")
        if not sep or not source.strip() or not target.strip():
            raise ValueError(f"--map entries must be 'dataset label=model class', got {item!r}")
        if source.strip() in mapping:
            raise ValueError(f"--map names {source.strip()!r} twice")
        mapping[source.strip()] = target.strip()
    return mapping


# --------------------------------------------------------------------------------------
# Features, cached per sequence

@dataclass(frozen=True)
class FeatureConfig:
    """How features are made offline: extractor parameters and the smoothing span."""

    window: int
    feature_set: str = "thesis"
    smooth_span: int = 11

    def extractor(self, seq: Sequence) -> FeatureExtractor:
        return FeatureExtractor(seq.joint_model, window=self.window, rate_hz=seq.rate_hz,
                                feature_set=self.feature_set)


def _features_code_digest() -> str:
    from .. import features, preprocessing
    digest = hashlib.sha1()
    for module in (features, preprocessing):
        with open(module.__file__, "rb") as f:
            digest.update(f.read())
    return digest.hexdigest()[:16]


def _sequence_key(seq: Sequence, config: FeatureConfig, code: str) -> str:
    digest = hashlib.sha1()
    for array in (seq.positions, seq.valid, seq.times):
        digest.update(np.ascontiguousarray(array).tobytes())
    digest.update(repr((seq.joint_model, float(seq.rate_hz), config, code)).encode())
    return digest.hexdigest()


def sequence_features(sequences: SequenceType[Sequence], config: FeatureConfig,
                      cache_dir=None, progress: bool = True,
                      context: Optional[Mapping[str, Sequence]] = None) -> List[np.ndarray]:
    """(T_i, F) features of each sequence, moving-averaged with ``config.smooth_span``.

    ``context`` (recording id -> the whole recording, e.g.
    ``datasets.load_utkinect_recordings``): a sequence cut out of a recording
    (``extra['recording']``) gets the rows of the recording's features at its frames, so
    its first frames' speeds use the frames recorded just before it (as a continuous
    sensor stream would) and the moving average runs over the stream instead of stopping
    at the cut. Frames outside the labelled segments are never scored or trained on.

    With ``cache_dir`` each sequence's matrix is kept in ``<cache_dir>/<sha1>.npy``, keyed
    by the sequence's arrays, the configuration and the source of the feature code, so a
    changed extractor never reads stale features. Cache files hold derived data: keep
    them out of the repository (the default is under the git-ignored ``artifacts/``).
    """
    from tqdm import tqdm
    code = _features_code_digest() if cache_dir else ""
    if cache_dir:
        pathlib.Path(cache_dir).mkdir(parents=True, exist_ok=True)
    if context is not None:
        parents = {}
        out = []
        for seq in tqdm(sequences, desc="features", unit="seq", disable=not progress, leave=False):
            key = seq.extra.get("recording")
            if key not in context:
                raise ValueError(f"no context recording {key!r} for sequence {seq.source!r}")
            if key not in parents:
                parents[key] = sequence_features([context[key]], config, cache_dir, False)[0]
            rows = np.flatnonzero(np.isin(context[key].times, seq.times))
            if len(rows) != len(seq):
                raise ValueError(f"sequence {seq.source!r} is not a cut of recording {key!r}")
            out.append(parents[key][rows])
        return out
    out = []
    for seq in tqdm(sequences, desc="features", unit="seq", disable=not progress, leave=False):
        path = pathlib.Path(cache_dir) / (_sequence_key(seq, config, code) + ".npy") if cache_dir else None
        if path is not None and path.is_file():
            try:
                out.append(np.load(path, allow_pickle=False))
                continue
            except (OSError, ValueError):
                pass  # unreadable cache entry: recompute and overwrite
        feats = config.extractor(seq).transform_sequence(seq)
        if config.smooth_span > 1:
            feats = moving_average(feats, span=config.smooth_span)
        if path is not None:
            tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
            np.save(tmp, feats, allow_pickle=False)
            os.replace(tmp, path)
        out.append(feats)
    return out


# --------------------------------------------------------------------------------------
# Protocols

@dataclass
class Fold:
    name: str
    train: np.ndarray
    test: np.ndarray


def _subject_number(subject: str) -> int:
    digits = "".join(ch for ch in subject if ch.isdigit())
    if not digits:
        raise ValueError(f"subject {subject!r} has no number (cross-subject needs sNN)")
    return int(digits)


def make_folds(sequences: SequenceType[Sequence], protocol: str,
               max_splits: Optional[int] = None, seed: int = 0) -> List[Fold]:
    """Train/test sequence indices of each fold of ``protocol`` (see the module docstring).

    ``max_splits`` (``cross-subject-all`` only): a seeded random sample of that many of the
    splits, in their enumeration order, for an estimate when all 252 would take too long.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    index = np.arange(len(sequences))
    if protocol in ("new-person", "loso"):
        key = (lambda s: s.subject) if protocol == "new-person" else \
            (lambda s: s.extra.get("recording", s.subject))
        groups = [key(s) for s in sequences]
        names = sorted(set(groups))
        if len(names) < 2:
            raise ValueError(f"{protocol} needs at least two {'subjects' if protocol == 'new-person' else 'recordings'}, "
                             f"found {names}")
        groups = np.array(groups, dtype=object)
        return [Fold(name, index[groups != name], index[groups == name]) for name in names]
    numbers = np.array([_subject_number(s.subject) for s in sequences])
    subjects = sorted(set(numbers.tolist()))
    if protocol == "cross-subject":
        train = np.isin(numbers, [n for n in subjects if n % 2 == 1])
        if train.all() or not train.any():
            raise ValueError("cross-subject needs both odd and even subject numbers")
        return [Fold("odd-train/even-test", index[train], index[~train])]
    half = len(subjects) // 2
    splits = list(itertools.combinations(subjects, half))
    if max_splits is not None and max_splits < len(splits):
        if max_splits < 1:
            raise ValueError(f"max_splits must be >= 1, got {max_splits}")
        keep = np.sort(np.random.default_rng(seed).choice(len(splits), size=max_splits, replace=False))
        splits = [splits[i] for i in keep]
    folds = []
    for chosen in splits:
        train = np.isin(numbers, chosen)
        folds.append(Fold("train " + ",".join(f"s{n:02d}" for n in chosen), index[train], index[~train]))
    return folds


# --------------------------------------------------------------------------------------
# One fold

def _fit_predict_fold(train_feats, train_labels, train_groups, test_feats, classes, methods,
                      calibrate, memory) -> Dict[str, List[Tuple[np.ndarray, int]]]:
    """Fit on the training frames, predict each test sequence.

    ``train_groups`` (one id per training sequence) keeps the calibration folds inside the
    training data from splitting a sequence (or recording). Returns method -> [(frame
    class indices (T,), sequence class index[, majority class index])] per test sequence:
    DBMM's sequence class is its final posterior's, and it adds the majority of its frames.
    """
    from ..dbmm import DBMMEnsemble
    x_train = np.concatenate(train_feats)
    y_train = np.concatenate(train_labels)
    groups = np.concatenate([np.full(len(f), g) for f, g in zip(train_feats, train_groups)])
    normalizer = MinMaxNormalizer().fit(x_train)
    ensemble = DBMMEnsemble(base=BASE_METHODS, calibrate=calibrate, memory=memory)
    ensemble.fit(normalizer.transform(x_train), np.asarray(classes, dtype=object)[y_train],
                 groups=groups)
    order = _class_order(ensemble.classes_, classes)
    lengths = [len(f) for f in test_feats]
    raw = ensemble.base_predict_proba(normalizer.transform(np.concatenate(test_feats)))
    dbmm_filter = ensemble.make_filter() if "DBMM" in methods else None
    out: Dict[str, List[Tuple[np.ndarray, int]]] = {m: [] for m in methods}
    start = 0
    for length in lengths:
        seq_raw = raw[:, start:start + length]
        start += length
        probas = seq_raw[:, :, order]  # columns in the order of ``classes``
        for i, name in enumerate(BASE_METHODS):
            if name in methods:
                out[name].append(_frames_and_majority(probas[i]))
        if "AV" in methods:
            out["AV"].append(_frames_and_majority(probas.mean(axis=0)))
        if dbmm_filter is not None:
            dbmm_filter.reset()
            posterior = dbmm_filter.filter_sequence(seq_raw)[:, order]
            frames = posterior.argmax(axis=1)
            out["DBMM"].append((frames, int(posterior[-1].argmax()),
                                int(np.bincount(frames, minlength=posterior.shape[1]).argmax())))
    return out


def _class_order(fitted_classes, classes) -> np.ndarray:
    """Column permutation from the ensemble's ``classes_`` to ``classes``."""
    fitted = [str(c) for c in fitted_classes]
    missing = [c for c in classes if c not in fitted]
    if missing:
        raise ValueError(f"training folds lack the classes {missing}")
    return np.array([fitted.index(c) for c in classes])


def _frames_and_majority(posterior) -> Tuple[np.ndarray, int]:
    frames = posterior.argmax(axis=1)
    return frames, int(np.bincount(frames, minlength=posterior.shape[1]).argmax())


# --------------------------------------------------------------------------------------
# Cross-validation

@dataclass
class CrossValidationResult:
    classes: List[str]
    methods: Dict[str, Dict[str, object]]
    folds: int
    per_fold: Dict[str, List[float]] = field(default_factory=dict)


def _label_indices(sequences, classes) -> List[np.ndarray]:
    lookup = {c: i for i, c in enumerate(classes)}
    return [np.array([lookup.get(str(l), -1) for l in s.labels], dtype=int) for s in sequences]


def cross_validate(sequences: SequenceType[Sequence], features: SequenceType[np.ndarray],
                   protocol: str, methods: SequenceType[str] = METHODS, calibrate: bool = True,
                   memory: int = 5, classes: Optional[SequenceType[str]] = None,
                   n_jobs: int = 1, progress: bool = True,
                   max_splits: Optional[int] = None) -> CrossValidationResult:
    """Run ``protocol`` over ``sequences`` (frame labels ``seq.labels``) with their ``features``.

    Frames whose label is not in ``classes`` (default: every label present; classes absent
    from ``sequences`` are dropped, order kept) are left out of training and of the
    scores; a test sequence is still filtered over all its frames.
    Folds run in ``n_jobs`` processes (joblib); results do not depend on ``n_jobs``.
    """
    from tqdm import tqdm
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ValueError(f"unknown methods {unknown}; known: {', '.join(METHODS)}")
    present = {str(l) for s in sequences for l in s.labels}
    classes = sorted(present) if classes is None else [c for c in classes if c in present]
    labels = _label_indices(sequences, classes)
    seq_label = np.array([classes.index(s.activity) if s.activity in classes else -1 for s in sequences])
    folds = make_folds(sequences, protocol, max_splits=max_splits)
    # The calibration folds inside the training data split it like the protocol does:
    # by subject (new-person, cross-subject) or by recording (loso: a UTKinect file of ~10
    # segments), so the out-of-fold posteriors behind the Platt sigmoids and the initial
    # weights see the same kind of novelty as the test.
    unit = [s.extra.get("recording", str(i)) if protocol == "loso" else s.subject
            for i, s in enumerate(sequences)]
    names = sorted(set(unit))
    group = [names.index(u) for u in unit]

    def job(fold: Fold):
        train = [i for i in fold.train if (labels[i] >= 0).any()]
        train_feats = [features[i][labels[i] >= 0] for i in train]
        train_labels = [labels[i][labels[i] >= 0] for i in train]
        test = [i for i in fold.test if (labels[i] >= 0).any()]
        if not test:
            return fold, test, None
        return fold, test, _fit_predict_fold(train_feats, train_labels, [group[i] for i in train],
                                             [features[i] for i in test], classes, methods,
                                             calibrate, memory)

    if n_jobs == 1:
        results = (job(f) for f in folds)
    else:
        from joblib import Parallel, delayed
        results = Parallel(n_jobs=n_jobs, return_as="generator")(delayed(job)(f) for f in folds)
    pooled = {m: ([], [], [], []) for m in methods}
    seq_majority: Dict[str, List[bool]] = {m: [] for m in methods}
    per_fold: Dict[str, List[float]] = {m: [] for m in methods}
    per_fold_metrics: Dict[str, List[Dict[str, object]]] = {m: [] for m in methods}
    for fold, test, predictions in tqdm(results, total=len(folds), desc=f"{protocol} folds",
                                        unit="fold", disable=not progress, leave=False):
        if predictions is None:
            continue
        for m in methods:
            fold_true, fold_pred, fold_seq_true, fold_seq_pred = [], [], [], []
            for i, (frames, seq_pred, *majority) in zip(test, predictions[m]):
                keep = labels[i] >= 0
                fold_true.append(labels[i][keep])
                fold_pred.append(frames[keep])
                if seq_label[i] >= 0:
                    fold_seq_true.append(seq_label[i])
                    fold_seq_pred.append(seq_pred)
                    if majority:
                        seq_majority[m].append(majority[0] == seq_label[i])
            y_true, y_pred = np.concatenate(fold_true), np.concatenate(fold_pred)
            for acc, values in zip(pooled[m], (y_true, y_pred, fold_seq_true, fold_seq_pred)):
                acc.append(np.asarray(values))
            per_fold[m].append(float(np.mean(y_true == y_pred)))
            if protocol == "cross-subject-all":
                per_fold_metrics[m].append(compute_metrics(y_true, y_pred, classes,
                                                           fold_seq_true, fold_seq_pred))
    methods_out = {}
    for m in methods:
        y_true, y_pred, s_true, s_pred = (np.concatenate(v) for v in pooled[m])
        metrics = compute_metrics(y_true, y_pred, classes, s_true, s_pred)
        if protocol == "cross-subject-all":
            # The companion paper's figure: the mean over the 252 splits.
            for key in ("accuracy", "precision", "recall", "sequence_accuracy"):
                values = [fm[key] for fm in per_fold_metrics[m]]
                metrics[f"pooled_{key}"] = metrics[key]
                metrics[key] = float(np.mean(values))
                metrics[f"{key}_std"] = float(np.std(values))
        if seq_majority[m]:
            metrics["sequence_accuracy_majority"] = float(np.mean(seq_majority[m]))
        methods_out[m] = metrics
    return CrossValidationResult(classes=classes, methods=methods_out, folds=len(folds),
                                 per_fold=per_fold)
