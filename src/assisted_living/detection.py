"""Risk-detection figures of a fixed model over labelled streams: recall of a
risk class and the latency from its onset to the first decision of that class, with the
streaming decision rule the online classifica node uses (evaluation.streaming.model_stream)."""
from typing import Dict, List, Mapping, Optional, Sequence as SequenceType

import numpy as np

from .classifica_config import node_decision
from .decision import DecisionSettings
from .evaluation.streaming import LOST_TIMEOUT_S, delivered_blocks, model_stream
from .sequence_io import Sequence


def episodes(labels, times, risk_class: str) -> List[tuple]:
    """(onset time, end time) of each contiguous run of ``risk_class`` frames."""
    is_risk = np.asarray([str(l) == risk_class for l in labels])
    edges = np.flatnonzero(np.diff(np.concatenate([[0], is_risk.astype(int), [0]])))
    return [(float(times[a]), float(times[b - 1])) for a, b in zip(edges[::2], edges[1::2])]


def detection_latencies(model, sequences: SequenceType[Sequence], risk_class: str,
                        max_latency_s: float = 10.0,
                        kinematic_check: Optional[Mapping[str, float]] = {},
                        lost_timeout_s: float = LOST_TIMEOUT_S,
                        decision: Optional[DecisionSettings] = None) -> Dict[str, object]:
    """For every episode of ``risk_class`` in ``sequences``: detected when a decision of
    that class ends at or after the onset and within ``max_latency_s`` of it; the latency
    is the decision's time (its ``window_end``, the frame that triggered it) minus the
    onset. Decisions of the class before the onset are counted as ``early_false``.
    ``decided_before_loss``: the decision came from a frame at or before the last one
    classifica received before the tracker first lost the person after the onset
    (evaluation.streaming.delivered_blocks; a decision made at the loss by ``lost()`` counts).
    ``kinematic_check``: as in evaluation.streaming.model_stream (None: posterior alone);
    ``decision``: the rule's settings (default: classifica's, node_decision)."""
    decision = node_decision(model.decision) if decision is None else decision
    decider = model.make_decider(decision)
    rows = []
    for seq in sequences:
        _, events = model_stream(model, seq, decider, kinematic_check=kinematic_check,
                                 lost_timeout_s=lost_timeout_s)
        decisions = [e for e in events if getattr(e, "label", None) == risk_class]
        # the last frame classifica receives before each time the tracker loses the person
        losses = [float(seq.times[frames[-1]]) for frames, lost in delivered_blocks(seq, lost_timeout_s)
                  if lost]
        for onset, end in episodes(seq.labels, seq.times, risk_class):
            after = [d for d in decisions if onset <= d.window_end <= onset + max_latency_s]
            lost_at = next((t for t in losses if t >= onset), None)
            rows.append({
                "tracking_lost_after_s": None if lost_at is None else lost_at - onset,
                "decided_before_loss": bool(after) and (lost_at is None or after[0].window_end <= lost_at),
                "sequence": seq.extra.get("scenario", seq.source), "subject": seq.subject,
                "onset_s": onset - float(seq.times[0]),
                "latency_s": (after[0].window_end - onset) if after else None,
                "early_decision": bool(after[0].early) if after else None,
                "early_false": sum(d.window_end < onset for d in decisions),
            })
    latencies = np.array([r["latency_s"] for r in rows if r["latency_s"] is not None])
    return {
        "risk_class": risk_class, "episodes": len(rows), "detected": int(len(latencies)),
        "recall": float(len(latencies) / len(rows)) if rows else None,
        "detected_before_loss": sum(r["decided_before_loss"] for r in rows),
        "latency_median_s": float(np.median(latencies)) if len(latencies) else None,
        "latency_max_s": float(latencies.max()) if len(latencies) else None,
        "max_latency_s": max_latency_s, "decision": decision.to_dict(), "rows": rows,
    }
