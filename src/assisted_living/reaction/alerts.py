"""Incidents and their alerts: the open incidents, their repeat schedule and acknowledgement,
journaled as they happen and restored from the journal at start."""
import time
import uuid
from dataclasses import dataclass, field, replace
from typing import Callable, Dict, List, Optional, Tuple

from .journal import (ACKNOWLEDGEMENT, ANSWER, INCIDENT, NOTIFICATION, QUESTION,
                      RESTARTED_DURING_DIALOGUE, IncidentJournal, iso_utc, open_incident_records,
                      unresolved_question_records)
from .machine import ActivityEvent, CallForHelp
from .notifier import NotifierResult

def new_incident_id(wall_time: float) -> str:
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(wall_time)) + "-" + uuid.uuid4().hex[:8]


@dataclass
class Incident:
    """One call for help. ``time`` is wall-clock Unix seconds; the rest is the journal record."""
    id: str
    time: float
    activity: str
    answer: str
    reason: str
    user_id: int = 0
    confidence: float = 0.0
    class_names: List[str] = field(default_factory=list)
    posteriors: List[float] = field(default_factory=list)
    decision_stamp: float = 0.0
    question_id: str = ""             # the journaled help question that led to it
    restored: bool = False            # read back from the journal at start
    repeat: int = 0                   # alerts sent so far for this incident
    last_sent: Optional[float] = None  # machine clock of the last alert

    def to_record(self) -> dict:
        return {"type": INCIDENT, "id": self.id, "time": self.time, "time_iso": iso_utc(self.time),
                "activity": self.activity, "answer": self.answer, "reason": self.reason,
                "user_id": self.user_id, "confidence": self.confidence,
                "class_names": list(self.class_names), "posteriors": list(self.posteriors),
                "decision_stamp": self.decision_stamp, "question_id": self.question_id}

    @classmethod
    def from_record(cls, r: dict) -> "Incident":
        return cls(id=r["id"], time=float(r["time"]), activity=str(r["activity"]),
                   answer=str(r["answer"]), reason=str(r["reason"]), user_id=int(r.get("user_id", 0)),
                   confidence=float(r.get("confidence", 0.0)),
                   class_names=[str(x) for x in r.get("class_names", [])],
                   posteriors=[float(x) for x in r.get("posteriors", [])],
                   decision_stamp=float(r.get("decision_stamp", 0.0)),
                   question_id=str(r.get("question_id", "")), restored=True)

    def payload(self) -> dict:
        """What the notifier gets: the record plus the alert's repeat count."""
        data = self.to_record()
        del data["type"]
        data.update(repeat=self.repeat, restored=self.restored)
        return data


def _activity_fields(a: Optional[ActivityEvent]) -> dict:
    if a is None:
        return dict(activity="", user_id=0, confidence=0.0, class_names=[], posteriors=[],
                    decision_stamp=0.0)
    return dict(activity=a.label, user_id=a.user_id, confidence=a.confidence,
                class_names=list(a.class_names), posteriors=list(a.posteriors), decision_stamp=a.stamp)


