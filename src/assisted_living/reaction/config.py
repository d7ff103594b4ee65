"""The reaction node's parameters, validated (docs/reaction.md).

config/reaction.yaml is the single source of their defaults: ``from_params`` starts from that
file and lets the node's private parameters override it, so the node started without the
file loaded (rosrun, a bad-parameter check) has the same values as under the launch files.
"""
import os
import re
from dataclasses import dataclass, fields
from typing import Mapping, Tuple

import yaml

from ..params import check_number, config_from_params, reject_unknown
from .notifier import Notifier

SAY_MODES = ("service", "topic")


@dataclass(frozen=True)
class ReactionNodeConfig:
    """``nodes/reaction``'s private parameters; the meaning of each is in config/reaction.yaml."""

    reactions_file: str           # "" = the package's config/reactions.yaml
    journal_path: str             # "" = $ROS_HOME/assisted_living/incidents.jsonl
    notifier_command: Tuple[str, ...]  # argv of the caregiver notifier; () = log only
    notifier_timeout: float       # s
    notify_on_repeat: bool
    alert_repeat_period: float    # s
    say_mode: str                 # service or topic
    say_service_wait: float       # s
    service_wait: float           # s
    retry_period: float           # s
    recognizer_service_type: str  # e.g. std_srvs/Trigger
    max_activity_age: float       # s
    tick_rate: float              # Hz
    state_publish_rate: float     # Hz

    @classmethod
    def from_params(cls, params: Mapping, defaults_file) -> "ReactionNodeConfig":
        """``defaults_file`` (config/reaction.yaml) overridden by ``params`` (the ``~`` dict);
        an unknown, missing or bad value raises ValueError naming it."""
        path = os.fspath(defaults_file)
        try:
            with open(path, encoding="utf-8") as stream:
                defaults = yaml.safe_load(stream) or {}
        except (OSError, yaml.YAMLError) as e:
            raise ValueError(f"{path}: cannot read the reaction node's defaults: {e}") from e
        if not isinstance(defaults, dict):
            raise ValueError(f"{path}: must be a mapping of parameters")
        known = [field.name for field in fields(cls)]
        reject_unknown(defaults, known, f"parameter(s) in {path}")
        missing = [name for name in known if name not in defaults]
        if missing:
            raise ValueError(f"{path}: no default for {missing}")
        return config_from_params(cls, {**defaults, **dict(params)})

    def __post_init__(self):
        for name in ("reactions_file", "journal_path"):
            _require(self, name, isinstance(getattr(self, name), str), 'a path or ""')
        _require(self, "notifier_command", isinstance(self.notifier_command, (list, tuple)),
                 "a list of strings (argv)")
        object.__setattr__(self, "notifier_command", tuple(self.notifier_command))
        _require(self, "notify_on_repeat", isinstance(self.notify_on_repeat, bool), "true or false")
        _require(self, "say_mode", self.say_mode in SAY_MODES, " or ".join(SAY_MODES))
        _require(self, "recognizer_service_type", isinstance(self.recognizer_service_type, str)
                 and re.fullmatch(r"\w+/\w+", self.recognizer_service_type) is not None,
                 "a service type such as std_srvs/Trigger or std_srvs/Empty")
        for name in ("notifier_timeout", "alert_repeat_period", "say_service_wait", "service_wait",
                     "retry_period", "max_activity_age"):
            _positive(name, "s", getattr(self, name))
        for name in ("tick_rate", "state_publish_rate"):
            _positive(name, "Hz", getattr(self, name))
        try:
            self.notifier()
        except ValueError as e:
            raise ValueError(f"~notifier_command/~notifier_timeout: {e}") from None

    def notifier(self) -> Notifier:
        return Notifier(self.notifier_command, self.notifier_timeout)

    def table_file(self, package_dir: str) -> str:
        """The reaction table to load; ``package_dir`` is the assisted_living package's."""
        return self.reactions_file or os.path.join(package_dir, "config", "reactions.yaml")

    def journal_file(self, ros_home: str) -> str:
        return self.journal_path or os.path.join(ros_home, "assisted_living", "incidents.jsonl")


def _require(config, name, ok, what):
    if not ok:
        raise ValueError(f"~{name} must be {what}, got {getattr(config, name)!r}")


def _positive(name, unit, value):
    try:
        check_number(name, value, minimum=0, strict=True)
    except ValueError:
        raise ValueError(f"~{name} must be > 0 {unit}, got {value!r}") from None
