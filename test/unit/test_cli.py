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
    for name in ("evaluate", "train", "benchmark"):
        assert name in cli.SUBCOMMANDS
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
    assert "Hours scanned" in capsys.readouterr().out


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
    for prefix in ("1. batch features:", "2. streaming features + DBMM per frame: median",
                   "3. model load:", "4. training time:"):
        assert prefix in out
