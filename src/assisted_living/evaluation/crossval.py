"""Cross-validation of the base classifiers, AV and the DBMM: thesis chapter 5.1.

Features of every sequence (eq. 3.4-3.7, computed once per sequence and cached), the
moving average of eq. 3.8 per sequence (offline data only, thesis features:
:func:`default_smooth_span`), then in every fold a min-max normaliser (eq. 3.9) and the
base classifiers fitted on the training sequences only. The base set is a parameter
(``base``: the thesis's NBC, SVM, kNN by default; the companion paper's NBC, SVM, ANN).
One fit of the base classifiers per fold serves all methods:

* each base classifier (``NBC``, ``SVM``, ``kNN``, ``ANN``): its posterior, frame by frame;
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
  the other 5 (companion paper, thesis appendix A, section V-A); metrics are the mean over
  splits (``accuracy_std`` their spread).

The calibration folds inside each training set fit on their own training groups with
their own min-max (see :func:`cross_validate`), so a fit is shared by every split that
repeats its subject set. Before this, they used the whole training set's min-max, which
let the held-out calibration subject set the range it was scored in (never clipped, unlike
test data) and tied each fit to its split.
"""
import hashlib
import itertools
import os
import pathlib
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from ..dbmm import BASE_CLASSIFIERS, THESIS_BASE
from ..features import FeatureExtractor
from ..preprocessing import MinMaxNormalizer, moving_average
from ..sequence_io import Sequence
from .metrics import compute_metrics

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

THESIS_SMOOTH_SPAN = 11
"""The span of the thesis's offline moving average (eq. 3.8, N = 5, section 3.2)."""
SMOOTHED_FEATURE_SETS = ("thesis", "extended")


def default_smooth_span(feature_set: str) -> int:
    """Eq. 3.8's span for offline features of ``feature_set``: 11 for the thesis's sets
    (section 3.2: N = 5 neighbours on either side, span 2N + 1), 1 (off) for any other:
    the companion paper's pre-processing (thesis appendix A, end of section IV) is the
    min-max normalisation alone, with no moving average."""
    return THESIS_SMOOTH_SPAN if feature_set in SMOOTHED_FEATURE_SETS else 1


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
    """A digest of the source of the feature code: features.py, preprocessing.py and the
    package's modules they use (e.g. spatiotemporal_features.py, skeleton.py)."""
    import sys
    import types
    from .. import features, preprocessing
    package = features.__name__.rpartition(".")[0]
    modules = {features.__name__: features, preprocessing.__name__: preprocessing}
    for module in (features, preprocessing):
        for value in vars(module).values():
            name = value.__name__ if isinstance(value, types.ModuleType) else \
                getattr(value, "__module__", None)
            if isinstance(name, str) and name.startswith(package + ".") and name in sys.modules:
                modules[name] = sys.modules[name]
    digest = hashlib.sha1()
    for name in sorted(modules):
        with open(modules[name].__file__, "rb") as f:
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

@dataclass
class _Frames:
    """The labelled frames of every sequence, concatenated: the rows the folds train on."""

    x: np.ndarray            # (N, F) raw features (before eq. 3.9)
    y: np.ndarray            # (N,) index into ``classes``
    group: np.ndarray        # (N,) calibration unit (subject or recording) of each row
    rows: List[np.ndarray]   # global row indices of each sequence's labelled frames


def _subject_set_scores(frames: _Frames, key: Tuple[int, ...], score_groups, base, n_classes,
                        random_state) -> Tuple[Dict[int, np.ndarray], float]:
    """Fit the base classifiers on the frames of the groups ``key`` alone, min-max
    normalised with their own range (eq. 3.9, as the test data are), and return their raw
    scores on the frames of each group of ``score_groups``: {group: (n_base, n_g, C)}, and
    the CPU seconds spent. A function of ``key`` alone, so one fit serves every split whose
    training set contains these groups."""
    import time
    from ..dbmm import fit_raw_estimator, raw_scores
    started = time.process_time()
    train = np.flatnonzero(np.isin(frames.group, key))
    normalizer = MinMaxNormalizer().fit(frames.x[train])
    x_train = normalizer.transform(frames.x[train])
    estimators = [fit_raw_estimator(name, x_train, frames.y[train], frames.group[train],
                                    None, random_state) for name in base]
    out = {}
    for g in score_groups:
        rows = np.flatnonzero(frames.group == g)
        x = normalizer.transform(frames.x[rows])
        out[int(g)] = np.stack([raw_scores(name, est, x, np.arange(n_classes))
                                for name, est in zip(base, estimators)])
    return out, time.process_time() - started


