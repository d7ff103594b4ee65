"""Synthetic sequences and datasets: subject x activity x take -> ``Sequence``.

Every random choice comes from ``SeedSequence(seed, spawn_key=(subject index, activity
code, take, stream))``: the motion (stream 0) and the sensor errors (stream 1) have
independent streams, so the same command gives the same bytes and changing the noise
model does not change the motion.
"""
import zlib
from dataclasses import dataclass
from typing import Dict, Iterable, Iterator, List, Sequence as SequenceType, Tuple

import numpy as np

from .. import activities as thesis
from ..sequence_io import Sequence
from . import movements as acts
from .calibration import sensor_model, sway_params, tracker_profile
from .motion import MotionBuilder, SyntheticMotion
from .sensor import SensorModel, SensorPose, observe, person_in_view
from .subjects import Subject

RATE_HZ = 30.0
SOURCE = "assisted_living synthesiser v1"
DEFAULT_DURATION = 10.0


@dataclass(frozen=True)
class ViewSampler:
    """Distributions of the sensor placement and of where the person is (uniform ranges).

    The Kinect sits on the robot at ``sensor_height`` m, tilted by ``tilt_deg``; the person
    starts ``distance`` m away at ``bearing_deg`` inside the field of view, facing any way
    (``facing="any"``: uniform; or "front", "back", "side" +- 20 degrees).
    """

    distance: Tuple[float, float] = (2.2, 4.2)
    bearing_deg: Tuple[float, float] = (-18.0, 18.0)
    sensor_height: Tuple[float, float] = (0.9, 1.3)
    tilt_deg: Tuple[float, float] = (-10.0, 4.0)
    facing: str = "any"

    def __post_init__(self):
        if not 0.5 <= self.distance[0] <= self.distance[1] <= 6.0:
            raise ValueError("distance range must lie within 0.5-6 m")
        if self.facing not in ("any", "front", "back", "side"):
            raise ValueError("facing must be any, front, back or side")

    def sample(self, rng: np.random.Generator):
        pose = SensorPose(0.0, 0.0, float(rng.uniform(*self.sensor_height)), 0.0,
                          float(rng.uniform(*self.tilt_deg)))
        distance = float(rng.uniform(*self.distance))
        bearing = float(rng.uniform(*self.bearing_deg))
        x, y = person_in_view(pose, distance, bearing)
        towards_sensor = np.arctan2(-y, -x)
        offset = {"any": rng.uniform(-np.pi, np.pi),
                  "front": np.radians(rng.uniform(-20, 20)),
                  "back": np.pi + np.radians(rng.uniform(-20, 20)),
                  "side": rng.choice([-1, 1]) * np.pi / 2 + np.radians(rng.uniform(-20, 20))}
        yaw = float(towards_sensor + offset[self.facing])
        area = acts.WalkArea(apex=(pose.x, pose.y), yaw=pose.yaw,
                             r_min=max(1.6, self.distance[0]), r_max=min(4.2, self.distance[1] + 0.3),
                             half_angle=np.radians(21))
        view = {"distance_m": f"{distance:.3f}", "bearing_deg": f"{bearing:.2f}",
                "view_deg": f"{np.degrees(np.angle(np.exp(1j * (yaw - towards_sensor)))):.1f}"}
        return pose, (x, y), yaw, area, view


def activity_code(activity: str) -> int:
    return zlib.crc32(activity.encode("utf-8")) & 0x7FFFFFFF


def streams(seed: int, subject: Subject, activity: str, take: int):
    """(motion rng, sensor rng) for one synthetic sequence."""
    keys = (subject.index, activity_code(activity), int(take))
    return (np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=keys + (0,))),
            np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=keys + (1,))))


