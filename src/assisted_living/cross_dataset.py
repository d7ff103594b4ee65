"""Cross-dataset evaluation: a recipe trained without one real dataset, judged on all of it.

That is the honest stand-in for a home the robot has never been in: other people, another
room, another sensor set-up and another labelling. For each real dataset D of a recipe,

1. the recipe is trained without D (:meth:`TrainingRecipe.without`; the synthetic people
   are made once and shared by every fold);
2. the model runs unchanged over every sequence of D with the online streaming rule
   (:func:`assisted_living.evaluation.streaming.evaluate_model`: classifica's decision
   rule, the torso-less frames dropped, a lost person restarting recognition, the
   kinematic check on), each sequence resampled to the model's rate, D's labels mapped by
   the recipe's own map for D;
3. per mapped class it reports the sequence accuracy by the final posterior (the thesis's
   rule) and by the majority of the clip's frames, the 5 s window accuracy and the frame
   recall, and the false alarms per hour of each risk class over all of D.

``pooled_new_person_folds`` gives the other protocol: all real datasets together, one
person (dataset and subject) left out at a time.
"""
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from . import recipe as recipes
from .evaluation.report import percent
from .sequence_io import Sequence

CELL_KEYS = ("sequence_accuracy", "sequence_accuracy_majority", "window_accuracy", "recall")


def leave_dataset_out_splits(recipe: recipes.TrainingRecipe,
                             only: Optional[SequenceType[str]] = None) -> List[Tuple[str, recipes.TrainingRecipe]]:
    """``[(left-out dataset, the recipe without it)]`` for each real dataset of the recipe
    (or of ``only``); a recipe with a single real dataset has no split without real data
    left, which is still a valid split (synthetic people alone)."""
    names = recipe.dataset_names()
    chosen = names if only is None else list(only)
    unknown = [n for n in chosen if n not in names]
    if unknown:
        raise ValueError(f"datasets {unknown} are not in recipe {recipe.path} (it has {names})")
    return [(name, recipe.without([name])) for name in chosen]


def person_key(seq: Sequence) -> str:
    """The person a real sequence shows: ``<dataset>/<subject>``."""
    return f"{seq.extra.get('dataset', 'project')}/{seq.subject}"


def pooled_new_person_folds(real: SequenceType[Sequence]) -> List[Tuple[str, np.ndarray, np.ndarray]]:
    """``[(person, train indices, test indices)]``: every real person left out once."""
    keys = np.array([person_key(s) for s in real], dtype=object)
    index = np.arange(len(real))
    return [(p, index[keys != p], index[keys == p]) for p in sorted(set(keys))]


def evaluate_on(model, seqs: SequenceType[Sequence], progress: bool = False,
                kinematic_check: Optional[Mapping[str, float]] = {}) -> Dict[str, object]:
    """``evaluate_model`` of ``model`` over ``seqs`` (labels already mapped to the model's
    classes), each resampled to the model's rate as ``evaluate --model`` does, with
    classifica's decision rule. ``kinematic_check`` as for evaluate_model ({}: its
    defaults, None: off)."""
    from .classifica_config import node_decision
    from .evaluation.streaming import at_model_rate, evaluate_model
    decision = node_decision(model.decision)
    return evaluate_model(model, at_model_rate(model, seqs, decision), {c: c for c in model.classes},
                          progress=progress, kinematic_check=kinematic_check, decision=decision)


def cells(results: Mapping[str, object]) -> Dict[str, Dict[str, object]]:
    """Per class present in the evaluated data: the four accuracies and their counts."""
    per_class = results["methods"]["model"]["per_class"]
    out = {}
    for cls, m in per_class.items():
        if not m.get("frames") and not m.get("sequences"):
            continue
        out[cls] = {"sequences": m.get("sequences", 0), "windows": m.get("windows", 0),
                    "frames": m.get("frames", 0),
                    **{k: m.get(k) for k in CELL_KEYS}}
    return out


