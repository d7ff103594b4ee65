"""`assisted-living cross-dataset`: a training recipe judged on datasets it has not seen.

  assisted-living cross-dataset --out artifacts/cross-dataset           # default recipe
  assisted-living cross-dataset --pooled-new-person --out DIR           # also one person out
  assisted-living cross-dataset --recipe config/training/default.yaml --datasets cad60 --out DIR

For each real dataset of the recipe: train the recipe without it, run that model
unchanged over all of it (assisted_living.cross_dataset). ``--pooled-new-person`` adds the
pooled figure: all real datasets together, one person left out at a time. ``--domain-auc``
adds the domain classifier between datasets per shared class, on the model's features.
Writes DIR/results.json and DIR/report.md, and prints the tables.
"""
import json
import os
import pathlib
import sys
import time

import numpy as np


def add_arguments(parser):
    parser.add_argument("--recipe", help="training recipe (default config/training/default.yaml)")
    parser.add_argument("--data-dir", help="folder of the datasets (default: $ASSISTED_LIVING_DATA, "
                        "else ../shared/datasets)")
    parser.add_argument("--datasets", help="comma-separated datasets to leave out (default: each "
                        "real dataset of the recipe)")
    parser.add_argument("--pooled-new-person", action="store_true",
                        help="also all real datasets pooled, one person left out at a time")
    parser.add_argument("--max-people", type=int,
                        help="with --pooled-new-person: a seeded random sample of this many people "
                             "(default: every person; about 2.5 min of 2 cores each)")
    parser.add_argument("--adaptation-people", type=int,
                        help="with --adaptation: the first this many people (default: all)")
    parser.add_argument("--adaptation", metavar="DATASET",
                        help="also adapting to one person: for each person of DATASET (one with "
                             "two takes per person, e.g. utkinect), the recipe without them "
                             "against the recipe plus their first take (train --extra-data), "
                             "both tested on their second take")
    parser.add_argument("--domain-auc", action="store_true",
                        help="also the domain classifier between the datasets, per shared class")
    parser.add_argument("--no-kinematic-check", dest="kinematic_check", action="store_false",
                        help="decide risk classes on the posterior alone")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                        help="folds in parallel processes (default 2)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--quiet", action="store_true")


def _log(args, text):
    if not args.quiet:
        print(text, flush=True)


def _kinematic(args):
    """evaluate_model's kinematic_check: {} (its defaults) or None (off)."""
    return {} if args.kinematic_check else None


def _fold(recipe, loaded, test_seqs, kinematic_check, name, extra=()):
    """Train ``recipe`` on ``loaded`` sources (plus ``extra`` sequences) and evaluate on
    ``test_seqs``."""
    from . import cross_dataset, recipe as recipes
    started = time.time()
    model = recipes.train(recipe, recipes.training_sequences(recipe, loaded=loaded, extra=extra))
    trained = time.time() - started
    results = cross_dataset.evaluate_on(model, test_seqs, kinematic_check=kinematic_check)
    row = cross_dataset.summary_row(results)
    row.update({"name": name, "training_s": trained, "wall_s": time.time() - started,
                "training_frames": model.manifest["training_data"]["frames_per_class"],
                "confusion": results["methods"]["model"]["confusion"],
                "per_sequence": results["per_sequence"]})
    return row


def _run_folds(args, jobs):
    if args.jobs > 1 and len(jobs) > 1:
        from joblib import Parallel, delayed
        return Parallel(n_jobs=args.jobs)(delayed(_fold)(*job) for job in jobs)
    return [_fold(*job) for job in jobs]


