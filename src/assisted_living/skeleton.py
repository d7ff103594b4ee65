"""Skeleton joint models: the 15 OpenNI/NiTE joints and the 20 Kinect SDK v1 joints.

Every array of joints in the library is ``(..., J, 3)`` in metres, in the order of
``JointModel.joint_names``. Sensor-frame coordinates follow REP 103 as openni_tracker
publishes them under ``openni_depth_frame``: x forward (away from the sensor), y left,
z up. Dataset loaders convert their native axes to this convention.
"""
from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np


@dataclass(frozen=True)
class JointModel:
    """A named skeleton layout.

    ``bones`` are (parent, child) index pairs for drawing and bone-length checks;
    ``angles`` are the (end, vertex, end) triples of the thesis's six angle features
    (figure 3.5: elbows, hips, knees), by joint name.
    """

    name: str
    joint_names: Tuple[str, ...]
    torso: str
    bones: Tuple[Tuple[str, str], ...]
    angles: Tuple[Tuple[str, str, str], ...]

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    def index(self, joint_name: str) -> int:
        return self.joint_names.index(joint_name)

    @property
    def torso_index(self) -> int:
        return self.index(self.torso)

    def bone_indices(self) -> np.ndarray:
        return np.array([(self.index(a), self.index(b)) for a, b in self.bones], dtype=int)

    def angle_indices(self) -> np.ndarray:
        return np.array([tuple(self.index(j) for j in triple) for triple in self.angles], dtype=int)

    def mirror_permutation(self) -> np.ndarray:
        """Index array that swaps every left_* joint with its right_* twin."""
        perm = []
        for name in self.joint_names:
            if name.startswith("left_"):
                name = "right_" + name[len("left_"):]
            elif name.startswith("right_"):
                name = "left_" + name[len("right_"):]
            perm.append(self.index(name))
        return np.array(perm, dtype=int)


OPENNI15 = JointModel(
    name="openni15",
    joint_names=(
        "head", "neck", "torso",
        "left_shoulder", "left_elbow", "left_hand",
        "right_shoulder", "right_elbow", "right_hand",
        "left_hip", "left_knee", "left_foot",
        "right_hip", "right_knee", "right_foot",
    ),
    torso="torso",
    bones=(
        ("head", "neck"), ("neck", "torso"),
        ("neck", "left_shoulder"), ("left_shoulder", "left_elbow"), ("left_elbow", "left_hand"),
        ("neck", "right_shoulder"), ("right_shoulder", "right_elbow"), ("right_elbow", "right_hand"),
        ("torso", "left_hip"), ("left_hip", "left_knee"), ("left_knee", "left_foot"),
        ("torso", "right_hip"), ("right_hip", "right_knee"), ("right_knee", "right_foot"),
    ),
    angles=(
        ("left_hand", "left_elbow", "left_shoulder"),
        ("right_hand", "right_elbow", "right_shoulder"),
        ("left_shoulder", "left_hip", "left_knee"),
        ("right_shoulder", "right_hip", "right_knee"),
        ("left_foot", "left_knee", "left_hip"),
        ("right_foot", "right_knee", "right_hip"),
    ),
)

KINECT20 = JointModel(
    name="kinect20",
    joint_names=(
        "hip_center", "spine", "shoulder_center", "head",
        "left_shoulder", "left_elbow", "left_wrist", "left_hand",
        "right_shoulder", "right_elbow", "right_wrist", "right_hand",
        "left_hip", "left_knee", "left_ankle", "left_foot",
        "right_hip", "right_knee", "right_ankle", "right_foot",
    ),
    torso="spine",
    bones=(
        ("hip_center", "spine"), ("spine", "shoulder_center"), ("shoulder_center", "head"),
        ("shoulder_center", "left_shoulder"), ("left_shoulder", "left_elbow"),
        ("left_elbow", "left_wrist"), ("left_wrist", "left_hand"),
        ("shoulder_center", "right_shoulder"), ("right_shoulder", "right_elbow"),
        ("right_elbow", "right_wrist"), ("right_wrist", "right_hand"),
        ("hip_center", "left_hip"), ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
        ("left_ankle", "left_foot"),
        ("hip_center", "right_hip"), ("right_hip", "right_knee"), ("right_knee", "right_ankle"),
        ("right_ankle", "right_foot"),
    ),
    angles=(
        ("left_hand", "left_elbow", "left_shoulder"),
        ("right_hand", "right_elbow", "right_shoulder"),
        ("left_shoulder", "left_hip", "left_knee"),
        ("right_shoulder", "right_hip", "right_knee"),
        ("left_ankle", "left_knee", "left_hip"),
        ("right_ankle", "right_knee", "right_hip"),
    ),
)

JOINT_MODELS: Dict[str, JointModel] = {m.name: m for m in (OPENNI15, KINECT20)}

# Kinect SDK v1 (20) -> OpenNI (15). OpenNI's "hand" is the palm, closest to SDK's hand;
# its "foot" is at the ankle height of the SDK skeleton, so the SDK ankle is used.
KINECT20_TO_OPENNI15: Dict[str, str] = {
    "head": "head",
    "neck": "shoulder_center",
    "torso": "spine",
    "left_shoulder": "left_shoulder",
    "left_elbow": "left_elbow",
    "left_hand": "left_hand",
    "right_shoulder": "right_shoulder",
    "right_elbow": "right_elbow",
    "right_hand": "right_hand",
    "left_hip": "left_hip",
    "left_knee": "left_knee",
    "left_foot": "left_ankle",
    "right_hip": "right_hip",
    "right_knee": "right_knee",
    "right_foot": "right_ankle",
}


def get_joint_model(name: str) -> JointModel:
    try:
        return JOINT_MODELS[name]
    except KeyError:
        raise ValueError(f"unknown joint model {name!r}; known: {sorted(JOINT_MODELS)}") from None


# Index array: ``kinect20_array[..., KINECT20_TO_OPENNI15_INDEX, :]`` is an OpenNI-15 array.
KINECT20_TO_OPENNI15_INDEX = np.array(
    [KINECT20.index(KINECT20_TO_OPENNI15[name]) for name in OPENNI15.joint_names], dtype=int)
