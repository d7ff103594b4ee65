"""Training recipes: one YAML file says everything about a model's training data.

A recipe (``config/training/default.yaml`` for the shipped model) names the real datasets
used, each one's label map to the model's classes, the synthetic people (how many, which
activities, their label map), the rate every sequence is resampled to, the frame stride
and the seed. ``scripts/train_default_model`` reads the default recipe and nothing else;
``assisted-living train --recipe FILE`` trains any recipe, ``cross-dataset`` leaves one
real dataset out of it at a time.

Labels that a source's map does not list are not trained on (they stay in the sequences
as :data:`UNMAPPED`, so an evaluation still scans those frames for false alarms).

A bad recipe raises :class:`RecipeError`, one line that names the file and the key.
"""
import pathlib
from dataclasses import dataclass
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from . import datasets
from .activities import OTHER, THESIS_ACTIVITIES
from .augment import Augmentation, augmented_copies
from .preprocessing import to_rate
from .sequence_io import Sequence

UNMAPPED = "(unmapped)"
"""The label of frames a recipe does not train on."""
TRAINING_MAX_GAP_S = 1.0
"""The longest gap between two frames that resampling the training data interpolates across, s
(the shipped model was trained so; the decision rule's ``max_gap_s`` is classifica's)."""
DEFAULT_RECIPE = pathlib.Path(__file__).resolve().parents[2] / "config" / "training" / "default.yaml"

_TOP_KEYS = {"description", "classes", "joints", "rate_hz", "window_s", "frame_stride", "seed",
             "knn_max_samples", "max_class_frames", "feature_set", "datasets", "synthetic",
             "augment"}
_AUGMENT_KEYS = {"copies", "heading_deg", "tilt_deg", "scale", "mirror"}
_DATASET_KEYS = {"map", "subjects", "train"}
_SYNTHETIC_KEYS = {"subjects", "first_subject", "seed", "takes", "duration_s", "activities",
                   "map", "noise"}


class RecipeError(ValueError):
    """A recipe that cannot be used: ``path: key: what is wrong``."""

    def __init__(self, path, key: str, message: str):
        self.path, self.key = str(path), key
        super().__init__(f"{path}: {key}: {message}")


@dataclass(frozen=True)
class DatasetSource:
    """One real dataset of a recipe: its label map (dataset label -> class), optionally the
    subjects used (default all), and ``train`` (False: only judged on, in cross-dataset
    evaluation, never trained on)."""

    name: str
    label_map: Mapping[str, str]
    subjects: Optional[Tuple[str, ...]] = None
    train: bool = True


@dataclass(frozen=True)
class SyntheticSource:
    """Synthetic people (assisted_living.synthesis): ``subjects`` people of population
    ``seed`` from index ``first_subject``, ``takes`` x ``duration_s`` of each activity;
    ``label_map``: synthetic label -> class (unlisted labels are not trained on)."""

    subjects: int
    activities: Tuple[str, ...]
    label_map: Mapping[str, str]
    seed: int = 1
    first_subject: int = 0
    takes: int = 1
    duration_s: float = 10.0
    noise: str = "calibrated"


