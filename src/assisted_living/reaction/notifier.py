"""The caregiver notifier: runs the configured command once per alert, the incident as JSON."""
import json
import os
import signal
import subprocess
from dataclasses import dataclass
from typing import Optional, Sequence

@dataclass(frozen=True)
class NotifierResult:
    ok: bool
    returncode: Optional[int]
    message: str


class Notifier:
    """Runs ``command`` (an argv list, no shell) once per alert, with the incident as JSON on
    stdin and in the environment (ASSISTED_LIVING_INCIDENT, ASSISTED_LIVING_INCIDENT_ID,
    ASSISTED_LIVING_ALERT_REPEAT). A command running longer than ``timeout`` s is killed with
    its process group. An empty command only reports that nobody was notified."""

    def __init__(self, command: Sequence[str] = (), timeout: float = 10.0):
        if isinstance(command, str) or not all(isinstance(a, str) and a for a in command):
            raise ValueError(f"notifier command must be a list of non-empty strings, got {command!r}")
        if not (isinstance(timeout, (int, float)) and not isinstance(timeout, bool) and timeout > 0):
            raise ValueError(f"notifier timeout must be > 0 s, got {timeout!r}")
        self.command = list(command)
        self.timeout = float(timeout)

    def notify(self, payload: dict) -> NotifierResult:
        text = json.dumps(payload, sort_keys=True, ensure_ascii=False)
        if not self.command:
            return NotifierResult(True, None, "no notifier command configured: incident only logged")
        env = dict(os.environ, ASSISTED_LIVING_INCIDENT=text,
                   ASSISTED_LIVING_INCIDENT_ID=str(payload.get("id", "")),
                   ASSISTED_LIVING_ALERT_REPEAT=str(payload.get("repeat", 0)))
        try:
            proc = subprocess.Popen(self.command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, env=env, start_new_session=True)
        except OSError as e:
            return NotifierResult(False, None, f"cannot run {self.command[0]}: {e.strerror or e}")
        try:
            out, err = proc.communicate(text.encode("utf-8"), timeout=self.timeout)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.communicate()
            return NotifierResult(False, None, f"{self.command[0]} killed after {self.timeout:g} s")
        tail = (err or out).decode("utf-8", "replace").strip().splitlines()[-3:]
        detail = (": " + " | ".join(tail)) if tail else ""
        if proc.returncode != 0:
            return NotifierResult(False, proc.returncode,
                                  f"{self.command[0]} exited with {proc.returncode}{detail}")
        return NotifierResult(True, 0, f"{self.command[0]} ok{detail}")