def _inner_folds(frames: _Frames, outer_rows, cv) -> List[Tuple[Tuple[int, ...], Tuple[int, ...]]]:
    """The calibration folds inside an outer training set (``training_folds``, grouped by
    calibration unit) as (training groups, held-out groups); empty when a fold is not made
    of whole groups (fewer than two groups: folds over frames)."""
    from ..dbmm import training_folds
    groups = frames.group[outer_rows]
    folds = training_folds(frames.y[outer_rows], groups, cv)
    out = []
    for train, test in folds:
        train_groups = tuple(sorted(set(groups[train].tolist())))
        test_groups = tuple(sorted(set(groups[test].tolist())))
        if set(train_groups) & set(test_groups):
            return []
        out.append((train_groups, test_groups))
    return out


def _assemble_out_of_fold(frames: _Frames, outer_rows, inner, scores, n_base, n_classes):
    """(n_base, N_outer, C) raw out-of-fold scores of an outer training set from the
    subject-set scores ``scores[training groups][held-out group]``."""
    oof = np.zeros((n_base, len(outer_rows), n_classes))
    groups = frames.group[outer_rows]
    for train_groups, test_groups in inner:
        for g in test_groups:
            oof[:, groups == g] = scores[train_groups][g]
    return oof


def _fit_predict_fold(frames: _Frames, train_seqs, test_feats, classes, methods, base,
                      calibrate, memory, cv, random_state, shared=None):
    """Fit on the labelled frames of ``train_seqs``, predict each test sequence.

    The calibration folds inside the training data (``training_folds`` by calibration
    unit, so they never split a sequence or recording) fit the base classifiers on their
    own training groups, normalised with those groups' own min-max. ``shared``
    ({training groups: {held-out group: scores}}) holds those fits' scores when computed
    once for all splits; missing ones are fitted here (the same function, the same
    numbers). Returns (method -> [(frame class indices (T,), sequence class index[,
    majority class index])] per test sequence, CPU seconds and number of the inner fits
    done here, the DBMM's initial weights);
    DBMM's sequence class is its final posterior's, and it adds the majority of its frames.
    """
    from ..dbmm import DBMMEnsemble
    outer_rows = np.concatenate([frames.rows[i] for i in train_seqs])
    x_raw = frames.x[outer_rows]
    y_names = np.asarray(classes, dtype=object)[frames.y[outer_rows]]
    groups = frames.group[outer_rows]
    normalizer = MinMaxNormalizer().fit(x_raw)
    ensemble = DBMMEnsemble(base=base, calibrate=calibrate, memory=memory, cv=cv,
                            random_state=random_state)
    fitted = sorted(set(y_names.tolist()))
    columns = np.array([list(classes).index(c) for c in fitted])
    inner = _inner_folds(frames, outer_rows, cv)
    inner_cpu, inner_fits = 0.0, 0
    out_of_fold = None
    if inner:
        scores = dict(shared or {})
        for train_groups, test_groups in inner:
            missing = [g for g in test_groups if g not in scores.get(train_groups, {})]
            if missing:
                computed, cpu = _subject_set_scores(frames, train_groups, missing, base,
                                                    len(classes), random_state)
                scores[train_groups] = {**scores.get(train_groups, {}), **computed}
                inner_cpu += cpu
                inner_fits += 1
        out_of_fold = _assemble_out_of_fold(frames, outer_rows, inner, scores, len(base),
                                            len(classes))[:, :, columns]
    ensemble.fit(normalizer.transform(x_raw), y_names, groups=groups, out_of_fold=out_of_fold)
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
        for i, name in enumerate(base):
            if name in methods:
                out[name].append(_frames_and_majority(probas[i]))
        if "AV" in methods:
            out["AV"].append(_frames_and_majority(probas.mean(axis=0)))
        if dbmm_filter is not None:
            dbmm_filter.reset()
            posterior = dbmm_filter.filter_sequence(seq_raw)[:, order]
            frames_pred = posterior.argmax(axis=1)
            out["DBMM"].append((frames_pred, int(posterior[-1].argmax()),
                                int(np.bincount(frames_pred, minlength=posterior.shape[1]).argmax())))
    return out, inner_cpu, inner_fits, ensemble.weights_


