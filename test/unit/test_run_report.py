"""The simulated home's run judged: decisions against the truth, losses and re-acquisition,
the following distance, the jump warning, the checks and the report folder."""
import json
import math

import pytest

from assisted_living.sim.run_report import RunReport, StateSample, checks, format_summary, judge, write_report
from assisted_living.navigation import RoomBounds

CLASSES = ["walking", "standing still", "falling down", "jumping"]
JUMP_TEXT = "Please do not jump. Jumping is not allowed here."


def _sample(t, tracked, person=(3.0, 0.0), robot=(0.0, 0.0, 0.0), finished=False):
    return StateSample(t, tracked, person, robot, True, finished)


def _fall_run():
    report = RunReport(warnings={"jumping": JUMP_TEXT})
    report.begin(0.0)
    for t, label in [(0.0, "walking"), (10.0, "standing still"), (20.0, "falling down")]:
        report.on_ground_truth(label, t)
    report.on_tracked(4.0)
    report.on_goal(1.0)
    report.on_decision("walking", 4.0, 9.0, CLASSES, False, 0.9, 9.1)
    report.on_decision("walking", 8.0, 13.0, CLASSES, False, 0.6, 13.1)      # mostly standing
    report.on_decision("sitting", 13.0, 18.0, CLASSES + ["sitting"], False, 0.5, 18.1)
    report.on_event("fall_onset", 20.0)
    report.on_decision("falling down", 20.0, 21.2, CLASSES, True, 0.8, 21.3)
    report.on_robot_said("Do you need help?", 21.5)
    report.on_person_said("yes", 24.0)
    report.on_heard("yes", 24.8)
    report.on_alert("i1", False, 25.0)
    report.on_alert("i1", False, 26.0)
    for k in range(300):
        report.on_state(_sample(k * 0.1, k * 0.1 >= 4.0, finished=k * 0.1 >= 28.0))
    return report


def test_decisions_are_compared_with_the_truth_over_their_windows():
    s = _fall_run().summary([{"type": "incident", "time": 25.0}, {"type": "question", "time": 21.5}])
    assert (s["decisions"], s["comparable_decisions"], s["agreeing_decisions"]) == (4, 4, 2)
    assert s["agreement"] == 0.5
    assert s["found_s"] == pytest.approx(4.0) and s["goals"] == 1
    assert s["fall_decision_latency_s"] == pytest.approx(1.3)
    assert s["question_latency_s"] == pytest.approx(1.5)
    assert s["alerts"] == 1 and s["incidents_journaled"] == 1
    # walking and the fall were decided right; standing still (10 s) never
    assert s["activities"] == {"walking": {"truth_s": 10.0, "decided": True},
                               "standing still": {"truth_s": 10.0, "decided": False},
                               "falling down": {"truth_s": pytest.approx(9.9), "decided": True}}
    problems = judge(s)
    assert len(problems) == 1 and "2/3; never: standing still" in problems[0]
    assert any("no alert after the person got up and said no twice" in p
               for p in judge(s, expect_alert=False))
    assert any(line.startswith("PASS  'Do you need help?'") and "1.50 s" in line
               for line in format_summary(s))


def test_losses_reacquisition_and_the_tracked_fraction():
    report = RunReport()
    report.begin(0.0)
    tracked = lambda t: 2.0 <= t < 10.0 or 11.5 <= t < 20.0 or t >= 24.0   # noqa: E731
    for k in range(300):
        t = k * 0.1
        report.on_state(_sample(t, tracked(t + 1e-9), finished=t >= 28.0))
    s = report.summary()
    assert s["found_s"] == pytest.approx(2.0)
    assert [x["lost_s"] for x in s["losses"]] == pytest.approx([10.0, 20.0])
    assert [x["reacquired_after_s"] for x in s["losses"]] == pytest.approx([1.5, 4.0])
    assert s["reacquisition_median_s"] == pytest.approx(2.75)
    assert s["reacquisition_max_s"] == pytest.approx(4.0)
    assert s["tracked_fraction"] == pytest.approx((26.1 - 5.5) / 26.1, abs=0.01)   # 2..28 s
    tracking = next(c for c in checks(s) if c.name.startswith("tracked"))
    assert not tracking.ok and "2 losses" in tracking.figure


def _distance(t):
    if t < 2.0:
        return 2.6                               # watching, before the follow
    if t < 6.0:
        return 2.6                               # following
    if t < 8.0:
        return 2.6 - 0.6 * (t - 6.0)             # walks towards the robot: down to 1.4 m
    if t < 10.0:
        return 0.6                               # passes during the step aside
    return 2.4                                   # faced again