@dataclass(frozen=True)
class TrainingRecipe:
    """The parsed recipe; see the module docstring and config/training/default.yaml."""

    path: str
    classes: Tuple[str, ...]
    datasets: Tuple[DatasetSource, ...]
    synthetic: Optional[SyntheticSource]
    joints: int = 15
    rate_hz: float = 30.0
    window_s: float = 1.0 / 3.0
    frame_stride: int = 1
    seed: int = 1
    knn_max_samples: Optional[int] = 3000
    max_class_frames: Optional[int] = None
    feature_set: str = "thesis"
    description: str = ""
    augment: Augmentation = Augmentation()

    @property
    def window(self) -> int:
        """t_w in frames at ``rate_hz``."""
        return max(1, int(round(self.window_s * self.rate_hz)))

    def dataset_names(self) -> List[str]:
        """Every real dataset of the recipe, trained on or only judged on."""
        return [d.name for d in self.datasets]

    def training_dataset_names(self) -> List[str]:
        return [d.name for d in self.datasets if d.train]

    def source(self, name: str) -> DatasetSource:
        for d in self.datasets:
            if d.name == name:
                return d
        raise KeyError(f"dataset {name!r} is not in recipe {self.path}")

    def without(self, excluded: SequenceType[str]) -> "TrainingRecipe":
        """The same recipe without the real datasets ``excluded``. A thesis class that no
        remaining real dataset has is then learnt from the synthetic people instead (its
        synthetic activity is added to ``synthetic``): leaving out the only real dataset
        of a class tests the synthesiser's version of it."""
        import dataclasses
        unknown = [e for e in excluded if e not in self.dataset_names()]
        if unknown:
            raise ValueError(f"datasets {unknown} are not in recipe {self.path} "
                             f"(it has {self.dataset_names()})")
        kept = tuple(d for d in self.datasets if d.name not in excluded)
        covered = {c for d in kept if d.train for c in d.label_map.values()}
        synthetic = self.synthetic
        if synthetic is not None:
            covered |= set(synthetic.label_map.values())
        missing = [c for c in self.classes if c not in covered and c in THESIS_ACTIVITIES]
        if missing:
            if synthetic is None:
                raise ValueError(f"without {list(excluded)}, recipe {self.path} has no data of "
                                 f"{missing} and no synthetic people to learn them from")
            synthetic = dataclasses.replace(
                synthetic, activities=synthetic.activities + tuple(missing),
                label_map={**synthetic.label_map, **{c: c for c in missing}})
        return dataclasses.replace(self, datasets=kept, synthetic=synthetic)


# ------------------------------------------------------------------------------ parsing

def _check_keys(path, where: str, table, known) -> None:
    if not isinstance(table, dict):
        raise RecipeError(path, where or "(top level)", f"must be a mapping, not {type(table).__name__}")
    for key in table:
        if key not in known:
            name = f"{where}.{key}" if where else str(key)
            raise RecipeError(path, name, f"unknown key; known: {', '.join(sorted(known))}")


def _number(path, key, value, minimum, integer=False, strict=False):
    """``value`` if params.check_number accepts it, else a RecipeError naming ``key``."""
    from .params import check_number
    try:
        check_number(key, value, minimum, strict=strict, integer=integer)
    except ValueError as exc:
        raise RecipeError(path, key, str(exc).split(" ", 1)[1]) from None
    return value


def _label_map(path, key, table, classes) -> Dict[str, str]:
    if not isinstance(table, dict):
        raise RecipeError(path, key, "must be a mapping 'dataset label: class'")
    out = {}
    for source, target in table.items():
        if str(target) not in classes:
            raise RecipeError(path, f"{key}.{source}", f"class {target!r} is not among the "
                              f"recipe's classes {list(classes)}")
        out[str(source)] = str(target)
    return out


