"""`assisted-living detection`: fall recall and latency of a fixed model on held-out
synthetic scenario streams. Each stream is a held-out subject (subject indices
from --first-subject, never the training ones), a random viewpoint and distance, a few
seconds of a daily activity, then a fall (forward, backward, to the left or right) and lying."""
import json
import pathlib

import numpy as np

from .activities import FALLING_DOWN
from .synthesis.movements import FALL_DIRECTIONS

BEFORE = ("walking", "standing still", "talking on the phone")


def add_arguments(parser):
    parser.add_argument("--model", default="", help="model directory (default: models/default)")
    parser.add_argument("--streams", type=int, default=30, help="number of fall streams")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--first-subject", type=int, default=500,
                        help="first held-out subject index (training uses 0..9)")
    parser.add_argument("--no-kinematic-check", dest="kinematic_check", action="store_false",
                        help="decide on the posterior alone, without classifica's kinematic evidence")
    parser.add_argument("--out", default="", help="write detection.json here")


def fall_script(i: int, rng, first_subject: int, seed: int) -> dict:
    """One held-out fall stream as a scenario script (synthesis.scenarios format)."""
    yaw = float(rng.uniform(0, 360))
    distance = float(rng.uniform(1.8, 3.8))
    bearing = float(rng.uniform(-15, 15))
    x = distance * np.cos(np.radians(bearing))
    y = distance * np.sin(np.radians(bearing))
    before = BEFORE[i % len(BEFORE)]
    first = {"activity": before, "duration": float(rng.uniform(4.0, 7.0))}
    if before == "walking":
        first["waypoints"] = [[x - 0.5, y + 0.4], [x, y]]
    return {
        "name": f"heldout_fall_{i:03d}", "seed": seed + i,
        "subject": {"seed": seed, "index": first_subject + i},
        "sensor": {"x": 0.0, "y": 0.0, "height": float(rng.uniform(0.9, 1.3)), "yaw_deg": 0.0,
                   "tilt_deg": float(rng.uniform(-10, 0))},
        "person": {"x": x, "y": y, "yaw_deg": yaw},
        "segments": [first, {"activity": FALLING_DOWN, "duration": 8.0,
                             "direction": FALL_DIRECTIONS[i % len(FALL_DIRECTIONS)]}],
    }


def run(args) -> int:
    from .detection import detection_latencies
    from .model import ActivityModel
    from .synthesis import scenarios

    model_dir = args.model or ActivityModel.default_directory()
    model = ActivityModel.load(model_dir)
    rng = np.random.default_rng(args.seed)
    sequences = [scenarios.run(fall_script(i, rng, args.first_subject, args.seed)).sequence
                 for i in range(args.streams)]
    result = detection_latencies(model, sequences, FALLING_DOWN,
                                 kinematic_check={} if args.kinematic_check else None)
    result.update({"model": str(model_dir), "streams": args.streams, "seed": args.seed,
                   "kinematic_check": args.kinematic_check,
                   "first_subject": args.first_subject})
    print(f"falls: {result['detected']}/{result['episodes']} detected (recall "
          f"{100 * result['recall']:.1f}%), latency from onset median "
          f"{result['latency_median_s']:.2f} s, max {result['latency_max_s']:.2f} s; "
          f"'falling down' decisions before the onset: "
          f"{sum(r['early_false'] for r in result['rows'])}; decided before the tracker lost the "
          f"person: {result['detected_before_loss']}/{result['episodes']}")
    missed = [r["sequence"] for r in result["rows"] if r["latency_s"] is None]
    if missed:
        print("missed:", ", ".join(missed))
    if args.out:
        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "detection.json").write_text(json.dumps(result, indent=2))
    return 0
