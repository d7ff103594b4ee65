"""The classifica node's parameters (config/classifica.yaml), without ROS."""
import inspect
from dataclasses import dataclass, field
from typing import Dict, List, Optional

from .params import check_number, reject_unknown
from .risk_check import KinematicRiskCheck
from .skeleton import OPENNI15


def kinematic_defaults() -> Dict[str, float]:
    """KinematicRiskCheck's thresholds and their defaults (config/classifica.yaml mirrors them)."""
    return {name: p.default for name, p in inspect.signature(KinematicRiskCheck).parameters.items()
            if name not in ("joint_model", "risk_classes")}


@dataclass
class ClassificaConfig:
    """``model_dir`` empty means the package's ``models/default``; ``base_classifiers``
    empty means all of the model's; ``risk_threshold`` 0 and ``risk_min_s`` < 0 keep the
    model's early-decision rule. ``kinematic_check`` false decides risk classes on the
    posterior alone; ``kinematic`` holds the KinematicRiskCheck thresholds; the check runs
    in ``fixed_frame`` (tf from the skeleton's frame; "" or no transform: the sensor frame),
    so the robot's own motion is not taken for the person's."""

    model_dir: str = ""
    base_classifiers: List[str] = field(default_factory=list)
    window_s: float = 5.0
    max_gap_s: float = 0.5
    risk_threshold: float = 0.0
    risk_min_s: float = -1.0
    publish_posterior: bool = True
    kinematic_check: bool = True
    kinematic: Dict[str, float] = field(default_factory=kinematic_defaults)
    fixed_frame: str = "odom"

    def __post_init__(self):
        check_number("window_s", self.window_s, minimum=0, strict=True)
        check_number("max_gap_s", self.max_gap_s, minimum=0, strict=True)
        check_number("risk_threshold", self.risk_threshold, minimum=0, maximum=1)
        check_number("risk_min_s", self.risk_min_s)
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

    def kinematic_overrides(self) -> Optional[Dict[str, float]]:
        """StreamingRecognizer's ``kinematic_check`` argument (None: posterior alone)."""
        return dict(self.kinematic) if self.kinematic_check else None

    def decision_overrides(self) -> dict:
        """Keyword overrides of the model's decision rule (WindowDecider parameters)."""
        overrides = {"window_s": float(self.window_s), "max_gap_s": float(self.max_gap_s)}
        if self.risk_threshold > 0:
            overrides["risk_threshold"] = float(self.risk_threshold)
        if self.risk_min_s >= 0:
            overrides["risk_min_s"] = float(self.risk_min_s)
        return overrides
