"""Where the synthesiser's sensor, sway and tracker-profile parameters come from.

``calibration.json`` (next to this file) holds the values *fitted to real data* by
``assisted-living realism --calibrate`` (docs/synthesis.md, "Calibration"): summary
statistics only, no frames of any dataset. Without it, or with ``kind="prior"``, the
literature priors are used: the sensor defaults of :class:`~.sensor.SensorModel`
(Khoshelham and Oude Elberink 2012), :class:`~.poses.SwayParams` and Winter's proportions.
"""
import json
import os
import pathlib
from typing import Dict, Optional

from .body import LENGTH_KEYS, WINTER_PROFILE
from .poses import SwayParams
from .sensor import SensorModel

CALIBRATION_FILE = pathlib.Path(__file__).with_name("calibration.json")
NOISE_KINDS = ("calibrated", "prior", "none")

# Tracking artefacts the public datasets cannot show (their files were cut around good
# tracking), so they are modelling choices, not fits: rare invalid joints and dropouts.
ARTEFACTS = {"invalid_rate_hz": 0.02, "invalid_mean_s": 0.2, "dropout_per_min": 0.3,
             "dropout_s": (0.3, 1.5)}


def load_calibration(path=None) -> Optional[Dict]:
    path = pathlib.Path(path) if path else CALIBRATION_FILE
    if not path.is_file():
        return None
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    if data.get("version") != 1:
        raise ValueError(f"{path}: unsupported calibration version {data.get('version')!r}")
    return data


def sensor_model(kind: str = "calibrated", calibration: Dict = None,
                 joint_model: str = "openni15") -> SensorModel:
    """The tracker error model: ``calibrated`` (fitted), ``prior`` (literature) or ``none``.

    The noise is fitted to NiTE (openni15); the Kinect SDK's (kinect20) is the same model
    scaled by ``noise_scale[joint_model]`` of the calibration.
    """
    if kind not in NOISE_KINDS:
        raise ValueError(f"noise must be one of {NOISE_KINDS}, not {kind!r}")
    if kind == "none":
        return SensorModel.noiseless()
    values = dict(ARTEFACTS)
    scale = 1.0
    if kind == "calibrated":
        calibration = calibration if calibration is not None else load_calibration()
        if calibration:
            values.update(calibration.get("sensor", {}))
            scale = float(calibration.get("noise_scale", {}).get(joint_model, 1.0))
    return SensorModel.from_dict(values).scaled(scale)


def sway_params(kind: str = "calibrated", calibration: Dict = None) -> SwayParams:
    if kind == "calibrated":
        calibration = calibration if calibration is not None else load_calibration()
        if calibration and "sway" in calibration:
            return SwayParams.from_dict(calibration["sway"])
    return SwayParams()


def tracker_profile(joint_model: str, kind: str = "calibrated",
                    calibration: Dict = None) -> Dict[str, float]:
    """Segment lengths as fractions of the stature for ``joint_model``'s tracker."""
    profile = dict(WINTER_PROFILE)
    if kind == "calibrated":
        calibration = calibration if calibration is not None else load_calibration()
        if calibration:
            profile.update({k: float(v) for k, v in
                            calibration.get("profiles", {}).get(joint_model, {}).items()
                            if k in LENGTH_KEYS})
    return profile


def save_calibration(values: Dict, path=None) -> None:
    from ..sequence_io import atomic_write_text
    values = dict(values)
    values["version"] = 1
    path = path or CALIBRATION_FILE
    atomic_write_text(path, json.dumps(values, indent=2, sort_keys=True) + "\n")
    os.chmod(path, 0o644)   # a package data file, readable by everyone
