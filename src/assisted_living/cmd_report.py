"""`assisted-living report`: Markdown tables of measured figures.

  assisted-living report default-model OUT_DIR    # the tables of scripts/measure_default_model
"""
import pathlib

REPORTS = {"default-model": "a model's figures: held-out synthetic people, false alarms, fall "
                            "detection, and its recipe on real people it has not seen"}


def add_arguments(parser):
    sub = parser.add_subparsers(dest="report", metavar="REPORT")
    sub.required = True
    default = sub.add_parser("default-model", help=REPORTS["default-model"],
                             description=REPORTS["default-model"] + ".")
    default.add_argument("out_dir", metavar="OUT_DIR",
                         help="scripts/measure_default_model's output folder: on/ and off/ (the "
                              "kinematic check on and off), each with heldout/results.json and "
                              "detection/detection.json, and cross-dataset/report.md; a missing "
                              "one is left out (default of the script: artifacts/default-model)")


def run(args) -> int:
    from .evaluation.report import default_model_report
    print(default_model_report(pathlib.Path(args.out_dir)), end="")
    return 0