def make_builder(subject: Subject, joint_model: str, rng: np.random.Generator,
                 calibration: str = "calibrated", start_xy=(0.0, 0.0), start_yaw: float = 0.0,
                 area: acts.WalkArea = None, rate_hz: float = RATE_HZ) -> MotionBuilder:
    """A motion builder for ``subject`` with the body the tracker of ``joint_model`` sees."""
    kind = "prior" if calibration == "none" else calibration
    body = subject.body(tracker_profile(joint_model, kind))
    b = MotionBuilder(subject, body, joint_model, rng, rate_hz=rate_hz, start_xy=start_xy,
                      start_yaw=start_yaw, sway=sway_params(kind))
    b.area = area
    b.pose = acts.base_stance(b, start_yaw)
    return b


# Dataset variants: the posture a seated-or-standing activity starts in, and lead-ins.
SEATED_P = {thesis.WORKING_ON_COMPUTER: 0.75, thesis.TALKING_ON_THE_PHONE: 0.35}
# Walking speed factor of a dataset walk (1 = Winter's young-adult norm, ~1.2 m/s at 1.70 m):
# the people this robot watches over walk slower at home; comfortable gait speed is
# 0.6-1.0 m/s in older adults and below 0.6 m/s in frail ones (Studenski et al., JAMA 2011;
# Bohannon and Andrews 2011), so walks span ~0.5-1.3 m/s.
WALK_SPEED_FACTOR = (0.4, 1.1)


def synthesize_motion(subject: Subject, activity: str, seed: int, duration: float = DEFAULT_DURATION,
                      joint_model: str = "openni15", view: ViewSampler = None, take: int = 0,
                      calibration: str = "calibrated", options: Dict = None):
    """One activity of one subject in the room; returns (motion, sensor pose, view metadata).

    Falls start after a short lead-in (0.5-2 s standing or walking, labelled as such), so
    every fall file has a real onset; seated variants of working on the computer and
    talking on the phone start seated; a walk draws its speed (``WALK_SPEED_FACTOR``).
    """
    if activity not in acts.GENERATORS:
        raise ValueError(f"unknown activity {activity!r}")
    rng, _ = streams(seed, subject, activity, take)
    view = view or ViewSampler()
    pose, xy, yaw, area, view_meta = view.sample(rng)
    b = make_builder(subject, joint_model, rng, calibration, xy, yaw, area)
    options = dict(options or {})
    if activity == thesis.FALLING_DOWN:
        lead = float(rng.uniform(0.5, 2.0))
        if rng.random() < 0.4:
            acts.generate(b, thesis.WALKING, lead)
        else:
            acts.generate(b, thesis.STANDING_STILL, lead)
    elif activity == thesis.WALKING and "speed" not in options:
        options["speed"] = float(rng.uniform(*WALK_SPEED_FACTOR))
    elif activity in SEATED_P:
        if "posture" not in options:
            options["posture"] = "seated" if rng.random() < SEATED_P[activity] else "standing"
        if options["posture"] == "seated":
            acts.start_seated(b)
    acts.generate(b, activity, duration, **options)
    motion = b.finish({"activity": activity, **view_meta,
                       **{f"option_{k}": str(v) for k, v in options.items()}})
    return motion, pose, view_meta


