import pathlib

import pytest
import yaml

from assisted_living.online import ClassificaConfig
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
    assert ClassificaConfig().decision_overrides() == {"window_s": 5.0, "max_gap_s": 0.5}
    cfg = ClassificaConfig(risk_threshold=0.6, risk_min_s=0.2)
    assert cfg.decision_overrides()["risk_threshold"] == 0.6
    assert cfg.decision_overrides()["risk_min_s"] == 0.2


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
