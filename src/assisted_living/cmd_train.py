"""`assisted-living train`: fit an activity model on a dataset or a recipe, write its directory.

  assisted-living train --recipe config/training/default.yaml --out models/default
  assisted-living train --recipe config/training/default.yaml --extra-data ~/data/ana --out models/ana
  assisted-living train --dataset project --data-dir recordings/ --out models/mine
  assisted-living train --dataset cad60 --classes 'still,talking on the phone,working on computer' \\
      --map 'still=standing still' --out artifacts/models/cad60-robot

A model trained on a public dataset is derived from that data: keep it out of the
repository (artifacts/ is git-ignored). The shipped default model is trained by the
recipe config/training/default.yaml (scripts/train_default_model).
"""
import pathlib
import sys
import time

from . import datasets, evaluation
from .dbmm import BASE_CLASSIFIERS, THESIS_BASE
from .features import FEATURE_SETS


def add_arguments(parser):
    parser.add_argument("--recipe", help="a training recipe (config/training/*.yaml): every "
                        "setting of the training data comes from it")
    parser.add_argument("--extra-data", help="with --recipe: a folder of your own .alseq "
                        "recordings (skeleton_recorder), labelled with the recipe's classes, "
                        "added to its training data")
    parser.add_argument("--exclude-dataset", help="with --recipe: comma-separated real datasets "
                        "of the recipe to leave out")
    parser.add_argument("--dataset", choices=datasets.DATASETS)
    parser.add_argument("--data-dir", help="folder of the datasets, or of this dataset / the "
                        ".alseq files (project)")
    parser.add_argument("--out", required=True, help="model directory to write")
    parser.add_argument("--joints", type=int, choices=(15, 20),
                        help="15 maps 20-joint data to the OpenNI joints (default: native)")
    parser.add_argument("--classes", help="comma-separated classes to train (default: every "
                        "label; cad60: the 12 activities); applied after --map")
    parser.add_argument("--map", help="'dataset label=class,...' renames labels first")
    parser.add_argument("--risk-classes", help="comma-separated risk classes (default: "
                        "falling down, running, jumping among the classes)")
    parser.add_argument("--window", type=int, help="t_w in frames (default: 1 on utkinect, else 1/3 s)")
    parser.add_argument("--feature-set", default="thesis", choices=FEATURE_SETS,
                        help="default: thesis")
    parser.add_argument("--base", help=f"the DBMM's base classifiers, some of "
                        f"{','.join(BASE_CLASSIFIERS)} (default {','.join(THESIS_BASE)}, the "
                        "thesis's; NBC,SVM,ANN is the companion paper's)")
    parser.add_argument("--smooth-span", type=int, default=1,
                        help="moving average on the training features (default 1 = off, as "
                             "the online recogniser does not smooth)")
    parser.add_argument("--no-calibrate", dest="calibrate", action="store_false")
    parser.add_argument("--memory", type=int, default=5, help="DBMM memory s (default 5)")
    parser.add_argument("--knn-max-samples", type=int,
                        help="keep at most this many kNN training rows (bounds size and latency)")
    parser.add_argument("--description", default="", help="free text for the manifest")
    parser.add_argument("--quiet", action="store_true")


def _run_recipe(args) -> int:
    from . import recipe as recipes
    started = time.time()
    try:
        recipe = recipes.load_recipe(args.recipe)
        if args.exclude_dataset:
            recipe = recipe.without([d.strip() for d in args.exclude_dataset.split(",") if d.strip()])
        extra = datasets.load_project(args.extra_data, joints=recipe.joints) if args.extra_data else []
        seqs = recipes.training_sequences(recipe, args.data_dir, extra=extra, progress=not args.quiet)
        model = recipes.train(recipe, seqs, progress=not args.quiet,
                              description=args.description or None)
        about = {"excluded": args.exclude_dataset, "extra_data": args.extra_data}
        out = _save(model, args, started, **{k: str(v) for k, v in about.items() if v})
    except (FileNotFoundError, ValueError) as exc:
        print(f"train: {exc}", file=sys.stderr)
        return 1
    _report(model, out)
    return 0


def _save(model, args, started, **training_data) -> pathlib.Path:
    """Write the model with its training time, data folder and ``training_data`` notes."""
    model.manifest["training_time_s"] = time.time() - started
    model.manifest["training_data"]["data_dir"] = str(datasets.data_root(args.data_dir))
    model.manifest["training_data"].update(training_data)
    return model.save(pathlib.Path(args.out))


def _report(model, out) -> None:
    metrics = model.manifest["training_metrics"]
    print(f"wrote {out}: {len(model.classes)} classes {model.classes}, risk {model.risk_classes}, "
          f"{model.extractor().n_features} {model.feature_set} features ({model.joint_model}), "
          f"initial weights " + ", ".join(f"{n} {w:.3f}" for n, w in
                                          zip(model.ensemble.base_names_, model.initial_weights)))
    print(f"training frames {model.manifest['training_data']['frames']}, DBMM accuracy on them "
          f"{100 * metrics['DBMM_frame_accuracy']:.2f}% (optimistic), "
          f"{model.manifest['training_time_s']:.1f} s")


def run(args) -> int:
    if args.recipe:
        if args.dataset or args.map or args.classes or args.base:
            print("train: --recipe gives the datasets, maps, classes and model settings; drop "
                  "--dataset, --map, --classes and --base", file=sys.stderr)
            return 2
        return _run_recipe(args)
    if args.extra_data or args.exclude_dataset:
        print("train: --extra-data and --exclude-dataset need --recipe", file=sys.stderr)
        return 2
    if not args.dataset:
        print("train: give --recipe or --dataset", file=sys.stderr)
        return 2
    from .cmd_evaluate import _relabel, parse_base, requested_classes, with_labels_among
    from .model import ActivityModel
    started = time.time()
    try:
        seqs = datasets.load_dataset(args.dataset, args.data_dir, joints=args.joints)
        seqs = _relabel(seqs, evaluation.parse_label_map(args.map))
        classes = requested_classes(args)
        if classes is not None:
            seqs = with_labels_among(seqs, classes)
        if not seqs:
            raise ValueError(f"no training sequence has a label among {classes}")
        rate = float(seqs[0].rate_hz)
        window = args.window or evaluation.default_window(args.dataset, rate)
        risk = [c.strip() for c in args.risk_classes.split(",")] if args.risk_classes else None
        extra = {} if args.knn_max_samples is None else {"knn_max_samples": args.knn_max_samples}
        base = parse_base(args.base)
        model = ActivityModel.fit(seqs, window=window, rate_hz=rate, feature_set=args.feature_set,
                                  classes=classes, risk_classes=risk, calibrate=args.calibrate,
                                  memory=args.memory, smooth_span=args.smooth_span,
                                  description=args.description or f"trained on {args.dataset}",
                                  progress=not args.quiet, base=base, **extra)
        out = _save(model, args, started, dataset=args.dataset, label_map=args.map or "")
    except (FileNotFoundError, ValueError) as exc:
        print(f"train: {exc}", file=sys.stderr)
        return 1
    _report(model, out)
    return 0
