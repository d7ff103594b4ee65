"""The reaction module (thesis section 4.5, figures 4.5 and 4.6), without ROS.

* ``table``: ``ReactionTable``, the look-up table of ``config/reactions.yaml`` (activity ->
  reaction, the help dialogue, following, the phrases that mean yes / no / follow / stop),
  validated at load with every error listed.
* ``machine``: ``ReactionMachine``, the decision tree of figure 4.6 as a pure, deterministic
  state machine, its inputs (``ActivityEvent``) and the effects it returns.
* ``journal``: ``IncidentJournal``, the JSON-lines journal of incidents and acknowledgements,
  each line flushed and fsynced; a corrupt line is reported and skipped.
* ``alerts``: ``AlertBook``, the open incidents, their repeat schedule and acknowledgement,
  restored from the journal at start.
* ``notifier``: ``Notifier``, runs the configured caregiver command with the incident as JSON.
* ``config``, ``calls``, ``runner``: the node's parameters, its calls to other nodes (worker
  threads, retried switches, say's service or topic) and the machine at work behind them.

docs/reaction.md has the decision tree, the table format and the safety decisions.
"""
from .alerts import AlertBook, Incident, new_incident_id
from .calls import CallFailed
from .config import ReactionNodeConfig
from .journal import (ACKNOWLEDGEMENT, ANSWER, INCIDENT, NOTIFICATION, QUESTION,
                      RESTARTED_DURING_DIALOGUE, IncidentJournal, JournalError, iso_utc,
                      open_incident_records, unresolved_question_records)
from .machine import (ASKING, CALLING_FOR_HELP, FOLLOWING, MONITORING, STATES, WAITING_FOR_ANSWER,
                      WARNING, ActivityEvent, CallForHelp, EnableFollower, HelpAsked, HelpDeclined,
                      Listen, Note, ReactionMachine, ReactionStatus, Say, StateChange)
from .notifier import Notifier, NotifierResult
from .runner import ReactionPorts, ReactionRunner
from .table import (ACTIONS, ASK_FOR_HELP, FOLLOW, INTENTS, MONITOR, NO, STOP_FOLLOWING, WARN, YES,
                    FollowingRules, HelpDialogue, Reaction, ReactionTable, ReactionTableError,
                    SpeechRules, UnknownActivity)

__all__ = [
    "AlertBook", "Incident", "new_incident_id",
    "CallFailed", "ReactionNodeConfig",
    "ACKNOWLEDGEMENT", "ANSWER", "INCIDENT", "NOTIFICATION", "QUESTION",
    "RESTARTED_DURING_DIALOGUE", "IncidentJournal", "JournalError", "iso_utc",
    "open_incident_records", "unresolved_question_records",
    "ASKING", "CALLING_FOR_HELP", "FOLLOWING", "MONITORING", "STATES", "WAITING_FOR_ANSWER",
    "WARNING", "ActivityEvent", "CallForHelp", "EnableFollower", "HelpAsked", "HelpDeclined",
    "Listen", "Note", "ReactionMachine", "ReactionStatus", "Say", "StateChange",
    "Notifier", "NotifierResult", "ReactionPorts", "ReactionRunner",
    "ACTIONS", "ASK_FOR_HELP", "FOLLOW", "INTENTS", "MONITOR", "NO", "STOP_FOLLOWING", "WARN",
    "YES", "FollowingRules", "HelpDialogue", "Reaction", "ReactionTable", "ReactionTableError",
    "SpeechRules", "UnknownActivity",
]
