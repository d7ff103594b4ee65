"""The incident journal, the alert book (repeat, acknowledge, restore) and the notifier."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from assisted_living import reaction as rx
from assisted_living.reaction import (AlertBook, CallForHelp, IncidentJournal, JournalError,
                                      Notifier, NotifierResult)

from conftest import REPO

NOTIFY_TO_FILE = str(REPO / "test" / "notify_to_file")


def _call(answer="yes", label="falling down"):
    activity = rx.ActivityEvent(label, 0.83, True, user_id=3, class_names=("falling down", "walking"),
                                posteriors=(0.83, 0.17), stamp=1234.5)
    return CallForHelp(activity, answer, f"answered {answer!r}" if answer else "no answer within 10 s")


class Clock:
    def __init__(self, t=1.7e9):
        self.t = t

    def __call__(self):
        self.t += 1.0
        return self.t


def _ids():
    counter = iter(range(1, 1000))
    return lambda wall: f"inc-{next(counter)}"


def _book(path, period=60.0):
    return AlertBook(IncidentJournal(path), period, wall_clock=Clock(), id_factory=_ids())


def _lines(path):
    return [json.loads(line) for line in open(path, encoding="utf-8").read().splitlines()]


# --- journal ---------------------------------------------------------------------------

def test_append_fsyncs_each_record_and_the_new_folder(tmp_path, monkeypatch):
    path = tmp_path / "sub" / "incidents.jsonl"
    synced = []
    real_fsync = os.fsync

    def fsync(fd):
        synced.append(os.path.realpath(f"/proc/self/fd/{fd}"))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    journal = IncidentJournal(path)
    journal.append({"type": "incident", "id": "a", "time": 1.0, "activity": "falling down",
                    "answer": "", "reason": "r"})
    assert str(path) in synced and str(path.parent) in synced  # file, then its new directory entry
    before = len(synced)
    journal.append({"type": "acknowledgement", "id": "a", "time": 2.0, "by": "me"})
    assert synced[before:] == [str(path)]  # every append is synced before it returns
    assert [r["type"] for r in _lines(path)] == ["incident", "acknowledgement"]


def test_append_is_visible_to_a_reader_at_once(tmp_path):
    path = tmp_path / "j.jsonl"
    journal = IncidentJournal(path)
    journal.append({"type": "acknowledgement", "id": "a", "time": 2.0, "by": "me"})
    assert IncidentJournal(path).read() == ([{"type": "acknowledgement", "id": "a", "time": 2.0, "by": "me"}], [])


def test_corrupt_lines_are_reported_and_skipped_never_losing_the_rest(tmp_path):
    path = tmp_path / "j.jsonl"
    good = [{"type": "incident", "id": f"i{k}", "time": float(k), "activity": "falling down",
             "answer": "yes", "reason": "r"} for k in range(3)]
    lines = [json.dumps(good[0]), "{not json", json.dumps(good[1]), "[1, 2]",
             json.dumps({"type": "party", "id": "x", "time": 1}),
             json.dumps({"type": "incident", "id": "y", "time": 1}),
             json.dumps({"type": "acknowledgement", "id": "", "time": 1, "by": "me"}),
             json.dumps({"type": "acknowledgement", "id": "z", "time": "noon", "by": "me"}),
             "", json.dumps(good[2])]
    path.write_bytes(("\n".join(lines) + "\n").encode() + b"\xff\xfe\n")
    records, errors = IncidentJournal(path).read()
    assert records == good
    assert len(errors) == 7
    for number, text in [(2, "not a JSON record"), (4, "not a JSON object"), (5, "unknown record type 'party'"),
                         (6, "incident record without activity, answer, reason"), (7, "bad id ''"),
                         (8, "bad time 'noon'"), (11, "not a JSON record")]:
        assert any(e.startswith(f"{path}:{number}: ") and text in e for e in errors), (number, errors)


def test_a_torn_last_line_does_not_swallow_the_next_record(tmp_path):
    path = tmp_path / "j.jsonl"
    journal = IncidentJournal(path)
    journal.append({"type": "acknowledgement", "id": "a", "time": 1.0, "by": "me"})
    with open(path, "ab") as f:
        f.write(b'{"type": "incident", "id": "b", "ti')  # power cut mid-write
    journal.append({"type": "acknowledgement", "id": "c", "time": 3.0, "by": "me"})
    records, errors = journal.read()
    assert [r["id"] for r in records] == ["a", "c"] and len(errors) == 1 and ":2:" in errors[0]


def test_missing_journal_reads_empty_and_unwritable_is_a_clear_error(tmp_path):
    assert IncidentJournal(tmp_path / "none.jsonl").read() == ([], [])
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(JournalError, match=f"journal {blocker}/j.jsonl is not writable"):
        IncidentJournal(blocker / "j.jsonl").check_writable()
    ok = IncidentJournal(tmp_path / "new" / "j.jsonl")
    ok.check_writable()
    assert os.path.exists(ok.path)


def test_open_incident_records():
    inc = lambda i: {"type": "incident", "id": i, "time": 1.0, "activity": "a", "answer": "", "reason": ""}
    ack = lambda i: {"type": "acknowledgement", "id": i, "time": 2.0, "by": "x"}
    records = [inc("a"), inc("b"), ack("a"), inc("c"), inc("b"), {"type": "notification", "id": "c",
                                                                   "time": 3.0, "ok": True}]
    assert [r["id"] for r in rx.open_incident_records(records)] == ["b", "c"]


# --- alert book: raise, repeat, acknowledge, restore -----------------------------------

def test_incident_record_has_time_activity_posteriors_answer_and_id(tmp_path):
    path = tmp_path / "j.jsonl"
    book = _book(path)
    incident, error = book.raise_incident(_call("please help me"))
    assert error == ""
    [record] = _lines(path)
    assert record["type"] == "incident" and record["id"] == incident.id == "inc-1"
    assert record["activity"] == "falling down" and record["answer"] == "please help me"
    assert record["posteriors"] == [0.83, 0.17] and record["class_names"] == ["falling down", "walking"]
    assert record["time"] == incident.time and record["time_iso"].endswith("Z")
    assert record["user_id"] == 3 and record["confidence"] == 0.83 and record["decision_stamp"] == 1234.5


def test_default_incident_ids_are_unique_and_dated():
    ids = {rx.new_incident_id(1.7e9) for _ in range(100)}
    assert len(ids) == 100 and all(i.startswith("20231114T221320Z-") for i in ids)


def test_alert_repeats_every_period_until_acknowledged(tmp_path):
    path = tmp_path / "j.jsonl"
    book = _book(path, period=30.0)
    incident, _ = book.raise_incident(_call())
    [first] = book.due(100.0)
    assert first.id == incident.id and first.repeat == 0
    assert book.due(100.0) == [] and book.due(129.9) == []
    [second] = book.due(130.0)
    assert second.repeat == 1
    assert [i.repeat for i in book.due(165.0)] == [2]
    closed, error = book.acknowledge(incident.id, by="nurse")
    assert [i.id for i in closed] == [incident.id] and error == ""
    assert book.due(1000.0) == [] and book.open_incidents == []
    ack = _lines(path)[-1]
    assert ack["type"] == "acknowledgement" and ack["id"] == incident.id and ack["by"] == "nurse"


def test_acknowledge_by_id_all_or_unknown(tmp_path):
    book = _book(tmp_path / "j.jsonl")
    a, _ = book.raise_incident(_call())
    b, _ = book.raise_incident(_call(""))
    c, _ = book.raise_incident(_call())
    assert book.acknowledge("nope") == ([], "")
    assert [i.id for i in book.acknowledge(b.id)[0]] == [b.id]
    assert book.acknowledge(b.id) == ([], "")  # twice: nothing left to close
    assert [i.id for i in book.acknowledge("", by="")[0]] == [a.id, c.id]
    assert book.open_incidents == []
    acks = [r for r in _lines(tmp_path / "j.jsonl") if r["type"] == "acknowledgement"]
    assert [r["id"] for r in acks] == [b.id, a.id, c.id] and acks[-1]["by"] == "unknown"


def test_restart_restores_and_resends_unacknowledged_alerts(tmp_path):
    path = tmp_path / "j.jsonl"
    book = _book(path)
    kept, _ = book.raise_incident(_call("yes"))
    closed, _ = book.raise_incident(_call(""))
    book.due(0.0)
    book.acknowledge(closed.id)
    with open(path, "a") as f:
        f.write("garbage from a crash\n")
    # the node restarts: a new book on the same journal
    again = AlertBook(IncidentJournal(path), 60.0)
    errors = again.restore()
    assert len(errors) == 1 and "not a JSON record" in errors[0]
    [restored] = again.open_incidents
    assert restored.id == kept.id and restored.restored and restored.answer == "yes"
    assert restored.posteriors == [0.83, 0.17] and restored.activity == "falling down"
    [sent] = again.due(5.0)  # re-sent at once after the restart
    assert sent.id == kept.id and sent.payload()["restored"] is True
    again.acknowledge(kept.id, by="doctor")
    third = AlertBook(IncidentJournal(path), 60.0)
    assert third.restore() == [errors[0]] and third.open_incidents == []


def test_a_crash_during_the_help_dialogue_becomes_an_incident_at_restart(tmp_path):
    path = tmp_path / "j.jsonl"
    book = _book(path)
    qid, error = book.open_question(_call().activity)
    assert error == "" and _lines(path)[-1] == {
        "type": "question", "id": qid, "time": _lines(path)[-1]["time"], "time_iso": _lines(path)[-1]["time_iso"],
        "activity": "falling down", "user_id": 3, "confidence": 0.83, "class_names": ["falling down", "walking"],
        "posteriors": [0.83, 0.17], "decision_stamp": 1234.5}
    # killed before any answer: the restart calls for help, as silence would have
    again = AlertBook(IncidentJournal(path), 60.0)
    assert again.restore() == []
    [incident] = again.open_incidents
    assert incident.reason == rx.RESTARTED_DURING_DIALOGUE and incident.answer == ""
    assert incident.question_id == qid and incident.restored and incident.posteriors == [0.83, 0.17]
    assert [r["type"] for r in _lines(path)] == ["question", "incident"]
    # a second restart does not turn the same question into a second incident
    third = AlertBook(IncidentJournal(path), 60.0)
    third.restore()
    assert [i.id for i in third.open_incidents] == [incident.id]


def test_answered_questions_are_not_incidents_at_restart(tmp_path):
    path = tmp_path / "j.jsonl"
    book = _book(path)
    book.open_question(_call().activity)
    assert book.close_question("no") == ""
    assert book.close_question("no") == ""  # nothing open: nothing written
    qid, _ = book.open_question(_call().activity)
    incident, _ = book.raise_incident(_call("yes"))
    assert incident.question_id == qid and _lines(path)[-1]["question_id"] == qid
    book.acknowledge(incident.id)
    assert [r["type"] for r in _lines(path)] == ["question", "answer", "question", "incident", "acknowledgement"]
    again = AlertBook(IncidentJournal(path), 60.0)
    assert again.restore() == [] and again.open_incidents == []


def test_a_journal_that_cannot_be_written_never_stops_the_alert(tmp_path):
    class BrokenJournal(IncidentJournal):
        def append(self, record):
            raise OSError(28, "No space left on device")

    book = AlertBook(BrokenJournal(tmp_path / "j.jsonl"), 10.0)
    incident, error = book.raise_incident(_call())
    assert "No space left on device" in error
    assert [i.id for i in book.due(0.0)] == [incident.id]
    closed, error = book.acknowledge(incident.id)
    assert closed and "No space left" in error and book.open_incidents == []


def test_notifications_are_journaled(tmp_path):
    path = tmp_path / "j.jsonl"
    book = _book(path)
    incident, _ = book.raise_incident(_call())
    [sent] = book.due(0.0)
    assert book.record_notification(sent, NotifierResult(False, 3, "exit 3")) == ""
    note = _lines(path)[-1]
    assert note["type"] == "notification" and note["id"] == incident.id and note["ok"] is False
    assert note["returncode"] == 3 and note["repeat"] == 0
    assert [r["id"] for r in rx.open_incident_records(IncidentJournal(path).read()[0])] == [incident.id]


def test_repeat_period_must_be_positive(tmp_path):
    with pytest.raises(ValueError, match="repeat_period"):
        AlertBook(IncidentJournal(tmp_path / "j"), 0)


# --- notifier --------------------------------------------------------------------------

def _payload(tmp_path):
    book = _book(tmp_path / "j.jsonl")
    book.raise_incident(_call())
    [incident] = book.due(0.0)
    return incident.payload()


def test_notifier_runs_the_command_with_the_incident_on_stdin_and_env(tmp_path):
    out = tmp_path / "notified" / "out.jsonl"
    payload = _payload(tmp_path)
    result = Notifier([NOTIFY_TO_FILE, str(out)], timeout=30).notify(payload)
    assert result.ok and result.returncode == 0 and "notified inc-1" in result.message
    [line] = _lines(out)
    assert line["id"] == "inc-1" and line["env_id"] == "inc-1" and line["env_repeat"] == "0"
    assert line["env_incident_matches"] is True
    assert line["activity"] == "falling down" and line["posteriors"] == [0.83, 0.17]


def test_notifier_without_command_only_logs(tmp_path):
    result = Notifier([], 5).notify(_payload(tmp_path))
    assert result.ok and result.returncode is None and "only logged" in result.message


def test_notifier_failures(tmp_path):
    payload = _payload(tmp_path)
    failed = Notifier([NOTIFY_TO_FILE, str(tmp_path / "o"), "--exit", "3"], 30).notify(payload)
    assert not failed.ok and failed.returncode == 3 and "exited with 3" in failed.message
    missing = Notifier([str(tmp_path / "no-such-notifier")], 5).notify(payload)
    assert not missing.ok and "cannot run" in missing.message


def test_notifier_timeout_kills_the_command(tmp_path):
    out = tmp_path / "slow.jsonl"
    start = time.monotonic()
    result = Notifier([NOTIFY_TO_FILE, str(out), "--sleep", "60"], timeout=0.5).notify(_payload(tmp_path))
    assert not result.ok and "killed after 0.5 s" in result.message
    assert time.monotonic() - start < 30  # generous: it must not wait the 60 s
    time.sleep(0.2)
    assert not out.exists()


@pytest.mark.parametrize("command, timeout", [("notify-caregiver", 5), ([""], 5), ([1], 5),
                                              (["x"], 0), (["x"], True)])
def test_notifier_bad_parameters(command, timeout):
    with pytest.raises(ValueError):
        Notifier(command, timeout)


# --- `assisted-living reactions` -------------------------------------------------------

def test_cli_checks_tables_and_lists_journals(tmp_path, capsys):
    from assisted_living.cli import main
    assert main(["reactions", "--check", str(REPO / "config" / "reactions.yaml")]) == 0
    assert "falling down: ask_for_help" in capsys.readouterr().out
    bad = tmp_path / "bad.yaml"
    bad.write_text("activities: {runing: {action: warn}}\n")
    assert main(["reactions", "--check", str(bad)]) == 1
    assert "did you mean 'running'" in capsys.readouterr().out
    path = tmp_path / "j.jsonl"
    book = _book(path)
    a, _ = book.raise_incident(_call("yes"))
    b, _ = book.raise_incident(_call(""))
    book.acknowledge(a.id, by="nurse")
    assert main(["reactions", "--journal", str(path), "--open"]) == 0
    out = capsys.readouterr().out
    assert b.id in out and a.id not in out and "1 open" in out
    with open(path, "a") as f:
        f.write("{broken\n")
    assert main(["reactions", "--journal", str(path)]) == 1
    out = capsys.readouterr().out
    assert "acknowledged by nurse" in out and "no answer" in out and "1 line(s) skipped" in out


# --- the journal under process faults ----------------------------------------------------

def _record(k):
    return {"type": "incident", "id": f"i{k}", "time": float(k), "activity": "falling down",
            "answer": "", "reason": "r" * (k % 7)}


def test_each_record_is_one_write_of_its_whole_line(tmp_path, monkeypatch):
    path = tmp_path / "j.jsonl"
    journal = IncidentJournal(path)
    journal.append(_record(0))
    with open(path, "ab") as f:
        f.write(b'{"type": "incid')  # torn by a power cut
    writes = []
    real_write = os.write

    def write(fd, data):
        writes.append(bytes(data))
        return real_write(fd, data)

    monkeypatch.setattr(os, "write", write)
    journal.append(_record(1))
    journal.append(_record(2))
    # the newline that ends the torn line travels in the same write as the record after it
    assert writes == [b"\n" + json.dumps(_record(1), sort_keys=True).encode() + b"\n",
                      json.dumps(_record(2), sort_keys=True).encode() + b"\n"]


def test_a_journal_cut_anywhere_in_its_last_line_reads_back_every_whole_record(tmp_path):
    path = tmp_path / "j.jsonl"
    journal = IncidentJournal(path)
    for k in range(3):
        journal.append(_record(k))
    whole = path.read_bytes()
    start_of_last = whole.rindex(b"\n", 0, len(whole) - 1) + 1
    for cut in range(start_of_last + 1, len(whole) - 1):  # every byte inside the last line
        path.write_bytes(whole[:cut])
        records, errors = journal.read()
        assert records == [_record(0), _record(1)], cut
        assert len(errors) == 1 and errors[0].startswith(f"{path}:3: torn last line"), (cut, errors)
        journal.append(_record(9))  # the next record after the crash is whole and readable
        records, errors = journal.read()
        assert records == [_record(0), _record(1), _record(9)] and len(errors) == 1, cut
        assert f"{path}:3: not a JSON record" in errors[0], cut
    path.write_bytes(whole[:start_of_last])  # cut exactly between two records: nothing torn
    assert journal.read() == ([_record(0), _record(1)], [])


_WRITER = """
import sys
from assisted_living.reaction.journal import IncidentJournal
journal = IncidentJournal(sys.argv[1])
k = 0
while True:
    journal.append({"type": "incident", "id": f"i{k}", "time": float(k), "activity": "falling down",
                    "answer": "", "reason": "x" * (k % 5000)})
    print(k, flush=True)   # record k is in the journal
    k += 1
"""


def test_a_writer_killed_mid_stream_leaves_every_record_it_wrote_readable(tmp_path):
    path = tmp_path / "j.jsonl"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    writer = subprocess.Popen([sys.executable, "-c", _WRITER, str(path)], stdout=subprocess.PIPE,
                              text=True, env=env)
    try:
        done = -1
        while done < 200:  # long records (up to 5 kB): the kill lands during a write or an fsync
            line = writer.stdout.readline()
            assert line, "the writer died on its own"
            done = int(line)
        writer.send_signal(signal.SIGKILL)
        writer.wait(timeout=30)
        done = max([done] + [int(x) for x in writer.stdout.read().split()])
    finally:
        writer.kill()
        writer.stdout.close()
    records, errors = IncidentJournal(path).read()
    assert errors == []  # kill -9 cannot tear a single write()
    assert [r["id"] for r in records][:done + 1] == [f"i{k}" for k in range(done + 1)]
    assert len(records) in (done + 1, done + 2)  # at most the record being written when killed
