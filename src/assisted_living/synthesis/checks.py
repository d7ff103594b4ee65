"""Physical-check figures of synthetic motion (``assisted-living synthesize check``).

The unit tests assert bounds on a few subjects; this measures the same quantities over a
population and prints them, so the figures in reports come from one reproducible command.
"""
from typing import Dict, List

import numpy as np

from .. import activities as thesis
from ..skeleton import get_joint_model
from .movements import CONFOUNDER_ACTIVITIES
from .body import LM, centre_of_mass
from .generate import synthesize_motion, synthesize_sequence
from .motion import support_height
from .subjects import draw_subjects

DT = 1.0 / 30.0


def measure(activity: str, n_subjects: int, seed: int, duration: float = 8.0) -> Dict[str, float]:
    """Worst cases over ``n_subjects`` people (alternating the two joint models)."""
    worst = {"bone_sd_mm": 0.0, "penetration_mm": 0.0, "hand_speed": 0.0, "com_speed": 0.0,
             "com_accel": 0.0}
    descents: List[float] = []
    torso_end: List[float] = []
    for i, subject in enumerate(draw_subjects(n_subjects, seed=seed)):
        model = ("openni15", "kinect20")[i % 2]
        motion, _, _ = synthesize_motion(subject, activity, seed, duration, model, take=i)
        lm = motion.landmarks()
        floor = np.stack([support_height(motion.boxes, lm[:, j, :2]) for j in range(lm.shape[1])], 1)
        worst["penetration_mm"] = max(worst["penetration_mm"],
                                      1000 * float((floor + motion.body.radii() - lm[:, :, 2]).max()))
        for hand in ("left_hand", "right_hand"):
            speed = np.linalg.norm(np.diff(lm[:, LM[hand]], axis=0), axis=1) / DT
            worst["hand_speed"] = max(worst["hand_speed"], float(speed.max()))
        com = centre_of_mass(lm)
        worst["com_speed"] = max(worst["com_speed"],
                                 float((np.linalg.norm(np.diff(com, axis=0), axis=1) / DT).max()))
        worst["com_accel"] = max(worst["com_accel"],
                                 float((np.linalg.norm(np.diff(com, n=2, axis=0), axis=1) / DT ** 2).max()))
        seq = synthesize_sequence(subject, activity, seed, duration, model, take=i, noise="none")
        for a, b in get_joint_model(model).bone_indices():
            ok = seq.valid[:, a] & seq.valid[:, b]
            if ok.sum() >= 30:
                length = np.linalg.norm(seq.positions[ok, a] - seq.positions[ok, b], axis=1)
                worst["bone_sd_mm"] = max(worst["bone_sd_mm"], 1000 * float(length.std()))
        if activity == thesis.FALLING_DOWN:
            events = {name: t for t, name in motion.events}
            start = int(round(events["fall_onset"] * 30))
            head = lm[:, LM["head"], 2]
            below = np.flatnonzero(head[start:] < 0.5 * head[start])
            descents.append(below[0] * DT if len(below) else np.inf)
            torso_end.append(float(lm[-1, LM["torso"], 2]))
    if descents:
        worst["head_half_height_s_max"] = float(max(descents))
        worst["head_half_height_s_min"] = float(min(descents))
        worst["torso_end_m_max"] = float(max(torso_end))
    return worst


def report(n_subjects: int = 6, seed: int = 31) -> str:
    rows = ["| activity | max bone sd, noise off (mm) | max floor/furniture penetration (mm) | "
            "max hand speed (m/s) | max COM speed (m/s) | max COM accel. (m/s^2) | falls: head at "
            "half height after (s) | falls: max torso height at the end (m) |",
            "|---|---|---|---|---|---|---|---|"]
    for activity in list(thesis.THESIS_ACTIVITIES) + list(CONFOUNDER_ACTIVITIES):
        w = measure(activity, n_subjects, seed)
        fall = (f"{w['head_half_height_s_min']:.2f}-{w['head_half_height_s_max']:.2f}"
                if "head_half_height_s_max" in w else "")
        torso = f"{w['torso_end_m_max']:.2f}" if "torso_end_m_max" in w else ""
        rows.append(f"| {activity} | {w['bone_sd_mm']:.2g} | {w['penetration_mm']:.2g} | "
                    f"{w['hand_speed']:.2f} | {w['com_speed']:.2f} | {w['com_accel']:.0f} | "
                    f"{fall} | {torso} |")
    return "\n".join(rows)