def markdown_table(rows: Mapping[str, Mapping[str, object]], classes: SequenceType[str],
                   risk: SequenceType[str]) -> str:
    """One row per left-out dataset; each class cell: final-posterior / majority sequence
    accuracy, window accuracy, frame recall; the weakest accuracy of the table in bold;
    then false alarms per hour of each risk class and the hours scanned."""
    present = [c for c in classes if any(c in r["cells"] for r in rows.values())]
    weakest = min((r["cells"][c][k] for r in rows.values() for c in present if c in r["cells"]
                   for k in ("sequence_accuracy", "sequence_accuracy_majority", "window_accuracy")
                   if r["cells"][c].get(k) is not None), default=None)

    def fmt(value):
        text = percent(value, 0)
        return f"**{text}**" if value is not None and value == weakest else text

    head = "| left out | " + " | ".join(present) + " | " + \
        " | ".join(f"false {r} /h" for r in risk) + " | hours |"
    lines = [head, "|---|" + "---|" * (len(present) + len(risk) + 1)]
    for name, row in rows.items():
        cells_text = []
        for c in present:
            cell = row["cells"].get(c)
            if cell is None:
                cells_text.append("–")
                continue
            cells_text.append(f"{fmt(cell['sequence_accuracy'])} / {fmt(cell['sequence_accuracy_majority'])}"
                              f" seq ({cell['sequences']}), {fmt(cell['window_accuracy'])} win "
                              f"({cell['windows']}), {percent(cell['recall'], 0)} fr")
        alarms = [f"{row['false_alarms'][r]} ({row['false_alarms_per_hour'][r]:.1f})"
                  for r in risk]
        lines.append(f"| {name} | " + " | ".join(cells_text) + " | " + " | ".join(alarms) +
                     f" | {row['hours']:.2f} |")
    return "\n".join(lines)


def summary_row(results: Mapping[str, object]) -> Dict[str, object]:
    per_class = results["methods"]["model"]["per_class"]
    risk = results["risk_classes"]
    return {"cells": cells(results), "hours": results["hours_scanned"],
            "false_alarms": {r: per_class[r]["false_alarms"] for r in risk},
            "false_alarms_per_hour": {r: per_class[r]["false_alarms_per_hour"] or 0.0 for r in risk},
            "false_alarm_examples": {r: per_class[r]["false_alarm_examples"] for r in risk},
            "frame_accuracy": results["methods"]["model"]["accuracy"],
            "sequences": results["sequences"]}


def domain_aucs(recipe: recipes.TrainingRecipe, loaded: Mapping[str, SequenceType[Sequence]],
                max_frames: int = 2000) -> Dict[str, float]:
    """For each class that two sources share (the real datasets, and the synthetic people
    by their own labels), the out-of-fold AUC of a classifier telling one source's frames
    of the class from the other's (``synthesis.realism.domain_auc``: whole sequences out,
    at most ``max_frames`` frames a side), on the thesis features at the recipe's rate and
    window, each resampled with classifica's ``max_gap_s``. 0.5: the features do not tell
    the datasets apart; 1: they carry the setting."""
    from itertools import combinations
    from .classifica_config import ClassificaConfig
    from .features import FeatureExtractor
    from .preprocessing import to_rate
    from .synthesis.realism import domain_auc
    max_gap_s = ClassificaConfig.from_file().max_gap_s
    classes = set(recipe.classes)
    extractor = FeatureExtractor("openni15" if recipe.joints == 15 else "kinect20",
                                 window=recipe.window, rate_hz=recipe.rate_hz,
                                 feature_set=recipe.feature_set)
    per_class: Dict[str, Dict[str, List[np.ndarray]]] = {}
    for name, seqs in loaded.items():
        used = [s for s in seqs if classes & {str(l) for l in s.labels}]
        for seq in to_rate(used, recipe.rate_hz, max_gap_s):
            feats = extractor.transform_sequence(seq)
            labels = seq.labels.astype(str)
            for cls in classes & set(labels):
                rows = feats[labels == cls]
                if len(rows) >= 2:
                    per_class.setdefault(cls, {}).setdefault(name, []).append(rows)
    out = {}
    for cls in sorted(per_class):
        sources = per_class[cls]
        for a, b in combinations(sorted(sources), 2):
            if len(sources[a]) >= 2 and len(sources[b]) >= 2:
                out[f"{cls}: {a} vs {b}"] = domain_auc(sources[a], sources[b], max_frames=max_frames)
    return out
