"""Scripted scenario streams: a YAML script -> one continuous labelled sequence.

A script (config/scenarios/*.yaml, format in docs/synthesis.md) names a subject, the
Kinect's pose, where the person starts in the room and a list of segments, each an
activity with a duration and options::

    name: evening_fall
    seed: 7
    subject: {seed: 100, index: 0}
    sensor: {x: 0.0, y: 0.0, height: 1.1, yaw_deg: 0.0, tilt_deg: -5.0}
    person: {x: 3.0, y: 0.4, yaw_deg: 180.0}
    segments:
      - {activity: walking, duration: 6, waypoints: [[2.5, -0.5], [3.2, 0.5]]}
      - {activity: falling down, duration: 8, direction: forward}

Segments follow each other without teleporting: each starts from the pose the previous
one ended in (cross-faded), and posture changes the script leaves out (standing up from a
seat, getting up from the floor, sitting down before a seated activity) are inserted with
their own labels. Every frame carries its ground-truth label; events such as
``fall_onset`` are kept in the sequence metadata.
"""
import inspect
import pathlib
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np
import yaml

from ..params import check_number
from ..sequence_io import Sequence
from . import movements as acts
from .calibration import NOISE_KINDS, sensor_model
from .generate import RATE_HZ, make_builder, motion_to_sequence
from .motion import SyntheticMotion
from .sensor import SensorModel, SensorPose
from .subjects import Subject, draw_subject

_TOP_KEYS = {"name", "description", "seed", "subject", "sensor", "person", "area", "noise",
             "joint_model", "segments", "speech"}
SPEECH_EVENT = "say:"       # event name prefix of a scripted phrase: ``say:<phrase>``


class ScenarioError(ValueError):
    """A scenario script that cannot be run; the message names the file and the place."""


@dataclass
class ScenarioResult:
    """The person's motion in the room, the Kinect pose, and what the Kinect reports."""

    name: str
    motion: SyntheticMotion
    sensor_pose: SensorPose
    sequence: Sequence
    subject: Subject


def _err(where: str, message: str):
    raise ScenarioError(f"{where}: {message}")


def load_script(path) -> Dict:
    path = pathlib.Path(path)
    try:
        with open(path, encoding="utf-8") as f:
            script = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as exc:
        raise ScenarioError(f"{path}: cannot read the scenario: {exc}") from None
    if not isinstance(script, dict):
        _err(str(path), "a scenario is a YAML mapping")
    script.setdefault("name", path.stem)
    validate(script, str(path))
    return script


def _number(where, value, low=None, high=None):
    """``value`` as a float if params.check_number accepts it, else a ScenarioError at ``where``."""
    try:
        check_number("value", value, low, high)
    except ValueError as exc:
        _err(where, str(exc).replace("~value ", "", 1))
    return float(value)


