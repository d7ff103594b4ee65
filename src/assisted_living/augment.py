"""Augmentation of recorded skeleton sequences: the same motion as another sensor set-up,
another person's size or another tracker's side convention would show it.

Real datasets are few and each was taken in one room with one sensor placement. The
features carry some of that setting: per-axis velocities are in the sensor's axes (a
person walking towards the sensor and one walking across it move along different axes),
distances scale with body size, and trackers disagree about left and right
(../shared/notes/ros1-on-debian.md). Each augmented copy draws, per sequence:

* a heading: the skeleton turned about the vertical through its mean torso position (the
  person faces, and moves, another way in the room);
* a sensor tilt: the whole scene pitched about the sensor's y axis (a Kinect on a robot
  looks slightly up or down);
* a body scale: the joints' offsets from the torso scaled (a smaller or larger person at
  the same place);
* a mirror, with probability 1/2: left and right swapped and y negated (a left-handed
  person, or a tracker with the other side convention).

Frame labels, times and validity are unchanged. Everything is drawn from the generator
passed in, so a seeded recipe gives the same copies every run.
"""
from dataclasses import dataclass
from typing import List, Sequence as SequenceType

import numpy as np

from .sequence_io import Sequence


@dataclass(frozen=True)
class Augmentation:
    """How many augmented copies of each real sequence, and the ranges they are drawn from
    (uniform): ``heading_deg`` +-, ``tilt_deg`` +-, ``scale`` (min, max), ``mirror``."""

    copies: int = 0
    heading_deg: float = 60.0
    tilt_deg: float = 10.0
    scale: tuple = (0.9, 1.1)
    mirror: bool = True


def _rot_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rot_y(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def transform_sequence(seq: Sequence, heading: float, tilt: float, scale: float,
                       mirror: bool) -> Sequence:
    """``seq`` turned by ``heading`` (rad) about its vertical torso axis, scaled by
    ``scale`` about the torso, mirrored if ``mirror``, then seen through a sensor pitched
    by ``tilt`` (rad). Invalid joints stay invalid (and at 0)."""
    model = seq.model
    pos = np.array(seq.positions, dtype=float)
    valid = np.array(seq.valid, dtype=bool)
    t = model.torso_index
    torso = pos[:, t:t + 1, :]
    torso_ok = valid[:, t:t + 1, None]
    offsets = np.where(valid[..., None] & torso_ok, pos - torso, 0.0)
    centre = pos[valid[:, t], t].mean(axis=0) if valid[:, t].any() else np.zeros(3)
    if mirror:
        perm = model.mirror_permutation()
        offsets, valid = offsets[:, perm] * np.array([1.0, -1.0, 1.0]), valid[:, perm]
        torso = torso * np.array([1.0, -1.0, 1.0])
        centre = centre * np.array([1.0, -1.0, 1.0])
    turn = _rot_z(heading)
    torso = (torso - centre) @ turn.T + centre
    pos = torso + scale * offsets @ turn.T
    pos = pos @ _rot_y(tilt).T
    return Sequence.from_sensor_positions(pos, valid=valid, times=seq.times, labels=seq.labels,
                                          joint_model=seq.joint_model, subject=seq.subject,
                                          activity=seq.activity, rate_hz=seq.rate_hz,
                                          frame_id=seq.frame_id, source=seq.source,
                                          extra=dict(seq.extra))


def augmented_copies(seqs: SequenceType[Sequence], augmentation: Augmentation,
                     seed) -> List[Sequence]:
    """``augmentation.copies`` transformed copies of every sequence (not the originals),
    drawn from ``numpy.random.default_rng(seed)`` in sequence order."""
    rng = np.random.default_rng(seed)
    out = []
    for seq in seqs:
        for copy in range(augmentation.copies):
            heading = np.radians(rng.uniform(-augmentation.heading_deg, augmentation.heading_deg))
            tilt = np.radians(rng.uniform(-augmentation.tilt_deg, augmentation.tilt_deg))
            scale = rng.uniform(*augmentation.scale)
            mirror = bool(augmentation.mirror and rng.random() < 0.5)
            aug = transform_sequence(seq, heading, tilt, scale, mirror)
            aug.extra["augmented"] = f"{copy}: heading {np.degrees(heading):.0f} deg, tilt " \
                                     f"{np.degrees(tilt):.1f} deg, scale {scale:.2f}" + \
                                     (", mirrored" if mirror else "")
            out.append(aug)
    return out