def load_recipe(path=None) -> TrainingRecipe:
    """Parse and check a recipe file (default: the shipped default recipe)."""
    import yaml
    path = pathlib.Path(path or DEFAULT_RECIPE)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise RecipeError(path, "(file)", f"cannot read: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise RecipeError(path, "(file)", f"not valid YAML: {str(exc).splitlines()[0]}") from None
    _check_keys(path, "", raw, _TOP_KEYS)
    for required in ("classes", "datasets"):
        if required not in raw:
            raise RecipeError(path, required, "missing")
    classes = raw["classes"]
    if not isinstance(classes, list) or not classes or len(set(map(str, classes))) != len(classes):
        raise RecipeError(path, "classes", "must be a list of distinct class names")
    classes = tuple(str(c) for c in classes)
    unknown = [c for c in classes if c not in THESIS_ACTIVITIES and c != OTHER]
    if unknown:
        raise RecipeError(path, "classes", f"{unknown} are neither thesis activities "
                          f"{list(THESIS_ACTIVITIES)} nor {OTHER!r}")
    options = {}
    if "joints" in raw and raw["joints"] not in (15, 20):
        raise RecipeError(path, "joints", f"must be 15 or 20, not {raw['joints']!r}")
    options["joints"] = raw.get("joints", 15)
    for key, minimum, integer in (("rate_hz", 0, False), ("window_s", 0, False),
                                  ("frame_stride", 1, True), ("seed", 0, True)):
        if key in raw:
            options[key] = _number(path, key, raw[key], minimum, integer, strict=minimum == 0 and not integer)
    for key in ("knn_max_samples", "max_class_frames"):
        if key in raw:
            options[key] = None if raw[key] is None else _number(path, key, raw[key], 1, integer=True)
    if "feature_set" in raw:
        from .features import FEATURE_SETS
        if raw["feature_set"] not in FEATURE_SETS:
            raise RecipeError(path, "feature_set", f"must be one of {list(FEATURE_SETS)}")
        options["feature_set"] = raw["feature_set"]
    options["description"] = str(raw.get("description", ""))
    if raw.get("augment") is not None:
        options["augment"] = _augmentation(path, raw["augment"])
    table = raw["datasets"]
    _check_keys(path, "datasets", table, datasets.REAL_DATASETS)
    sources = []
    for name, spec in table.items():
        _check_keys(path, f"datasets.{name}", spec, _DATASET_KEYS)
        if "map" not in spec:
            raise RecipeError(path, f"datasets.{name}.map", "missing")
        subjects = spec.get("subjects")
        if subjects is not None and (not isinstance(subjects, list) or not subjects):
            raise RecipeError(path, f"datasets.{name}.subjects", "must be a non-empty list")
        train = spec.get("train", True)
        if not isinstance(train, bool):
            raise RecipeError(path, f"datasets.{name}.train", f"must be true or false, not {train!r}")
        label_map = _label_map(path, f"datasets.{name}.map", spec["map"], classes) if spec["map"] else {}
        if train and not label_map:
            raise RecipeError(path, f"datasets.{name}.map", "is empty: give a map, or train: false")
        sources.append(DatasetSource(name, label_map,
                                     tuple(str(s) for s in subjects) if subjects else None, train))
    synthetic = None
    if raw.get("synthetic") is not None:
        synthetic = _synthetic(path, raw["synthetic"], classes)
    if not sources and synthetic is None:
        raise RecipeError(path, "datasets", "the recipe has no training data")
    covered = {c for d in sources if d.train for c in d.label_map.values()}
    covered |= set(synthetic.label_map.values()) if synthetic is not None else set()
    unlearnt = [c for c in classes if c not in covered]
    if unlearnt:
        raise RecipeError(path, "classes", f"{unlearnt} are in no source's map")
    return TrainingRecipe(path=str(path), classes=classes, datasets=tuple(sources),
                          synthetic=synthetic, **options)


def _augmentation(path, spec) -> Augmentation:
    _check_keys(path, "augment", spec, _AUGMENT_KEYS)
    options = {}
    if "copies" in spec:
        options["copies"] = _number(path, "augment.copies", spec["copies"], 0, integer=True)
    for key in ("heading_deg", "tilt_deg"):
        if key in spec:
            options[key] = float(_number(path, f"augment.{key}", spec[key], 0))
    if "scale" in spec:
        scale = spec["scale"]
        if not (isinstance(scale, list) and len(scale) == 2 and
                all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in scale) and
                0 < scale[0] <= scale[1]):
            raise RecipeError(path, "augment.scale", f"must be [min, max] with 0 < min <= max, not {scale!r}")
        options["scale"] = (float(scale[0]), float(scale[1]))
    if "mirror" in spec:
        if not isinstance(spec["mirror"], bool):
            raise RecipeError(path, "augment.mirror", f"must be true or false, not {spec['mirror']!r}")
        options["mirror"] = spec["mirror"]
    return Augmentation(**options)


