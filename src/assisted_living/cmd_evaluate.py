"""`assisted-living evaluate`: cross-validate the classifiers on a dataset, or run a fixed model.

Cross-validation (thesis chapter 5.1):
  assisted-living evaluate --dataset utkinect --protocol loso --out artifacts/eval/utk
The companion paper's protocol and base classifiers (thesis appendix A, table I):
  assisted-living evaluate --dataset msr_action3d --protocol cross-subject-all \\
      --base NBC,SVM,ANN --out artifacts/eval/msr_all
Fixed model, no retraining:
  assisted-living evaluate --model models/default --dataset cad60 \\
      --map 'still=standing still,talking on the phone=talking on the phone' --out DIR
Writes DIR/results.json, DIR/confusion_<method>.png and prints a Markdown table.
"""
import os
import pathlib
import sys
import time

from . import datasets, evaluation
from .dbmm import BASE_CLASSIFIERS, THESIS_BASE
from .features import FEATURE_SETS
from .provenance import code_version, library_versions

MSR_SETS = ("AS1", "AS2", "AS3")


def add_arguments(parser):
    parser.add_argument("--dataset", required=True, choices=datasets.DATASETS)
    parser.add_argument("--data-dir", help="folder of the datasets, or of this dataset "
                        f"(default: ${datasets.DATA_ENV}, else ../shared/datasets)")
    parser.add_argument("--protocol", choices=evaluation.PROTOCOLS,
                        help="default: new-person (cad60, project), loso (utkinect), "
                             "cross-subject (msr_action3d)")
    parser.add_argument("--methods", help="comma-separated subset of the base classifiers, "
                        "AV and DBMM (default: all of them)")
    parser.add_argument("--joints", type=int, choices=(15, 20),
                        help="15 maps 20-joint data to the OpenNI joints (default: native)")
    parser.add_argument("--classes", help="comma-separated labels to keep (default: cad60 the "
                        "12 activities, others every label); applied after --map")
    parser.add_argument("--map", help="'dataset label=class,...': rename labels (cross-"
                        "validation) or map them to the model's classes (--model)")
    parser.add_argument("--max-splits", type=int,
                        help="cross-subject-all: a seeded random sample of this many of the 252 "
                             "splits per action set (default: all)")
    parser.add_argument("--action-set", default="all", choices=MSR_SETS + ("all",),
                        help="msr_action3d: one action set or all three (default)")
    parser.add_argument("--msr-version", default="real_world", choices=("real_world", "screen"))
    parser.add_argument("--window", type=int, help="t_w in frames (default: 1 on utkinect, "
                        "else 1/3 s)")
    parser.add_argument("--feature-set", default="thesis", choices=FEATURE_SETS,
                        help="default: thesis")
    parser.add_argument("--smooth-span", type=int,
                        help="moving-average span of eq. 3.8, 1 = off (default: 11 for the "
                             "thesis's feature sets (thesis, extended), as the thesis smooths its "
                             "offline data; 1 for any other set, e.g. the companion paper's, "
                             "which does not smooth)")
    parser.add_argument("--context", choices=("recording", "segment"),
                        help="utkinect: compute features over each whole recording and cut "
                             "the labelled segments out of them ('recording', default), or over "
                             "each segment alone ('segment')")
    parser.add_argument("--no-calibrate", dest="calibrate", action="store_false",
                        help="use the base classifiers' raw probabilities")
    parser.add_argument("--memory", type=int, default=5, help="DBMM memory s (default 5)")
    parser.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                        help="folds in parallel processes (default: 2, or 1 on one core)")
    parser.add_argument("--cache-dir", default=None,
                        help="feature cache (default artifacts/cache/features; 'none' = off)")
    parser.add_argument("--model", help="evaluate this trained model directory unchanged")
    parser.add_argument("--base", help="cross-validation: the DBMM's base classifiers, some of "
                        f"{','.join(BASE_CLASSIFIERS)} (default {','.join(THESIS_BASE)}, the "
                        "thesis's; NBC,SVM,ANN is the companion paper's). With --model: the "
                        "model's base classifiers the DBMM uses, e.g. NBC,SVM as on the thesis "
                        "robot (default: all of the model's)")
    parser.add_argument("--resample", choices=("model", "none"), default="model",
                        help="with --model: resample sequences recorded at another skeleton rate "
                             "to the model's (default), or use them as recorded")
    parser.add_argument("--no-kinematic-check", dest="kinematic_check", action="store_false",
                        help="with --model: decide risk classes on the posterior alone, without "
                             "the kinematic evidence classifica uses (risk_check.py)")
    parser.add_argument("--out", help="output folder (default artifacts/eval/<dataset>)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")


