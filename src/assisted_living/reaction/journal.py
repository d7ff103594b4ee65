"""The incident journal: an append-only JSON-lines file of help questions and answers,
incidents, acknowledgements and notifications, each line flushed and fsynced; a corrupt line
is reported and skipped."""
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
    """Append-only JSON-lines file: one record per line, each flushed and fsynced.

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
            self._open_for_append().close()
        except OSError as e:
            raise JournalError(e.errno, f"journal {self.path} is not writable: {e.strerror}") from e

    def _open_for_append(self):
        folder = os.path.dirname(os.path.abspath(self.path))
        os.makedirs(folder, exist_ok=True)
        created = not os.path.exists(self.path)
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        f = os.fdopen(fd, "ab")
        if created:
            os.fsync(fd)
            dir_fd = os.open(folder, os.O_RDONLY)
            try:
                os.fsync(dir_fd)
            finally:
                os.close(dir_fd)
        return f

    def append(self, record: dict) -> None:
        """Write ``record`` as one line, flush and fsync before returning."""
        line = json.dumps(record, sort_keys=True, ensure_ascii=False, allow_nan=False)
        with self._lock, self._open_for_append() as f:
            # A crash mid-write can leave a last line without its newline: start a new one.
            if f.tell() > 0 and not self._ends_with_newline():
                f.write(b"\n")
            f.write(line.encode("utf-8") + b"\n")
            f.flush()
            os.fsync(f.fileno())

    def _ends_with_newline(self) -> bool:
        with open(self.path, "rb") as r:
            r.seek(-1, os.SEEK_END)
            return r.read(1) == b"\n"

    def read(self) -> Tuple[List[dict], List[str]]:
        """Every valid record in file order, and one error string per line skipped."""
        records, errors = [], []
        try:
            with open(self.path, "rb") as f:
                raw_lines = f.read().split(b"\n")
        except FileNotFoundError:
            return records, errors
        for number, raw in enumerate(raw_lines, start=1):
            if not raw.strip():
                continue
            try:
                record = json.loads(raw.decode("utf-8"))
            except (UnicodeDecodeError, ValueError) as e:
                errors.append(f"{self.path}:{number}: not a JSON record ({e}), skipped")
                continue
            problem = _record_problem(record)
            if problem:
                errors.append(f"{self.path}:{number}: {problem}, skipped")
                continue
            records.append(record)
        return records, errors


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