def test_following_distance_counts_following_and_facing_but_not_the_step_aside():
    report = RunReport()
    report.begin(0.0)
    report.on_person_said("follow me", 1.0)
    report.on_follower_state("watching", 0.0)
    report.on_follower_state("following", 2.0)
    report.on_follower_state("facing", 6.0)
    report.on_follower_state("step_aside", 8.0)
    report.on_follower_state("facing", 10.0)
    for k in range(120):
        t = k * 0.1
        report.on_state(_sample(t, True, person=(_distance(t), 0.0)))
    report.on_odometry(0.3, 0.0, 3.0)
    report.on_odometry(-0.001, 0.2, 4.0)
    s = report.summary()
    assert s["follow_requested"] and s["step_asides"] == 1
    assert s["approach_samples"] == 19            # 6.1-7.9 s: closing at 0.6 m/s
    assert s["follow_samples"] == 40 + 1 + 20     # 2-6 s, 6.0 s, 10-12 s
    assert s["follow_distance_mean_m"] == pytest.approx((40 * 2.6 + 2.6 + 20 * 2.4) / 61)
    assert s["follow_distance_min_m"] == pytest.approx(1.46)   # the approach counts for the minimum
    assert s["step_aside_closest_m"] == pytest.approx(0.6)
    follow = next(c for c in checks(s) if c.name.startswith("following distance"))
    assert follow.ok
    assert next(c for c in checks(s) if "reverses" in c.name).ok
    report.on_odometry(-0.05, 0.0, 5.0)                 # backing up is a failure
    assert any("reverses" in p for p in judge(report.summary()))
    report.on_state(_sample(13.0, True, person=(1.0, 0.0)))   # too close while facing
    assert any("following distance" in p for p in judge(report.summary()))


def test_the_jump_warning_must_come_during_the_jump_or_soon_after():
    def run(said_at):
        report = RunReport(warnings={"jumping": JUMP_TEXT})
        report.begin(0.0)
        report.on_ground_truth("standing still", 0.0)
        report.on_ground_truth("jumping", 5.0)
        report.on_ground_truth("standing still", 10.0)
        report.on_state(_sample(40.0, True))
        if said_at is not None:
            report.on_robot_said(JUMP_TEXT, said_at)
        return report.summary()
    assert run(8.0)["jump_warned"] is True and run(19.0)["jump_warned"] is True
    assert run(25.0)["jump_warned"] is False and run(None)["jump_warned"] is False
    assert any("the jump is warned" in p for p in judge(run(None)))
    nobody_jumped = RunReport(warnings={"jumping": JUMP_TEXT}).summary()
    assert nobody_jumped["jump_warned"] is None
    assert not any("jump" in c.name for c in checks(nobody_jumped))


def test_false_alarms_fail_the_run():
    report = RunReport()
    report.begin(0.0)
    report.on_ground_truth("sitting down", 0.0)
    report.on_decision("falling down", 0.0, 1.0, ["falling down", "sitting down"], True, 0.9, 1.0)
    report.on_robot_said("Do you need help?", 1.2)
    report.on_alert("wrong", False, 3.0)
    report.on_tracked(0.5)
    s = report.summary()
    assert (s["false_fall_decisions"], s["questions_before_fall"], s["alerts_before_fall"]) == (1, 1, 1)
    assert any(p.startswith("no false 'falling down'") for p in judge(s))


def test_a_run_that_never_finds_the_person_fails():
    s = RunReport().summary()
    assert judge(s)[0].startswith("the robot finds the person")


def test_the_report_folder(tmp_path):
    report = _fall_run()
    report.on_posterior(CLASSES, [0.7, 0.1, 0.1, 0.1], 5.0)
    report.on_posterior(CLASSES, [0.1, 0.1, 0.7, 0.1], 21.0)
    report.on_reaction_state("monitoring", 0.0)
    report.on_reaction_state("asking", 21.4)
    journal = tmp_path / "incidents.jsonl"
    journal.write_text('{"type": "incident", "time": 25.0}\n')
    s = report.summary([{"type": "incident", "time": 25.0}])
    files = write_report(tmp_path / "report", report, s, True, RoomBounds(-1, 5, -2, 2), (),
                         str(journal))
    assert sorted(files) == ["journal", "map", "summary", "timeline"]
    for name in ("timeline.png", "map.png"):
        assert (tmp_path / "report" / name).read_bytes()[:4] == b"\x89PNG"
    saved = json.loads((tmp_path / "report" / "summary.json").read_text())
    assert saved["question_latency_s"] == pytest.approx(1.5)
    assert {c["name"] for c in saved["checks"]} >= {"the robot never reverses", "no false 'falling down'"}
    md = (tmp_path / "report" / "summary.md").read_text()
    assert "FAILED" in md and "| standing still | 10.0 | **no** |" in md
    assert (tmp_path / "report" / "incidents.jsonl").read_text() == journal.read_text()


def test_the_following_distance_goal_is_the_followers_own():
    report = RunReport(follow_distance=2.0)
    report.begin(0.0)
    report.on_person_said("follow me", 0.0)
    report.on_follower_state("following", 0.0)
    for k in range(50):
        report.on_state(_sample(k * 0.1, True, person=(2.6, 0.0)))
    s = report.summary()
    assert s["follow_distance_goal_m"] == 2.0
    assert any(p.startswith("following distance 2 +- 0.3 m") for p in judge(s))   # 2.6 is 0.6 off
    assert RunReport().summary()["follow_distance_goal_m"] == 2.5                  # FollowerParams'


