"""A trained activity model (features + normaliser + DBMM + classes) saved without pickle,
and the per-frame ``StreamingRecognizer`` shared by the online node and offline streaming
evaluation.

A model directory holds three files:

* ``model.json``: format version, the feature parameters (joint model, t_w, rate,
  feature set and its version, feature count and a digest of the feature names), the
  class list, the risk classes, the DBMM parameters and initial weights, the decision
  rule's settings (``DecisionSettings``; classifica's parameters override them), and the
  SHA-256 of ``arrays.npz``;
* ``arrays.npz``: plain numeric arrays (normaliser minimum and maximum, the compiled base
  classifiers of :meth:`DBMMEnsemble.get_state`), read with ``allow_pickle=False``;
* ``manifest.json``: what the model was trained on, library versions, date, command,
  and the metrics seen on the training data (for people, not read back).

Loading executes no code from the files: JSON and ``np.load(allow_pickle=False)`` only,
then reconstruction (``DBMMEnsemble.from_state``, ``MinMaxNormalizer.from_arrays``). A
model made with another feature version, another feature layout, or (when the caller
says which it needs) another joint model is refused with a :class:`ModelError`; so is a
missing, incomplete or corrupt directory.
"""
import dataclasses
import datetime
import hashlib
import json
import os
import pathlib
import sys
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType

import numpy as np

from .activities import FALLING_DOWN, OTHER, RISK_ACTIVITIES
from .dbmm import THESIS_BASE, DBMMEnsemble
from .decision import Decision, DecisionSettings, WindowDecider
from .features import FEATURE_VERSION, FeatureExtractor, StreamingFeatureExtractor
from .preprocessing import MinMaxNormalizer, moving_average, stream_break
from .risk_check import KinematicRiskCheck
from .params import check_number
from .sequence_io import Sequence, atomic_write_text
from .skeleton import get_joint_model

MODEL_FORMAT = "assisted_living activity model"
MODEL_FORMAT_VERSION = 1
_FILES = ("model.json", "arrays.npz", "manifest.json")
_PICKLE_SUFFIXES = (".pkl", ".pickle", ".joblib", ".sav")  # refused, never read


class ModelError(ValueError):
    """A model directory that cannot be used; the message says which and why."""


def _names_digest(names: SequenceType[str]) -> str:
    return hashlib.sha256("\n".join(names).encode()).hexdigest()[:16]


