"""Loaders of the public skeleton datasets and of the project's own recordings.

Every loader returns a list of :class:`assisted_living.sequence_io.Sequence`, one per
labelled action instance, in the project's sensor convention: metres, REP 103 axes
(x forward = depth away from the sensor, y left as seen from the sensor, z up), joints in
the order of :mod:`assisted_living.skeleton` (``kinect20`` or ``openni15``).
``joints=15`` maps 20-joint data to the 15 OpenNI joints through
``skeleton.KINECT20_TO_OPENNI15_INDEX`` so that 15-joint models run on it.

Native axes and their conversion. Checked on the data: the head has the largest
vertical coordinate; hands are nearer the sensor than the torso in clapping, typing and
drinking (people face the sensor); and, once the joint names are anatomical, the arm the
subjects use (their right: phone and drinking in CAD-60, throwing in UTKinect, the MSR
protocol's one-arm actions) is the "right" one and the left shoulder lies on the sensor's
right (smaller project y):

* UTKinect (Kinect SDK v1 skeleton space, metres; anatomical names): x to the sensor's
  left, y up, z depth. ``(x, y, z)_project = (z, x, y)_sdk``.
* MSR-Action3D real-world (Kinect skeleton space, metres, origin at the sensor): x to the
  sensor's left, y up (as the sensor is tilted), z depth, so ``(z, x, y)`` too; the joint
  order of the public loaders names the sides mirrored (their "right" arm is the one every
  subject waves), so the names are swapped. Its hip joints sit at the waist (see
  :func:`read_msr_file`), so its thigh is longer than the other datasets'.
* MSR-Action3D screen version: ``u v depth`` in a 320x240 depth image, depth in units of
  4 mm. It is back-projected with the pinhole model of :data:`MSR_SCREEN_INTRINSICS`
  (fitted to the real-world release, which was made from the same files), then converted
  as the real-world version.
* CAD-60 (OpenNI/NiTE real world, millimetres): x to the sensor's right, y up, z depth:
  ``(z, -x, y) / 1000``, the same conversion openni_tracker applies before publishing tf.
  NiTE names the sides mirrored (its LEFT_HAND is the person's right hand, as in
  openni_tracker's tf frames), so the names are swapped.

The project convention is therefore: ``left_*`` joints are the person's anatomical left.

Defects of the files (``../shared/datasets/README.md``) are handled here, each documented
at its loader. A file that is corrupt, truncated or wrongly shaped raises
:class:`DatasetError` (a ``SequenceFormatError``) whose message starts with ``path:line:``.
"""
import csv
import os
import pathlib
import re
from typing import Dict, Iterable, List, Optional, Sequence as SequenceType, Tuple

import numpy as np

from .sequence_io import Sequence, SequenceFormatError, iter_sequence_files, read_sequence
from .skeleton import KINECT20, KINECT20_TO_OPENNI15_INDEX, OPENNI15

DATA_ENV = "ASSISTED_LIVING_DATA"
DATASETS = ("cad60", "utkinect", "msr_action3d", "florence3d", "project")
REAL_DATASETS = DATASETS[:-1]
"""The public datasets (``project`` is the user's own recordings and the synthesiser's)."""


class DatasetError(SequenceFormatError):
    """A dataset file that cannot be read; the message is ``path:line: what is wrong``."""


def data_root(data_dir=None) -> pathlib.Path:
    """The folder holding the dataset folders: ``data_dir``, else $ASSISTED_LIVING_DATA,
    else ``../shared/datasets`` beside the repository."""
    if data_dir:
        return pathlib.Path(data_dir)
    if os.environ.get(DATA_ENV):
        return pathlib.Path(os.environ[DATA_ENV])
    repo = pathlib.Path(__file__).resolve().parents[2]
    return repo.parent / "shared" / "datasets"


def dataset_dir(name: str, data_dir=None) -> pathlib.Path:
    """The folder of dataset ``name``.

    ``data_dir`` may be the folder of all datasets or the dataset's own folder (one that
    holds the dataset's files directly); a missing folder raises FileNotFoundError.
    """
    root = data_root(data_dir)
    for candidate in (root / name, root):
        if _looks_like(name, candidate):
            return candidate
    raise FileNotFoundError(f"dataset {name} not found under {root} "
                            f"(pass --data-dir or set ${DATA_ENV})")


def _looks_like(name: str, folder: pathlib.Path) -> bool:
    if not folder.is_dir():
        return False
    if name == "utkinect":
        return (folder / "actionLabel.txt").is_file()
    if name == "cad60":
        return (folder / "labels_all_subjects.csv").is_file()
    if name == "msr_action3d":
        return (folder / "real_world_skeleton3D").is_dir() or (folder / "screen_skeleton_20joints").is_dir()
    if name == "florence3d":
        return any(folder.glob("a0?_s*_id*.txt"))
    if name == "project":
        return True
    raise ValueError(f"unknown dataset {name!r}; known: {', '.join(DATASETS)}")


def _map_joints(positions: np.ndarray, valid: np.ndarray, joints: int):
    """Keep all 20 Kinect joints, or map them to the 15 OpenNI joints."""
    if joints == 20:
        return positions, valid, KINECT20.name
    if joints == 15:
        return (positions[:, KINECT20_TO_OPENNI15_INDEX], valid[:, KINECT20_TO_OPENNI15_INDEX],
                OPENNI15.name)
    raise ValueError(f"joints must be 15 or 20, not {joints!r}")


def _text_lines(path):
    """``(1-based line number, stripped text)`` of each non-blank line of an ASCII text file."""
    with open(path, encoding="ascii", errors="replace") as f:
        for line_no, line in enumerate(f, start=1):
            text = line.strip()
            if text:
                yield line_no, text


