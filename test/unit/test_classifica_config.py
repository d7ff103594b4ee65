import pathlib

import pytest
import yaml

from assisted_living.classifica_config import ClassificaConfig, node_decision
from assisted_living.decision import DecisionSettings
from assisted_living.params import check_number, config_from_params

REPO = pathlib.Path(__file__).resolve().parents[2]


def test_shipped_yaml_matches_the_defaults():
    values = yaml.safe_load((REPO / "config" / "classifica.yaml").read_text())
    assert config_from_params(ClassificaConfig, values) == ClassificaConfig()


def test_unknown_parameter_is_named():
    with pytest.raises(ValueError, match="window_seconds"):
        config_from_params(ClassificaConfig, {"window_seconds": 5.0})


@pytest.mark.parametrize("name,value", [("window_s", 0.0), ("window_s", float("nan")),
                                        ("max_gap_s", -1), ("risk_threshold", 1.5),
                                        ("window_s", True), ("base_classifiers", "NBC")])
def test_bad_values_are_refused_with_their_name(name, value):
    with pytest.raises(ValueError, match=name):
        ClassificaConfig(**{name: value})


def test_decision_overrides_keep_the_model_rule_by_default():
    model = DecisionSettings(window_s=3.0, risk_threshold=0.8, risk_min_s=0.3, max_gap_s=1.0,
                             rule="mean")
    assert ClassificaConfig().decision(model) == DecisionSettings(
        window_s=5.0, risk_threshold=0.8, risk_min_s=0.3, max_gap_s=0.5, rule="mean")
    cfg = ClassificaConfig(risk_threshold=0.6, risk_min_s=0.2)
    assert cfg.decision(model).risk_threshold == 0.6
    assert cfg.decision(model).risk_min_s == 0.2
    assert ClassificaConfig(risk_min_s=0.0).decision(model).risk_min_s == 0.0
    with pytest.raises(ValueError, match="risk_min_s"):
        ClassificaConfig(risk_min_s=float("nan"))


def test_offline_evaluation_reads_the_nodes_file(tmp_path):
    """node_decision is the node's own merge over config/classifica.yaml (or another file)."""
    model = DecisionSettings()
    assert node_decision(model) == ClassificaConfig.from_file().decision(model)
    assert node_decision(model).max_gap_s == 0.5 and node_decision(model).window_s == 5.0
    other = tmp_path / "classifica.yaml"
    other.write_text("window_s: 2.0\nmax_gap_s: 0.25\nrisk_threshold: 0.9\n")
    assert node_decision(model, other) == DecisionSettings(window_s=2.0, max_gap_s=0.25,
                                                           risk_threshold=0.9)
    other.write_text("max_gap: 0.25\n")
    with pytest.raises(ValueError, match="max_gap"):
        node_decision(model, other)


def test_check_number_bounds():
    check_number("x", 3, minimum=0, maximum=3)
    with pytest.raises(ValueError, match="> 0"):
        check_number("x", 0, minimum=0, strict=True)
    with pytest.raises(ValueError, match="an integer"):
        check_number("x", 1.5, integer=True)


def test_kinematic_check_parameters():
    assert ClassificaConfig().kinematic_overrides()["fall_drop_m"] == 0.5
    assert ClassificaConfig(kinematic_check=False).kinematic_overrides() is None
    with pytest.raises(ValueError, match="fall_drop"):
        ClassificaConfig(kinematic={"fall_drop": 0.5})          # a typo is named
    with pytest.raises(ValueError, match="kinematic/fall_drop_m"):
        ClassificaConfig(kinematic={"fall_drop_m": -0.5})
    with pytest.raises(ValueError, match="kinematic_check"):
        ClassificaConfig(kinematic_check="yes")
