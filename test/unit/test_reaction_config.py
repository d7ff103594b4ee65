"""The reaction node's parameters: config/reaction.yaml's defaults, overrides and errors."""
import re

import pytest

from assisted_living.reaction import ReactionNodeConfig

from conftest import REPO

DEFAULTS = REPO / "config" / "reaction.yaml"


def _config(**params):
    return ReactionNodeConfig.from_params(params, DEFAULTS)


def test_the_shipped_defaults():
    cfg = _config()
    assert cfg == ReactionNodeConfig(
        reactions_file="", journal_path="", notifier_command=(), notifier_timeout=10.0,
        notify_on_repeat=True, alert_repeat_period=60.0, say_mode="service",
        say_service_wait=0.5, service_wait=1.0, retry_period=2.0,
        recognizer_service_type="std_srvs/Trigger", max_activity_age=3.0, tick_rate=10.0,
        state_publish_rate=1.0)


def test_private_parameters_override_the_defaults():
    cfg = _config(alert_repeat_period=1.0, notifier_command=["/bin/notify", "x"], say_mode="topic")
    assert cfg.alert_repeat_period == 1.0 and cfg.say_mode == "topic"
    assert cfg.notifier_command == ("/bin/notify", "x") and cfg.notifier().command == ["/bin/notify", "x"]
    assert cfg.service_wait == 1.0


def test_paths_default_to_the_package_table_and_ros_home():
    cfg = _config()
    assert cfg.table_file("/pkg") == "/pkg/config/reactions.yaml"
    assert cfg.journal_file("/home/r/.ros") == "/home/r/.ros/assisted_living/incidents.jsonl"
    cfg = _config(reactions_file="/etc/t.yaml", journal_path="/var/j.jsonl")
    assert cfg.table_file("/pkg") == "/etc/t.yaml" and cfg.journal_file("/x") == "/var/j.jsonl"


def test_an_unknown_parameter_is_named_on_one_line():
    with pytest.raises(ValueError) as info:
        _config(alert_repeat_periode=5.0)
    assert "alert_repeat_periode" in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("params, message", [
    (dict(say_mode="shout"), "~say_mode must be service or topic"),
    (dict(alert_repeat_period=0), "~alert_repeat_period must be > 0 s"),
    (dict(retry_period=-1.0), "~retry_period must be > 0 s"),
    (dict(service_wait=True), "~service_wait must be > 0 s"),
    (dict(max_activity_age=float("nan")), "~max_activity_age must be > 0 s"),
    (dict(tick_rate="fast"), "~tick_rate must be > 0 Hz"),
    (dict(state_publish_rate=0.0), "~state_publish_rate must be > 0 Hz"),
    (dict(notifier_timeout=0), "~notifier_timeout must be > 0 s"),
    (dict(notify_on_repeat="yes"), "~notify_on_repeat must be true or false"),
    (dict(journal_path=None), "~journal_path must be a path"),
    (dict(reactions_file=3), "~reactions_file must be a path"),
    (dict(notifier_command="/bin/notify"), "~notifier_command must be a list of strings"),
    (dict(notifier_command=["/bin/notify", ""]), "~notifier_command/~notifier_timeout"),
    (dict(recognizer_service_type="Trigger"), "~recognizer_service_type must be a service type"),
])
def test_bad_values_name_the_parameter(params, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        _config(**params)


def test_the_defaults_file_must_state_every_parameter_and_nothing_else(tmp_path):
    text = DEFAULTS.read_text()
    lacking = tmp_path / "lacking.yaml"
    lacking.write_text("\n".join(line for line in text.splitlines()
                                 if not line.startswith("tick_rate:")))
    with pytest.raises(ValueError, match=r"no default for \['tick_rate'\]"):
        ReactionNodeConfig.from_params({}, lacking)
    extra = tmp_path / "extra.yaml"
    extra.write_text(text + "\ntick_rat: 5.0\n")
    with pytest.raises(ValueError, match="tick_rat"):
        ReactionNodeConfig.from_params({}, extra)
    with pytest.raises(ValueError, match="cannot read"):
        ReactionNodeConfig.from_params({}, tmp_path / "missing.yaml")
