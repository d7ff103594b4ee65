"""`assisted-living reactions`: check a reaction table, list an incident journal (no ROS needed)."""
from .reaction.journal import (ACKNOWLEDGEMENT, INCIDENT, IncidentJournal, iso_utc,
                               open_incident_records)
from .reaction.table import WARN, ReactionTable, ReactionTableError


def add_arguments(parser):
    parser.add_argument("--check", metavar="TABLE", help="validate a reaction table (reactions.yaml)")
    parser.add_argument("--journal", metavar="PATH", help="list the incidents of a journal")
    parser.add_argument("--open", action="store_true", help="with --journal: only unacknowledged incidents")


def run(args) -> int:
    if not args.check and not args.journal:
        print("nothing to do: give --check TABLE and/or --journal PATH")
        return 2
    status = 0
    if args.check:
        try:
            table = ReactionTable.load(args.check)
        except ReactionTableError as e:
            print(e)
            status = 1
        else:
            for label, r in table.reactions.items():
                detail = f" {r.text!r}" if r.text else ""
                if r.action == WARN:
                    detail += f", not repeated within {r.repeat_after:g} s"
                print(f"{label}: {r.action}{detail}")
            print(f"{args.check}: ok, {len(table.reactions)} activities")
    if args.journal:
        records, errors = IncidentJournal(args.journal).read()
        for error in errors:
            print(f"skipped: {error}")
        acknowledged = {r["id"]: r for r in records if r["type"] == ACKNOWLEDGEMENT}
        shown = open_incident_records(records) if args.open else [r for r in records if r["type"] == INCIDENT]
        for r in shown:
            ack = acknowledged.get(r["id"])
            state = f"acknowledged by {ack['by']} at {iso_utc(ack['time'])}" if ack else "OPEN"
            answer = repr(r["answer"]) if r["answer"] else "no answer"
            print(f"{r['id']}  {iso_utc(r['time'])}  {r['activity']}  {answer}  {state}")
        n_open = len(open_incident_records(records))
        print(f"{args.journal}: {len(shown)} incident(s) listed, {n_open} open, {len(errors)} line(s) skipped")
        status = max(status, 1 if errors else 0)
    return status