def _synthetic(path, spec, classes) -> SyntheticSource:
    from .synthesis import resolve_activities
    _check_keys(path, "synthetic", spec, _SYNTHETIC_KEYS)
    for required in ("subjects", "activities", "map"):
        if required not in spec:
            raise RecipeError(path, f"synthetic.{required}", "missing")
    activities = spec["activities"]
    if not isinstance(activities, list) or not activities:
        raise RecipeError(path, "synthetic.activities", "must be a non-empty list")
    try:
        activities = tuple(resolve_activities(",".join(str(a) for a in activities)))
    except ValueError as exc:
        raise RecipeError(path, "synthetic.activities", str(exc)) from None
    options = {}
    for key, minimum, integer in (("seed", 0, True), ("first_subject", 0, True),
                                  ("takes", 1, True)):
        if key in spec:
            options[key] = _number(path, f"synthetic.{key}", spec[key], minimum, integer)
    if "duration_s" in spec:
        options["duration_s"] = float(_number(path, "synthetic.duration_s", spec["duration_s"], 0,
                                              strict=True))
    if "noise" in spec:
        if spec["noise"] not in ("calibrated", "prior", "none"):
            raise RecipeError(path, "synthetic.noise", "must be calibrated, prior or none")
        options["noise"] = spec["noise"]
    return SyntheticSource(subjects=_number(path, "synthetic.subjects", spec["subjects"], 1, True),
                           activities=activities,
                           label_map=_label_map(path, "synthetic.map", spec["map"], classes),
                           **options)


# ------------------------------------------------------------------------------ data

def relabel(seqs: SequenceType[Sequence], label_map: Mapping[str, str]) -> List[Sequence]:
    """Each sequence's frame labels (and ``activity``) through ``label_map``; labels it
    does not list become :data:`UNMAPPED`. The dataset's own label is kept in
    ``extra['dataset_label']``. Returns new Sequence objects."""
    import dataclasses
    out = []
    for seq in seqs:
        labels = np.array([label_map.get(str(l), UNMAPPED) for l in seq.labels], dtype=object)
        extra = dict(seq.extra, dataset_label=seq.activity)
        out.append(dataclasses.replace(seq, labels=labels, extra=extra,
                                       activity=label_map.get(seq.activity, UNMAPPED)))
    return out


def load_source(recipe: TrainingRecipe, name: str, data_dir=None) -> List[Sequence]:
    """The real dataset ``name`` of the recipe, at the recipe's joints and rate, its labels
    mapped (not resampled: evaluation resamples to the model's rate itself)."""
    source = recipe.source(name)
    options = {"subjects": list(source.subjects)} if source.subjects else {}
    if name == "msr_action3d" and source.subjects:
        options["subjects"] = [int("".join(ch for ch in s if ch.isdigit())) for s in source.subjects]
    seqs = datasets.load_dataset(name, data_dir, joints=recipe.joints, **options)
    return relabel(seqs, source.label_map)


def synthetic_sequences(source: SyntheticSource, joints: int = 15, progress: bool = False) -> List[Sequence]:
    """The recipe's synthetic people with the synthesiser's own labels (map them with
    ``relabel(seqs, source.label_map)``). Deterministic: each subject x activity x take is
    seeded on its own, so a superset of activities holds the same sequences."""
    from tqdm import tqdm
    from .synthesis import ViewSampler, dataset, draw_subjects
    joint_model = "openni15" if joints == 15 else "kinect20"
    subjects = draw_subjects(source.subjects, source.seed, source.first_subject)
    total = source.subjects * len(source.activities) * source.takes
    seqs = []
    for name, seq in tqdm(dataset(subjects, source.activities, source.seed, source.takes,
                                  source.duration_s, joint_model, ViewSampler(), source.noise),
                          total=total, desc="synthetic people", unit="seq", disable=not progress,
                          leave=False):
        seq.extra.setdefault("recording", name)
        seq.extra["dataset"] = "synthetic"
        seqs.append(seq)
    return seqs


