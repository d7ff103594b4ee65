"""Security: no text reaches a shell, model files are never unpickled, and the
journal and the alerts hold only the decision and its figures (README, "Security")."""
import ast
import hashlib
import json
import os
import pathlib
import pickle
import shutil
import sys

import numpy as np
import pytest

from conftest import REPO
from test_reaction_calls import Clock
from test_reaction_runner import RunnerPorts, Workers

from assisted_living.model import ActivityModel, ModelError
from assisted_living.reaction import (CALLING_FOR_HELP, WAITING_FOR_ANSWER, ActivityEvent, AlertBook,
                                      IncidentJournal, Notifier, ReactionNodeConfig, ReactionRunner,
                                      ReactionTable)

LIBRARY = REPO / "src" / "assisted_living"
SOURCES = sorted(LIBRARY.rglob("*.py")) + sorted(p for p in (REPO / "nodes").iterdir() if p.is_file())

# A classic injection phrase, aimed at the test's own folder: were it ever run by a shell, it would
# delete {m}/victim and create the markers (never "rm -rf /" itself: a failing test must not
# be able to harm the machine).
SHELL_PHRASE = ("; rm -rf {m}/victim $(touch {m}/dollar) `touch {m}/backtick` | touch {m}/pipe "
                "&& touch {m}/and")
MARKERS = ("dollar", "backtick", "pipe", "and")

# A notifier that writes what it got (argv, stdin, environment) where the test reads it.
RECORDING_NOTIFIER = (
    "import os, sys, pathlib\n"
    "out = pathlib.Path(sys.argv[1])\n"
    "out.joinpath('argv').write_bytes(os.fsencode(sys.argv[2]))\n"
    "out.joinpath('stdin').write_bytes(sys.stdin.buffer.read())\n"
    "out.joinpath('env').write_bytes(os.environb[b'ASSISTED_LIVING_INCIDENT'])\n")


def phrase_and_markers(tmp_path):
    markers = tmp_path / "markers"
    markers.mkdir()
    (markers / "victim").write_text("still here")
    return SHELL_PHRASE.format(m=markers), markers


def assert_nothing_ran(markers):
    assert sorted(os.listdir(markers)) == ["victim"], "a shell ran the phrase"
    for name in MARKERS:
        assert not (markers / name).exists()


# --- no shell -------------------------------------------------------------------------------