def _read_numeric_rows(path: pathlib.Path, n_columns: int, separator: Optional[str] = None,
                       allow_trailing_empty: bool = False, end_marker: Optional[str] = None
                       ) -> Tuple[np.ndarray, List[int]]:
    """Rows of ``n_columns`` finite-or-NaN floats and their 1-based line numbers.

    Blank lines are skipped; ``end_marker`` must be the last non-blank line when given.
    A wrong field count or a non-number raises DatasetError naming the line.
    """
    rows, line_numbers = [], []
    seen_end = False
    for line_no, text in _text_lines(path):
        if seen_end:
            raise DatasetError(path, line_no, f"data after the {end_marker!r} line")
        if end_marker is not None and text == end_marker:
            seen_end = True
            continue
        fields = text.split(separator)
        if allow_trailing_empty and fields and fields[-1] == "":
            fields = fields[:-1]
        if len(fields) != n_columns:
            raise DatasetError(path, line_no, f"{len(fields)} values, expected {n_columns}"
                               " (truncated or wrongly shaped file?)")
        try:
            rows.append([float(v) for v in fields])
        except ValueError as exc:
            raise DatasetError(path, line_no, f"not a number: {exc}") from None
        line_numbers.append(line_no)
    if end_marker is not None and not seen_end:
        raise DatasetError(path, line_numbers[-1] if line_numbers else 1,
                           f"no {end_marker!r} line: the file is truncated")
    if not rows:
        raise DatasetError(path, 1, "no data rows")
    return np.asarray(rows, dtype=float), line_numbers


def _joint_rows(path, n_values: int, n_joints: int) -> np.ndarray:
    """A file of one row of ``n_values`` finite numbers per joint, ``n_joints`` rows per
    frame: (T, n_joints, n_values). A row count that is not a multiple of ``n_joints``, or
    a non-finite value, raises DatasetError naming the line."""
    path = pathlib.Path(path)
    rows, line_numbers = _read_numeric_rows(path, n_values)
    if len(rows) % n_joints:
        raise DatasetError(path, line_numbers[-1], f"{len(rows)} rows is not a multiple of "
                           f"{n_joints} joints (truncated file?)")
    if not np.all(np.isfinite(rows)):
        bad = int(np.flatnonzero(~np.isfinite(rows).all(axis=1))[0])
        raise DatasetError(path, line_numbers[bad], "value is not finite")
    return rows.reshape(-1, n_joints, n_values)


# --------------------------------------------------------------------------------------
# UTKinect-Action3D

UTKINECT_VIDEO_RATE_HZ = 30.0
UTKINECT_ACTIONS = ("walk", "sitDown", "standUp", "pickUp", "carry", "throw", "push", "pull",
                    "waveHands", "clapHands")


def read_utkinect_labels(path) -> Dict[str, List[Tuple[str, Optional[int], Optional[int], int]]]:
    """Parse ``actionLabel.txt``: recording -> [(action, start id, end id, line)].

    A ``NaN NaN`` range (``s10_e02 carry``) is returned with ``None`` bounds so that the
    caller can skip it knowingly; any other defect raises DatasetError.
    """
    path = pathlib.Path(path)
    table: Dict[str, List[Tuple[str, Optional[int], Optional[int], int]]] = {}
    current = None
    for line_no, text in _text_lines(path):
        if re.fullmatch(r"s\d\d_e\d\d", text):
            current = text
            if current in table:
                raise DatasetError(path, line_no, f"recording {current} listed twice")
            table[current] = []
            continue
        match = re.fullmatch(r"(\w+):\s*(\S+)\s+(\S+)", text)
        if match is None or current is None:
            raise DatasetError(path, line_no, f"expected 'sSS_eEE' or 'action: start end', got {text!r}")
        action, start, end = match.groups()
        if action not in UTKINECT_ACTIONS:
            raise DatasetError(path, line_no, f"unknown action {action!r}")
        if start == "NaN" and end == "NaN":
            table[current].append((action, None, None, line_no))
            continue
        try:
            start_id, end_id = int(start), int(end)
        except ValueError:
            raise DatasetError(path, line_no, f"frame ids must be integers: {text!r}") from None
        if end_id < start_id:
            raise DatasetError(path, line_no, f"end frame {end_id} before start frame {start_id}")
        table[current].append((action, start_id, end_id, line_no))
    if not table:
        raise DatasetError(path, 1, "no recordings")
    return table


def read_utkinect_joints(path) -> Tuple[np.ndarray, np.ndarray]:
    """One ``joints_sSS_eEE.txt``: (frame ids (N,), positions (N, 20, 3) in project axes).

    Rows whose frame id repeats the previous one are dropped (the first is kept): the
    files hold ~2% such rows, distinct skeletons stamped with the same id, which would
    otherwise give two frames at one time. Frame ids must not decrease.
    """
    path = pathlib.Path(path)
    rows, line_numbers = _read_numeric_rows(path, 1 + 3 * KINECT20.n_joints)
    ids = rows[:, 0]
    if not np.all(np.isfinite(ids)) or np.any(ids != np.round(ids)):
        bad = int(np.flatnonzero(~np.isfinite(ids) | (ids != np.round(ids)))[0])
        raise DatasetError(path, line_numbers[bad], "frame id is not an integer")
    step = np.diff(ids)
    if np.any(step < 0):
        bad = int(np.flatnonzero(step < 0)[0]) + 1
        raise DatasetError(path, line_numbers[bad], f"frame id {int(ids[bad])} goes backwards")
    keep = np.concatenate([[True], step > 0])
    sdk = rows[keep, 1:].reshape(-1, KINECT20.n_joints, 3)
    positions = np.stack([sdk[..., 2], sdk[..., 0], sdk[..., 1]], axis=-1)
    return ids[keep].astype(int), positions