def _home(t, tracked=True, finished=False, in_view=True, kinect=(0.0, 0.0, 1.1, 0.0)):
    from assisted_living.sim.home import HomeState
    return HomeState("fall", t, 30.0, True, finished, "walking", 1, (3.0, 1.0, 1.0), in_view,
                     tracked, kinect, 3.0, 0.1)


def test_the_status_line_and_when_the_run_is_over():
    from assisted_living.decision import Decision
    from assisted_living.reaction import ASKING, MONITORING
    report = RunReport()
    report.begin(0.0)
    line = report.status_line(1.0, None)
    assert "robot (unknown)" in line and "home_sim not up yet" in line and "tracking -" in line
    assert "decision -" in line and "reaction -" in line and not report.scenario_over()
    report.on_ground_truth("walking", 0.0)
    report.on_home_state(_home(2.0), (0.5, -0.5, 0.0), 2.0)
    assert report.samples[-1] == StateSample(2.0, True, (3.0, 1.0), (0.5, -0.5, 0.0), True, False)
    report.on_tracking(True, 2.0)
    report.on_navigation_state("person_tracked", 2.0)
    report.on_decided(Decision("walking", [0.9, 0.1], 0.0, 2.0, 60, False, 0.9),
                      ["walking", "standing still"], 2.1)
    report.on_alert("i1", False, 2.2)
    line = report.status_line(3.0, (0.5, -0.5, math.pi / 2))
    assert "robot (+0.50, -0.50,  +90 deg) person_tracked" in line
    assert "truth 'walking' person tracked 3.0 m  +6 deg" in line
    assert "tracking TRACKED" in line and "decision 'walking' = 'walking'" in line
    assert "alerts 1" in line and report.tracked_times == [2.0]
    report.on_home_state(_home(30.0, finished=True), None, 30.0)
    report.on_reaction_state(ASKING, 30.0)
    assert not report.scenario_over()                 # a dialogue under way
    report.on_reaction_state(MONITORING, 31.0)
    assert report.scenario_over()
    report.on_tracking(False, 31.0)
    assert "tracking LOST" in report.status_line(32.0, None)


def test_the_run_ends_after_its_duration_or_once_settled_after_the_scenario():
    from assisted_living.sim.run_report import RunEnd
    fixed = RunEnd(duration=5.0)
    assert fixed.check(4.0, True) is None and fixed.check(5.0, False) == ""
    end = RunEnd(duration=0.0, max_duration=100.0, settle=3.0)
    assert end.check(1.0, True) is None and end.check(3.5, False) is None   # over, then not again
    assert end.check(4.0, True) is None and end.check(6.9, True) is None
    assert end.check(7.0, True) == ""
    assert "max_duration 100" in RunEnd(max_duration=100.0).check(100.0, False)


def test_replies_alert_table_and_conclusion(tmp_path):
    from types import SimpleNamespace
    from assisted_living.sim.run_report import conclude, expects_alert, journal_records
    # a person who stays down gets help whatever they say
    assert expects_alert(["yes"]) and expects_alert([""]) and expects_alert([])
    assert expects_alert(["No!"]) and expects_alert(["no", "no"])
    # one who got up: no alert only after "no" to both questions (the last reply repeats)
    assert not expects_alert(["No!"], got_up=True) and not expects_alert(["no", "no"], got_up=True)
    assert expects_alert(["no", "yes"], got_up=True) and expects_alert(["no", ""], got_up=True)
    assert expects_alert(["yes"], got_up=True)
    table = SimpleNamespace(reactions={"jumping": SimpleNamespace(action="warn", text=JUMP_TEXT),
                                       "falling down": SimpleNamespace(action="ask_for_help", text="?")},
                            phrases={"follow": ("follow me",)})
    report = RunReport.from_table("Do you need help?", table, window_s=4.0, follow_distance=2.0)
    assert report.warnings == {"jumping": "please do not jump jumping is not allowed here"}
    assert report.follow_phrases == {"follow me"} and report.window_s == 4.0
    summary = conclude(report, [], "journal.jsonl")
    assert summary["journal"] == "journal.jsonl" and summary["problems"] == judge(summary)
    assert journal_records(str(tmp_path / "missing.jsonl")) == ([], [])


def test_got_up_after_fall_reads_the_ground_truth():
    report = RunReport("Do you need help?")
    assert not report.got_up_after_fall()
    for t, label in ((0.0, "walking"), (5.0, "falling down"), (9.0, "lying")):
        report.on_ground_truth(label, t)
    assert not report.got_up_after_fall()
    report.on_ground_truth("standing still", 20.0)
    assert report.got_up_after_fall()