def run(args) -> int:
    from . import cross_dataset, recipe as recipes
    started = time.time()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        recipe = recipes.load_recipe(args.recipe)
        only = [d.strip() for d in args.datasets.split(",")] if args.datasets else None
        splits = cross_dataset.leave_dataset_out_splits(recipe, only)
        _log(args, f"loading the recipe's data ({', '.join(recipe.dataset_names())}"
                   f"{', synthetic' if recipe.synthetic else ''})")
        extra_activities = [a for _, r in splits if r.synthetic for a in r.synthetic.activities]
        loaded = recipes.load_all(recipe, args.data_dir, progress=not args.quiet,
                                  synthetic_activities=extra_activities)
    except (FileNotFoundError, ValueError) as exc:
        print(f"cross-dataset: {exc}", file=sys.stderr)
        return 1
    _log(args, f"{len(splits)} left-out datasets, {args.jobs} in parallel")
    jobs = [(without, loaded, loaded[name], _kinematic(args), name) for name, without in splits]
    rows = {row["name"]: row for row in _run_folds(args, jobs)}
    report = {"recipe": recipe.path, "kinematic_check": args.kinematic_check,
              "classes": list(recipe.classes), "leave_dataset_out": rows}
    _write(out, report)
    risk = [c for c in ("falling down", "running", "jumping") if c in recipe.classes]
    tables = ["## Leave one dataset out\n",
              "Each cell: sequences right by the final posterior / by the majority of their "
              "frames (count), 5 s windows right (count), frame recall.\n",
              cross_dataset.markdown_table(rows, recipe.classes, risk)]
    if args.pooled_new_person:
        real = [s for name in recipe.training_dataset_names() for s in loaded[name]]
        folds = cross_dataset.pooled_new_person_folds(real)
        if args.max_people is not None and args.max_people < len(folds):
            keep = np.sort(np.random.default_rng(recipe.seed).choice(len(folds), args.max_people,
                                                                     replace=False))
            folds = [folds[i] for i in keep]
        _log(args, f"pooled new-person: {len(folds)} people")
        jobs = []
        for person, train, test in folds:
            dataset = person.split("/")[0]
            kept = {name: [s for s in loaded[name] if cross_dataset.person_key(s) != person]
                    for name in recipe.dataset_names()}
            if "synthetic" in loaded:
                kept["synthetic"] = loaded["synthetic"]
            jobs.append((recipe, kept, [real[i] for i in test], _kinematic(args), person))
        people = _run_folds(args, jobs)
        pooled = _pool(people, recipe.classes, risk)
        report["pooled_new_person"] = {"people": {p["name"]: p for p in people}, "pooled": pooled,
                                       "of_people": len(cross_dataset.pooled_new_person_folds(real))}
        _write(out, report)
        tables += ["\n## Pooled new person (all real datasets, one person left out)\n",
                   cross_dataset.markdown_table({f"{len(people)} people, each once": pooled},
                                                recipe.classes, risk)]
    if args.adaptation:
        rows = _adaptation(args, recipe, loaded, args.adaptation)
        report["adaptation"] = rows
        _write(out, report)
        tables += [f"\n## Adapting to one person ({args.adaptation}: trained with the person's "
                   "first take or without them, tested on their second take)\n",
                   cross_dataset.markdown_table({k: _pool(v, recipe.classes, risk)
                                                 for k, v in rows.items()}, recipe.classes, risk)]
    if args.domain_auc:
        report["domain_auc"] = cross_dataset.domain_aucs(recipe, loaded)
        tables += ["\n## Domain classifier between datasets (AUC, 0.5 = indistinguishable)\n",
                   _auc_table(report["domain_auc"])]
    report["wall_time_s"] = time.time() - started
    text = "\n".join(tables) + f"\n\nWall time {report['wall_time_s']:.0f} s.\n"
    _write(out, report)
    (out / "report.md").write_text(text)
    print(text)
    return 0


def _adaptation(args, recipe, loaded, dataset):
    """Per person of ``dataset``: (without them) and (with their first take as extra data),
    both evaluated on their second take. Returns {"without the person": [rows],
    "with their first take": [rows]}."""
    from . import cross_dataset
    if dataset not in loaded:
        raise ValueError(f"--adaptation {dataset}: not a dataset of the recipe")
    seqs = loaded[dataset]
    trials = sorted({s.extra.get("trial") for s in seqs} - {None})
    if len(trials) < 2:
        raise ValueError(f"--adaptation {dataset}: needs two takes per person (extra['trial'])")
    first, second = trials[0], trials[1]
    jobs = []
    people = sorted({cross_dataset.person_key(s) for s in seqs})
    for person in people[:args.adaptation_people]:
        kept = dict(loaded)
        kept[dataset] = [s for s in seqs if cross_dataset.person_key(s) != person]
        own = [s for s in seqs if cross_dataset.person_key(s) == person]
        take1 = [s for s in own if s.extra.get("trial") == first]
        take2 = [s for s in own if s.extra.get("trial") == second]
        if not take1 or not take2:
            continue
        jobs.append((recipe, kept, take2, _kinematic(args), f"{person} without"))
        jobs.append((recipe, kept, take2, _kinematic(args), f"{person} with {first}", take1))
    _log(args, f"adaptation: {len(jobs) // 2} people of {dataset}, two models each")
    rows = _run_folds(args, jobs)
    return {"without the person": [r for r in rows if r["name"].endswith(" without")],
            f"with their first take ({first})": [r for r in rows if not r["name"].endswith(" without")]}


def _write(out, report):
    """results.json so far (a long run keeps what it has measured)."""
    (out / "results.json").write_text(json.dumps(report, indent=1, default=_json) + "\n")


def _json(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(type(value))


def _pool(people, classes, risk):
    """Every person's results summed into one table row (counts, not means of means)."""
    cells = {}
    for c in classes:
        parts = [p["cells"][c] for p in people if c in p["cells"]]
        if not parts:
            continue
        cell = {"sequences": sum(p["sequences"] for p in parts),
                "windows": sum(p["windows"] for p in parts),
                "frames": sum(p["frames"] for p in parts)}
        for key, weight in (("sequence_accuracy", "sequences"),
                            ("sequence_accuracy_majority", "sequences"),
                            ("window_accuracy", "windows"), ("recall", "frames")):
            total = sum(p[weight] for p in parts if p.get(key) is not None)
            cell[key] = (sum(p[key] * p[weight] for p in parts if p.get(key) is not None) / total
                         if total else None)
        cells[c] = cell
    hours = sum(p["hours"] for p in people)
    alarms = {r: sum(p["false_alarms"][r] for p in people) for r in risk}
    return {"cells": cells, "hours": hours, "false_alarms": alarms,
            "false_alarms_per_hour": {r: alarms[r] / hours if hours else 0.0 for r in risk}}


def _auc_table(aucs):
    lines = ["| class: source vs source | AUC |", "|---|---|"]
    lines += [f"| {k} | {v:.3f} |" for k, v in aucs.items()]
    return "\n".join(lines)
