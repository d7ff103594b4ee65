"""Outputs of an evaluation: results.json, confusion plots and Markdown tables, and the
report of a model's figures (:func:`default_model_report`, ``assisted-living report
default-model``)."""
import json
import pathlib
from typing import Dict, Iterable, Mapping, Optional, Tuple

import numpy as np

from ..activities import RISK_ACTIVITIES
from ..sequence_io import atomic_write_text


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


def percent(value, digits: int = 2) -> str:
    """``0.1234`` -> ``"12.34%"``; None or not finite -> ``"n/a"``."""
    return "n/a" if value is None or not np.isfinite(value) else f"{100 * value:.{digits}f}%"


def markdown_table(methods: Mapping[str, Mapping[str, object]], title: str = "") -> str:
    """A Markdown table: method, frame accuracy, macro precision, macro recall, sequence accuracy."""
    lines = [f"**{title}**", ""] if title else []
    lines += ["| method | accuracy | precision | recall | sequence accuracy |",
              "|---|---|---|---|---|"]
    for name, m in methods.items():
        lines.append(f"| {name} | {percent(m.get('accuracy'))} | {percent(m.get('precision'))} | "
                     f"{percent(m.get('recall'))} | {percent(m.get('sequence_accuracy'))} |")
    return "\n".join(lines)


def split_table(per_set: Mapping[str, Mapping[str, Mapping[str, object]]],
                methods: Iterable[str], title: str = "") -> Dict[str, object]:
    """The companion paper's table I (thesis appendix A): per action set, each method's
    mean frame accuracy over the splits, ± its standard deviation over the splits, and
    the mean sequence accuracy; a last row with the mean over the sets.

    ``per_set``: set name -> method -> the metrics of ``cross_validate`` (with
    ``accuracy``, ``accuracy_std`` and ``sequence_accuracy``, as ``cross-subject-all``
    gives them). Returns ``{"columns", "rows", "markdown"}``: rows maps each set and
    "mean" to method -> {accuracy, accuracy_std, sequence_accuracy} (the mean row's std
    is the mean of the sets' stds)."""
    methods = list(methods)
    rows: Dict[str, Dict[str, Dict[str, float]]] = {}
    for name, metrics in per_set.items():
        rows[name] = {m: {k: float(metrics[m].get(k, float("nan")))
                          for k in ("accuracy", "accuracy_std", "sequence_accuracy")}
                      for m in methods}
    if rows:
        rows["mean"] = {m: {k: float(np.mean([rows[n][m][k] for n in per_set]))
                            for k in ("accuracy", "accuracy_std", "sequence_accuracy")}
                        for m in methods}
    lines = [f"**{title}**", ""] if title else []
    lines += ["| action set | " + " | ".join(methods) + " |", "|---|" + "---|" * len(methods)]
    for name, cells in rows.items():
        label = "**mean**" if name == "mean" else name
        lines.append(f"| {label} | " + " | ".join(
            f"{100 * c['accuracy']:.2f} ± {100 * c['accuracy_std']:.2f} / "
            f"{100 * c['sequence_accuracy']:.2f}" for c in (cells[m] for m in methods)) + " |")
    lines += ["", "frame accuracy mean ± std over the splits / mean sequence accuracy (%)"]
    return {"columns": methods, "rows": rows, "markdown": "\n".join(lines)}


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


def false_alarm_table(runs: Iterable[Tuple[str, str, Mapping[str, object]]]) -> str:
    """Markdown: the false alarms of each risk class, count and per hour, one row per run
    ``(kinematic check, dataset, evaluate_model results)`` and, per kinematic check, one
    over all its runs; "n/a" where a risk class is not one of the model's."""
    lines = ["| kinematic check | dataset | hours | " + " | ".join(RISK_ACTIVITIES) + " |",
             "|---|---|---|" + "---|" * len(RISK_ACTIVITIES)]
    checks = {}
    for check, title, results in runs:
        checks.setdefault(check, []).append((title, results))
    for check, rows in checks.items():
        hours, counts = 0.0, {r: 0 for r in RISK_ACTIVITIES}
        for title, res in rows:
            per = res["methods"]["model"]["per_class"]
            h = res["hours_scanned"]
            hours += h
            cells = []
            for r in RISK_ACTIVITIES:
                if r not in res["risk_classes"]:
                    cells.append("n/a")
                    continue
                n = per[r]["false_alarms"]
                counts[r] += n
                cells.append(f"{n} ({n / h:.1f} / h)")
            lines.append(f"| {check} | {title} | {h:.3f} | " + " | ".join(cells) + " |")
        if hours:
            lines.append(f"| {check} | **all** | **{hours:.3f}** | " +
                         " | ".join(f"**{counts[r]} ({counts[r] / hours:.1f} / h)**"
                                    for r in RISK_ACTIVITIES) + " |")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# A model's figures, as scripts/measure_default_model writes them

