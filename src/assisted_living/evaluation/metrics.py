"""Frame and sequence metrics of thesis table 5.1: accuracy, macro precision and recall,
per class, and the confusion matrix (rows true, columns predicted, frame counts)."""
from typing import Dict

import numpy as np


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