def load_utkinect(data_dir=None, joints: int = 20, labels_file: str = "actionLabel.txt",
                  recordings: Optional[Iterable[str]] = None) -> List[Sequence]:
    """The 199 labelled UTKinect-Action3D segments (the official ``actionLabel.txt``).

    A segment is the frames whose id lies in ``[start, end]`` (inclusive); frames outside
    every segment are unlabelled and not returned. ``s10_e02 carry`` (``NaN NaN``) is
    skipped. ``subject`` is ``sSS``; ``extra['recording']`` is ``sSS_eEE``, the unit the
    thesis's leave-one-sequence-out protocol leaves out. Times are frame id / 30 s (ids
    count video frames); ``rate_hz`` is the skeleton rate of the file, 30 / median id step
    (5 or 7.5 Hz). ``recordings`` restricts loading to some ``sSS_eEE`` (for small tests).
    """
    folder = dataset_dir("utkinect", data_dir)
    labels_path = folder / labels_file
    table = read_utkinect_labels(labels_path)
    wanted = set(recordings) if recordings is not None else None
    sequences = []
    for recording, segments in table.items():
        if wanted is not None and recording not in wanted:
            continue
        joints_path = folder / f"joints_{recording}.txt"
        if not joints_path.is_file():
            raise DatasetError(labels_path, segments[0][3] - 1 if segments else 1,
                               f"{joints_path.name} not found for recording {recording}")
        ids, positions = read_utkinect_joints(joints_path)
        rate_hz = UTKINECT_VIDEO_RATE_HZ / float(np.median(np.diff(ids))) if len(ids) > 1 \
            else UTKINECT_VIDEO_RATE_HZ
        valid = np.isfinite(positions).all(axis=-1) & (np.abs(positions).sum(axis=-1) > 0)
        positions, valid, model_name = _map_joints(positions, valid, joints)
        subject, trial = recording.split("_")
        for action, start, end, line_no in segments:
            if start is None:
                continue
            inside = (ids >= start) & (ids <= end)
            if not inside.any():
                raise DatasetError(labels_path, line_no,
                                   f"segment {action} {start}-{end} has no frames in {joints_path.name}")
            sequences.append(Sequence.from_sensor_positions(
                positions[inside], valid=valid[inside],
                times=ids[inside] / UTKINECT_VIDEO_RATE_HZ,
                subject=subject, activity=action, joint_model=model_name, rate_hz=rate_hz,
                source=f"UTKinect-Action3D {joints_path.name} frames {start}-{end}",
                extra={"recording": recording, "trial": trial, "dataset": "utkinect"}))
    if wanted is not None and not sequences:
        raise ValueError(f"none of the recordings {sorted(wanted)} is in {labels_path}")
    return sequences


UTKINECT_UNLABELLED = "(unlabelled)"


def load_utkinect_recordings(data_dir=None, joints: int = 20,
                             recordings: Optional[Iterable[str]] = None) -> Dict[str, Sequence]:
    """Each whole ``joints_sSS_eEE.txt`` recording as one Sequence, keyed ``sSS_eEE``.

    Frame labels are the ``actionLabel.txt`` segment containing the frame (the later one
    where two segments share a boundary frame), else ``UTKINECT_UNLABELLED``. Used as the
    continuous context of the segments of :func:`load_utkinect` (same frames and times).
    """
    folder = dataset_dir("utkinect", data_dir)
    table = read_utkinect_labels(folder / "actionLabel.txt")
    wanted = set(recordings) if recordings is not None else None
    out: Dict[str, Sequence] = {}
    for recording, segments in table.items():
        if wanted is not None and recording not in wanted:
            continue
        joints_path = folder / f"joints_{recording}.txt"
        ids, positions = read_utkinect_joints(joints_path)
        valid = np.isfinite(positions).all(axis=-1) & (np.abs(positions).sum(axis=-1) > 0)
        positions, valid, model_name = _map_joints(positions, valid, joints)
        labels = np.full(len(ids), UTKINECT_UNLABELLED, dtype=object)
        for action, start, end, _line in sorted((s for s in segments if s[1] is not None),
                                                key=lambda s: s[1]):
            labels[(ids >= start) & (ids <= end)] = action
        rate_hz = UTKINECT_VIDEO_RATE_HZ / float(np.median(np.diff(ids))) if len(ids) > 1 \
            else UTKINECT_VIDEO_RATE_HZ
        subject, trial = recording.split("_")
        out[recording] = Sequence.from_sensor_positions(
            positions, valid=valid, times=ids / UTKINECT_VIDEO_RATE_HZ, labels=labels,
            subject=subject, activity=UTKINECT_UNLABELLED, joint_model=model_name,
            rate_hz=rate_hz, source=f"UTKinect-Action3D {joints_path.name}",
            extra={"recording": recording, "trial": trial, "dataset": "utkinect"})
    return out


# --------------------------------------------------------------------------------------
# CAD-60

CAD60_RATE_HZ = 30.0
CAD60_ACTIVITIES = (
    "brushing teeth", "cooking (chopping)", "cooking (stirring)", "drinking water",
    "opening pill container", "relaxing on couch", "rinsing mouth with water",
    "talking on couch", "talking on the phone", "wearing contact lenses",
    "working on computer", "writing on whiteboard")
"""The 12 activities of CAD-60 (besides ``still``, ``random`` and the unlabelled file)."""
_CAD60_VALUES = 1 + 11 * 14 + 4 * 4  # Frame#, 11 x (ORI 9, ORI_CONF, x, y, z, P_CONF), 4 x (x, y, z, P_CONF)
# CAD-60 joint order (README) -> index in our OpenNI-15 order, with left and right swapped
# (see read_cad60_file).
_CAD60_NAMES = ("head", "neck", "torso", "left_shoulder", "left_elbow", "right_shoulder",
                "right_elbow", "left_hip", "left_knee", "right_hip", "right_knee",
                "left_hand", "right_hand", "left_foot", "right_foot")


