"""The incident journal: an append-only JSON-lines file of help questions and answers,
incidents, acknowledgements and notifications. Each record is one write() of its whole line
on an O_APPEND descriptor, then fsync, so a kill -9 leaves whole records; a line torn by a
power cut, or any corrupt line, is reported and skipped."""
import json
import os
import threading
import time
from typing import List, Sequence, Tuple

class JournalError(OSError):
    """The journal cannot be opened or written."""


INCIDENT = "incident"
ACKNOWLEDGEMENT = "acknowledgement"
NOTIFICATION = "notification"
QUESTION = "question"
ANSWER = "answer"
_RECORD_FIELDS = {
    INCIDENT: ("id", "time", "activity", "answer", "reason"),
    ACKNOWLEDGEMENT: ("id", "time", "by"),
    NOTIFICATION: ("id", "time", "ok"),
    QUESTION: ("id", "time", "activity"),
    ANSWER: ("id", "time", "answer"),
}
RESTARTED_DURING_DIALOGUE = "the reaction node restarted during the help dialogue, no answer recorded"


class IncidentJournal:
    """Append-only JSON-lines file: one record per line, each written by one write() and fsynced.

    Records have a ``type`` (question, answer, incident, acknowledgement, notification) and an
    ``id`` (of the question or the incident).
    Reading reports each unreadable line (with its number) and keeps every other one.
    """

    def __init__(self, path):
        self.path = os.fspath(path)
        self._lock = threading.Lock()

    def check_writable(self) -> None:
        """Create the journal (and its folder) if needed; raise JournalError if it cannot be written."""
        try:
            os.close(self._open_for_append())
        except OSError as e:
            raise JournalError(e.errno, f"journal {self.path} is not writable: {e.strerror}") from e

    def _open_for_append(self) -> int:
        """A read-write O_APPEND descriptor; a new file and its directory entry are fsynced."""
        folder = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(folder, exist_ok=True)
        created = not os.path.exists(self.path)
        fd = os.open(self.path, os.O_RDWR | os.O_APPEND | os.O_CREAT, 0o644)
        if created:
            try:
                os.fsync(fd)
                dir_fd = os.open(folder, os.O_RDONLY)
                try:
                    os.fsync(dir_fd)
                finally:
                    os.close(dir_fd)
            except OSError:
                os.close(fd)
                raise
        return fd

    def append(self, record: dict) -> None:
        """Write ``record`` as one line with a single write(), then fsync, before returning.

        With O_APPEND the kernel places the whole buffer at the end of the file in one step, so
        a process killed at any point leaves either the whole record or none of it. A last line
        without its newline (a power cut mid-write) gets one first, in the same write, so the
        torn line never swallows this record."""
        line = json.dumps(record, sort_keys=True, ensure_ascii=False, allow_nan=False)
        data = line.encode("utf-8") + b"\n"
        with self._lock:
            fd = self._open_for_append()
            try:
                size = os.fstat(fd).st_size
                if size > 0 and os.pread(fd, 1, size - 1) != b"\n":
                    data = b"\n" + data
                _write_whole(fd, data)
                os.fsync(fd)
            finally:
                os.close(fd)

    def read(self) -> Tuple[List[dict], List[str]]:
        """Every valid record in file order, and one error string per line skipped."""
        records, errors = [], []
        try:
            with open(self.path, "rb") as f:
                raw_lines = f.read().split(b"\n")
        except FileNotFoundError:
            return records, errors
        torn = len(raw_lines)  # split() leaves b"" last when the file ends with a newline
        for number, raw in enumerate(raw_lines, start=1):
            if not raw.strip():
                continue
            try:
                record = json.loads(raw.decode("utf-8"))
            except (UnicodeDecodeError, ValueError) as e:
                what = "torn last line (a write cut short)" if number == torn else "not a JSON record"
                errors.append(f"{self.path}:{number}: {what} ({e}), skipped")
                continue
            problem = _record_problem(record)
            if problem:
                errors.append(f"{self.path}:{number}: {problem}, skipped")
                continue
            records.append(record)
        return records, errors


def _write_whole(fd: int, data: bytes) -> None:
    """write() until all of ``data`` is written (a regular file takes it in one call unless
    the disk is full or a signal interrupts it)."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _record_problem(record) -> str:
    if not isinstance(record, dict):
        return "not a JSON object"
    kind = record.get("type")
    if kind not in _RECORD_FIELDS:
        return f"unknown record type {kind!r}"
    missing = [k for k in _RECORD_FIELDS[kind] if k not in record]
    if missing:
        return f"{kind} record without {', '.join(missing)}"
    if not isinstance(record["id"], str) or not record["id"]:
        return f"{kind} record with a bad id {record['id']!r}"
    if not isinstance(record["time"], (int, float)) or isinstance(record["time"], bool):
        return f"{kind} record with a bad time {record['time']!r}"
    return ""


def unresolved_question_records(records: Sequence[dict]) -> List[dict]:
    """The help questions with neither an answer record nor an incident that names them."""
    resolved = {r["id"] for r in records if r["type"] == ANSWER}
    resolved |= {r.get("question_id") for r in records if r["type"] == INCIDENT}
    return [r for r in records if r["type"] == QUESTION and r["id"] not in resolved]


def open_incident_records(records: Sequence[dict]) -> List[dict]:
    """The incident records with no acknowledgement after them, oldest first."""
    acknowledged = {r["id"] for r in records if r["type"] == ACKNOWLEDGEMENT}
    seen, result = set(), []
    for r in records:
        if r["type"] == INCIDENT and r["id"] not in acknowledged and r["id"] not in seen:
            seen.add(r["id"])
            result.append(r)
    return result


def iso_utc(t: float) -> str:
    """Unix seconds as the journal's ``time_iso`` (UTC, milliseconds)."""
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + f".{int((t % 1) * 1000):03d}Z"
