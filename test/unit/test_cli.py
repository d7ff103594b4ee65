"""The `assisted-living evaluate / train / benchmark` subcommands, end to end on small data."""
import json

import pytest

from assisted_living import cli
from assisted_living.sequence_io import write_sequence

from test_model import synthetic_dataset


@pytest.fixture(scope="module")
def project_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("recordings")
    for i, seq in enumerate(synthetic_dataset(subjects=3, per=1, n_frames=60)):
        write_sequence(folder / f"{seq.subject}" / f"{i:02d}.alseq", seq)
    return folder


def test_subcommands_are_registered(capsys):
    for name in ("evaluate", "train", "benchmark", "report"):
        assert name in cli.SUBCOMMANDS
    with pytest.raises(SystemExit) as exc:
        cli.main(["report", "default-model", "--help"])
    assert exc.value.code == 0
    assert "OUT_DIR" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        cli.main(["evaluate", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--protocol" in out and "--model" in out and "--map" in out


def test_evaluate_cross_validation_writes_results(project_dir, tmp_path, capsys):
    out = tmp_path / "eval"
    code = cli.main(["evaluate", "--dataset", "project", "--data-dir", str(project_dir),
                     "--methods", "SVM,AV,DBMM", "--out", str(out), "--quiet", "--cache-dir", "none",
                     "--jobs", "1"])
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert results["dataset"] == "project" and results["protocol"] == "new-person"
    assert results["folds"] == 3 and results["feature_set"] == "thesis"
    assert results["n_features"] == 206 and results["parameters"]["window"] == 10
    assert results["wall_time_s"] > 0
    for name in ("SVM", "AV", "DBMM"):
        m = results["methods"][name]
        assert {"accuracy", "precision", "recall", "sequence_accuracy", "per_class",
                "confusion"} <= set(m)
        assert (out / f"confusion_{name}.png").is_file()
    assert "NBC" not in results["methods"]
    stdout = capsys.readouterr().out
    assert "| DBMM |" in stdout and "3 folds" in stdout


def test_train_then_evaluate_fixed_model(project_dir, tmp_path, capsys):
    model_dir = tmp_path / "model"
    assert cli.main(["train", "--dataset", "project", "--data-dir", str(project_dir),
                     "--out", str(model_dir), "--quiet"]) == 0
    assert (model_dir / "model.json").is_file()
    assert "wrote" in capsys.readouterr().out
    out = tmp_path / "fixed"
    code = cli.main(["evaluate", "--model", str(model_dir), "--dataset", "project",
                     "--data-dir", str(project_dir), "--map", "walking=walking,standing still=standing still",
                     "--out", str(out), "--quiet"])
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert list(results["methods"]) == ["model"] and results["mode"] == "fixed-model"
    model = results["methods"]["model"]
    assert model["frames"] == 2 * 3 * 60  # jumping is not mapped: false alarms only
    assert "false_alarms_per_hour" in model["per_class"]["jumping"]
    assert results["hours_scanned"] == pytest.approx(9 * 60 / 30 / 3600)
    assert (out / "confusion_model.png").is_file()
    assert "| on | project | 0.005 | n/a | n/a | " in capsys.readouterr().out  # false alarms


def test_bad_inputs_give_one_clear_line(tmp_path, capsys):
    assert cli.main(["evaluate", "--dataset", "utkinect", "--data-dir", str(tmp_path / "none"),
                     "--out", str(tmp_path / "o")]) == 1
    assert "dataset utkinect not found" in capsys.readouterr().err
    assert cli.main(["evaluate", "--dataset", "project", "--methods", "SVM,XYZ",
                     "--out", str(tmp_path / "o")]) == 2
    assert "unknown methods ['XYZ']" in capsys.readouterr().err
    assert cli.main(["evaluate", "--dataset", "project", "--model", str(tmp_path / "nomodel"),
                     "--out", str(tmp_path / "o")]) == 1
    assert "does not exist" in capsys.readouterr().err


def test_benchmark_prints_four_figures(capsys):
    assert cli.main(["benchmark", "--dataset", "synthetic", "--frames", "100"]) == 0
    out = capsys.readouterr().out
    for prefix in ("1. batch features:",
                   "2. streaming features + DBMM + kinematic check per frame: median",
                   "the same without the check: median", "the check costs x",
                   "3. model load:", "4. training time:"):
        assert prefix in out


RECIPE = """
classes: [walking, standing still, jumping, falling down, other]
frame_stride: 3
knn_max_samples: 300
datasets: {}
synthetic:
  subjects: 2
  duration_s: 3.0
  activities: [falling down, bending, jumping, standing still]
  map: {falling down: falling down, bending: other, walking: walking, jumping: jumping,
        standing still: standing still}
"""


def test_train_with_a_recipe_and_a_persons_own_recordings(project_dir, tmp_path, capsys):
    recipe = tmp_path / "recipe.yaml"
    recipe.write_text(RECIPE)
    out = tmp_path / "model"
    code = cli.main(["train", "--recipe", str(recipe), "--extra-data", str(project_dir),
                     "--out", str(out), "--quiet"])
    assert code == 0, capsys.readouterr().err
    manifest = json.loads((out / "manifest.json").read_text())
    data = manifest["training_data"]
    assert data["recipe"] == str(recipe) and data["extra_data"] == str(project_dir)
    assert any(s.startswith("project/") for s in data["subjects"])   # the person's own
    assert any(s.startswith("synthetic/") for s in data["subjects"])
    alone = tmp_path / "alone"
    assert cli.main(["train", "--recipe", str(recipe), "--out", str(alone), "--quiet"]) == 0
    without = json.loads((alone / "manifest.json").read_text())["training_data"]
    assert data["frames"] > without["frames"]
    # a recipe gives the data: --dataset, --map and --classes are refused with it
    assert cli.main(["train", "--recipe", str(recipe), "--dataset", "cad60", "--out", str(out)]) == 2
    assert "drop --dataset" in capsys.readouterr().err
    # a typo in the recipe: one line naming the file and the key
    recipe.write_text(RECIPE.replace("frame_stride", "frame_strid"))
    assert cli.main(["train", "--recipe", str(recipe), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert err == f"train: {recipe}: frame_strid: unknown key; known: " + \
        "augment, classes, datasets, description, feature_set, frame_stride, joints, " \
        "knn_max_samples, max_class_frames, rate_hz, seed, synthetic, window_s"


def test_cross_dataset_on_two_small_real_datasets(tmp_path, capsys):
    from conftest import require_dataset
    require_dataset("florence3d")
    require_dataset("utkinect")
    recipe = tmp_path / "recipe.yaml"
    recipe.write_text("""
classes: [sitting down, talking on the phone, walking, falling down, other]
frame_stride: 4
knn_max_samples: 300
datasets:
  florence3d:
    map: {sit down: sitting down, answer phone: talking on the phone, bow: other}
  utkinect:
    map: {sitDown: sitting down, walk: walking, pickUp: other}
synthetic:
  subjects: 2
  duration_s: 4.0
  activities: [falling down]
  map: {falling down: falling down}
""")
    out = tmp_path / "xd"
    code = cli.main(["cross-dataset", "--recipe", str(recipe), "--jobs", "1", "--quiet",
                     "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    report = json.loads((out / "results.json").read_text())
    rows = report["leave_dataset_out"]
    assert set(rows) == {"florence3d", "utkinect"}
    flo = rows["florence3d"]
    assert set(flo["cells"]) == {"sitting down", "talking on the phone", "other"}
    assert flo["cells"]["sitting down"]["sequences"] == 20
    assert flo["sequences"] == 215                        # every clip is scanned
    assert set(flo["false_alarms"]) == {"falling down"}
    # without UTKinect, walking is learnt from synthetic people: the sim-to-real figure
    assert rows["utkinect"]["training_frames"]["walking"] > 0
    assert rows["utkinect"]["cells"]["walking"]["sequences"] == 20
    text = (out / "report.md").read_text()
    assert "| florence3d |" in text and "| utkinect |" in text and "**" in text


def test_evaluate_cross_validation_with_the_papers_base_set(project_dir, tmp_path, capsys):
    out = tmp_path / "eval_paper"
    code = cli.main(["evaluate", "--dataset", "project", "--data-dir", str(project_dir),
                     "--base", "NBC,SVM,ANN", "--out", str(out), "--quiet", "--cache-dir",
                     "none", "--jobs", "1"])
    assert code == 0
    results = json.loads((out / "results.json").read_text())
    assert set(results["methods"]) == {"NBC", "SVM", "ANN", "AV", "DBMM"}   # sorted keys
    assert results["parameters"]["base"] == ["NBC", "SVM", "ANN"]
    assert results["parameters"]["smooth_span"] == 11          # thesis features: smoothed
    assert results["timing"]["worker_cpu_s"] > 0
    assert "| ANN |" in capsys.readouterr().out
    assert cli.main(["evaluate", "--dataset", "project", "--data-dir", str(project_dir),
                     "--base", "NBC,SVM,ANN", "--methods", "kNN", "--out", str(out),
                     "--quiet"]) == 1
    assert "kNN" in capsys.readouterr().err


def test_feature_sets_and_base_are_choices(capsys):
    from assisted_living.features import FEATURE_SETS
    with pytest.raises(SystemExit) as exc:
        cli.main(["evaluate", "--help"])
    assert exc.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "{" + ",".join(FEATURE_SETS) + "}" in out
    assert "default: 11 for the thesis's feature sets" in out and "NBC,SVM,ANN" in out
    with pytest.raises(SystemExit) as exc:
        cli.main(["train", "--dataset", "project", "--out", "x", "--feature-set", "nonsense"])
    assert exc.value.code == 2
    assert cli.main(["train", "--dataset", "project", "--out", "x", "--base", "NBC,RF"]) == 1
    assert "--base" in capsys.readouterr().err