def _repo() -> pathlib.Path:
    return pathlib.Path(__file__).resolve().parents[2]


def load_sequences(args, joints=None):
    """The dataset's sequences with --map and --classes applied (cross-validation mode)."""
    options = {}
    if args.dataset == "msr_action3d":
        options["version"] = args.msr_version
    seqs = datasets.load_dataset(args.dataset, args.data_dir, joints=joints or args.joints, **options)
    return seqs


def _relabel(seqs, mapping):
    if not mapping:
        return seqs
    for seq in seqs:
        seq.labels = seq.labels.copy()
        for i, label in enumerate(seq.labels):
            seq.labels[i] = mapping.get(str(label), label)
        seq.activity = mapping.get(seq.activity, seq.activity)
    return seqs


def requested_classes(args):
    """The classes of ``--classes``, else CAD-60's 12 activities, else None (every label)."""
    if args.classes:
        return [c.strip() for c in args.classes.split(",") if c.strip()]
    if args.dataset == "cad60":
        return list(datasets.CAD60_ACTIVITIES)
    return None


def with_labels_among(seqs, classes):
    """The sequences that have at least one frame labelled with one of ``classes``."""
    return [s for s in seqs if any(str(l) in classes for l in s.labels)]


def _cross_validation(args, methods, out_dir) -> int:
    started = time.time()
    base = parse_base(args.base)
    methods = list(methods or evaluation.method_names(base))
    missing = [m for m in methods if m not in evaluation.method_names(base)]
    if missing:
        raise ValueError(f"--methods {missing} are not among the base classifiers "
                         f"{','.join(base)}, AV and DBMM")
    protocol = args.protocol or evaluation.DEFAULT_PROTOCOL[args.dataset]
    seqs = _relabel(load_sequences(args), evaluation.parse_label_map(args.map))
    classes = requested_classes(args)
    if classes is not None:
        seqs = with_labels_among(seqs, classes)
        if not seqs:
            raise ValueError(f"no sequence has a label among {classes}")
    else:
        # the dataset's own class order (the thesis's figure 5.2 for UTKinect)
        present = {str(l) for s in seqs for l in s.labels}
        order = {"utkinect": datasets.UTKINECT_ACTIONS, "msr_action3d": datasets.MSR_ACTIONS}
        known = [c for c in order.get(args.dataset, ()) if c in present]
        classes = known + sorted(present - set(known))
    rate = float(seqs[0].rate_hz)
    window = args.window or evaluation.default_window(args.dataset, rate)
    smooth_span = args.smooth_span if args.smooth_span is not None else \
        evaluation.default_smooth_span(args.feature_set)
    config = evaluation.FeatureConfig(window=window, feature_set=args.feature_set,
                                      smooth_span=smooth_span)
    cache = None if (args.cache_dir or "").lower() == "none" else \
        (args.cache_dir or _repo() / "artifacts" / "cache" / "features")
    t0 = time.time()
    context_mode = args.context or ("recording" if args.dataset == "utkinect" else "segment")
    context = None
    if context_mode == "recording":
        if args.dataset != "utkinect":
            raise ValueError("--context recording applies to utkinect only (the other "
                             "datasets' files are whole sequences)")
        context = datasets.load_utkinect_recordings(args.data_dir, joints=args.joints or 20)
    feats = evaluation.sequence_features(seqs, config, cache_dir=cache, progress=not args.quiet,
                                         context=context)
    feature_seconds = time.time() - t0
    groups = [("all", list(range(len(seqs))))]
    if args.dataset == "msr_action3d":
        sets = MSR_SETS if args.action_set == "all" else (args.action_set,)
        groups = [(name, [i for i, s in enumerate(seqs)
                          if int(s.extra["action_number"]) in datasets.MSR_ACTION_SETS[name]])
                  for name in sets]
    results = {
        "mode": "cross-validation", "dataset": args.dataset, "protocol": protocol,
        "feature_set": args.feature_set, "joint_model": seqs[0].joint_model,
        "n_features": int(feats[0].shape[1]),
        "parameters": {"window": window, "smooth_span": smooth_span,
                       "feature_context": context_mode,
                       "calibrate": args.calibrate, "memory": args.memory,
                       "normaliser": "min-max of the training folds, test values clipped to [0, 1]",
                       "base": list(base),
                       "base_classifiers": "; ".join(BASE_DESCRIPTIONS[b] for b in base),
                       "label_map": args.map or "",
                       "msr_version": args.msr_version if args.dataset == "msr_action3d" else None,
                       "max_splits": args.max_splits,
                       "rate_hz": sorted({float(s.rate_hz) for s in seqs})},
        "data_dir": str(datasets.data_root(args.data_dir)),
        "sequences": len(seqs), "frames": int(sum(len(s) for s in seqs)),
        "library_versions": library_versions(), "code": code_version(),
    }
    per_group = {}
    tables = []
    for name, index in groups:
        cv = evaluation.cross_validate([seqs[i] for i in index], [feats[i] for i in index],
                                       protocol, methods=methods, calibrate=args.calibrate,
                                       memory=args.memory, classes=classes,
                                       n_jobs=args.jobs, progress=not args.quiet,
                                       max_splits=args.max_splits, base=base)
        per_group[name] = {"classes": cv.classes, "methods": cv.methods, "folds": cv.folds,
                           "per_fold_accuracy": cv.per_fold, "timing": cv.timing,
                           "initial_weights_per_fold": cv.initial_weights}
        suffix = "" if name == "all" else f"_{name}"
        label = f"{args.dataset} {protocol}" + ("" if name == "all" else f" {name}")
        for method, metrics in cv.methods.items():
            evaluation.plot_confusion(out_dir / f"confusion_{method}{suffix}.png", metrics["confusion"],
                                      cv.classes, f"{method}, {label} (% of true-class frames)")
        tables.append(evaluation.markdown_table(cv.methods, label))
    if len(groups) == 1 and args.dataset != "msr_action3d":
        results.update(per_group["all"])
    else:
        results["action_sets"] = per_group
        results["folds"] = sum(g["folds"] for g in per_group.values())
        keys = ("accuracy", "precision", "recall", "sequence_accuracy") + \
            (("accuracy_std",) if protocol == "cross-subject-all" else ())
        results["methods"] = {
            m: {key: float(sum(g["methods"][m][key] for g in per_group.values()) / len(per_group))
                for key in keys}
            for m in methods}
        if len(per_group) > 1:
            tables.append(evaluation.markdown_table(results["methods"], f"{args.dataset} "
                                                    f"{protocol} mean of {', '.join(per_group)}"))
        if protocol == "cross-subject-all":
            table = evaluation.split_table({n: g["methods"] for n, g in per_group.items()},
                                           methods, f"{args.dataset} {protocol}, "
                                           f"{per_group[groups[0][0]]['folds']} splits per set "
                                           "(companion paper, table I)")
            results["table_i"] = {"columns": table["columns"], "rows": table["rows"]}
            tables.append(table["markdown"])
    results["timing"] = {key: sum(g["timing"].get(key, 0) for g in per_group.values())
                         for key in ("shared_fits", "shared_fit_cpu_s", "unshared_fits",
                                     "unshared_fit_cpu_s", "split_cpu_s", "wall_s")}
    results["timing"]["worker_cpu_s"] = sum(results["timing"][k] for k in
                                            ("shared_fit_cpu_s", "unshared_fit_cpu_s", "split_cpu_s"))
    results["wall_time_s"] = time.time() - started
    results["feature_time_s"] = feature_seconds
    path = evaluation.write_results(out_dir, results)
    print("\n\n".join(tables))
    timing = results["timing"]
    print(f"\n{results['folds']} folds, {results['sequences']} sequences, {results['frames']} "
          f"frames, {results['wall_time_s']:.1f} s wall ({feature_seconds:.1f} s features); "
          f"fits CPU {timing['worker_cpu_s']:.1f} s: {timing['shared_fits']} shared "
          f"calibration fits {timing['shared_fit_cpu_s']:.1f} s, {timing['unshared_fits']} in "
          f"splits {timing['unshared_fit_cpu_s']:.1f} s, the rest of the splits "
          f"{timing['split_cpu_s']:.1f} s; wrote {path}")
    return 0


