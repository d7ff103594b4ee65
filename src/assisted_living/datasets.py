"""Loaders of the public skeleton datasets and of the project's own recordings.

Every loader returns a list of :class:`assisted_living.sequence_io.Sequence`, one per
labelled action instance, in the project's sensor convention: metres, REP 103 axes
(x forward = depth away from the sensor, y left as seen from the sensor, z up), joints in
the order of :mod:`assisted_living.skeleton` (``kinect20`` or ``openni15``).
``joints=15`` maps 20-joint data to the 15 OpenNI joints through
``skeleton.KINECT20_TO_OPENNI15_INDEX`` so that 15-joint models run on it.

Native axes and their conversion (checked on the data: the head has the largest vertical
coordinate, and for a person facing the sensor the left shoulder lies on the sensor's right):

* UTKinect (Kinect SDK v1 skeleton space, metres): x to the sensor's left, y up, z depth.
  ``(x, y, z)_project = (z, x, y)_sdk``.
* MSR-Action3D real-world (metres) and CAD-60 (OpenNI/NiTE real world, millimetres):
  x to the sensor's right, y up, z depth. ``(x, y, z)_project = (z, -x, y)`` (and /1000
  for CAD-60), the same conversion openni_tracker applies before publishing tf.
* MSR-Action3D screen version: ``u v depth`` in a 320x240 depth image, depth in units of
  4 mm. It is back-projected with the pinhole model of :data:`MSR_SCREEN_INTRINSICS`
  (fitted to the real-world release, which was made from the same files), then converted
  as the real-world version.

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

from .sequence_io import Sequence, SequenceFormatError, read_sequences
from .skeleton import KINECT20, KINECT20_TO_OPENNI15_INDEX, OPENNI15

DATA_ENV = "ASSISTED_LIVING_DATA"
DATASETS = ("cad60", "utkinect", "msr_action3d", "project")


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


def _read_numeric_rows(path: pathlib.Path, n_columns: int, separator: Optional[str] = None,
                       allow_trailing_empty: bool = False, end_marker: Optional[str] = None
                       ) -> Tuple[np.ndarray, List[int]]:
    """Rows of ``n_columns`` finite-or-NaN floats and their 1-based line numbers.

    Blank lines are skipped; ``end_marker`` must be the last non-blank line when given.
    A wrong field count or a non-number raises DatasetError naming the line.
    """
    rows, line_numbers = [], []
    seen_end = False
    with open(path, encoding="ascii", errors="replace") as f:
        for line_no, line in enumerate(f, start=1):
            text = line.strip()
            if not text:
                continue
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
    with open(path, encoding="ascii", errors="replace") as f:
        for line_no, line in enumerate(f, start=1):
            text = line.strip()
            if not text:
                continue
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