def _file_digest(path: pathlib.Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


class ActivityModel:
    """Everything needed to turn skeleton frames into activity posteriors.

    Build with :meth:`fit` (training) or :meth:`load`; ``save(dir)`` writes a model
    directory. Attributes: ``feature_params`` (``FeatureExtractor.params()``),
    ``normalizer`` (fitted MinMaxNormalizer), ``ensemble`` (fitted DBMMEnsemble),
    ``classes`` (its ``classes_`` order, the order of every posterior), ``risk_classes``,
    ``decision`` (its DecisionSettings), ``smooth_span`` (the moving
    average used on the training features; 1 for online models), ``manifest``.
    """

    def __init__(self, feature_params: Mapping[str, object], normalizer: MinMaxNormalizer,
                 ensemble: DBMMEnsemble, risk_classes: SequenceType[str] = (),
                 decision: Optional[DecisionSettings] = None, smooth_span: int = 1,
                 manifest: Optional[Mapping[str, object]] = None):
        self.feature_params = dict(feature_params)
        self.normalizer = normalizer
        self.ensemble = ensemble
        self.classes = [str(c) for c in ensemble.classes_]
        unknown = [r for r in risk_classes if r not in self.classes]
        if unknown:
            raise ValueError(f"risk classes {unknown} are not among the classes {self.classes}")
        self.risk_classes = list(risk_classes)
        self.decision = DecisionSettings() if decision is None else decision
        self.smooth_span = int(smooth_span)
        self.manifest = dict(manifest or {})
        n_features = self.extractor().n_features
        if normalizer.n_features_in_ != n_features or ensemble.n_features_in_ != n_features:
            raise ValueError(f"feature count mismatch: extractor {n_features}, normaliser "
                             f"{normalizer.n_features_in_}, ensemble {ensemble.n_features_in_}")

    # ---------------------------------------------------------------- properties
    @property
    def joint_model(self) -> str:
        return str(self.feature_params["joint_model"])

    @property
    def feature_set(self) -> str:
        return str(self.feature_params["feature_set"])

    @property
    def initial_weights(self) -> np.ndarray:
        return np.asarray(self.ensemble.weights_, dtype=float)

    def extractor(self) -> FeatureExtractor:
        return FeatureExtractor(**self.feature_params)

    def streaming_extractor(self) -> StreamingFeatureExtractor:
        return StreamingFeatureExtractor(**self.feature_params)

    def make_risk_check(self, **params) -> KinematicRiskCheck:
        """The kinematic evidence for this model's risk classes (``params``: its thresholds)."""
        return KinematicRiskCheck(get_joint_model(self.joint_model), self.risk_classes, **params)

    def make_decider(self, settings: Optional[DecisionSettings] = None) -> WindowDecider:
        """The decision rule over this model's classes, with ``settings`` (default: the model's)."""
        return WindowDecider(self.classes, self.risk_classes,
                             self.decision if settings is None else settings)

    # ---------------------------------------------------------------- training
    @classmethod
    def fit(cls, sequences: SequenceType[Sequence], window: int = 10,
            rate_hz: Optional[float] = None, feature_set: str = "thesis",
            classes: Optional[SequenceType[str]] = None,
            risk_classes: Optional[SequenceType[str]] = None, calibrate: bool = True,
            memory: int = 5, smooth_span: int = 1, decision: Optional[DecisionSettings] = None,
            description: str = "", progress: bool = False, frame_stride: int = 1,
            max_class_frames: Optional[int] = None, base: SequenceType[str] = THESIS_BASE,
            **ensemble_params) -> "ActivityModel":
        """Train on ``sequences`` (frame labels ``seq.labels``; frames whose label is not in
        ``classes``, default every label, are left out).

        All sequences must share one joint model. ``rate_hz`` (default: the first
        sequence's) is the extractor's nominal rate; time stamps are used when present.
        ``smooth_span`` 1 (default) trains on unsmoothed features, as the streaming
        recogniser sees them (the thesis smoothed offline data only). ``risk_classes``
        default: the thesis's risk activities that are among the classes. The calibration
        folds inside the training data never split a subject (``seq.subject``).
        ``frame_stride`` k trains on every k-th frame of each sequence (features are still
        computed over all its frames): neighbouring frames are nearly identical, so this
        cuts training time and the kNN memory at little cost in accuracy.
        ``max_class_frames``: a class with more training frames than this keeps that many,
        evenly spaced over its frames in sequence order (no class swamps the others).
        ``base``: the DBMM's base classifiers (default the thesis's NBC, SVM, kNN;
        ``dbmm.PAPER_BASE`` NBC, SVM, ANN is the companion paper's); the ANN validates its
        early stopping on whole held-out training subjects.
        """
        check_number("frame_stride", frame_stride, minimum=1, integer=True)
        from tqdm import tqdm
        if not sequences:
            raise ValueError("no training sequences")
        joint_models = {s.joint_model for s in sequences}
        if len(joint_models) != 1:
            raise ValueError(f"training sequences mix joint models {sorted(joint_models)}")
        joint_model = joint_models.pop()
        rate = float(rate_hz if rate_hz is not None else sequences[0].rate_hz)
        extractor = FeatureExtractor(joint_model, window=window, rate_hz=rate, feature_set=feature_set)
        all_labels = sorted({str(l) for s in sequences for l in s.labels})
        classes = list(classes) if classes is not None else all_labels
        xs, ys, groups = [], [], []
        subjects = sorted({s.subject for s in sequences})
        for seq in tqdm(sequences, desc="features", unit="seq", disable=not progress, leave=False):
            feats = extractor.transform_sequence(seq)
            if smooth_span > 1:
                feats = moving_average(feats, span=smooth_span)
            keep = np.isin(seq.labels.astype(str), classes)
            keep &= np.arange(len(keep)) % frame_stride == 0
            xs.append(feats[keep])
            ys.append(seq.labels.astype(str)[keep])
            groups.append(np.full(int(keep.sum()), subjects.index(seq.subject)))
        if max_class_frames is not None:
            xs, ys, groups = _cap_class_frames(xs, ys, groups, int(max_class_frames))
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        if len(x) == 0:
            raise ValueError(f"no training frame has a label among {classes}")
        missing = sorted(set(classes) - set(y))
        if missing:
            raise ValueError(f"no training frame of the classes {missing}")
        normalizer = MinMaxNormalizer().fit(x)
        ensemble = DBMMEnsemble(base=tuple(base), calibrate=calibrate, memory=memory,
                                **ensemble_params)
        if progress:
            print(f"fitting the DBMM's {', '.join(ensemble.base)} on {len(x)} frames of "
                  f"{len(subjects)} subjects ({ensemble.cv} calibration folds)", file=sys.stderr,
                  flush=True)
        ensemble.fit(normalizer.transform(x), y.astype(object),
                     groups=np.concatenate(groups) if len(subjects) > 1 else None)
        if risk_classes is None:
            risk_classes = [r for r in RISK_ACTIVITIES if r in classes]
        manifest = {
            "description": description,
            "training_data": {"sequences": len(sequences), "frames": int(len(x)),
                              "subjects": subjects, "classes": classes,
                              "frames_per_class": {c: int(np.sum(y == c)) for c in classes},
                              "sources": sorted({s.extra.get("dataset", s.source.split(" ")[0])
                                                 for s in sequences})},
        }
        model = cls(extractor.params(), normalizer, ensemble, risk_classes=risk_classes,
                    decision=decision, smooth_span=smooth_span, manifest=manifest)
        model.manifest["training_metrics"] = model._training_metrics(xs, ys)
        return model

    def _training_metrics(self, xs, ys) -> Dict[str, float]:
        """Frame accuracy on the training frames (optimistic by construction)."""
        correct = {name: 0 for name in self.ensemble.base_names_ + ("AV", "DBMM")}
        total = 0
        dbmm_filter = self.ensemble.make_filter()
        for x, y in zip(xs, ys):
            if not len(x):
                continue
            base = self.ensemble.base_predict_proba(self.normalizer.transform(x))
            classes = np.asarray(self.classes)
            for i, name in enumerate(self.ensemble.base_names_):
                correct[name] += int(np.sum(classes[base[i].argmax(axis=1)] == y))
            correct["AV"] += int(np.sum(classes[base.mean(axis=0).argmax(axis=1)] == y))
            correct["DBMM"] += int(np.sum(classes[dbmm_filter.filter_sequence(base).argmax(axis=1)] == y))
            total += len(y)
        return {f"{name}_frame_accuracy": c / total for name, c in correct.items()}

    # ---------------------------------------------------------------- prediction
    def features(self, seq: Sequence) -> np.ndarray:
        """Normalised features of a whole sequence, as training saw them."""
        feats = self.extractor().transform_sequence(seq)
        if self.smooth_span > 1:
            feats = moving_average(feats, span=self.smooth_span)
        return self.normalizer.transform(feats)

    def posteriors(self, seq: Sequence) -> np.ndarray:
        """(T, C) DBMM posteriors of a whole sequence (batch path)."""
        base = self.ensemble.base_predict_proba(self.features(seq))
        return self.ensemble.make_filter().filter_sequence(base)

    # ---------------------------------------------------------------- persistence
    def save(self, directory) -> pathlib.Path:
        """Write the model directory (created if needed; files replaced atomically)."""
        from .provenance import library_versions
        directory = pathlib.Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        params, arrays = self.ensemble.get_state()
        arrays = dict(arrays)
        arrays["normalizer.min"] = self.normalizer.min_
        arrays["normalizer.max"] = self.normalizer.max_
        tmp = directory / ".arrays.tmp.npz"
        with open(tmp, "wb") as f:
            np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})
        tmp.replace(directory / "arrays.npz")
        extractor = self.extractor()
        spec = {
            "format": MODEL_FORMAT, "format_version": MODEL_FORMAT_VERSION,
            "features": dict(self.feature_params, feature_version=FEATURE_VERSION,
                             n_features=extractor.n_features,
                             feature_names_digest=_names_digest(extractor.feature_names()),
                             smooth_span=self.smooth_span),
            "classes": self.classes, "risk_classes": self.risk_classes,
            "initial_weights": {n: float(w) for n, w in zip(self.ensemble.base_names_,
                                                            self.ensemble.weights_)},
            "ensemble": params,
            "normalizer": {"clip": bool(self.normalizer.clip),
                           "constant_tol": float(self.normalizer.constant_tol)},
            "decision": self.decision.to_dict(),
            "arrays_sha256": _file_digest(directory / "arrays.npz"),
        }
        manifest = dict(self.manifest)
        manifest.setdefault("created", datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"))
        manifest["library_versions"] = library_versions()
        manifest.setdefault("command", " ".join(sys.argv))
        atomic_write_text(directory / "manifest.json", json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        atomic_write_text(directory / "model.json", json.dumps(spec, indent=2) + "\n")
        for name in _FILES:  # readable by the node's user (temporary files are 0600)
            os.chmod(directory / name, 0o644)
        return directory

    @staticmethod
    def default_directory() -> pathlib.Path:
        """The shipped default model: ``models/default`` of this package."""
        return pathlib.Path(__file__).resolve().parents[2] / "models" / "default"

    @classmethod
    def load(cls, directory, joint_model: Optional[str] = None) -> "ActivityModel":
        """Read a model directory; ``joint_model`` (e.g. ``"openni15"``) refuses others."""
        directory = pathlib.Path(directory)
        if not directory.is_dir():
            raise ModelError(f"model directory {directory} does not exist")
        missing = [f for f in _FILES if not (directory / f).is_file()]
        if missing:
            raise ModelError(f"model directory {directory} is incomplete: missing {', '.join(missing)}")
        pickles = sorted(f.name for f in directory.iterdir() if f.suffix.lower() in _PICKLE_SUFFIXES)
        if pickles:
            raise ModelError(f"model directory {directory} holds {', '.join(pickles)}: this library "
                             "never unpickles (a pickle can run code); remove it or retrain")
        try:
            spec = json.loads((directory / "model.json").read_text(encoding="utf-8"))
            manifest = json.loads((directory / "manifest.json").read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ModelError(f"model {directory}: unreadable JSON: {exc}") from None
        if not isinstance(spec, dict) or spec.get("format") != MODEL_FORMAT:
            raise ModelError(f"model {directory}: model.json is not an {MODEL_FORMAT}")
        if spec.get("format_version") != MODEL_FORMAT_VERSION:
            raise ModelError(f"model {directory}: format version {spec.get('format_version')!r}, "
                             f"this library reads {MODEL_FORMAT_VERSION}")
        try:
            feats = dict(spec["features"])
            version = str(feats.pop("feature_version"))
            n_features = int(feats.pop("n_features"))
            names_digest = feats.pop("feature_names_digest")
            smooth_span = int(feats.pop("smooth_span", 1))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"model {directory}: model.json lacks feature information ({exc})") from None
        if version != FEATURE_VERSION:
            raise ModelError(f"model {directory} was made with feature version {version}, this "
                             f"library computes version {FEATURE_VERSION}: retrain the model")
        if joint_model is not None and feats.get("joint_model") != joint_model:
            raise ModelError(f"model {directory} is for joint model {feats.get('joint_model')!r}, "
                             f"not {joint_model!r}: use a model trained on {joint_model} skeletons")
        try:
            extractor = FeatureExtractor(**feats)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"model {directory}: bad feature parameters: {exc}") from None
        if extractor.n_features != n_features or \
                _names_digest(extractor.feature_names()) != names_digest:
            raise ModelError(f"model {directory}: its {feats.get('feature_set')!r} features "
                             f"({n_features}) differ from this library's ({extractor.n_features}): "
                             "retrain the model")
        if _file_digest(directory / "arrays.npz") != spec.get("arrays_sha256"):
            raise ModelError(f"model {directory}: arrays.npz does not match its checksum (corrupt "
                             "or replaced file)")
        try:
            with np.load(directory / "arrays.npz", allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
            normalizer = MinMaxNormalizer.from_arrays(arrays.pop("normalizer.min"),
                                                      arrays.pop("normalizer.max"),
                                                      **spec.get("normalizer", {}))
            ensemble = DBMMEnsemble.from_state(spec["ensemble"], arrays)
            decision = DecisionSettings.from_dict(spec["decision"]) if "decision" in spec else None
            model = cls(feats, normalizer, ensemble, risk_classes=spec.get("risk_classes", []),
                        decision=decision, smooth_span=smooth_span, manifest=manifest)
            model.make_decider()  # validates the decision parameters
        except (KeyError, TypeError, ValueError, OSError) as exc:
            raise ModelError(f"model {directory}: inconsistent contents: {exc}") from None
        if model.classes != list(spec.get("classes", [])):
            raise ModelError(f"model {directory}: class list of model.json and arrays.npz differ")
        return model


def _cap_class_frames(xs, ys, groups, cap: int):
    """Per-sequence arrays with each class thinned to at most ``cap`` frames overall,
    evenly spaced over the class's frames in order (deterministic)."""
    labels = np.concatenate(ys)
    keep = np.ones(len(labels), dtype=bool)
    for c in np.unique(labels):
        rows = np.flatnonzero(labels == c)
        if len(rows) > cap:
            chosen = np.zeros(len(rows), dtype=bool)
            chosen[np.round(np.linspace(0, len(rows) - 1, cap)).astype(int)] = True
            keep[rows[~chosen]] = False
    bounds = np.cumsum([0] + [len(y) for y in ys])
    parts = [keep[a:b] for a, b in zip(bounds[:-1], bounds[1:])]
    return ([x[k] for x, k in zip(xs, parts)], [y[k] for y, k in zip(ys, parts)],
            [g[k] for g, k in zip(groups, parts)])


class StreamingRecognizer:
    """Per-frame recognition with a model: features, normaliser, base classifiers, DBMM
    filter and the window decision rule, in that order (no moving average: online).

    ``push(positions (J, 3), valid (J,), stamp) -> posterior (C,)`` in ``classes`` order
    (the DBMM's, given the kinematic evidence: WindowDecider.evidence_posterior);
    the decisions and discontinuities the frame triggered are in ``last_events``. A time
    stamp going backwards or jumping by more than the decider's ``max_gap_s`` restarts
    the features and the DBMM recursion before the frame is used (the decider reports the
    discontinuity). ``flush()`` decides the open window (end of an offline sequence);
    ``reset()`` forgets everything (a new person). ``base`` (e.g. ``["NBC", "SVM"]``)
    uses only those base classifiers, as the thesis's robot did (section 5.2). With the
    kinematic check and a sensor pose, a person lying on the floor for its ``long_lie_s``
    is decided "falling down" by the body alone (``Decision.found_on_floor``), once per
    lie, unless a fall was decided and the person has not been seen up since (the torso
    twice ``floor_torso_max_m`` above the floor): the lie is then that fall's aftermath,
    also after the tracker lost them (:meth:`lost` keeps that memory, :meth:`reset` not).
    ``kinematic_check``: KinematicRiskCheck thresholds (``{}``: its defaults), or None to
    decide risk classes on the posterior alone. ``decision``: the rule's DecisionSettings
    (default: the model's; classifica passes its ``ClassificaConfig.decision``).
    """

    def __init__(self, model: ActivityModel, base: Optional[SequenceType[str]] = None,
                 kinematic_check: Optional[Mapping[str, float]] = {},
                 decision: Optional[DecisionSettings] = None):
        self.model = model
        self.classes = model.classes
        self._features = model.streaming_extractor()
        self.joint_names = self._features.model.joint_names
        self.base_names = tuple(base) if base else tuple(model.ensemble.base_names_)
        self._members = model.ensemble.member_indices(self.base_names)
        self._filter = model.ensemble.make_filter(members=self._members)
        self.decider = model.make_decider(decision)
        self.risk_check = None if kinematic_check is None else model.make_risk_check(**kinematic_check)
        self._normalizer = model.normalizer
        self._ensemble = model.ensemble
        self._n_joints = self._features.model.n_joints
        self._members_used = [model.ensemble.members_[i] for i in self._members]
        norm = model.normalizer
        self._norm_min, self._norm_scale, self._norm_clip = norm.min_, norm.scale_, bool(norm.clip)
        self._norm_constant = np.flatnonzero(norm.constant_)
        self.reset()

    def reset(self) -> None:
        self._features.reset()
        self._filter.reset()
        self.decider.reset()
        if self.risk_check is not None:
            self.risk_check.reset()
        self._last_stamp: Optional[float] = None
        self.last_events: List[object] = []
        self.posterior: Optional[np.ndarray] = None
        self._down_after_fall = False   # a fall was decided; not seen up since
        self._floor_frames = 0          # frames of the current lie on the floor
        self._floor_decided = False     # this lie has had its decision

    def push(self, positions, valid, stamp: float, sensor_pose=None) -> np.ndarray:
        """``sensor_pose`` (R, t) to a fixed frame, for the kinematic check only
        (KinematicRiskCheck.push); the features stay in the sensor frame, as trained."""
        positions = np.asarray(positions, dtype=float)
        if positions.shape != (self._n_joints, 3):
            raise ValueError(f"the model expects ({self._n_joints}, 3) joint positions "
                             f"({self.model.joint_model}), got {positions.shape}")
        stamp = float(stamp)
        if self._last_stamp is not None and \
                stream_break(self._last_stamp, stamp, self.decider.settings.max_gap_s):
            self._features.reset()
            self._filter.reset()
            if self.risk_check is not None:
                self.risk_check.reset()
        feats = self._features.push(positions, valid, stamp)
        x = self._normalise(feats)
        posterior = self._filter.update(np.stack([m.predict_proba_row(x) for m in self._members_used]))
        supported = None if self.risk_check is None else \
            self.risk_check.push(positions, valid, stamp, sensor_pose)
        self.last_events = self.decider.update(stamp, posterior, supported)
        self._last_stamp = stamp
        self.posterior = self.decider.evidence_posterior(posterior, supported)
        if self.risk_check is not None:
            self.last_events = [self._not_up_while_on_the_floor(e) for e in self.last_events]
            if FALLING_DOWN in self.model.risk_classes:
                self._found_on_floor(stamp)
        return self.posterior

    def _not_up_while_on_the_floor(self, event):
        """A decision of an activity done up (not a risk class, not "other") over a window
        that the person lay on the floor for, all of it (KinematicRiskCheck.on_floor_since):
        the body says otherwise, so it is decided "other", and ``overruled`` names the label
        the posterior gave. (In the hour soak a person lying after a fall was decided
        "talking on the phone", which the reaction took for the person seen up.)"""
        since = self.risk_check.on_floor_since
        if (not isinstance(event, Decision) or since is None or since > event.window_start
                or event.label in self.model.risk_classes or event.label == OTHER
                or OTHER not in self.classes):
            return event
        return dataclasses.replace(event, label=OTHER, overruled=event.label,
                                   confidence=float(event.posterior[list(self.classes).index(OTHER)]))

    def _found_on_floor(self, stamp: float) -> None:
        """Appends to ``last_events`` the fall decided by a long lie on the floor, if due."""
        check = self.risk_check
        if any(isinstance(e, Decision) and e.label == FALLING_DOWN for e in self.last_events):
            self._down_after_fall = True
        elif check.torso_z is not None and check.torso_z >= 2 * check.floor_torso_max_m:
            self._down_after_fall = False
        if check.on_floor_since is None:
            self._floor_frames, self._floor_decided = 0, False
            return
        self._floor_frames += 1
        if self._floor_decided or check.lying_on_floor_for(stamp) < check.long_lie_s:
            return
        self._floor_decided = True
        if self._down_after_fall:
            return           # the fall was decided: the lie is its aftermath
        self.last_events.append(Decision(
            label=FALLING_DOWN, posterior=self.posterior.copy(), window_start=check.on_floor_since,
            window_end=stamp, frame_count=self._floor_frames, early=True,
            confidence=float(self.posterior[list(self.classes).index(FALLING_DOWN)]),
            found_on_floor=True))
        self._down_after_fall = True

    def _normalise(self, feats) -> np.ndarray:
        """``MinMaxNormalizer.transform`` of one feature row (eq. 3.9), its same
        operations without its per-call checks; it refuses non-finite features alike."""
        if not np.isfinite(feats).all():
            self._normalizer.transform(feats)   # raises, naming the column
        x = (feats - self._norm_min) / self._norm_scale
        if self._norm_clip:
            np.minimum(np.maximum(x, 0.0, out=x), 1.0, out=x)
        if len(self._norm_constant):
            x[self._norm_constant] = 0.0
        return x

    def lost(self) -> list:
        """The tracker lost the person: the risk decisions that implies (a fall in
        progress, see WindowDecider.lost; none without the kinematic check); then the
        recogniser starts afresh."""
        supported = self.risk_check.lost() if self.risk_check is not None else frozenset()
        decisions = self.decider.lost(supported)
        down = self._down_after_fall or any(d.label == FALLING_DOWN for d in decisions)
        self.reset()
        self._down_after_fall = down
        return decisions

    def flush(self):
        """The open window's decision (or None); the recogniser then starts afresh."""
        decision = self.decider.flush()
        self.reset()
        return decision