BASE_DESCRIPTIONS = {"NBC": "GaussianNB", "SVM": "linear SVC C=1 one-vs-one, Platt scaling",
                     "kNN": "kNN k=20",
                     "ANN": "MLP 40 tanh hidden units, softmax output, early stopping on "
                            "held-out training subjects"}


def parse_base(text):
    """``'NBC,SVM,ANN'`` -> ('NBC', 'SVM', 'ANN'); None -> the thesis's base set."""
    if not text:
        return THESIS_BASE
    base = tuple(b.strip() for b in text.split(",") if b.strip())
    unknown = [b for b in base if b not in BASE_CLASSIFIERS]
    if unknown or not base or len(set(base)) != len(base):
        raise ValueError(f"--base must name distinct base classifiers among "
                         f"{','.join(BASE_CLASSIFIERS)}, got {text!r}")
    return base


def run(args) -> int:
    allowed = evaluation.method_names(BASE_CLASSIFIERS)
    methods = [m.strip() for m in (args.methods or "").split(",") if m.strip()] or None
    unknown = [m for m in methods or [] if m not in allowed]
    if unknown:
        print(f"evaluate: unknown methods {unknown}; known: {', '.join(allowed)}",
              file=sys.stderr)
        return 2
    out_dir = pathlib.Path(args.out) if args.out else _repo() / "artifacts" / "eval" / args.dataset
    out_dir.mkdir(parents=True, exist_ok=True)
    try:
        if args.model:
            return _fixed_model(args, out_dir)
        return _cross_validation(args, methods, out_dir)
    except (FileNotFoundError, ValueError) as exc:
        print(f"evaluate: {exc}", file=sys.stderr)
        return 1


