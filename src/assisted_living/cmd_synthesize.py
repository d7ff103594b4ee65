"""`assisted-living synthesize`: synthetic skeleton datasets and scenario streams (.alseq).

Datasets (N subjects x activities x takes, seeded; the same command writes the same bytes):
  assisted-living synthesize dataset --subjects 20 --seed 1 --out artifacts/synth/train
  assisted-living synthesize dataset --subjects 8 --seed 2 --out artifacts/synth/test
Held-out people: another --seed (ids synS-iiii never collide) or --first-subject.
Scenario streams (config/scenarios/*.yaml, docs/synthesis.md):
  assisted-living synthesize scenario config/scenarios/daily_fall.yaml --out /tmp/fall.alseq
The class names, including the fall confounders, and their default-model mapping:
  assisted-living synthesize classes
Physical checks measured over a population (worst cases, a Markdown table):
  assisted-living synthesize check --subjects 6
"""
import json
import pathlib
import sys

from .sequence_io import atomic_write_text, write_sequence


def add_arguments(parser):
    sub = parser.add_subparsers(dest="what", metavar="WHAT")
    sub.required = True
    d = sub.add_parser("dataset", help="subjects x activities x takes, one .alseq per take")
    d.add_argument("--out", required=True, help="output folder (one sub-folder per subject)")
    d.add_argument("--subjects", type=int, default=10, help="number of subjects (default 10)")
    d.add_argument("--seed", type=int, default=1, help="population and motion seed (default 1)")
    d.add_argument("--first-subject", type=int, default=0,
                   help="index of the first subject (default 0): other indices = other people")
    d.add_argument("--activities", default="all",
                   help="all (8 thesis + confounders, default), thesis, confounders, or a "
                        "comma-separated list of class names")
    d.add_argument("--takes", type=int, default=1, help="sequences per subject and activity")
    d.add_argument("--duration", type=float, default=10.0, help="seconds per take (default 10)")
    d.add_argument("--joint-model", default="openni15", choices=("openni15", "kinect20"))
    d.add_argument("--noise", default="calibrated", choices=("calibrated", "prior", "none"),
                   help="tracker error model: fitted (default), literature prior, or none")
    d.add_argument("--distance", type=float, nargs=2, metavar=("MIN", "MAX"),
                   help="person-sensor distance range in m (default 2.2 4.2)")
    d.add_argument("--facing", default="any", choices=("any", "front", "back", "side"))
    s = sub.add_parser("scenario", help="a scripted stream from a YAML scenario")
    s.add_argument("script", help="scenario YAML (config/scenarios/*.yaml)")
    s.add_argument("--out", required=True, help="output .alseq file")
    s.add_argument("--seed", type=int, help="override the script's seed")
    sub.add_parser("classes", help="print the synthetic classes and the default-model mapping")
    c = sub.add_parser("check", help="measure the physical checks over a population (Markdown)")
    c.add_argument("--subjects", type=int, default=6)
    c.add_argument("--seed", type=int, default=31)


def _dataset(args) -> int:
    from .synthesis import ViewSampler, dataset, draw_subjects, resolve_activities
    from .synthesis.movements import DEFAULT_MODEL_LABELS
    if args.subjects < 1 or args.takes < 1 or args.duration <= 0 or args.first_subject < 0:
        print("synthesize: --subjects and --takes must be >= 1, --duration > 0, "
              "--first-subject >= 0", file=sys.stderr)
        return 2
    try:
        activities = resolve_activities(args.activities)
        view = ViewSampler(**({"distance": tuple(args.distance)} if args.distance else {}),
                           facing=args.facing)
    except ValueError as exc:
        print(f"synthesize: {exc}", file=sys.stderr)
        return 2
    out = pathlib.Path(args.out)
    subjects = draw_subjects(args.subjects, args.seed, args.first_subject)
    files = []
    frames = 0
    for name, seq in dataset(subjects, activities, args.seed, args.takes, args.duration,
                             args.joint_model, view, args.noise):
        write_sequence(out / name, seq)
        files.append(name)
        frames += len(seq)
    manifest = {
        "command": "assisted-living synthesize dataset",
        "seed": args.seed, "first_subject": args.first_subject, "subjects": args.subjects,
        "takes": args.takes, "duration_s": args.duration, "joint_model": args.joint_model,
        "noise": args.noise, "activities": activities, "view": view.__dict__,
        "people": [{"id": s.subject_id, "sex": s.sex, "height_m": round(s.height, 3),
                    "handedness": s.handedness} for s in subjects],
        "default_model_labels": {a: DEFAULT_MODEL_LABELS[a] for a in sorted(DEFAULT_MODEL_LABELS)},
        "files": files, "frames": frames,
    }
    atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=1, sort_keys=True,
                                                        default=list) + "\n")
    print(f"wrote {len(files)} sequences ({frames} frames, {frames / 30 / 60:.1f} min) "
          f"of {args.subjects} subjects to {out}")
    return 0


def _scenario(args) -> int:
    from .synthesis.scenarios import ScenarioError, run_file, segment_table
    try:
        result = run_file(args.script, args.seed)
    except ScenarioError as exc:
        print(f"synthesize: {exc}", file=sys.stderr)
        return 2
    write_sequence(args.out, result.sequence)
    seq = result.sequence
    print(f"wrote {args.out}: {len(seq)} frames, {seq.times[-1]:.1f} s, "
          f"{seq.valid.all(axis=1).mean():.1%} of frames fully valid")
    for row in segment_table(seq):
        print(f"  {row['start_s']:7.2f}-{row['end_s']:7.2f} s  {row['label']}")
    if "events" in seq.extra:
        print(f"  events: {seq.extra['events']}")
    return 0


def _classes(args) -> int:
    from .activities import THESIS_ACTIVITIES
    from .synthesis.movements import (CONFOUNDER_ACTIVITIES, DEFAULT_MODEL_LABELS,
                                      TRANSITION_ACTIVITIES)
    for group, names in (("thesis", THESIS_ACTIVITIES), ("confounder", CONFOUNDER_ACTIVITIES),
                         ("transition", TRANSITION_ACTIVITIES)):
        for name in names:
            print(f"{group:10s}  {name:22s} -> {DEFAULT_MODEL_LABELS[name]}")
    return 0


def _check(args) -> int:
    from .synthesis.checks import report
    print(report(args.subjects, args.seed))
    return 0


def run(args) -> int:
    return {"dataset": _dataset, "scenario": _scenario, "classes": _classes,
            "check": _check}[args.what](args)