HELDOUT = "held-out synthetic people (daily activities, fall confounders)"
CHECKS = ("on", "off")


def _load(path: pathlib.Path) -> Optional[dict]:
    return json.loads(path.read_text()) if path.exists() else None


def heldout_table(out: pathlib.Path) -> str:
    """Recognition of the held-out synthetic people, kinematic check on and off; per class
    and the confusion matrix with it on."""
    lines = ["| kinematic check | frame accuracy | precision | recall | 5 s windows | "
             "sequence (final posterior) |", "|---|---|---|---|---|---|"]
    details = ""
    for check in CHECKS:
        res = _load(out / check / "heldout" / "results.json")
        if res is None:
            continue
        m = res["methods"]["model"]
        lines.append(f"| {check} | {percent(m['accuracy'])} | {percent(m['precision'])} | "
                     f"{percent(m['recall'])} | {percent(m['window_accuracy'])} ({m['windows']} windows) | "
                     f"{percent(m['sequence_accuracy'])} |")
        if check == "on":
            per = [f"{c} {100 * v['precision']:.1f} / {100 * v['recall']:.1f}"
                   for c, v in m["per_class"].items() if v["frames"]]
            details = ("\nPer class, precision / recall (frames): " + ", ".join(per) + ".\n\n" +
                       confusion_markdown(m["confusion"], res["classes"]))
    return "\n".join(lines) + "\n" + details


def heldout_false_alarm_table(out: pathlib.Path) -> str:
    """:func:`false_alarm_table` of the held-out synthetic people, kinematic check on and off."""
    runs = [(check, HELDOUT, res) for check in CHECKS
            for res in [_load(out / check / "heldout" / "results.json")] if res is not None]
    return false_alarm_table(runs)


def detection_table(out: pathlib.Path) -> str:
    """Fall recall and latency (``assisted-living detection``), kinematic check on and off."""
    lines = ["| kinematic check | recall | decided before the tracker lost the person | "
             "latency median | max | decisions before the onset |", "|---|---|---|---|---|---|"]
    for check in CHECKS:
        res = _load(out / check / "detection" / "detection.json")
        if res is None:
            continue
        early = sum(r["early_false"] for r in res["rows"])
        lines.append(f"| {check} | {res['detected']} / {res['episodes']} ({percent(res['recall'])}) | "
                     f"{res['detected_before_loss']} / {res['episodes']} | "
                     f"{res['latency_median_s']:.2f} s | {res['latency_max_s']:.2f} s | {early} |")
    return "\n".join(lines)


def default_model_report(out) -> str:
    """The Markdown report of a model's figures in ``out`` (scripts/measure_default_model's
    output folder): ``on/`` and ``off/`` (kinematic check on and off), each with the
    ``results.json`` of ``heldout`` and the ``detection.json`` of ``detection``, and
    ``cross-dataset/report.md`` (assisted-living cross-dataset); a missing one is left out."""
    out = pathlib.Path(out)
    text = ""
    for title, table in (("Held-out synthetic subjects", heldout_table(out)),
                         ("False alarms on held-out synthetic people", heldout_false_alarm_table(out)),
                         ("Fall detection on held-out synthetic streams", detection_table(out))):
        text += f"### {title}\n\n{table}\n\n"
    cross = out / "cross-dataset" / "report.md"
    if cross.exists():
        text += "### The recipe on real people it has not seen\n\n"
        text += cross.read_text().replace("## ", "#### ") + "\n"
    return text