def read_cad60_file(path, use_confidence: bool = False) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One CAD-60 sequence file: (frame numbers (T,), positions (T, 15, 3), valid (T, 15)).

    Positions are converted from NiTE real-world millimetres (x to the sensor's right,
    y up, z depth) to project metres ``(z, -x, y) / 1000``. NiTE's LEFT/RIGHT names are
    mirrored: its LEFT_* joints are the person's right (three of the four subjects hold
    the phone in the "LEFT" hand, and the dataset has one left-handed subject), so they
    are swapped into anatomical names, the project's convention. NiTE keeps estimating a
    joint it is not confident about (38% of the frames of one elbow and hand; the
    positions still move smoothly) and openni_tracker publishes those estimates to the
    robot, so by default every joint is valid; ``use_confidence`` marks joints of
    confidence 0 invalid instead. The file must end with ``END``.
    """
    path = pathlib.Path(path)
    rows, line_numbers = _read_numeric_rows(path, _CAD60_VALUES, separator=",",
                                            allow_trailing_empty=True, end_marker="END")
    frames = rows[:, 0]
    step = np.diff(frames)
    if np.any(step <= 0):
        bad = int(np.flatnonzero(step <= 0)[0]) + 1
        raise DatasetError(path, line_numbers[bad], f"frame number {frames[bad]:g} does not increase")
    xyz, conf = [], []
    for j in range(11):
        base = 1 + 14 * j + 10
        xyz.append(rows[:, base:base + 3])
        conf.append(rows[:, base + 3])
    for j in range(4):
        base = 1 + 11 * 14 + 4 * j
        xyz.append(rows[:, base:base + 3])
        conf.append(rows[:, base + 3])
    nite = np.stack(xyz, axis=1) / 1000.0
    conf = np.stack(conf, axis=1)
    if not np.all(np.isfinite(nite)):
        bad = int(np.flatnonzero(~np.isfinite(nite).all(axis=(1, 2)))[0])
        raise DatasetError(path, line_numbers[bad], "position is not finite")
    positions_named = np.stack([nite[..., 2], -nite[..., 0], nite[..., 1]], axis=-1)
    valid_named = (conf > 0.5) if use_confidence else np.ones(conf.shape, dtype=bool)
    # NiTE name -> anatomical name: swap left_/right_.
    anatomical = [n.replace("left_", "@").replace("right_", "left_").replace("@", "right_")
                  for n in _CAD60_NAMES]
    order = [anatomical.index(name) for name in OPENNI15.joint_names]
    return frames.astype(int), positions_named[:, order], valid_named[:, order]


def load_cad60(data_dir=None, joints: int = 15, activities: Optional[SequenceType[str]] = None,
               subjects: Optional[Iterable[str]] = None, use_confidence: bool = False,
               include_unlabeled: bool = False) -> List[Sequence]:
    """CAD-60 sequences labelled by ``labels_all_subjects.csv`` (one sequence per file).

    ``activities`` keeps only those labels (default: every label except ``UNLABELED``);
    ``subjects`` keeps some of ``s1``..``s4``. ``extra['recording']`` is the 10-digit id.
    The CSV's frame count must match the file's. Only 15-joint data exists (``joints=15``).
    """
    if joints != 15:
        raise ValueError("CAD-60 has the 15 OpenNI joints only (joints=15)")
    folder = dataset_dir("cad60", data_dir)
    labels_path = folder / "labels_all_subjects.csv"
    wanted_subjects = set(subjects) if subjects is not None else None
    sequences = []
    with open(labels_path, encoding="utf-8", newline="") as f:
        reader = csv.DictReader(f)
        missing = {"subject", "sequence_id", "activity", "frames"} - set(reader.fieldnames or ())
        if missing:
            raise DatasetError(labels_path, 1, f"missing columns {sorted(missing)}")
        for row in reader:
            line_no = reader.line_num
            activity = row["activity"]
            if activity == "UNLABELED" and not include_unlabeled:
                continue
            if activities is not None and activity not in activities:
                continue
            subject = f"s{row['subject']}"
            if wanted_subjects is not None and subject not in wanted_subjects:
                continue
            path = folder / f"{row['sequence_id']}.txt"
            if not path.is_file():
                raise DatasetError(labels_path, line_no, f"{path.name} not found")
            frames, positions, valid = read_cad60_file(path, use_confidence=use_confidence)
            try:
                expected = int(row["frames"])
            except ValueError:
                raise DatasetError(labels_path, line_no, f"frames {row['frames']!r} is not an integer") from None
            if expected != len(frames):
                raise DatasetError(path, len(frames), f"{len(frames)} frames, but {labels_path.name}"
                                   f" line {line_no} says {expected}")
            sequences.append(Sequence.from_sensor_positions(
                positions, valid=valid, times=(frames - frames[0]) / CAD60_RATE_HZ,
                subject=subject, activity=activity, joint_model=OPENNI15.name,
                rate_hz=CAD60_RATE_HZ, source=f"CAD-60 {path.name}",
                extra={"recording": row["sequence_id"], "dataset": "cad60"}))
    if not sequences:
        raise ValueError(f"no CAD-60 sequence matches activities={activities} subjects={subjects}")
    return sequences


# --------------------------------------------------------------------------------------
# MSR-Action3D

MSR_RATE_HZ = 15.0
MSR_ACTIONS = (
    "high arm wave", "horizontal arm wave", "hammer", "hand catch", "forward punch",
    "high throw", "draw x", "draw tick", "draw circle", "hand clap", "two hand wave",
    "side-boxing", "bend", "forward kick", "side kick", "jogging", "tennis swing",
    "tennis serve", "golf swing", "pick up & throw")
"""Actions a01..a20."""
MSR_ACTION_SETS = {
    "AS1": (2, 3, 5, 6, 10, 13, 18, 20),
    "AS2": (1, 4, 7, 8, 9, 11, 12, 14),
    "AS3": (6, 14, 15, 16, 17, 18, 19, 20),
}
"""The three action sets of Li et al. (2010), by action number."""
MSR_SCREEN_INTRINSICS = {"focal_px": 285.63, "cx": 160.0, "cy": 120.0, "depth_units_per_m": 250.0}
"""Pinhole model of the screen release (320x240): u = cx + f x/z, v = cy - f y/z,
depth = 250 z. Fitted by least squares to the real-world release; the focal length is the
Kinect SDK's nominal one for a 320x240 depth image (571.26 / 2 px, its skeleton-to-depth-image
transform), so the screen release is the SDK's projection of the real-world skeletons.
Residuals over the 566 files with the same frame count in both releases, overflow markers
(below) aside: median 0.40 px, largest 0.71 px (integer pixels), depth within 0.63 units."""
MSR_SCREEN_LIMIT_PX = 1.0e6
"""A screen coordinate beyond this is the release's overflow marker, not a pixel: a joint
above the image's top edge (v < 0) is stored as 2.1474800e+009 (2^31 - 1). 85 joints in 20
files, all raised hands and wrists; the real-world release has them (y 0.85-1.08 m)."""
# File joint order (README "as used by public loaders") -> our KINECT20 names. The
# loaders' R/L names are mirrored: the arm the subjects were told to use (their right)
# is the file's "L" arm in every high-arm-wave, hammer and high-throw sequence. The
# anatomical names are therefore the swapped ones.
_MSR_FILE_JOINTS = ("left_shoulder", "right_shoulder", "shoulder_center", "spine", "left_hip",
                    "right_hip", "hip_center", "left_elbow", "right_elbow", "left_wrist",
                    "right_wrist", "left_hand", "right_hand", "left_knee", "right_knee",
                    "left_ankle", "right_ankle", "left_foot", "right_foot", "head")
_MSR_ORDER = np.array([_MSR_FILE_JOINTS.index(n) for n in KINECT20.joint_names], dtype=int)


def read_msr_file(path, version: str = "real_world") -> Tuple[np.ndarray, np.ndarray]:
    """One MSR-Action3D file: positions (T, 20, 3) in project metres and valid (T, 20).

    Real-world: ``x y z c`` in the Kinect skeleton space (metres, origin at the sensor,
    x to the sensor's LEFT, y up, z depth), giving ``(z, x, y)``. Screen: ``u v depth c``
    back-projected with MSR_SCREEN_INTRINSICS; a joint whose u or v is the overflow marker
    (beyond MSR_SCREEN_LIMIT_PX, a raised hand above the image) is invalid there.

    Checked against anatomy (``python3 -m assisted_living.datasets``, docs/dataset-format.md):
    the scale is right and the same in every direction (a forearm measures 0.29 m whether
    it lies across the image or along the depth axis, within 2%); shin 0.43 m, upper arm
    0.275 m, shoulder width 0.36 m and standing height (head above the ankle) 1.58 m are
    those of adults. The thigh, 0.54 m, is long because this tracker (2010, before the
    Kinect SDK) puts the hip joints at the waist's outer contour: at the hip centre's height
    (UTKinect's SDK hips: 0.07 m below it) and 0.35 m apart, the body's hip breadth (the SDK's
    and NiTE's hips are 0.15-0.20 m apart, the hip joint centres). The joint order is
    right: a swapped hip and knee or a mislabelled joint would break the shin or the
    trunk, which are anatomical. In depth, the spine and hip centre lie 0.10 m behind the
    shoulders' and hips' mean and the neck 0.08 m before it (UTKinect: within 0.03 m), in
    both releases: the torso joint of the 15-joint mapping is 0.10 m deeper in the body.

    The fourth column is a tracking confidence for the 15 joints the tracker measures
    (mean 0.54-0.99, lowest for the hips and hands; 0.13-0.33 where the legs are lost) and 0 for
    the five it derives (neck, spine, hip centre, feet); it is not used. Deep bends do lose
    the legs: in 18% of the frames of ``bend`` and ``pick up & throw`` even the lower ankle
    is more than 0.15 m from where it stood, and the torso drops by up to 1.25 m; these are
    the tracker's output and are kept. A frame whose 20 joints are all zero
    (``a13_s09_e02``) is invalid. The row count must be a multiple of 20.
    """
    n_joints = KINECT20.n_joints
    data = _joint_rows(path, 4, n_joints)[:, _MSR_ORDER, :3]
    blank = np.all(data == 0, axis=(1, 2))
    if version == "real_world":
        x, y, z = data[..., 0], data[..., 1], data[..., 2]
    elif version == "screen":
        k = MSR_SCREEN_INTRINSICS
        overflow = np.any(np.abs(data[..., :2]) > MSR_SCREEN_LIMIT_PX, axis=-1)
        z = data[..., 2] / k["depth_units_per_m"]
        x = (data[..., 0] - k["cx"]) * z / k["focal_px"]
        y = (k["cy"] - data[..., 1]) * z / k["focal_px"]
    else:
        raise ValueError(f"version must be 'real_world' or 'screen', not {version!r}")
    positions = np.stack([z, x, y], axis=-1)
    valid = np.repeat(~blank[:, None], n_joints, axis=1) & (z > 0)
    if version == "screen":
        valid &= ~overflow
    positions = np.where(valid[..., None], positions, 0.0)
    return positions, valid


def msr_file_list(folder: pathlib.Path) -> List[str]:
    """The 557 sequence names of ``files_used_in_cvpr12_paper.txt``."""
    path = folder / "files_used_in_cvpr12_paper.txt"
    names = []
    for line_no, text in _text_lines(path):
        if not re.fullmatch(r"a\d\d_s\d\d_e\d\d", text):
            raise DatasetError(path, line_no, f"not a sequence name: {text!r}")
        names.append(text)
    return names


def load_msr_action3d(data_dir=None, joints: int = 20, version: str = "real_world",
                      action_set: Optional[str] = None, file_list: str = "cvpr12",
                      subjects: Optional[Iterable[int]] = None,
                      actions: Optional[Iterable[int]] = None) -> List[Sequence]:
    """MSR-Action3D sequences.

    ``version``: ``real_world`` or ``screen``. ``file_list``: ``cvpr12`` (the 557 of the
    usual protocol) or ``all`` (567; a sequence with no valid frame, the all-zero
    ``a13_s09_e02``, is skipped). ``action_set``: ``AS1``/``AS2``/``AS3`` or None (all 20).
    ``subjects``/``actions`` filter by number. ``subject`` is ``sSS``;
    ``extra['action_number']`` is ``AA``.
    """
    folder = dataset_dir("msr_action3d", data_dir)
    sub = {"real_world": ("real_world_skeleton3D", "_skeleton3D.txt"),
           "screen": ("screen_skeleton_20joints", "_skeleton.txt")}
    if version not in sub:
        raise ValueError(f"version must be 'real_world' or 'screen', not {version!r}")
    sub_dir, suffix = sub[version]
    if file_list == "cvpr12":
        names = msr_file_list(folder)
    elif file_list == "all":
        names = sorted(p.name[:-len(suffix)] for p in (folder / sub_dir).glob("*" + suffix))
    else:
        raise ValueError(f"file_list must be 'cvpr12' or 'all', not {file_list!r}")
    wanted_actions = set(MSR_ACTION_SETS[action_set]) if action_set else None
    if action_set and action_set not in MSR_ACTION_SETS:
        raise ValueError(f"action_set must be one of {sorted(MSR_ACTION_SETS)}")
    if actions is not None:
        wanted_actions = set(actions) & wanted_actions if wanted_actions else set(actions)
    wanted_subjects = set(subjects) if subjects is not None else None
    sequences = []
    for name in names:
        action, subject, trial = (int(v) for v in re.findall(r"\d\d", name))
        if wanted_actions is not None and action not in wanted_actions:
            continue
        if wanted_subjects is not None and subject not in wanted_subjects:
            continue
        path = folder / sub_dir / (name + suffix)
        if not path.is_file():
            raise FileNotFoundError(f"{path} (listed in the file list) not found")
        positions, valid = read_msr_file(path, version)
        if not valid.any():
            continue
        positions, valid, model_name = _map_joints(positions, valid, joints)
        sequences.append(Sequence.from_sensor_positions(
            positions, valid=valid, times=np.arange(len(positions)) / MSR_RATE_HZ,
            subject=f"s{subject:02d}", activity=MSR_ACTIONS[action - 1], joint_model=model_name,
            rate_hz=MSR_RATE_HZ, source=f"MSR-Action3D {version} {path.name}",
            extra={"recording": name, "trial": f"e{trial:02d}", "action_number": f"{action:02d}",
                   "dataset": "msr_action3d"}))
    if not sequences:
        raise ValueError("no MSR-Action3D sequence matches the filters")
    return sequences


# --------------------------------------------------------------------------------------
# Florence 3D Actions

FLORENCE_ACTIONS = ("wave", "drink from a bottle", "answer phone", "clap", "tight lace",
                    "sit down", "stand up", "read watch", "bow")
"""Actions a01..a09."""
FLORENCE_RATE_HZ = 5.75
"""Estimated skeleton rate (the files give none): the peak vertical torso speed of sitting
down and of standing up, per frame in Florence and per second in UTKinect, give 5.0 and
6.5 Hz; their mean (:func:`estimate_florence_rate`, docs/results.md)."""
_FLORENCE_NAME = re.compile(r"a(\d\d)_s(\d+)_id(\d+)\.txt")


def read_florence_file(path) -> np.ndarray:
    """One Florence 3D file: positions (T, 15, 3) in project metres.

    15 rows per frame of ``x y z`` millimetres, in the OpenNI-15 order of
    :data:`assisted_living.skeleton.OPENNI15`; x to the sensor's left, y up, z depth (the
    Kinect SDK's axes, inferred from the data; the dataset README says how), so
    ``(z, x, y) / 1000`` as for UTKinect. The names are anatomical (the phone and the
    bottle are held in the ``right`` hand, and the ``left`` shoulder lies on the sensor's
    right). The row count must be a multiple of 15.
    """
    native = _joint_rows(path, 3, OPENNI15.n_joints) / 1000.0
    return np.stack([native[..., 2], native[..., 0], native[..., 1]], axis=-1)


def load_florence3d(data_dir=None, joints: int = 15, rate_hz: float = FLORENCE_RATE_HZ,
                    subjects: Optional[Iterable[str]] = None) -> List[Sequence]:
    """The 215 Florence 3D Actions clips, one Sequence each, stamped at ``rate_hz``
    (default the estimated :data:`FLORENCE_RATE_HZ`). ``subject`` is ``sN``;
    ``extra['recording']`` is the file name without ``.txt``. 15 joints only."""
    if joints != 15:
        raise ValueError("Florence 3D has the 15 OpenNI joints only (joints=15)")
    folder = dataset_dir("florence3d", data_dir)
    wanted = set(subjects) if subjects is not None else None
    sequences = []
    for path in sorted(folder.glob("a*_s*_id*.txt")):
        match = _FLORENCE_NAME.fullmatch(path.name)
        if match is None:
            continue
        action, subject, sample = (int(v) for v in match.groups())
        if not 1 <= action <= len(FLORENCE_ACTIONS):
            raise DatasetError(path, 1, f"unknown action number {action}")
        if wanted is not None and f"s{subject}" not in wanted:
            continue
        positions = read_florence_file(path)
        sequences.append(Sequence.from_sensor_positions(
            positions, times=np.arange(len(positions)) / float(rate_hz),
            subject=f"s{subject}", activity=FLORENCE_ACTIONS[action - 1],
            joint_model=OPENNI15.name, rate_hz=float(rate_hz), source=f"Florence 3D {path.name}",
            extra={"recording": path.stem, "dataset": "florence3d"}))
    if not sequences:
        raise ValueError(f"no Florence 3D clip under {folder} matches subjects={subjects}")
    return sequences


def peak_torso_speed(seq: Sequence, direction: float = -1.0) -> float:
    """The largest vertical torso speed of ``seq`` downwards (``direction`` -1) or upwards
    (+1), by its time stamps (m per stamp unit)."""
    z = seq.positions[:, seq.model.torso_index, 2]
    return float(np.max(direction * np.diff(z) / np.diff(seq.times)))


FLORENCE_UTKINECT_SHARED = (("sit down", "sitDown", -1.0), ("stand up", "standUp", 1.0))
"""The actions both datasets hold, and the direction the torso moves in them."""


def estimate_florence_rate(data_dir=None) -> Dict[str, object]:
    """The Florence skeleton rate from the two actions it shares with UTKinect, which is
    time-stamped: the median peak vertical torso speed of sitting down (downwards) and of
    standing up (upwards) is measured per frame in Florence (loaded at 1 Hz, so a second
    is a frame) and per second in UTKinect; each ratio estimates the rate, and
    ``rate_hz`` is their mean. Peak speeds do not depend on how tightly a clip is cut."""
    flo = load_florence3d(data_dir, rate_hz=1.0)
    utk = load_utkinect(data_dir, joints=15)
    per_action = {}
    for f_name, u_name, direction in FLORENCE_UTKINECT_SHARED:
        per_frame = np.median([peak_torso_speed(s, direction) for s in flo if s.activity == f_name])
        per_second = np.median([peak_torso_speed(s, direction) for s in utk if s.activity == u_name])
        per_action[f_name] = float(per_second / per_frame)
    return {"per_action_hz": per_action, "rate_hz": float(np.mean(list(per_action.values())))}


# --------------------------------------------------------------------------------------
# Body measures: every loader's units, axes and joint order checked against anatomy

BEND_ACTIVITIES = {"cad60": (), "utkinect": ("pickUp",), "msr_action3d": ("bend", "pick up & throw"),
                   "florence3d": ("bow",), "project": ()}
"""Each dataset's actions that lower the trunk, for the torso drop of :func:`body_measures`."""
BODY_MEASURES = ("thigh", "shin", "upper_arm", "shoulder_width", "hip_width", "trunk",
                 "standing_height", "bend_torso_drop", "bend_feet_off_floor")
FEET_OFF_FLOOR_M = 0.15
"""When even the lower foot is further than this from its height at the start of a bend,
the tracker has lost the legs: a bending person stands on that foot."""


def _knee_angle_deg(pos: np.ndarray, side: str) -> np.ndarray:
    idx = OPENNI15.index
    thigh = pos[:, idx(side + "hip")] - pos[:, idx(side + "knee")]
    shin = pos[:, idx(side + "foot")] - pos[:, idx(side + "knee")]
    cosine = (thigh * shin).sum(-1) / (np.linalg.norm(thigh, axis=-1) * np.linalg.norm(shin, axis=-1))
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))


def body_measures(sequences: Iterable[Sequence],
                  bend_activities: Iterable[str] = ()) -> Dict[str, float]:
    """Median body measures in metres (:data:`BODY_MEASURES`) over the frames of
    ``sequences`` whose 15 joints are all valid; 20-joint data is measured in its 15-joint
    mapping (:func:`to_joints`, so "foot" is the SDK's ankle).

    * ``thigh`` hip-knee, ``shin`` knee-foot, ``upper_arm`` shoulder-elbow: the mean of the
      left and right medians; ``shoulder_width``, ``hip_width``: left to right joint;
    * ``trunk``: neck to the midpoint of the hips;
    * ``standing_height``: the head above the lower foot in standing frames (hip midpoint
      to shoulder midpoint within 15 degrees of vertical, both knees straighter than 160
      degrees); NaN without such frames;
    * ``bend_torso_drop``: over the sequences of ``bend_activities``, the largest fall of
      the torso below its median height in the sequence's first 5 valid frames (the
      deepest bend); ``bend_feet_off_floor``: the fraction of those sequences' frames in
      which even the lower foot is more than :data:`FEET_OFF_FLOOR_M` from its height at
      the start, which a body standing on its feet cannot do. Both NaN without bends.
    """
    idx = OPENNI15.index
    frames, drops, off_floor = [], [], []
    bends = set(bend_activities)
    for seq in sequences:
        seq = to_joints(seq, 15)
        pos = seq.positions[seq.valid.all(axis=1)]
        frames.append(pos)
        if seq.activity in bends and len(pos) >= 5:
            torso = pos[:, idx("torso"), 2]
            feet = np.minimum(pos[:, idx("left_foot"), 2], pos[:, idx("right_foot"), 2])
            drops.append(float(np.median(torso[:5]) - torso.min()))
            off_floor.append(np.abs(feet - np.median(feet[:5])) > FEET_OFF_FLOOR_M)
    pos = np.concatenate(frames)
    if not len(pos):
        raise ValueError("no frame with all 15 joints valid")

    def length(a, b):
        return float(np.median(np.linalg.norm(pos[:, idx(a)] - pos[:, idx(b)], axis=-1)))

    def both_sides(a, b):
        return (length("left_" + a, "left_" + b) + length("right_" + a, "right_" + b)) / 2

    hips = (pos[:, idx("left_hip")] + pos[:, idx("right_hip")]) / 2
    trunk = (pos[:, idx("left_shoulder")] + pos[:, idx("right_shoulder")]) / 2 - hips
    standing = ((trunk[:, 2] > np.cos(np.radians(15.0)) * np.linalg.norm(trunk, axis=-1))
                & (_knee_angle_deg(pos, "left_") > 160.0) & (_knee_angle_deg(pos, "right_") > 160.0))
    height = pos[standing, idx("head"), 2] - np.minimum(pos[standing, idx("left_foot"), 2],
                                                        pos[standing, idx("right_foot"), 2])
    return {
        "thigh": both_sides("hip", "knee"), "shin": both_sides("knee", "foot"),
        "upper_arm": both_sides("shoulder", "elbow"),
        "shoulder_width": length("left_shoulder", "right_shoulder"),
        "hip_width": length("left_hip", "right_hip"),
        "trunk": float(np.median(np.linalg.norm(pos[:, idx("neck")] - hips, axis=-1))),
        "standing_height": float(np.median(height)) if len(height) else float("nan"),
        "bend_torso_drop": max(drops) if drops else float("nan"),
        "bend_feet_off_floor": float(np.concatenate(off_floor).mean()) if off_floor else float("nan"),
    }


BODY_MEASURE_SOURCES = (("cad60", {}), ("utkinect", {}), ("msr_action3d", {}),
                        ("msr_action3d", {"version": "screen"}), ("florence3d", {}))
"""The loaders (and options) of :func:`body_measure_table`."""


def body_measure_table(data_dir=None) -> str:
    """:func:`body_measures` of every public dataset found, as a Markdown table (a dataset
    that is absent is listed as such). ``python3 -m assisted_living.datasets`` prints it."""
    lines = ["| dataset | " + " | ".join(BODY_MEASURES) + " |",
             "|---|" + "---|" * len(BODY_MEASURES)]
    for name, options in BODY_MEASURE_SOURCES:
        label = name + "".join(f" {v}" for v in options.values())
        try:
            seqs = load_dataset(name, data_dir, **options)
        except FileNotFoundError:
            lines.append(f"| {label} | " + " | ".join(["absent"] * len(BODY_MEASURES)) + " |")
            continue
        measures = body_measures(seqs, BEND_ACTIVITIES[name])
        lines.append(f"| {label} | " + " | ".join(f"{measures[k]:.3f}" for k in BODY_MEASURES) + " |")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# The project's own format and the dispatcher

def load_project(data_dir, joints: Optional[int] = None) -> List[Sequence]:
    """Every ``.alseq`` file below ``data_dir`` (recordings, synthesiser output).

    ``joints=15`` maps 20-joint files to 15 joints; ``joints=20`` refuses 15-joint files.
    ``extra['recording']`` defaults to the file path (one file = one left-out unit).
    """
    folder = pathlib.Path(data_dir) if data_dir else data_root(None) / "project"
    if not folder.is_dir():
        raise FileNotFoundError(f"project recordings folder {folder} not found (pass --data-dir)")
    sequences = []
    for path in iter_sequence_files(folder):
        seq = read_sequence(path)
        seq.extra.setdefault("recording", os.path.relpath(path, folder))
        seq.extra.setdefault("dataset", "project")
        sequences.append(to_joints(seq, joints, path))
    if not sequences:
        raise FileNotFoundError(f"no .alseq files under {folder}")
    return sequences


def to_joints(seq: Sequence, joints: Optional[int], what="sequence") -> Sequence:
    """``seq`` with ``joints`` joints (None: unchanged); 20 -> 15 via KINECT20_TO_OPENNI15_INDEX."""
    n = seq.model.n_joints
    if joints is None or joints == n:
        return seq
    if joints == 15 and n == 20:
        idx = KINECT20_TO_OPENNI15_INDEX
        # Both models' torso is the SDK spine, so torso-frame coordinates carry over.
        return Sequence(positions=seq.positions[:, idx], positions_torso=seq.positions_torso[:, idx],
                        valid=seq.valid[:, idx], times=seq.times, labels=seq.labels,
                        subject=seq.subject, activity=seq.activity, joint_model=OPENNI15.name,
                        frame_id=seq.frame_id, rate_hz=seq.rate_hz, source=seq.source,
                        extra=dict(seq.extra))
    raise ValueError(f"{what}: cannot turn {n} joints into {joints}")


def load_dataset(name: str, data_dir=None, joints: Optional[int] = None, **options) -> List[Sequence]:
    """Dispatch to the loader of ``name`` (one of DATASETS); ``joints`` None = native."""
    if name == "utkinect":
        return load_utkinect(data_dir, joints=joints or 20, **options)
    if name == "cad60":
        return load_cad60(data_dir, joints=joints or 15, **options)
    if name == "msr_action3d":
        return load_msr_action3d(data_dir, joints=joints or 20, **options)
    if name == "florence3d":
        return load_florence3d(data_dir, joints=joints or 15, **options)
    if name == "project":
        return load_project(data_dir, joints=joints, **options)
    raise ValueError(f"unknown dataset {name!r}; known: {', '.join(DATASETS)}")


if __name__ == "__main__":
    print(body_measure_table())
