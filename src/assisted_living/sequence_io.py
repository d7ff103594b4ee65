"""The project's own skeleton sequence format (``*.alseq``), documented in docs/dataset-format.md.

A sequence is one person's joints over time, with per-frame labels, in both frames of
reference the thesis keeps (section 4.4): the sensor frame and the torso frame.
Writers are atomic (temporary file, fsync, rename), so a crash never leaves a half file.
"""
import io
import os
import tempfile
from dataclasses import dataclass, field
from typing import Dict, Iterable, List

import numpy as np

from .skeleton import JointModel, get_joint_model

FORMAT_MAGIC = "# assisted_living sequence v1"
SUFFIX = ".alseq"
_META_KEYS_REQUIRED = ("subject", "activity", "joint_model", "frame_id", "rate_hz")


class SequenceFormatError(ValueError):
    """A sequence file that does not follow the format; the message names file and line."""

    def __init__(self, path, line, message):
        super().__init__(f"{path}:{line}: {message}")
        self.path = path
        self.line = line


@dataclass
class Sequence:
    """One skeleton sequence.

    ``positions`` (T, J, 3) are sensor-frame metres (REP 103 axes); ``positions_torso``
    (T, J, 3) are the same joints in the torso frame; ``valid`` (T, J) flags usable joints
    (positions of invalid joints are 0). ``times`` (T,) are seconds from the sequence start
    or tf stamps; ``labels`` (T,) is the ground-truth activity of each frame.
    """

    positions: np.ndarray
    positions_torso: np.ndarray
    valid: np.ndarray
    times: np.ndarray
    labels: np.ndarray
    subject: str
    activity: str
    joint_model: str = "openni15"
    frame_id: str = "openni_depth_frame"
    rate_hz: float = 30.0
    source: str = ""
    extra: Dict[str, str] = field(default_factory=dict)

    def __post_init__(self):
        self.positions = np.asarray(self.positions, dtype=float)
        self.positions_torso = np.asarray(self.positions_torso, dtype=float)
        self.valid = np.asarray(self.valid, dtype=bool)
        self.times = np.asarray(self.times, dtype=float)
        self.labels = np.asarray(self.labels, dtype=object)
        n_frames, n_joints = self.valid.shape
        model = self.model
        if n_joints != model.n_joints:
            raise ValueError(f"{model.name} has {model.n_joints} joints, arrays have {n_joints}")
        for name in ("positions", "positions_torso"):
            if getattr(self, name).shape != (n_frames, n_joints, 3):
                raise ValueError(f"{name} has shape {getattr(self, name).shape}, "
                                 f"expected {(n_frames, n_joints, 3)}")
        if self.times.shape != (n_frames,) or self.labels.shape != (n_frames,):
            raise ValueError("times and labels need one entry per frame")

    @property
    def model(self) -> JointModel:
        return get_joint_model(self.joint_model)

    def __len__(self):
        return len(self.times)

    @classmethod
    def from_sensor_positions(cls, positions, valid=None, times=None, labels=None, **meta):
        """Build a sequence whose torso frame is the sensor frame translated to the torso.

        Datasets with no torso orientation (UTKinect, MSR-Action3D, the synthesiser) use this.
        """
        positions = np.asarray(positions, dtype=float)
        n_frames = positions.shape[0]
        model = get_joint_model(meta.get("joint_model", "openni15"))
        if valid is None:
            valid = np.isfinite(positions).all(axis=-1)
        valid = np.asarray(valid, dtype=bool) & np.isfinite(positions).all(axis=-1)
        positions = np.where(valid[..., None], positions, 0.0)
        torso = positions[:, model.torso_index:model.torso_index + 1, :]
        torso_ok = valid[:, model.torso_index:model.torso_index + 1, None]
        positions_torso = np.where(valid[..., None] & torso_ok, positions - torso, 0.0)
        if times is None:
            times = np.arange(n_frames) / float(meta.get("rate_hz", 30.0))
        if labels is None:
            labels = [meta["activity"]] * n_frames
        return cls(positions=positions, positions_torso=positions_torso, valid=valid,
                   times=times, labels=np.asarray(labels, dtype=object), **meta)


def _columns(model: JointModel) -> List[str]:
    cols = ["time", "label"]
    cols += [f"{j}.{a}" for j in model.joint_names for a in "xyz"]
    cols += [f"{j}.torso_{a}" for j in model.joint_names for a in "xyz"]
    cols += [f"{j}.valid" for j in model.joint_names]
    return cols


def _check_label(label: str) -> str:
    if "\t" in label or "\n" in label or not label:
        raise ValueError(f"labels must be non-empty and free of tabs and newlines: {label!r}")
    return label