def validate(script: Dict, where: str = "scenario") -> None:
    """Check a script's structure and values; raises ScenarioError naming the problem."""
    unknown = set(script) - _TOP_KEYS
    if unknown:
        _err(where, f"unknown keys {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")
    segments = script.get("segments")
    if not isinstance(segments, list) or not segments:
        _err(where, "'segments' must be a non-empty list")
    noise = script.get("noise", "calibrated")
    if not isinstance(noise, dict) and noise not in NOISE_KINDS:
        _err(f"{where}: noise", f"must be one of {NOISE_KINDS} or a mapping of sensor parameters")
    if script.get("joint_model", "openni15") not in ("openni15", "kinect20"):
        _err(f"{where}: joint_model", "must be openni15 or kinect20")
    for key in ("subject", "sensor", "person", "area"):
        if key in script and not isinstance(script[key], dict):
            _err(f"{where}: {key}", "must be a mapping")
    for key, value in script.get("sensor", {}).items():
        if key not in ("x", "y", "height", "yaw_deg", "tilt_deg"):
            _err(f"{where}: sensor", f"unknown key {key!r}")
        _number(f"{where}: sensor.{key}", value)
    for key, value in script.get("person", {}).items():
        if key not in ("x", "y", "yaw_deg"):
            _err(f"{where}: person", f"unknown key {key!r}")
        _number(f"{where}: person.{key}", value)
    for key, value in script.get("area", {}).items():
        if key not in ("x", "y", "yaw_deg", "r_min", "r_max", "half_angle_deg"):
            _err(f"{where}: area", f"unknown key {key!r}")
        _number(f"{where}: area.{key}", value)
    for key, value in script.get("subject", {}).items():
        if key not in ("seed", "index", "height", "handedness"):
            _err(f"{where}: subject", f"unknown key {key!r}; allowed: seed, index, height, handedness")
        if key in ("seed", "index") and (isinstance(value, bool) or not isinstance(value, int)):
            _err(f"{where}: subject.{key}", f"must be an integer, not {value!r}")
    for i, seg in enumerate(segments):
        here = f"{where}: segments[{i}]"
        if not isinstance(seg, dict):
            _err(here, "each segment is a mapping with 'activity' and 'duration'")
        activity = seg.get("activity")
        if activity not in acts.GENERATORS:
            _err(here, f"unknown activity {activity!r}; known: {', '.join(acts.GENERATORS)}")
        if "duration" not in seg and activity not in acts.TRANSITION_ACTIVITIES:
            _err(here, "missing 'duration' (seconds)")
        if "duration" in seg:
            _number(f"{here}.duration", seg["duration"], 0.1, 3600.0)
        options = {k: v for k, v in seg.items() if k not in ("activity", "duration")}
        params = inspect.signature(acts.GENERATORS[activity]).parameters
        accepts_any = any(p.kind == p.VAR_KEYWORD for p in params.values())
        allowed = [p for p in params if p not in ("b", "duration") and not p.startswith("_")]
        bad = [k for k in options if k not in allowed] if not accepts_any else []
        if bad:
            _err(here, f"{activity!r} has no option {bad}; options: {allowed or 'none'}")
    speech = script.get("speech", [])
    if not isinstance(speech, list):
        _err(f"{where}: speech", "must be a list of {segment, text, after_s}")
    for i, line in enumerate(speech):
        here = f"{where}: speech[{i}]"
        if not isinstance(line, dict) or set(line) - {"segment", "text", "after_s"} \
                or not {"segment", "text"} <= set(line):
            _err(here, "needs segment (an index into segments) and text, and may give after_s")
        segment = line["segment"]
        if isinstance(segment, bool) or not isinstance(segment, int) \
                or not 0 <= segment < len(segments):
            _err(f"{here}.segment", f"must be an index into segments (0..{len(segments) - 1})")
        text = line["text"]
        if not isinstance(text, str) or not text.strip() \
                or not all(c.isalpha() or c in " '" for c in text):
            _err(f"{here}.text", f"must be words (letters, spaces, apostrophes), not {text!r}")
        _number(f"{here}.after_s", line.get("after_s", 0.0), 0.0, 3600.0)


def _subject(spec: Dict, where: str) -> Subject:
    seed = int(spec.get("seed", 0))
    index = int(spec.get("index", 0))
    subject = draw_subject(seed, index)
    overrides = {k: spec[k] for k in ("height", "handedness") if k in spec}
    if "height" in overrides:
        _number(f"{where}: subject.height", overrides["height"], 1.4, 2.1)
    if overrides.get("handedness", "right") not in ("left", "right"):
        _err(f"{where}: subject.handedness", "must be left or right")
    if overrides:
        from dataclasses import replace
        subject = replace(subject, **overrides)
    return subject


