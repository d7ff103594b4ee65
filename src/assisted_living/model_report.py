"""Markdown tables of a model's figures written by scripts/measure_default_model.

  python3 -m assisted_living.model_report OUT_DIR

OUT_DIR holds ``on/`` and ``off/`` (kinematic check on and off), each with the
``results.json`` of ``heldout`` and the ``detection.json`` of ``detection``, and
``cross-dataset/report.md`` (assisted-living cross-dataset); a missing one is left out.
"""
import json
import pathlib
import sys

from .evaluation import confusion_markdown

SCANNED = (("heldout", "held-out synthetic people (daily activities, fall confounders)"),)
RISKS = ("falling down", "running", "jumping")


def _load(path: pathlib.Path):
    return json.loads(path.read_text()) if path.exists() else None


def _pct(x):
    return "n/a" if x is None else f"{100 * x:.2f}%"


def _count(fraction, total):
    return "n/a" if fraction is None else f"{round(fraction * total)} / {total}"


def heldout_table(out: pathlib.Path) -> str:
    lines = ["| kinematic check | frame accuracy | precision | recall | 5 s windows | "
             "sequence (final posterior) |", "|---|---|---|---|---|---|"]
    details = ""
    for check in ("on", "off"):
        res = _load(out / check / "heldout" / "results.json")
        if res is None:
            continue
        m = res["methods"]["model"]
        lines.append(f"| {check} | {_pct(m['accuracy'])} | {_pct(m['precision'])} | "
                     f"{_pct(m['recall'])} | {_pct(m['window_accuracy'])} ({m['windows']} windows) | "
                     f"{_pct(m['sequence_accuracy'])} |")
        if check == "on":
            per = [f"{c} {100 * v['precision']:.1f} / {100 * v['recall']:.1f}"
                   for c, v in m["per_class"].items() if v["frames"]]
            details = ("\nPer class, precision / recall (frames): " + ", ".join(per) + ".\n\n" +
                       confusion_markdown(m["confusion"], res["classes"]))
    return "\n".join(lines) + "\n" + details


def false_alarm_table(out: pathlib.Path) -> str:
    lines = ["| kinematic check | dataset | hours | " + " | ".join(RISKS) + " |",
             "|---|---|---|" + "---|" * len(RISKS)]
    for check in ("on", "off"):
        hours, counts = 0.0, {r: 0 for r in RISKS}
        for key, title in SCANNED:
            res = _load(out / check / key / "results.json")
            if res is None:
                continue
            per = res["methods"]["model"]["per_class"]
            h = res["hours_scanned"]
            hours += h
            cells = []
            for r in RISKS:
                if r not in res["risk_classes"]:
                    cells.append("n/a")  # not a class of this model
                    continue
                n = per[r]["false_alarms"]
                counts[r] += n
                cells.append(f"{n} ({n / h:.1f} / h)")
            lines.append(f"| {check} | {title} | {h:.3f} | " + " | ".join(cells) + " |")
        if hours:
            lines.append(f"| {check} | **all** | **{hours:.3f}** | " +
                         " | ".join(f"**{counts[r]} ({counts[r] / hours:.1f} / h)**" for r in RISKS) + " |")
    return "\n".join(lines)


def detection_table(out: pathlib.Path) -> str:
    lines = ["| kinematic check | recall | decided before the tracker lost the person | "
             "latency median | max | decisions before the onset |", "|---|---|---|---|---|---|"]
    for check in ("on", "off"):
        res = _load(out / check / "detection" / "detection.json")
        if res is None:
            continue
        early = sum(r["early_false"] for r in res["rows"])
        lines.append(f"| {check} | {res['detected']} / {res['episodes']} ({_pct(res['recall'])}) | "
                     f"{res['detected_before_loss']} / {res['episodes']} | "
                     f"{res['latency_median_s']:.2f} s | {res['latency_max_s']:.2f} s | {early} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    out = pathlib.Path(args[0])
    for title, table in (("Held-out synthetic subjects", heldout_table(out)),
                         ("False alarms on held-out synthetic people", false_alarm_table(out)),
                         ("Fall detection on held-out synthetic streams", detection_table(out))):
        print(f"### {title}\n\n{table}\n")
    cross = out / "cross-dataset" / "report.md"
    if cross.exists():
        print("### The recipe on real people it has not seen\n")
        print(cross.read_text().replace("## ", "#### "))
    return 0


if __name__ == "__main__":
    sys.exit(main())