def load_all(recipe: TrainingRecipe, data_dir=None, progress: bool = False,
             synthetic_activities: SequenceType[str] = ()) -> Dict[str, List[Sequence]]:
    """Every source of the recipe: ``{dataset name: sequences (labels mapped), ...,
    "synthetic": sequences (the synthesiser's labels)}``, the last only when the recipe has
    synthetic people. ``synthetic_activities`` makes more synthetic activities than the
    recipe's own (for :meth:`TrainingRecipe.without`)."""
    loaded = {name: load_source(recipe, name, data_dir) for name in recipe.dataset_names()}
    if recipe.synthetic is not None:
        import dataclasses
        activities = tuple(dict.fromkeys(recipe.synthetic.activities + tuple(synthetic_activities)))
        loaded["synthetic"] = synthetic_sequences(
            dataclasses.replace(recipe.synthetic, activities=activities), recipe.joints, progress)
    return loaded


def training_sequences(recipe: TrainingRecipe, data_dir=None, extra: SequenceType[Sequence] = (),
                       max_gap_s: float = TRAINING_MAX_GAP_S, progress: bool = False,
                       loaded: Optional[Mapping[str, SequenceType[Sequence]]] = None) -> List[Sequence]:
    """All of the recipe's training sequences at its rate: every real dataset with its
    augmented copies (``augment``, assisted_living.augment), the synthetic people, and
    ``extra`` (a user's own recordings, labelled with the model's classes). ``loaded``
    (from :func:`load_all`, possibly of a larger recipe) supplies sources already read. Subjects are made unique across sources (``<dataset>/<subject>``)
    so that the calibration folds inside the training data never split a person."""
    import dataclasses
    if loaded is None:
        loaded = load_all(recipe, data_dir, progress)
    seqs = []
    for name in recipe.training_dataset_names():
        seqs += loaded[name]
        if recipe.augment.copies:  # a seed per dataset: leaving one out changes no other's copies
            seqs += augmented_copies(loaded[name], recipe.augment,
                                     [recipe.seed, datasets.REAL_DATASETS.index(name)])
    if recipe.synthetic is not None:
        wanted = set(recipe.synthetic.activities)
        seqs += relabel([s for s in loaded["synthetic"] if s.activity in wanted],
                        recipe.synthetic.label_map)
    for seq in extra:
        unknown = sorted({str(l) for l in seq.labels} - set(recipe.classes) - {UNMAPPED})
        if unknown:
            raise ValueError(f"{seq.source or seq.extra.get('recording')}: labels {unknown} are "
                             f"not classes of the recipe {list(recipe.classes)}")
        seqs.append(seq)
    seqs = [dataclasses.replace(s, subject=f"{s.extra.get('dataset', 'project')}/{s.subject}")
            for s in seqs]
    return to_rate(seqs, recipe.rate_hz, max_gap_s)


def train(recipe: TrainingRecipe, sequences: SequenceType[Sequence], progress: bool = False,
          description: Optional[str] = None):
    """Fit an :class:`assisted_living.model.ActivityModel` on ``sequences`` (from
    :func:`training_sequences`) with the recipe's settings."""
    from .model import ActivityModel
    model = ActivityModel.fit(sequences, window=recipe.window, rate_hz=recipe.rate_hz,
                              feature_set=recipe.feature_set, classes=list(recipe.classes),
                              frame_stride=recipe.frame_stride, random_state=recipe.seed,
                              knn_max_samples=recipe.knn_max_samples,
                              max_class_frames=recipe.max_class_frames,
                              description=recipe.description if description is None else description,
                              progress=progress)
    model.manifest["training_data"]["recipe"] = recipe.path
    model.manifest["training_data"]["datasets"] = {
        d.name: dict(d.label_map) for d in recipe.datasets}
    if recipe.synthetic is not None:
        s = recipe.synthetic
        model.manifest["training_data"]["synthetic"] = {
            "subjects": s.subjects, "seed": s.seed, "first_subject": s.first_subject,
            "activities": list(s.activities), "takes": s.takes, "duration_s": s.duration_s,
            "map": dict(s.label_map)}
    return model
