"""Offline evaluation: protocols, features per sequence, metrics, results.json, confusion plots.

Cross-validation (``cross_validate``) reproduces thesis chapter 5.1: features of every
sequence (eq. 3.4-3.7, computed once per sequence and cached), the moving average of
eq. 3.8 per sequence (offline data only), then in every fold a min-max normaliser
(eq. 3.9) and the base classifiers fitted on the training sequences only. One fit of the
base classifiers per fold serves all five methods:

* ``NBC``, ``SVM``, ``kNN``: each base classifier's posterior, frame by frame;
* ``AV``: the plain average of the base posteriors;
* ``DBMM``: the recursive filter (eq. 2.21-2.26) run over each test sequence from a
  uniform prior (reset at every sequence).

Metrics (thesis table 5.1): frame-level accuracy, macro precision and macro recall over
all test frames of all folds pooled, per-class precision and recall, the confusion matrix
(rows true, columns predicted, frame counts). ``sequence_accuracy``: the class of the
final DBMM posterior for DBMM (the thesis's rule, section 3.3; DBMM also reports
``sequence_accuracy_majority``), the majority of frame decisions for the other methods,
against the sequence's main label.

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
import json
import os
import pathlib
import platform
from dataclasses import dataclass, field
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from .features import FeatureExtractor
from .preprocessing import MinMaxNormalizer, moving_average, stream_breaks
from .sequence_io import Sequence, atomic_write_text
from .tracking import ListenerConfig

LOST_TIMEOUT_S = ListenerConfig.lost_timeout  # tf_listener's default (config/tf_listener.yaml)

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
    from . import features, preprocessing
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
    from .dbmm import DBMMEnsemble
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
# Metrics

def compute_metrics(y_true, y_pred, classes, seq_true=None, seq_pred=None) -> Dict[str, object]:
    """Frame-level accuracy, macro precision/recall (thesis table 5.1), per class, confusion."""
    from sklearn.metrics import confusion_matrix, precision_recall_fscore_support
    labels = np.arange(len(classes))
    y_true = np.asarray(y_true, dtype=int)
    y_pred = np.asarray(y_pred, dtype=int)
    if len(y_true) == 0:
        out = {"accuracy": float("nan"), "precision": float("nan"), "recall": float("nan"),
               "per_class": {c: {"precision": float("nan"), "recall": float("nan"), "frames": 0}
                             for c in classes},
               "confusion": np.zeros((len(classes), len(classes)), dtype=int).tolist(), "frames": 0}
        if seq_true is not None:
            out["sequence_accuracy"] = float(np.mean(np.asarray(seq_true) == np.asarray(seq_pred))) \
                if len(seq_true) else float("nan")
            out["sequences"] = int(len(seq_true))
        return out
    present = np.isin(labels, y_true)
    precision, recall, _f, support = precision_recall_fscore_support(
        y_true, y_pred, labels=labels, zero_division=0)
    out: Dict[str, object] = {
        "accuracy": float(np.mean(y_true == y_pred)) if len(y_true) else float("nan"),
        # Macro averages over the classes that occur in the test frames.
        "precision": float(np.mean(precision[present])) if present.any() else float("nan"),
        "recall": float(np.mean(recall[present])) if present.any() else float("nan"),
        "per_class": {c: {"precision": float(p), "recall": float(r), "frames": int(s)}
                      for c, p, r, s in zip(classes, precision, recall, support)},
        "confusion": confusion_matrix(y_true, y_pred, labels=labels).tolist(),
        "frames": int(len(y_true)),
    }
    if seq_true is not None:
        seq_true = np.asarray(seq_true, dtype=int)
        seq_pred = np.asarray(seq_pred, dtype=int)
        out["sequence_accuracy"] = float(np.mean(seq_true == seq_pred)) if len(seq_true) else float("nan")
        out["sequences"] = int(len(seq_true))
    return out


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


# --------------------------------------------------------------------------------------
# Output: results.json, confusion plots, Markdown

def library_versions() -> Dict[str, str]:
    import matplotlib
    import scipy
    import sklearn
    versions = {"python": platform.python_version(), "numpy": np.__version__,
                "scipy": scipy.__version__, "scikit-learn": sklearn.__version__,
                "matplotlib": matplotlib.__version__}
    try:
        import skops
        versions["skops"] = skops.__version__
    except ImportError:
        pass
    return versions


def code_version() -> Dict[str, object]:
    """The feature version and, when run from a git checkout, the commit and whether the
    recognition-core files differ from it (so a figure can be traced to its code)."""
    import subprocess
    from .features import FEATURE_VERSION
    out: Dict[str, object] = {"feature_version": FEATURE_VERSION}
    repo = pathlib.Path(__file__).resolve().parents[2]
    try:
        out["git_commit"] = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], check=True,
                                           capture_output=True, text=True, timeout=10).stdout.strip()
        core = [f"src/assisted_living/{m}.py" for m in
                ("features", "preprocessing", "dbmm", "decision", "datasets", "evaluation", "model")]
        dirty = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--"] + core,
                               check=True, capture_output=True, text=True, timeout=10).stdout
        out["uncommitted_changes"] = sorted(line[3:] for line in dirty.splitlines())
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def write_results(out_dir, results: Mapping[str, object]) -> pathlib.Path:
    """``out_dir/results.json`` (atomic, sorted keys, NaN written as null)."""
    path = pathlib.Path(out_dir) / "results.json"
    atomic_write_text(path, json.dumps(_json_safe(results), indent=2, sort_keys=True) + "\n")
    return path


def _json_safe(value):
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return None if not np.isfinite(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    return value


def plot_confusion(path, confusion, classes, title: str) -> pathlib.Path:
    """A labelled heat map of the row-normalised confusion matrix (percent of each true
    class), like thesis figure 5.1: true class down, predicted across, every cell printed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cm = np.asarray(confusion, dtype=float)
    rows = cm.sum(axis=1, keepdims=True)
    pct = np.divide(100.0 * cm, rows, out=np.zeros_like(cm), where=rows > 0)
    n = len(classes)
    size = max(5.0, 0.62 * n + 2.5)
    fig, ax = plt.subplots(figsize=(size + 1.0, size))
    image = ax.imshow(pct, cmap="Blues", vmin=0, vmax=100)
    ax.set_xticks(range(n))
    ax.set_yticks(range(n))
    ax.set_xticklabels(classes, rotation=45, ha="right", fontsize=9)
    ax.set_yticklabels(classes, fontsize=9)
    ax.set_xlabel("predicted class")
    ax.set_ylabel("true class")
    ax.set_title(title, fontsize=10)
    font = 8 if n <= 12 else 6
    for i in range(n):
        for j in range(n):
            if rows[i, 0] == 0:
                continue
            ax.text(j, i, f"{pct[i, j]:.1f}" if pct[i, j] >= 0.05 else "0",
                    ha="center", va="center", fontsize=font,
                    color="white" if pct[i, j] > 55 else "black")
    fig.colorbar(image, ax=ax, fraction=0.046, pad=0.04, label="% of the true class's frames")
    fig.tight_layout()
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _pct(value) -> str:
    return "n/a" if value is None or not np.isfinite(value) else f"{100 * value:.2f}%"


