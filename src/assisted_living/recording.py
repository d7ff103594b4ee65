"""Recording the skeleton stream to labelled ``.alseq`` files (the thesis saved both frames
of reference to text files, section 4.4), for users who build their own training set.

:class:`SequenceRecorder` accumulates :class:`~assisted_living.tracking.SkeletonFrame` s of
one user and writes them atomically (``sequence_io.write_sequence``: temporary file, fsync,
rename), so a crash never leaves a half file and a stop keeps what was recorded. Times in the
file are seconds from the first frame's tf stamp; that stamp is kept, in nanoseconds, in
the ``start_stamp_ns`` metadata, and the user id in ``user_id``.
"""
import os
from typing import List, Optional

import numpy as np

from .sequence_io import SUFFIX, Sequence, write_sequence
from .skeleton import OPENNI15
from .tracking import NS_PER_S, SkeletonFrame


class SequenceRecorder:
    """Accumulates one user's frames into one labelled :class:`Sequence`.

    ``activity`` is the sequence's main label and every frame's default label; ``label``
    (see :meth:`set_label`) can change the label of the frames that follow, for scripted
    scenarios with transitions.
    """

    def __init__(self, subject: str, activity: str, frame_id: str = "openni_depth_frame",
                 rate_hz: float = 30.0, source: str = "skeleton_recorder"):
        for name, value in (("subject", subject), ("activity", activity)):
            if not value or any(c in str(value) for c in "\t\n"):
                raise ValueError(f"{name} must be a non-empty text without tabs or newlines")
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, not {rate_hz}")
        self.subject = str(subject)
        self.activity = str(activity)
        self.frame_id = frame_id
        self.rate_hz = float(rate_hz)
        self.source = source
        self.label = self.activity
        self.user_id: Optional[int] = None
        self._frames: List[SkeletonFrame] = []
        self._labels: List[str] = []

    def __len__(self):
        return len(self._frames)

    def set_label(self, label: str) -> None:
        if not label or "\t" in label or "\n" in label:
            raise ValueError(f"labels must be non-empty and free of tabs and newlines: {label!r}")
        self.label = label

    def accepts(self, frame: SkeletonFrame) -> bool:
        """True when ``frame`` belongs to this recording (same user, same sensor frame)."""
        return ((self.user_id is None or frame.user_id == self.user_id)
                and frame.frame_id == self.frame_id)

    def add(self, frame: SkeletonFrame) -> None:
        if tuple(frame.joint_names) != OPENNI15.joint_names:
            raise ValueError("the recorder stores OpenNI-15 skeletons")
        if not self.accepts(frame):
            raise ValueError(f"frame of user {frame.user_id} in {frame.frame_id} does not belong "
                             f"to this recording (user {self.user_id} in {self.frame_id})")
        if self._frames and frame.stamp_ns <= self._frames[-1].stamp_ns:
            raise ValueError(f"frame stamps must increase ({frame.stamp_ns} after "
                             f"{self._frames[-1].stamp_ns})")
        self.user_id = frame.user_id
        self._frames.append(frame)
        self._labels.append(self.label)

    def to_sequence(self) -> Sequence:
        if not self._frames:
            raise ValueError("nothing recorded")
        start = self._frames[0].stamp_ns
        valid = np.array([f.valid for f in self._frames], dtype=bool)
        positions = np.array([f.positions for f in self._frames], dtype=float)
        positions_torso = np.array([f.positions_torso for f in self._frames], dtype=float)
        ok = valid[..., None] & np.isfinite(positions) & np.isfinite(positions_torso)
        valid &= ok.all(axis=-1)
        return Sequence(
            positions=np.where(valid[..., None], positions, 0.0),
            positions_torso=np.where(valid[..., None], positions_torso, 0.0),
            valid=valid,
            times=np.array([(f.stamp_ns - start) / NS_PER_S for f in self._frames]),
            labels=np.array(self._labels, dtype=object),
            subject=self.subject, activity=self.activity, joint_model=OPENNI15.name,
            frame_id=self.frame_id, rate_hz=self.rate_hz, source=self.source,
            extra={"user_id": str(self.user_id), "start_stamp_ns": str(start)})

    def save(self, path) -> int:
        """Write the recording atomically to ``path``; returns the number of frames (0: none)."""
        if not self._frames:
            return 0
        write_sequence(path, self.to_sequence())
        return len(self._frames)


def part_path(path: str, part: int) -> str:
    """``walk.alseq`` for part 1, then ``walk-2.alseq``, ``walk-3.alseq`` ..."""
    if part <= 1:
        return path
    stem = path[:-len(SUFFIX)] if path.endswith(SUFFIX) else path
    return f"{stem}-{part}{SUFFIX}"


class RecordingSession:
    """The recorder node's logic: one file per followed user, saved atomically.

    When the stream switches to another user, the current file is saved and a new part
    (``<name>-2.alseq`` ...) starts, because a sequence holds one person. :meth:`autosave`
    rewrites the current part (atomically) so a crash loses at most one autosave period;
    :meth:`close` saves it one last time (the node calls it on Ctrl-C).
    """

    def __init__(self, path: str, subject: str, activity: str, frame_id: str = "openni_depth_frame",
                 rate_hz: float = 30.0, source: str = "skeleton_recorder"):
        path = os.fspath(path)
        if not path.endswith(SUFFIX):
            raise ValueError(f"the output file must end with {SUFFIX}: {path}")
        self.path = path
        self._args = dict(subject=subject, activity=activity, frame_id=frame_id,
                          rate_hz=rate_hz, source=source)
        self.part = 1
        self.recorder = SequenceRecorder(**self._args)
        self.saved: List[str] = []

    @property
    def current_path(self) -> str:
        return part_path(self.path, self.part)

    def add(self, frame: SkeletonFrame) -> None:
        if len(self.recorder) and not self.recorder.accepts(frame):
            label = self.recorder.label
            self._save_current()
            self.part += 1
            self.recorder = SequenceRecorder(**self._args)
            self.recorder.set_label(label)
        self.recorder.add(frame)

    def set_label(self, label: str) -> None:
        self.recorder.set_label(label)

    def _save_current(self) -> int:
        n = self.recorder.save(self.current_path)
        if n and self.current_path not in self.saved:
            self.saved.append(self.current_path)
        return n

    def autosave(self) -> int:
        return self._save_current()

    def close(self) -> List[str]:
        """Save the current part; returns every file written."""
        self._save_current()
        return list(self.saved)