def _fold_job(frames, fold, train, test, test_feats, classes, methods, base, calibrate, memory,
              cv, random_state, shared):
    import time
    started = time.process_time()
    if not test:
        return fold, test, None, None, (0.0, 0.0, 0)
    predictions, inner_cpu, inner_fits, weights = _fit_predict_fold(
        frames, train, test_feats, classes, methods, base, calibrate, memory, cv, random_state,
        shared)
    return fold, test, predictions, weights, (time.process_time() - started - inner_cpu,
                                              inner_cpu, inner_fits)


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
    base: List[str] = field(default_factory=lambda: list(THESIS_BASE))
    timing: Dict[str, float] = field(default_factory=dict)
    initial_weights: List[List[float]] = field(default_factory=list)
    """The DBMM's initial weights (eq. 2.25, in ``base`` order) of each fold with a test."""


def _label_indices(sequences, classes) -> List[np.ndarray]:
    lookup = {c: i for i, c in enumerate(classes)}
    return [np.array([lookup.get(str(l), -1) for l in s.labels], dtype=int) for s in sequences]


def cross_validate(sequences: SequenceType[Sequence], features: SequenceType[np.ndarray],
                   protocol: str, methods: Optional[SequenceType[str]] = None,
                   calibrate: bool = True, memory: int = 5,
                   classes: Optional[SequenceType[str]] = None, n_jobs: int = 1,
                   progress: bool = True, max_splits: Optional[int] = None,
                   base: SequenceType[str] = THESIS_BASE, share_fits: bool = True,
                   cv: int = 5, random_state: int = 0) -> CrossValidationResult:
    """Run ``protocol`` over ``sequences`` (frame labels ``seq.labels``) with their ``features``.

    ``base``: the DBMM's base classifiers (default the thesis's NBC, SVM, kNN; the
    companion paper's: ``dbmm.PAPER_BASE``). ``methods`` (default: ``base`` + AV + DBMM) is a
    subset of those.
    Frames whose label is not in ``classes`` (default: every label present; classes absent
    from ``sequences`` are dropped, order kept) are left out of training and of the
    scores; a test sequence is still filtered over all its frames.

    Inside each training set, the ``cv`` calibration folds (Platt sigmoids and initial
    weights, :mod:`..dbmm`) are grouped like the protocol: by subject, or by recording for
    ``loso``. Each calibration fold fits the base classifiers on its own training groups,
    min-max normalised with those groups' own range, as the test data are normalised with
    the training set's; so a fold's fit depends on its set of groups alone. With
    ``share_fits`` (default) each distinct set is fitted once and serves every split that
    contains it: ``cross-subject-all`` trains on 5 of 10 subjects, its 252 x 5 calibration
    fits are leave-one-subject-out on 4-subject sets, of which there are C(10, 4) = 210.
    ``share_fits=False`` fits them inside every split: the same numbers, slower. (With
    fewer than two groups the ensemble's own folds over frames serve, unshared.)
    Folds (and shared fits) run in ``n_jobs`` processes (joblib); results do not depend
    on ``n_jobs`` or on the order. ``timing`` of the result: ``shared_fits`` and
    ``shared_fit_cpu_s`` (calibration-fold fits done once), ``unshared_fits`` and
    ``unshared_fit_cpu_s`` (done inside a split), ``split_cpu_s`` (the rest of the splits:
    final fits, Platt sigmoids, prediction, DBMM filter), ``wall_s``.
    """
    import time
    from tqdm import tqdm
    started = time.time()
    base = tuple(base)
    unknown_base = [b for b in base if b not in BASE_CLASSIFIERS]
    if unknown_base or not base:
        raise ValueError(f"base must name some of {', '.join(BASE_CLASSIFIERS)}, got {list(base)}")
    allowed = method_names(base)
    methods = list(allowed if methods is None else methods)
    unknown = [m for m in methods if m not in allowed]
    if unknown:
        raise ValueError(f"unknown methods {unknown} for base {','.join(base)}; known: "
                         f"{', '.join(allowed)}")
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
    data = _frames(features, labels, group)

    sides, inner = [], []
    for fold in folds:
        train = [int(i) for i in fold.train if (labels[i] >= 0).any()]
        test = [int(i) for i in fold.test if (labels[i] >= 0).any()]
        sides.append((train, test))
        inner.append(_inner_folds(data, np.concatenate([data.rows[i] for i in train]), cv)
                     if share_fits and train and test else [])
    # the subject (or recording) sets that several splits fit on, each fitted once
    wanted: Dict[Tuple[int, ...], set] = {}
    uses: Dict[Tuple[int, ...], int] = {}
    for fold_inner in inner:
        for train_groups, test_groups in fold_inner:
            wanted.setdefault(train_groups, set()).update(test_groups)
            uses[train_groups] = uses.get(train_groups, 0) + 1
    keys = sorted(k for k in wanted if uses[k] > 1)
    shared: Dict[Tuple[int, ...], Dict[int, np.ndarray]] = {}
    timing = {"shared_fits": len(keys), "shared_fit_cpu_s": 0.0}
    calls = ((_subject_set_scores, (data, k, sorted(wanted[k]), base, len(classes),
                                    random_state)) for k in keys)
    if keys:
        fitted = tqdm(_run(calls, n_jobs), total=len(keys), desc="shared fits", unit="fit",
                      disable=not progress, leave=False)
        for (scores, cpu), k in zip(fitted, keys):   # the generator first: run it to its end
            shared[k] = scores
            timing["shared_fit_cpu_s"] += cpu

    def fold_call(index):
        train, test = sides[index]
        needed = {k: {g: shared[k][g] for g in held_out} for k, held_out in inner[index]
                  if k in shared}
        return _fold_job, (data, folds[index], train, test, [features[i] for i in test],
                           classes, methods, base, calibrate, memory, cv, random_state, needed)

    results = _run((fold_call(i) for i in range(len(folds))), n_jobs)
    timing.update(split_cpu_s=0.0, unshared_fit_cpu_s=0.0, unshared_fits=0)
    pooled = {m: ([], [], [], []) for m in methods}
    seq_majority: Dict[str, List[bool]] = {m: [] for m in methods}
    per_fold: Dict[str, List[float]] = {m: [] for m in methods}
    per_fold_metrics: Dict[str, List[Dict[str, object]]] = {m: [] for m in methods}
    initial_weights: List[List[float]] = []
    for fold, test, predictions, weights, (split_cpu, inner_cpu, inner_fits) in tqdm(
            results, total=len(folds), desc=f"{protocol} folds", unit="fold",
            disable=not progress, leave=False):
        timing["split_cpu_s"] += split_cpu
        timing["unshared_fit_cpu_s"] += inner_cpu
        timing["unshared_fits"] += inner_fits
        if predictions is None:
            continue
        initial_weights.append([float(w) for w in weights])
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
    timing["wall_s"] = time.time() - started
    return CrossValidationResult(classes=classes, methods=methods_out, folds=len(folds),
                                 per_fold=per_fold, base=list(base), timing=timing,
                                 initial_weights=initial_weights)


