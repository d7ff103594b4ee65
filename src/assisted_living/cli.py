"""`assisted-living SUBCOMMAND ...`: one entry point, each subcommand in its own module.

A subcommand module defines ``add_arguments(parser)`` and ``run(args) -> int``; it is
imported only when its subcommand runs, so ``--help`` stays fast.
"""
import argparse
import importlib
import sys

SUBCOMMANDS = {
    # name: (module, one-line help)
    "evaluate": ("assisted_living.cmd_evaluate", "cross-validate the classifiers on a dataset, or run a fixed model"),
    "train": ("assisted_living.cmd_train", "train an activity model on a dataset and write its directory"),
    "cross-dataset": ("assisted_living.cmd_cross_dataset", "train a recipe without each real dataset, judge it on that dataset"),
    "benchmark": ("assisted_living.cmd_benchmark", "time features, streaming DBMM, model load and training"),
    "reactions": ("assisted_living.cmd_reactions", "check a reaction table, list the incident journal"),
    "synthesize": ("assisted_living.cmd_synthesize", "synthetic skeleton datasets and scenario streams"),
    "realism": ("assisted_living.cmd_realism", "compare synthetic and real skeletons; fit the synthesiser"),
    "speech-rates": ("assisted_living.speech.rates", "recognition rate per phrase on espeak-ng WAVs of the vocabulary"),
    "detection": ("assisted_living.cmd_detection", "fall recall and latency of a model on held-out synthetic streams"),
    "report": ("assisted_living.cmd_report", "Markdown tables of measured figures (default-model: scripts/measure_default_model's)"),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="assisted-living", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, (module, help_text) in SUBCOMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in SUBCOMMANDS:
        parser.parse_args(argv)
        return 2
    name = argv[0]
    module = importlib.import_module(SUBCOMMANDS[name][0])
    sub_parser = argparse.ArgumentParser(prog=f"assisted-living {name}",
                                         description=SUBCOMMANDS[name][1])
    module.add_arguments(sub_parser)
    args = sub_parser.parse_args(argv[1:])
    return int(module.run(args) or 0)