def motion_to_sequence(motion: SyntheticMotion, pose: SensorPose, model: SensorModel,
                       rng: np.random.Generator, subject: Subject = None, activity: str = None,
                       extra: Dict[str, str] = None) -> Sequence:
    """What the robot's Kinect reports of ``motion``: a ``Sequence`` in the sensor frame.

    ``pose``: one :class:`SensorPose` or one per frame (a moving robot; the metadata then
    describe the first).
    """
    obs = observe(motion.joints(), motion.times, motion.joint_model, pose, model, rng,
                  motion.boxes, motion.rate_hz)
    first = pose if isinstance(pose, SensorPose) else list(pose)[0]
    meta = {"sensor_height_m": f"{first.height:.3f}", "sensor_tilt_deg": f"{first.tilt_deg:.2f}",
            "sensor_x_m": f"{first.x:.3f}", "sensor_y_m": f"{first.y:.3f}",
            "sensor_yaw_deg": f"{np.degrees(first.yaw):.2f}",
            "sensor_moving": "no" if isinstance(pose, SensorPose) else "yes"}
    if motion.events:
        meta["events"] = ";".join(f"{name}@{t:.3f}" for t, name in motion.events)
    if subject is not None:
        meta.update(subject.metadata())
    meta.update({k: v for k, v in motion.meta.items() if k != "activity"})
    meta.update(extra or {})
    labels = motion.labels[obs.keep]
    # Micrometres and microseconds: far below the Kinect's resolution, and it makes the
    # written bytes independent of the last-bit rounding differences that numpy's kernels
    # may show from one run (memory layout) to the next.
    positions = np.round(obs.positions, 6)
    times = np.round(obs.times, 6)
    return Sequence.from_sensor_positions(
        positions, valid=obs.valid, times=times, labels=list(labels),
        subject=subject.subject_id if subject is not None else motion.meta.get("subject", "synthetic"),
        activity=activity or motion.meta.get("activity", str(labels[0])),
        joint_model=motion.joint_model, frame_id="openni_depth_frame", rate_hz=motion.rate_hz,
        source=SOURCE, extra=meta)


def synthesize_sequence(subject: Subject, activity: str, seed: int, duration: float = DEFAULT_DURATION,
                        joint_model: str = "openni15", view: ViewSampler = None, take: int = 0,
                        noise: str = "calibrated", options: Dict = None,
                        model: SensorModel = None) -> Sequence:
    """One synthetic sequence as the tracker reports it (``noise``: calibrated/prior/none)."""
    motion, pose, _ = synthesize_motion(subject, activity, seed, duration, joint_model, view,
                                        take, "prior" if noise == "none" else noise, options)
    _, sensor_rng = streams(seed, subject, activity, take)
    model = model or sensor_model(noise, joint_model=joint_model)
    return motion_to_sequence(motion, pose, model, sensor_rng, subject, activity,
                              {"synthesis_seed": str(seed), "take": str(take), "noise": noise})


def activity_slug(activity: str) -> str:
    return activity.replace(" ", "_")


def dataset(subjects: SequenceType[Subject], activities: Iterable[str], seed: int,
            takes: int = 1, duration: float = DEFAULT_DURATION, joint_model: str = "openni15",
            view: ViewSampler = None, noise: str = "calibrated") -> Iterator[Tuple[str, Sequence]]:
    """(relative file name, sequence) for every subject x activity x take."""
    activities = list(activities)
    for subject in subjects:
        for activity in activities:
            for take in range(takes):
                seq = synthesize_sequence(subject, activity, seed, duration, joint_model, view,
                                          take, noise)
                yield f"{subject.subject_id}/{activity_slug(activity)}_{take:02d}.alseq", seq


def resolve_activities(spec: str) -> List[str]:
    """``all`` | ``thesis`` | ``confounders`` | a comma-separated list of class names."""
    groups = {"all": list(thesis.THESIS_ACTIVITIES) + list(acts.CONFOUNDER_ACTIVITIES),
              "thesis": list(thesis.THESIS_ACTIVITIES),
              "confounders": list(acts.CONFOUNDER_ACTIVITIES)}
    if spec in groups:
        return groups[spec]
    names = [a.strip().replace("_", " ") for a in spec.split(",") if a.strip()]
    unknown = [a for a in names if a not in acts.GENERATORS]
    if unknown or not names:
        raise ValueError(f"unknown activities {unknown or spec!r}; known: "
                         f"{', '.join(acts.GENERATORS)} (or all, thesis, confounders)")
    return names


__all__ = ["ViewSampler", "synthesize_motion", "synthesize_sequence", "motion_to_sequence",
           "dataset", "make_builder", "streams", "resolve_activities", "activity_slug",
           "RATE_HZ", "SOURCE", "DEFAULT_DURATION"]
