"""The classifica node's parameters (config/classifica.yaml), without ROS."""
from dataclasses import dataclass, field
from typing import List

from .params import check_number


@dataclass
class ClassificaConfig:
    """``model_dir`` empty means the package's ``models/default``; ``base_classifiers``
    empty means all of the model's; ``risk_threshold`` 0 and ``risk_min_s`` < 0 keep the
    model's early-decision rule."""

    model_dir: str = ""
    base_classifiers: List[str] = field(default_factory=list)
    window_s: float = 5.0
    max_gap_s: float = 0.5
    risk_threshold: float = 0.0
    risk_min_s: float = -1.0
    publish_posterior: bool = True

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

    def decision_overrides(self) -> dict:
        """Keyword overrides of the model's decision rule (WindowDecider parameters)."""
        overrides = {"window_s": float(self.window_s), "max_gap_s": float(self.max_gap_s)}
        if self.risk_threshold > 0:
            overrides["risk_threshold"] = float(self.risk_threshold)
        if self.risk_min_s >= 0:
            overrides["risk_min_s"] = float(self.risk_min_s)
        return overrides
