"""The streaming twin of the online pipeline: a trained model run unchanged over recorded
sequences as classifica would run it (no retraining), and what it decides.

:func:`delivered_blocks` is what tf_listener delivers of a sequence, :func:`model_stream`
what classifica's StreamingRecognizer outputs over it, :func:`evaluate_model` the figures
over a dataset (frames, windows, sequences, false alarms per hour). The decision rule is
classifica's own: the model's settings with config/classifica.yaml over them
(:func:`~assisted_living.classifica_config.node_decision`), unless a caller passes others.
"""
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType, Tuple

import numpy as np

from ..classifica_config import node_decision
from ..decision import DecisionSettings
from ..preprocessing import stream_breaks, to_rate
from ..sequence_io import Sequence
from ..tracking import ListenerConfig
from .metrics import compute_metrics

LOST_TIMEOUT_S = ListenerConfig.lost_timeout  # tf_listener's default (config/tf_listener.yaml)


def at_model_rate(model, sequences: SequenceType[Sequence],
                  decision: DecisionSettings) -> List[Sequence]:
    """``sequences`` recorded at another skeleton rate resampled to the model's
    (preprocessing.to_rate); a gap longer than the rule's ``max_gap_s`` stays a gap, where
    the recogniser restarts."""
    return to_rate(sequences, float(model.feature_params["rate_hz"]), decision.max_gap_s)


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
    ``model.StreamingRecognizer(model, base, kinematic_check, decision)``, with ``lost()``
    where the tracker would lose the person (a unit test checks the equality), but with
    the features and base classifiers computed per block of frames, which is much faster.
    The window left open at the end is decided (``flush``). A frame that does not reach
    classifica keeps the previous frame's posterior (uniform before the first one).
    ``decider``: the WindowDecider (default: the model's classes with classifica's rule,
    :func:`node_decision`). ``base``: the base classifiers used (default all).
    ``kinematic_check``: as for StreamingRecognizer (None: posterior alone).
    """
    decider = decider or model.make_decider(node_decision(model.decision))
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
        for start, end in stream_breaks(times, decider.settings.max_gap_s):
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
                   kinematic_check: Optional[Mapping[str, float]] = {},
                   decision: Optional[DecisionSettings] = None) -> Dict[str, object]:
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
    ``base_classifiers`` parameter; ``kinematic_check`` as in :func:`model_stream`;
    ``decision`` the rule's settings (default: classifica's, :func:`node_decision`).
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
    decision = node_decision(model.decision) if decision is None else decision
    decider = model.make_decider(decision)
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
        "parameters": {"features": model.feature_params, "decision": decision.to_dict(),
                       "initial_weights": model.initial_weights.tolist(),
                       "base_classifiers": list(base) if base else list(model.ensemble.base_names_)},
        "per_sequence": per_sequence, "folds": 0, "protocol": "fixed model",
    }