def markdown_table(methods: Mapping[str, Mapping[str, object]], title: str = "") -> str:
    """A Markdown table: method, frame accuracy, macro precision, macro recall, sequence accuracy."""
    lines = [f"**{title}**", ""] if title else []
    lines += ["| method | accuracy | precision | recall | sequence accuracy |",
              "|---|---|---|---|---|"]
    for name, m in methods.items():
        lines.append(f"| {name} | {_pct(m.get('accuracy'))} | {_pct(m.get('precision'))} | "
                     f"{_pct(m.get('recall'))} | {_pct(m.get('sequence_accuracy'))} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# A fixed, trained model over a dataset (no retraining)

def delivered_blocks(seq: Sequence, lost_timeout_s: float) -> List[Tuple[np.ndarray, bool]]:
    """What reaches classifica of ``seq`` online: ``[(frame indices, ends_lost)]``.

    tf_listener drops the frames without a tracked torso and reports the person lost when
    none of their joints has been seen for ``lost_timeout_s`` (a stretch of frames with no
    valid joint, or a gap in the stamps); classifica then restarts. So a block is a run of
    frames with a valid torso between two losses; ``ends_lost`` says a loss ended it (the
    last block of a sequence ends with the sequence instead, unless nothing is seen over
    its last ``lost_timeout_s``).
    """
    times = np.asarray(seq.times, dtype=float)
    seen = np.flatnonzero(seq.valid.any(axis=1))
    torso = seq.valid[:, seq.model.torso_index]
    blocks, current = [], []
    for n, k in enumerate(seen):
        if torso[k]:
            current.append(k)
        nxt = seen[n + 1] if n + 1 < len(seen) else None
        if nxt is not None and (times[nxt] < times[k] or times[nxt] - times[k] > lost_timeout_s):
            if current:
                blocks.append((np.array(current, dtype=int), True))
            current = []
    if current:  # nothing seen over the end of the sequence for long: lost there too
        ends_lost = len(seen) > 0 and times[-1] - times[seen[-1]] > lost_timeout_s
        blocks.append((np.array(current, dtype=int), bool(ends_lost)))
    return blocks


def model_stream(model, seq: Sequence, decider=None, base: Optional[SequenceType[str]] = None,
                 kinematic_check: Optional[Mapping[str, float]] = {},
                 lost_timeout_s: float = LOST_TIMEOUT_S):
    """What the online recogniser would output over ``seq``: (posteriors (T, C), events).

    The frames that reach classifica (:func:`delivered_blocks`) are pushed through
    ``model.StreamingRecognizer(model, base=base, kinematic_check=...)``, with ``lost()``
    where the tracker would lose the person (a unit test checks the equality), but with
    the features and base classifiers computed per block of frames, which is much faster.
    The window left open at the end is decided (``flush``). A frame that does not reach
    classifica keeps the previous frame's posterior (uniform before the first one).
    ``base``: the base classifiers used (default all). ``kinematic_check``: as for
    StreamingRecognizer (None: posterior alone).
    """
    decider = decider or model.make_decider()
    decider.reset()
    extractor = model.extractor()
    members = model.ensemble.member_indices(base) if base else None
    dbmm_filter = model.ensemble.make_filter(members=members)
    check = None if kinematic_check is None else model.make_risk_check(**kinematic_check)
    n_classes = len(model.classes)
    posteriors = np.full((len(seq), n_classes), np.nan)
    events = []
    for frames, ends_lost in delivered_blocks(seq, lost_timeout_s):
        times = seq.times[frames]
        supported = [None] * len(frames)
        for start, end in stream_breaks(times, decider.max_gap_s):
            idx = frames[start:end]
            feats = extractor.transform(seq.positions[idx], seq.valid[idx], seq.times[idx])
            base_probas = model.ensemble.base_predict_proba(model.normalizer.transform(feats))
            if members is not None:
                base_probas = base_probas[members]
            posteriors[idx] = dbmm_filter.filter_sequence(base_probas)
            if check is not None:
                check.reset()
                for n, i in zip(range(start, end), idx):
                    supported[n] = check.push(seq.positions[i], seq.valid[i], seq.times[i])
        for i, support in zip(frames, supported):
            events.extend(decider.update(seq.times[i], posteriors[i], support))
            posteriors[i] = decider.evidence_posterior(posteriors[i], support)
        if ends_lost:  # the check restarts with the next block's first break
            events.extend(decider.lost(check.lost() if check is not None else frozenset()))
    last = decider.flush()
    if last is not None:
        events.append(last)
    previous = np.full(n_classes, 1.0 / n_classes)
    for i in range(len(seq)):  # frames that did not reach classifica keep the last posterior
        if np.isnan(posteriors[i, 0]):
            posteriors[i] = previous
        previous = posteriors[i]
    return posteriors, events


def _duration_s(seq: Sequence) -> float:
    """Seconds a sequence covers: first to last stamp plus one nominal frame period."""
    if len(seq) == 0:
        return 0.0
    return float(seq.times[-1] - seq.times[0]) + 1.0 / float(seq.rate_hz)


def evaluate_model(model, sequences: SequenceType[Sequence], label_map: Mapping[str, str],
                   progress: bool = True, base: Optional[SequenceType[str]] = None,
                   kinematic_check: Optional[Mapping[str, float]] = {}) -> Dict[str, object]:
    """Run a trained ``model`` unchanged over ``sequences``, as the robot would.

    ``label_map`` maps dataset labels to model classes (empty: labels that are model
    classes map to themselves). Frames whose label is not mapped are not scored; they,
    like every frame, count for false alarms. Returns the results.json content (method
    ``model``): frame metrics, ``sequence_accuracy`` (argmax of the final posterior),
    ``window_accuracy`` (each decision of the window rule against the majority mapped
    label of its frames; early risk decisions excluded), ``sequence_accuracy_majority``
    (the majority of the sequence's scored frames: right for clips labelled as a whole),
    per class; and for each risk
    class ``false_alarms`` and ``false_alarms_per_hour`` over ``hours_scanned`` (all
    frames): a decision of the risk class at a frame whose true label is not that class.
    An early decision and the window decision after it in the same window count once.
    ``base`` restricts the DBMM to some base classifiers, like the node's
    ``base_classifiers`` parameter; ``kinematic_check`` as in :func:`model_stream`.
    The sequence-level truth is the mapped label of the last frame (what the final
    posterior should say; a synthetic confounder ends standing).
    """
    from tqdm import tqdm
    classes = list(model.classes)
    mapping = dict(label_map) if label_map else {c: c for c in classes}
    bad = sorted({v for v in mapping.values() if v not in classes})
    if bad:
        raise ValueError(f"--map targets {bad} are not classes of the model {classes}")
    lookup = {c: i for i, c in enumerate(classes)}
    y_true, y_pred, s_true, s_pred, w_true, w_pred = [], [], [], [], [], []
    s_majority = []
    risk = list(model.risk_classes)
    false_alarms = {r: 0 for r in risk}
    alarm_examples: Dict[str, List[str]] = {r: [] for r in risk}
    seconds = 0.0
    unmapped_seconds = 0.0
    decider = model.make_decider()
    per_sequence = []
    for seq in tqdm(sequences, desc="model", unit="seq", disable=not progress, leave=False):
        truth = np.array([lookup.get(mapping.get(str(l), ""), -1) for l in seq.labels])
        posteriors, events = model_stream(model, seq, decider, base=base,
                                          kinematic_check=kinematic_check)
        duration = _duration_s(seq)
        seconds += duration
        if not (truth >= 0).any():
            unmapped_seconds += duration
        scored = truth >= 0
        y_true.append(truth[scored])
        y_pred.append(posteriors.argmax(axis=1)[scored])
        seq_class = int(truth[-1]) if len(truth) else -1
        if seq_class >= 0:
            s_true.append(seq_class)
            s_pred.append(int(posteriors[-1].argmax()))
            frame_classes = posteriors.argmax(axis=1)[scored]
            s_majority.append(int(np.bincount(frame_classes, minlength=len(classes)).argmax()))
        early_windows: Dict[str, List[Tuple[float, float]]] = {r: [] for r in risk}
        for event in events:
            if not hasattr(event, "label"):
                continue  # a Discontinuity
            inside = (seq.times >= event.window_start) & (seq.times <= event.window_end)
            if not event.early:
                labels = truth[inside & scored]
                if len(labels):
                    w_true.append(int(np.bincount(labels).argmax()))
                    w_pred.append(lookup[event.label])
            if event.label in false_alarms:
                frame = int(np.searchsorted(seq.times, event.window_end, side="right")) - 1
                frame = min(max(frame, 0), len(seq) - 1)
                if truth[frame] == lookup[event.label]:
                    continue
                if event.early:
                    early_windows[event.label].append(event.window_end)
                elif any(event.window_start <= t <= event.window_end for t in early_windows[event.label]):
                    continue  # the same alarm, already raised early in this window
                false_alarms[event.label] += 1
                if len(alarm_examples[event.label]) < 20:
                    alarm_examples[event.label].append(
                        f"{seq.source or seq.extra.get('recording', '?')} ({seq.activity}) at "
                        f"{event.window_end - seq.times[0]:.1f} s{' early' if event.early else ''}")
        per_sequence.append({"recording": seq.extra.get("recording", ""), "activity": seq.activity,
                             "mapped": mapping.get(seq.activity), "frames": len(seq),
                             "final": classes[int(posteriors[-1].argmax())]})
    metrics = compute_metrics(np.concatenate(y_true) if y_true else [],
                              np.concatenate(y_pred) if y_pred else [], classes, s_true, s_pred)
    metrics["window_accuracy"] = float(np.mean(np.array(w_true) == np.array(w_pred))) if w_true else None
    metrics["windows"] = len(w_true)
    metrics["sequence_accuracy_majority"] = \
        float(np.mean(np.array(s_true) == np.array(s_majority))) if s_true else None
    for i, c in enumerate(classes):
        seq_mask = np.array(s_true) == i
        win_mask = np.array(w_true) == i
        metrics["per_class"][c]["sequence_accuracy"] = \
            float(np.mean(np.array(s_pred)[seq_mask] == i)) if seq_mask.any() else None
        metrics["per_class"][c]["sequence_accuracy_majority"] = \
            float(np.mean(np.array(s_majority)[seq_mask] == i)) if seq_mask.any() else None
        metrics["per_class"][c]["sequences"] = int(seq_mask.sum())
        metrics["per_class"][c]["window_accuracy"] = \
            float(np.mean(np.array(w_pred)[win_mask] == i)) if win_mask.any() else None
        metrics["per_class"][c]["windows"] = int(win_mask.sum())
    hours = seconds / 3600.0
    for r in risk:
        metrics["per_class"][r]["false_alarms"] = false_alarms[r]
        metrics["per_class"][r]["false_alarms_per_hour"] = false_alarms[r] / hours if hours > 0 else None
        metrics["per_class"][r]["false_alarm_examples"] = alarm_examples[r]
    return {
        "mode": "fixed-model", "classes": classes, "risk_classes": risk,
        "label_map": mapping, "methods": {"model": metrics}, "sequences": len(sequences),
        "frames": int(sum(len(s) for s in sequences)), "hours_scanned": hours,
        "hours_unmapped": unmapped_seconds / 3600.0,
        "false_alarms_per_hour": {r: metrics["per_class"][r]["false_alarms_per_hour"] for r in risk},
        "feature_set": model.feature_set, "joint_model": model.joint_model,
        "parameters": {"features": model.feature_params, "decision": model.decision_params,
                       "initial_weights": model.initial_weights.tolist(),
                       "base_classifiers": list(base) if base else list(model.ensemble.base_names_)},
        "per_sequence": per_sequence, "folds": 0, "protocol": "fixed model",
    }


def false_alarm_table(results: Mapping[str, object]) -> str:
    """Markdown: false alarms of each risk class over the hours scanned."""
    per_class = results["methods"]["model"]["per_class"]
    lines = [f"Hours scanned: {results['hours_scanned']:.3f}", "",
             "| risk class | false alarms | per hour |", "|---|---|---|"]
    for r in results["risk_classes"]:
        rate = per_class[r]["false_alarms_per_hour"]
        lines.append(f"| {r} | {per_class[r]['false_alarms']} | "
                     f"{'n/a' if rate is None else f'{rate:.2f}'} |")
    return "\n".join(lines)


def confusion_markdown(confusion, classes, digits: int = 1) -> str:
    """A Markdown table of the row-normalised confusion matrix in percent (rows: true)."""
    cm = np.asarray(confusion, dtype=float)
    rows = cm.sum(axis=1, keepdims=True)
    pct = np.divide(100.0 * cm, rows, out=np.zeros_like(cm), where=rows > 0)
    lines = ["| true \\ predicted | " + " | ".join(classes) + " |",
             "|---|" + "---|" * len(classes)]
    for name, row in zip(classes, pct):
        cells = [f"**{v:.{digits}f}**" if i == j else f"{v:.{digits}f}"
                 for j, (i, v) in enumerate(zip([classes.index(name)] * len(row), row))]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