def run(script: Dict, seed: Optional[int] = None, where: str = "scenario",
        noise_model: SensorModel = None) -> ScenarioResult:
    """Run a validated script; ``seed`` overrides the script's."""
    validate(script, where)
    seed = int(script.get("seed", 0) if seed is None else seed)
    subject = _subject(script.get("subject", {}), where)
    joint_model = script.get("joint_model", "openni15")
    s = {"x": 0.0, "y": 0.0, "height": 1.1, "yaw_deg": 0.0, "tilt_deg": 0.0}
    s.update(script.get("sensor", {}))
    try:
        pose = SensorPose(float(s["x"]), float(s["y"]), float(s["height"]),
                          np.radians(float(s["yaw_deg"])), float(s["tilt_deg"]))
    except ValueError as exc:
        _err(f"{where}: sensor", str(exc))
    person = {"x": pose.x + 3.0 * np.cos(pose.yaw), "y": pose.y + 3.0 * np.sin(pose.yaw),
              "yaw_deg": np.degrees(pose.yaw) + 180.0}
    person.update(script.get("person", {}))
    a = {"x": pose.x, "y": pose.y, "yaw_deg": np.degrees(pose.yaw), "r_min": 1.8, "r_max": 4.0,
         "half_angle_deg": 21.0}
    a.update(script.get("area", {}))
    area = acts.WalkArea((float(a["x"]), float(a["y"]), ), np.radians(float(a["yaw_deg"])),
                         float(a["r_min"]), float(a["r_max"]), np.radians(float(a["half_angle_deg"])))
    noise = script.get("noise", "calibrated")
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(subject.index, 0)))
    sensor_rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(subject.index, 1)))
    calibration = "calibrated" if isinstance(noise, dict) else noise
    b = make_builder(subject, joint_model, rng, calibration,
                     (float(person["x"]), float(person["y"])), np.radians(float(person["yaw_deg"])),
                     area, RATE_HZ)
    speech = {}
    for line in script.get("speech", []):
        speech.setdefault(line["segment"], []).append(line)
    for i, seg in enumerate(script["segments"]):
        for line in speech.get(i, []):   # the person speaks, e.g. "follow me" (the home simulator)
            b.event(SPEECH_EVENT + " ".join(line["text"].split()),
                    b.frames(float(line.get("after_s", 0.0))) if line.get("after_s") else 0)
        options = {k: v for k, v in seg.items() if k not in ("activity", "duration")}
        if "waypoints" in options:
            try:
                options["waypoints"] = [np.asarray(w, dtype=float).reshape(2) for w in options["waypoints"]]
            except (TypeError, ValueError):
                _err(f"{where}: segments[{i}].waypoints", "must be a list of [x, y] points")
        try:
            acts.generate(b, seg["activity"], seg.get("duration"), **options)
        except (ValueError, TypeError) as exc:
            _err(f"{where}: segments[{i}] ({seg['activity']})", str(exc))
    name = str(script.get("name", "scenario"))
    motion = b.finish({"activity": "scenario", "scenario": name})
    if noise_model is None:
        noise_model = (SensorModel.from_dict({**sensor_model("calibrated", None, joint_model).as_dict(),
                                              **noise})
                       if isinstance(noise, dict) else sensor_model(noise, None, joint_model))
    seq = motion_to_sequence(motion, pose, noise_model, sensor_rng, subject,
                             activity=_main_label(motion.labels),
                             extra={"scenario": name, "synthesis_seed": str(seed),
                                    "noise": noise if isinstance(noise, str) else "custom"})
    return ScenarioResult(name, motion, pose, seq, subject)


def run_file(path, seed: Optional[int] = None) -> ScenarioResult:
    return run(load_script(path), seed, where=str(path))


def _main_label(labels) -> str:
    """The sequence's main label: a risk activity if one occurs, else the commonest label."""
    from ..activities import RISK_ACTIVITIES
    present = list(dict.fromkeys(labels))
    for risk in RISK_ACTIVITIES:
        if risk in present:
            return risk
    values, counts = np.unique(np.asarray(labels, dtype=str), return_counts=True)
    return str(values[np.argmax(counts)])


def segment_table(seq: Sequence) -> List[Dict]:
    """Runs of equal labels: [{label, start_s, end_s}] (for reports and tests)."""
    out = []
    labels = list(seq.labels)
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            out.append({"label": labels[start], "start_s": float(seq.times[start]),
                        "end_s": float(seq.times[i - 1])})
            start = i
    return out


__all__ = ["ScenarioError", "ScenarioResult", "load_script", "validate", "run", "run_file",
           "segment_table"]
