#!/usr/bin/env python3
"""Deterministic synthetic skeletons for tests and the demo (never from the real datasets).

``walking_in_place()`` is a person 2.5 m in front of the sensor, facing it, marching on the
spot: knees and arms swing, the torso bobs and yaws a little. Its torso frame is rotated
like openni_tracker's (x: the person's right, y: up, z: the person's back, for a person
facing the sensor), so the two frames of reference really differ.

Run as a script to write one: ``test/unit/skeleton_fixtures.py OUT.alseq [FRAMES]``; it
prints the path without a newline, so a launch file's ``<param command=...>`` can create the
file before any node starts.
"""
import math
import sys

import numpy as np

from assisted_living.sequence_io import Sequence, write_sequence
from assisted_living.skeleton import OPENNI15

# Body coordinates (forward, left, up) in metres, feet on the floor, standing still.
_STANDING = {
    "head": (0.0, 0.0, 1.65), "neck": (0.0, 0.0, 1.45), "torso": (0.0, 0.0, 1.17),
    "left_shoulder": (0.0, 0.19, 1.42), "left_elbow": (0.0, 0.22, 1.14),
    "left_hand": (0.02, 0.23, 0.88),
    "right_shoulder": (0.0, -0.19, 1.42), "right_elbow": (0.0, -0.22, 1.14),
    "right_hand": (0.02, -0.23, 0.88),
    "left_hip": (0.0, 0.10, 0.95), "left_knee": (0.0, 0.10, 0.52), "left_foot": (0.0, 0.10, 0.08),
    "right_hip": (0.0, -0.10, 0.95), "right_knee": (0.0, -0.10, 0.52),
    "right_foot": (0.0, -0.10, 0.08),
}
# openni_tracker's torso axes for a person facing the sensor, in the sensor frame.
TORSO_AXES_FACING = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def _rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _body_pose(phase: float) -> np.ndarray:
    """(15, 3) body coordinates at step phase ``phase`` (radians)."""
    p = {k: np.array(v, dtype=float) for k, v in _STANDING.items()}
    thigh, shin = 0.43, 0.44
    for side, sign in (("left", 1.0), ("right", -1.0)):
        lift = max(0.0, sign * math.sin(phase)) * 0.9        # hip flexion (rad)
        bend = 1.6 * lift                                       # knee flexion
        hip = p[f"{side}_hip"]
        knee = hip + thigh * np.array([math.sin(lift), 0.0, -math.cos(lift)])
        foot = knee + shin * np.array([math.sin(lift - bend), 0.0, -math.cos(lift - bend)])
        p[f"{side}_knee"], p[f"{side}_foot"] = knee, foot
        swing = -0.35 * sign * math.sin(phase)                 # arms swing opposite the legs
        shoulder = p[f"{side}_shoulder"]
        elbow = shoulder + 0.28 * np.array([math.sin(swing), 0.0, -math.cos(swing)])
        hand = elbow + 0.26 * np.array([math.sin(swing + 0.3), 0.0, -math.cos(swing + 0.3)])
        p[f"{side}_elbow"], p[f"{side}_hand"] = elbow, hand
    bob = 0.02 * abs(math.sin(phase))
    for name in ("head", "neck", "torso", "left_shoulder", "right_shoulder", "left_elbow",
                 "right_elbow", "left_hand", "right_hand", "left_hip", "right_hip"):
        p[name] = p[name] + np.array([0.0, 0.0, bob])
    return np.array([p[j] for j in OPENNI15.joint_names])


def walking_in_place(n_frames: int = 90, rate_hz: float = 30.0, distance: float = 2.5,
                     lateral: float = 0.1, floor_z: float = -0.9, step_hz: float = 1.0,
                     yaw_amplitude: float = 0.15, activity: str = "walking",
                     subject: str = "synthetic") -> Sequence:
    """A deterministic walking-in-place sequence in the sensor frame (REP 103)."""
    n = int(n_frames)
    positions = np.zeros((n, 15, 3))
    positions_torso = np.zeros((n, 15, 3))
    facing = np.diag([-1.0, -1.0, 1.0])  # body (forward, left, up) -> sensor, facing the sensor
    origin = np.array([distance, lateral, floor_z])
    torso = OPENNI15.torso_index
    for i in range(n):
        t = i / rate_hz
        phase = 2 * math.pi * step_hz * t
        yaw = yaw_amplitude * math.sin(phase / 2)
        body_to_sensor = _rot_z(yaw) @ facing
        p = origin + _body_pose(phase) @ body_to_sensor.T
        torso_axes = _rot_z(yaw) @ TORSO_AXES_FACING
        positions[i] = p
        positions_torso[i] = (p - p[torso]) @ torso_axes
    return Sequence(positions=positions, positions_torso=positions_torso,
                    valid=np.ones((n, 15), dtype=bool), times=np.arange(n) / rate_hz,
                    labels=np.array([activity] * n, dtype=object), subject=subject,
                    activity=activity, rate_hz=rate_hz, source="test/unit/skeleton_fixtures.py")


def write_walking_sequence(path, n_frames: int = 90, **kwargs) -> Sequence:
    seq = walking_in_place(n_frames, **kwargs)
    write_sequence(path, seq)
    return seq


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit("usage: skeleton_fixtures.py OUT.alseq [FRAMES]")
    write_walking_sequence(sys.argv[1], int(sys.argv[2]) if len(sys.argv) == 3 else 90)
    sys.stdout.write(sys.argv[1])