def _fixed_model(args, out_dir) -> int:
    from .classifica_config import node_decision
    from .model import ActivityModel
    started = time.time()
    model = ActivityModel.load(args.model)
    decision = node_decision(model.decision)  # classifica's rule: config/classifica.yaml
    joints = 15 if model.joint_model == "openni15" else 20
    if args.dataset == "cad60" and joints == 20:
        raise ValueError(f"model {args.model} uses 20 joints; CAD-60 has 15")
    seqs = load_sequences(args, joints=joints)
    rate = float(model.feature_params["rate_hz"])
    resampled = 0
    if args.resample == "model":
        before = [s.rate_hz for s in seqs]
        seqs = evaluation.at_model_rate(model, seqs, decision)
        resampled = sum(a != s.rate_hz for a, s in zip(before, seqs))
    mapping = evaluation.parse_label_map(args.map)
    base = [b.strip() for b in args.base.split(",") if b.strip()] if args.base else None
    check = {} if args.kinematic_check else None
    results = evaluation.evaluate_model(model, seqs, mapping, progress=not args.quiet, base=base,
                                        kinematic_check=check, decision=decision)
    results.update({"dataset": args.dataset, "model": str(args.model),
                    "resampled_sequences": resampled, "resampled_to_hz": rate if resampled else None,
                    "kinematic_check": args.kinematic_check,
                    "data_dir": str(datasets.data_root(args.data_dir)),
                    "library_versions": library_versions(), "code": code_version()})
    metrics = results["methods"]["model"]
    if metrics.get("frames"):
        evaluation.plot_confusion(out_dir / "confusion_model.png", metrics["confusion"],
                                  results["classes"], f"model {pathlib.Path(args.model).name} on "
                                  f"{args.dataset} (% of true-class frames)")
    results["wall_time_s"] = time.time() - started
    path = evaluation.write_results(out_dir, results)
    print(evaluation.markdown_table(results["methods"], f"model on {args.dataset}"))
    print(evaluation.false_alarm_table([("on" if args.kinematic_check else "off", args.dataset,
                                         results)]))
    print(f"\n{results['sequences']} sequences, {results['hours_scanned']:.3f} h scanned, "
          f"{results['wall_time_s']:.1f} s; wrote {path}")
    return 0