def method_names(base: SequenceType[str] = THESIS_BASE) -> Tuple[str, ...]:
    """The methods a cross-validation with base classifiers ``base`` reports: each base
    classifier, AV and the DBMM."""
    return tuple(base) + ("AV", "DBMM")


METHODS = method_names()
"""The default methods: the thesis's base classifiers, AV and the DBMM."""


def _frames(features, labels, group) -> _Frames:
    rows, start, xs, ys, gs = [], 0, [], [], []
    for feats, lab, g in zip(features, labels, group):
        keep = lab >= 0
        n = int(keep.sum())
        rows.append(np.arange(start, start + n))
        start += n
        xs.append(np.asarray(feats)[keep])
        ys.append(lab[keep])
        gs.append(np.full(n, g))
    width = np.asarray(features[0]).shape[1] if len(features) else 0
    return _Frames(x=np.concatenate(xs) if xs else np.zeros((0, width)),
                   y=np.concatenate(ys).astype(int) if ys else np.zeros(0, int),
                   group=np.concatenate(gs).astype(int) if gs else np.zeros(0, int), rows=rows)


def _run(calls, n_jobs):
    """Results of ``calls`` in order, in this process or in ``n_jobs`` joblib processes."""
    if n_jobs == 1:
        return (function(*args) for function, args in calls)
    from joblib import Parallel, delayed
    return Parallel(n_jobs=n_jobs, return_as="generator")(delayed(f)(*a) for f, a in calls)