def format_sequence(seq: Sequence) -> str:
    """The file text of ``seq``. Floats are written with 17 significant digits: exact."""
    model = seq.model
    out = io.StringIO()
    out.write(FORMAT_MAGIC + "\n")
    meta = {"subject": seq.subject, "activity": seq.activity, "joint_model": model.name,
            "frame_id": seq.frame_id, "rate_hz": repr(float(seq.rate_hz)), "source": seq.source}
    meta.update(seq.extra)
    for key, value in meta.items():
        if "\n" in str(value) or ":" in key:
            raise ValueError(f"metadata {key!r} cannot hold newlines or colons in the key")
        out.write(f"# {key}: {value}\n")
    out.write("\t".join(_columns(model)) + "\n")
    n = len(seq)
    sensor = seq.positions.reshape(n, -1)
    torso = seq.positions_torso.reshape(n, -1)
    valid = seq.valid.astype(int)
    for i in range(n):
        fields = [repr(float(seq.times[i])), _check_label(str(seq.labels[i]))]
        fields += [repr(float(v)) for v in sensor[i]]
        fields += [repr(float(v)) for v in torso[i]]
        fields += [str(v) for v in valid[i]]
        out.write("\t".join(fields) + "\n")
    return out.getvalue()


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically: see :func:`atomic_write_bytes`."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder, fsync, rename."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=os.path.basename(path), dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    dir_fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def write_sequence(path, seq: Sequence) -> None:
    atomic_write_text(path, format_sequence(seq))


def read_sequence(path) -> Sequence:
    """Read one ``.alseq`` file; any defect raises SequenceFormatError naming file and line."""
    path = os.fspath(path)
    meta: Dict[str, str] = {}
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    if not lines or lines[0].strip() != FORMAT_MAGIC:
        raise SequenceFormatError(path, 1, f"not an assisted_living sequence (expected {FORMAT_MAGIC!r})")
    line_no = 1
    while line_no < len(lines) and lines[line_no].startswith("#"):
        key, sep, value = lines[line_no][1:].partition(":")
        if not sep:
            raise SequenceFormatError(path, line_no + 1, "metadata line without 'key: value'")
        meta[key.strip()] = value.strip()
        line_no += 1
    for key in _META_KEYS_REQUIRED:
        if key not in meta:
            raise SequenceFormatError(path, line_no, f"missing metadata '{key}'")
    try:
        model = get_joint_model(meta["joint_model"])
    except ValueError as exc:
        raise SequenceFormatError(path, line_no, str(exc)) from None
    expected = _columns(model)
    if line_no >= len(lines) or lines[line_no].split("\t") != expected:
        raise SequenceFormatError(path, line_no + 1, f"column header does not match {model.name}")
    line_no += 1
    n_joints = model.n_joints
    times, labels, numbers, valid = [], [], [], []
    for i in range(line_no, len(lines)):
        text = lines[i]
        if not text:
            if i == len(lines) - 1:
                break
            raise SequenceFormatError(path, i + 1, "empty line inside the data")
        fields = text.split("\t")
        if len(fields) != len(expected):
            raise SequenceFormatError(path, i + 1, f"{len(fields)} fields, expected {len(expected)}"
                                      " (truncated file?)")
        try:
            times.append(float(fields[0]))
            numbers.append([float(v) for v in fields[2:2 + 6 * n_joints]])
            flags = [int(v) for v in fields[2 + 6 * n_joints:]]
        except ValueError as exc:
            raise SequenceFormatError(path, i + 1, f"not a number: {exc}") from None
        if any(v not in (0, 1) for v in flags):
            raise SequenceFormatError(path, i + 1, "valid flags must be 0 or 1")
        labels.append(fields[1])
        valid.append(flags)
    if not times:
        raise SequenceFormatError(path, line_no, "no frames")
    numbers = np.asarray(numbers, dtype=float)
    n = len(times)
    known = {"subject", "activity", "joint_model", "frame_id", "rate_hz", "source"}
    return Sequence(
        positions=numbers[:, :3 * n_joints].reshape(n, n_joints, 3),
        positions_torso=numbers[:, 3 * n_joints:].reshape(n, n_joints, 3),
        valid=np.asarray(valid, dtype=bool),
        times=np.asarray(times),
        labels=np.asarray(labels, dtype=object),
        subject=meta["subject"], activity=meta["activity"], joint_model=model.name,
        frame_id=meta["frame_id"], rate_hz=float(meta["rate_hz"]), source=meta.get("source", ""),
        extra={k: v for k, v in meta.items() if k not in known},
    )


def iter_sequence_files(folder) -> Iterable[str]:
    """Every ``*.alseq`` file below ``folder``, sorted, for the project-format loader."""
    found = []
    for root, _dirs, files in os.walk(os.fspath(folder)):
        found += [os.path.join(root, f) for f in files if f.endswith(SUFFIX)]
    return sorted(found)


def read_sequences(folder) -> List[Sequence]:
    files = list(iter_sequence_files(folder))
    if not files:
        raise FileNotFoundError(f"no {SUFFIX} files under {folder}")
    return [read_sequence(f) for f in files]