class AlertBook:
    """The open incidents: journaled when raised, re-alerted every ``repeat_period`` s until
    acknowledged, restored from the journal by ``restore()``.

    ``now`` is the caller's monotonic clock (the repeat schedule); journal times come from
    ``wall_clock``. A journal that cannot be written never stops an alert: the error is
    returned for logging and the incident stays open in memory.
    """

    def __init__(self, journal: IncidentJournal, repeat_period: float,
                 wall_clock: Callable[[], float] = time.time,
                 id_factory: Callable[[float], str] = new_incident_id):
        if not (isinstance(repeat_period, (int, float)) and repeat_period > 0):
            raise ValueError(f"repeat_period must be > 0 s, got {repeat_period!r}")
        self.journal = journal
        self.repeat_period = float(repeat_period)
        self.wall_clock = wall_clock
        self.id_factory = id_factory
        self._open: Dict[str, Incident] = {}
        self._question = ""  # id of the help question asked and not yet resolved

    @property
    def open_incidents(self) -> List[Incident]:
        return list(self._open.values())

    def restore(self) -> List[str]:
        """Load every unacknowledged incident of the journal, and turn every help question left
        without answer or incident (the node died mid-dialogue) into a new incident, as silence
        would have. Returns the skipped-line and journal errors."""
        records, errors = self.journal.read()
        for r in open_incident_records(records):
            try:
                incident = Incident.from_record(r)
            except (TypeError, ValueError) as e:
                errors.append(f"{self.journal.path}: incident {r['id']}: unusable record ({e}), skipped")
                continue
            self._open.setdefault(incident.id, incident)
        for q in unresolved_question_records(records):
            try:
                fields = dict(activity=str(q["activity"]), user_id=int(q.get("user_id", 0)),
                              confidence=float(q.get("confidence", 0.0)),
                              class_names=[str(x) for x in q.get("class_names", [])],
                              posteriors=[float(x) for x in q.get("posteriors", [])],
                              decision_stamp=float(q.get("decision_stamp", 0.0)))
            except (TypeError, ValueError) as e:
                fields = dict(activity=str(q.get("activity", "")))
                errors.append(f"{self.journal.path}: question {q['id']}: partly unusable ({e})")
            wall = float(self.wall_clock())
            incident = Incident(id=self.id_factory(wall), time=wall, answer="",
                                reason=RESTARTED_DURING_DIALOGUE, question_id=q["id"], restored=True,
                                **fields)
            self._open[incident.id] = incident
            error = self._append(incident.to_record())
            if error:
                errors.append(error)
        return errors

    def open_question(self, activity: ActivityEvent) -> Tuple[str, str]:
        """Journal that the help question is asked about ``activity``; returns its id and a
        journal error ("" when written). The next incident or ``close_question`` resolves it."""
        wall = float(self.wall_clock())
        self._question = self.id_factory(wall)
        record = {"type": QUESTION, "id": self._question, "time": wall, "time_iso": iso_utc(wall),
                  **_activity_fields(activity)}
        return self._question, self._append(record)

    def close_question(self, answer: str) -> str:
        """Journal the 'no' answer to the open question (nothing if none is open)."""
        if not self._question:
            return ""
        wall = float(self.wall_clock())
        record = {"type": ANSWER, "id": self._question, "time": wall, "time_iso": iso_utc(wall),
                  "answer": answer}
        self._question = ""
        return self._append(record)

    def raise_incident(self, call: CallForHelp) -> Tuple[Incident, str]:
        """Journal a new incident (resolving the open question); returns it and a journal error
        ("" when written)."""
        wall = float(self.wall_clock())
        incident = Incident(id=self.id_factory(wall), time=wall, answer=call.answer, reason=call.reason,
                            question_id=self._question, **_activity_fields(call.activity))
        self._question = ""
        self._open[incident.id] = incident
        return incident, self._append(incident.to_record())

    def due(self, now: float) -> List[Incident]:
        """The incidents whose alert must be sent now (never sent, or sent ``repeat_period`` ago);
        marks them sent."""
        result = []
        for incident in self._open.values():
            if incident.last_sent is None or now - incident.last_sent >= self.repeat_period:
                incident.last_sent = float(now)
                result.append(replace(incident))
                incident.repeat += 1
        return result

    def acknowledge(self, incident_id: str = "", by: str = "") -> Tuple[List[Incident], str]:
        """Close one incident (or every open one when ``incident_id`` is empty) and journal it.
        Returns the closed incidents and a journal error ("" when written); an unknown id closes
        nothing."""
        ids = [incident_id] if incident_id else list(self._open)
        closed, errors = [], []
        for i in ids:
            incident = self._open.pop(i, None)
            if incident is None:
                continue
            wall = float(self.wall_clock())
            error = self._append({"type": ACKNOWLEDGEMENT, "id": i, "time": wall,
                                  "time_iso": iso_utc(wall), "by": by or "unknown"})
            if error:
                errors.append(error)
            closed.append(incident)
        return closed, "; ".join(errors)

    def record_notification(self, incident: Incident, result: NotifierResult) -> str:
        wall = float(self.wall_clock())
        return self._append({"type": NOTIFICATION, "id": incident.id, "time": wall,
                             "time_iso": iso_utc(wall), "repeat": incident.repeat,
                             "ok": result.ok, "returncode": result.returncode,
                             "message": result.message})

    def _append(self, record) -> str:
        try:
            self.journal.append(record)
            return ""
        except (OSError, ValueError) as e:
            return f"journal {self.journal.path}: could not write a {record['type']} record: {e}"