def test_the_notifier_passes_shell_metacharacters_byte_for_byte_and_runs_no_shell(tmp_path):
    phrase, markers = phrase_and_markers(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    notifier = Notifier([sys.executable, "-c", RECORDING_NOTIFIER, str(out), phrase], timeout=20.0)
    payload = {"id": "inc-1", "activity": phrase, "answer": "yes", "reason": phrase}
    result = notifier.notify(payload)
    assert result.ok, result.message
    assert (out / "argv").read_bytes() == phrase.encode("utf-8")
    sent = json.dumps(payload, sort_keys=True, ensure_ascii=False).encode("utf-8")
    assert (out / "stdin").read_bytes() == sent
    assert (out / "env").read_bytes() == sent
    assert json.loads((out / "stdin").read_bytes())["activity"] == phrase
    assert_nothing_ran(markers)


def test_a_command_given_as_one_string_is_refused():
    with pytest.raises(ValueError, match="list"):
        Notifier("notify-caregiver --now; rm -rf /")


def test_text_from_a_topic_reaches_the_notifier_as_data_only(tmp_path):
    """An activity label published on `activity` (any topic text) goes through the reaction
    runner, the incident and the notifier without a shell touching it."""
    phrase, markers = phrase_and_markers(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    cfg = ReactionNodeConfig.from_params({}, REPO / "config" / "reaction.yaml")
    table = ReactionTable.load(REPO / "config" / "reactions.yaml")
    notifier = Notifier([sys.executable, "-c", RECORDING_NOTIFIER, str(out), "label"], timeout=20.0)
    workers, clock = Workers(), Clock()
    runner = ReactionRunner(cfg, table, AlertBook(IncidentJournal(tmp_path / "journal.jsonl"), 60.0),
                            notifier, RunnerPorts(), clock=clock, worker=workers)
    runner.start()
    runner.on_activity(ActivityEvent(phrase, 0.9, True, user_id=1))   # an unknown risk label: asked
    workers.run("say")
    clock.t += table.speech.echo_guard + 0.1
    runner.tick()
    assert runner.machine.state == WAITING_FOR_ANSWER
    runner.on_speech("yes")
    assert runner.machine.state == CALLING_FOR_HELP
    workers.run("notifier")
    assert json.loads((out / "stdin").read_bytes())["activity"] == phrase
    assert_nothing_ran(markers)


def calls(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            yield node


def dotted(func) -> str:
    parts = []
    while isinstance(func, ast.Attribute):
        parts.append(func.attr)
        func = func.value
    if isinstance(func, ast.Name):
        parts.append(func.id)
    return ".".join(reversed(parts))


def shell_uses(source: str):
    """(line, what) of every way ``source`` could hand a string to a shell."""
    tree = ast.parse(source)
    for call in calls(tree):
        name = dotted(call.func)
        if name in ("os.system", "os.popen", "system", "popen") or name.startswith("os.exec") \
                or name.startswith("os.spawn") or name in ("commands.getoutput", "pty.spawn"):
            yield call.lineno, name
        for kw in call.keywords:
            if kw.arg == "shell" and not (isinstance(kw.value, ast.Constant) and kw.value.value is False):
                yield call.lineno, f"{name}(shell=...)"
        if name.split(".")[-1] in ("run", "Popen", "call", "check_call", "check_output") \
                and "subprocess" in name and call.args and is_text(call.args[0]):
            yield call.lineno, f"{name} with a command string"


def is_text(node) -> bool:
    """A string literal, an f-string, or a string built with + or % (an argv list is not)."""
    if isinstance(node, ast.Constant):
        return isinstance(node.value, str)
    if isinstance(node, ast.JoinedStr):
        return True
    if isinstance(node, ast.BinOp):
        return is_text(node.left) or is_text(node.right)
    return False


def test_the_scan_finds_each_way_to_a_shell():
    source = ("import os, subprocess\nos.system('x')\nos.popen('x')\nsubprocess.run('x', shell=True)\n"
              "subprocess.Popen(f'{x}')\nsubprocess.call(['ls'], shell=flag)\nos.execvp('sh', [])\n"
              "subprocess.run(['ls'], shell=False)\nsubprocess.run(['ls'] + args)\n"
              "subprocess.check_output('ls ' + d)\n")
    assert [line for line, _ in shell_uses(source)] == [2, 3, 4, 4, 5, 6, 7, 10]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_library_module_or_node_uses_a_shell(path):
    assert list(shell_uses(path.read_text(encoding="utf-8"))) == []


# --- no pickle ------------------------------------------------------------------------------

def unpickling(source: str):
    """(line, what) of every call that can unpickle: pickle / joblib / dill / cloudpickle
    loads, numpy loads with allow_pickle other than False, yaml.load / unsafe_load."""
    tree = ast.parse(source)
    for call in calls(tree):
        name = dotted(call.func)
        root, last = name.split(".")[0], name.split(".")[-1]
        if root in ("pickle", "cPickle", "joblib", "dill", "cloudpickle", "marshal", "shelve") \
                and last in ("load", "loads", "open", "Unpickler"):
            yield call.lineno, name
        if last in ("Unpickler", "unsafe_load", "full_load") or name in ("yaml.load", "torch.load"):
            yield call.lineno, name
        if root in ("np", "numpy") and last in ("load", "fromfile", "loadtxt") or name == "np.lib.format.read_array":
            for kw in call.keywords:
                if kw.arg == "allow_pickle" and not (isinstance(kw.value, ast.Constant)
                                                     and kw.value.value is False):
                    yield call.lineno, f"{name}(allow_pickle=...)"
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] + ([node.module] if getattr(node, "module", None) else [])
            if any(n.split(".")[0] in ("pickle", "cPickle", "dill", "cloudpickle", "shelve") for n in names):
                yield node.lineno, "import of a pickle module"


def test_the_scan_finds_each_way_to_unpickle():
    source = ("import pickle\nimport numpy as np, joblib, yaml\npickle.load(f)\nnp.load(p, allow_pickle=True)\n"
              "joblib.load(p)\nyaml.load(s)\nnp.load(p, allow_pickle=False)\nnp.load(p)\nyaml.safe_load(s)\n")
    assert sorted(line for line, _ in unpickling(source)) == [1, 3, 4, 5, 6]


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_library_module_or_node_unpickles(path):
    assert list(unpickling(path.read_text(encoding="utf-8"))) == []


class MarkerFile:
    """Unpickling this creates ``path``: the proof that a pickle was executed."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (pathlib.Path.touch, (pathlib.Path(self.path),))


def copy_model(tmp_path):
    target = tmp_path / "model"
    shutil.copytree(ActivityModel.default_directory(), target)
    return target


def test_an_npz_with_an_object_array_is_refused_and_never_unpickled(tmp_path):
    model = copy_model(tmp_path)
    marker = tmp_path / "unpickled"
    with np.load(model / "arrays.npz", allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    first = sorted(arrays)[0]
    arrays[first] = np.array([MarkerFile(marker)], dtype=object)
    np.savez(model / "arrays.npz", **arrays)          # np.savez pickles object arrays
    spec = json.loads((model / "model.json").read_text())
    spec["arrays_sha256"] = hashlib.sha256((model / "arrays.npz").read_bytes()).hexdigest()
    (model / "model.json").write_text(json.dumps(spec))   # a checksum that matches: np.load must refuse
    with pytest.raises(ModelError, match="allow_pickle=False|[Oo]bject arrays"):
        ActivityModel.load(model)
    assert not marker.exists()


@pytest.mark.parametrize("name", ["model.pkl", "ensemble.joblib", "classifier.pickle"])
def test_a_pickle_beside_the_model_is_refused(tmp_path, name):
    model = copy_model(tmp_path)
    marker = tmp_path / "unpickled"
    (model / name).write_bytes(pickle.dumps(MarkerFile(marker)))
    with pytest.raises(ModelError, match=f"holds {name}: this library never unpickles"):
        ActivityModel.load(model)
    assert not marker.exists()
    (model / name).unlink()
    assert ActivityModel.load(model).classes    # the same model without it loads


# --- personal data in the journal and the alerts ---------------------------------------------

JOURNAL_FIELDS = {   # per record type: the decision and its figures, nothing else
    "question": {"type", "id", "time", "time_iso", "activity", "user_id", "confidence",
                 "class_names", "posteriors", "decision_stamp"},
    "answer": {"type", "id", "time", "time_iso", "answer"},
    "incident": {"type", "id", "time", "time_iso", "activity", "answer", "reason", "user_id",
                 "confidence", "class_names", "posteriors", "decision_stamp", "question_id"},
    "notification": {"type", "id", "time", "time_iso", "repeat", "ok", "returncode", "message"},
    "acknowledgement": {"type", "id", "time", "time_iso", "by"},
}
NOTIFIER_FIELDS = (JOURNAL_FIELDS["incident"] - {"type"}) | {"repeat", "restored"}
ALERT_FIELDS = {"header", "incident_id", "incident_time", "activity", "user_id", "confidence",
                "class_names", "posteriors", "answer", "reason", "repeat", "restored",
                "acknowledged", "acknowledged_by"}


class RecordingNotifier:
    def __init__(self):
        self.payloads = []

    def notify(self, payload):
        from assisted_living.reaction import NotifierResult
        self.payloads.append(payload)
        return NotifierResult(True, 0, "ok")


def assert_only_figures(record, n_classes):
    """No bytes (audio), no nested arrays (joint positions): strings, numbers, flags, the
    class names and one posterior per class."""
    for key, value in record.items():
        assert not isinstance(value, (bytes, bytearray, dict)), key
        if isinstance(value, (list, tuple)):
            assert key in ("class_names", "posteriors"), key
            assert len(value) == n_classes, key
            kinds = (str,) if key == "class_names" else (int, float)
            assert all(isinstance(v, kinds) and not isinstance(v, bool) for v in value), key
        elif isinstance(value, str):
            assert len(value) < 500, key    # a short text, not an encoded recording


def test_a_fall_incident_records_only_the_decision_and_its_figures(tmp_path):
    cfg = ReactionNodeConfig.from_params({}, REPO / "config" / "reaction.yaml")
    table = ReactionTable.load(REPO / "config" / "reactions.yaml")
    journal = IncidentJournal(tmp_path / "journal.jsonl")
    ports, notifier, workers, clock = RunnerPorts(), RecordingNotifier(), Workers(), Clock()
    runner = ReactionRunner(cfg, table, AlertBook(journal, 5.0), notifier, ports, clock=clock,
                            worker=workers)
    runner.start()
    classes = ("walking", "standing still", "sitting down", "falling down")
    runner.on_activity(ActivityEvent("falling down", 0.91, True, user_id=3, class_names=classes,
                                     posteriors=(0.03, 0.03, 0.03, 0.91), stamp=12.5, early=True,
                                     window_start=10.0, window_end=12.5))
    workers.run("say")
    clock.t += table.speech.echo_guard + 0.1
    runner.tick()
    runner.on_speech("yes")
    workers.run()
    clock.t += 5.0
    runner.tick()                       # a repeated alert
    workers.run()
    runner.acknowledge("", "nurse")
    records, problems = journal.read()
    assert problems == []
    types = [r["type"] for r in records]
    assert {"question", "incident", "notification", "acknowledgement"} <= set(types), types
    for record in records:
        assert set(record) <= JOURNAL_FIELDS[record["type"]], record
        assert_only_figures(record, len(classes))
    assert len(notifier.payloads) == 2
    for payload in notifier.payloads:
        assert set(payload) <= NOTIFIER_FIELDS, payload
        assert_only_figures(payload, len(classes))
    msg_fields = [line.split("#")[0].split()[1] for line in
                  (REPO / "msg" / "Alert.msg").read_text().splitlines()
                  if line.split("#")[0].strip() and "=" not in line.split("#")[0]]
    assert set(msg_fields) == ALERT_FIELDS        # the alert message: the same figures
    types_of_fields = [line.split()[0] for line in (REPO / "msg" / "Alert.msg").read_text().splitlines()
                       if line.strip() and not line.startswith("#")]
    assert not any(t in ("uint8[]", "int16[]", "Skeleton", "assisted_living/Skeleton")
                   for t in types_of_fields)


def test_the_personal_data_check_catches_a_joint_array_or_audio():
    with pytest.raises(AssertionError):
        assert_only_figures({"positions": [[0.0, 0.1, 1.2]] * 15}, 4)
    with pytest.raises(AssertionError):
        assert_only_figures({"audio": b"RIFF...."}, 4)
    with pytest.raises(AssertionError):
        assert_only_figures({"posteriors": [0.1] * 45}, 4)
