"""The classifica node's parameters (config/classifica.yaml), without ROS.

:meth:`ClassificaConfig.decision` is where the node's parameters override a model's
decision rule; the node calls it, and so does the offline streaming evaluation
(:func:`node_decision`, with the same file), so both run the same rule.
"""
import inspect
import math
import pathlib
from dataclasses import dataclass, field
from typing import Dict, List, Optional

from .decision import DecisionSettings
from .params import config_from_params, reject_unknown
from .risk_check import KinematicRiskCheck
from .skeleton import OPENNI15

CONFIG_FILE = pathlib.Path(__file__).resolve().parents[2] / "config" / "classifica.yaml"
"""The node's parameter file, loaded by launch/core.launch."""


def kinematic_defaults() -> Dict[str, float]:
    """KinematicRiskCheck's thresholds and their defaults (config/classifica.yaml mirrors them)."""
    return {name: p.default for name, p in inspect.signature(KinematicRiskCheck).parameters.items()
            if name not in ("joint_model", "risk_classes")}


@dataclass
class ClassificaConfig:
    """``model_dir`` empty means the package's ``models/default``; ``base_classifiers``
    empty means all of the model's; ``window_s`` and ``max_gap_s`` replace the model's;
    ``risk_threshold`` 0 and ``risk_min_s`` < 0 keep the model's (:meth:`decision`).
    ``kinematic_check`` false decides risk classes on the posterior alone; ``kinematic``
    holds the KinematicRiskCheck thresholds; the check runs in ``fixed_frame`` (tf from
    the skeleton's frame; "" or no transform: the sensor frame), so the robot's own
    motion is not taken for the person's."""

    model_dir: str = ""
    base_classifiers: List[str] = field(default_factory=list)
    window_s: float = DecisionSettings.window_s
    max_gap_s: float = 0.5
    risk_threshold: float = 0.0
    risk_min_s: float = -1.0
    publish_posterior: bool = True
    kinematic_check: bool = True
    kinematic: Dict[str, float] = field(default_factory=kinematic_defaults)
    fixed_frame: str = "odom"

    def __post_init__(self):
        self.decision(DecisionSettings())  # the decision parameters, checked where they are used
        if not isinstance(self.base_classifiers, list) or \
                not all(isinstance(b, str) for b in self.base_classifiers):
            raise ValueError(f"~base_classifiers must be a list of names, "
                             f"not {self.base_classifiers!r}")
        if not isinstance(self.publish_posterior, bool):
            raise ValueError("~publish_posterior must be true or false")
        if not isinstance(self.fixed_frame, str):
            raise ValueError(f"~fixed_frame must be a frame name or \"\", not {self.fixed_frame!r}")
        if not isinstance(self.kinematic_check, bool):
            raise ValueError("~kinematic_check must be true or false")
        if not isinstance(self.kinematic, dict):
            raise ValueError(f"~kinematic must be a dictionary, not {self.kinematic!r}")
        reject_unknown(self.kinematic, kinematic_defaults(), "~kinematic parameter(s)")
        try:
            KinematicRiskCheck(OPENNI15, **self.kinematic)
        except ValueError as exc:
            raise ValueError(f"~kinematic/{exc}") from None

    @classmethod
    def from_file(cls, path=CONFIG_FILE) -> "ClassificaConfig":
        """The parameters of a YAML file such as config/classifica.yaml (unknown keys are an error)."""
        import yaml
        return config_from_params(cls, yaml.safe_load(pathlib.Path(path).read_text(encoding="utf-8")) or {})

    def kinematic_overrides(self) -> Optional[Dict[str, float]]:
        """StreamingRecognizer's ``kinematic_check`` argument (None: posterior alone)."""
        return dict(self.kinematic) if self.kinematic_check else None

    def decision(self, model_settings: DecisionSettings) -> DecisionSettings:
        """The decision rule the node runs with a model whose own is ``model_settings``:
        this config's ``window_s`` and ``max_gap_s``, its ``risk_threshold`` unless 0 and
        its ``risk_min_s`` unless negative, the model's for the rest. Bad values raise
        ValueError naming the parameter (DecisionSettings validates them)."""
        overrides = {"window_s": self.window_s, "max_gap_s": self.max_gap_s}
        if self.risk_threshold != 0:
            overrides["risk_threshold"] = self.risk_threshold
        if not (_is_number(self.risk_min_s) and math.isfinite(self.risk_min_s) and self.risk_min_s < 0):
            overrides["risk_min_s"] = self.risk_min_s
        return model_settings.replace(**overrides)


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def node_decision(model_settings: DecisionSettings, path=CONFIG_FILE) -> DecisionSettings:
    """The decision rule classifica runs with a model whose own is ``model_settings``,
    its parameters read from ``path`` (default config/classifica.yaml, as the launch
    files load them): what the offline streaming evaluation uses."""
    return ClassificaConfig.from_file(path).decision(model_settings)
