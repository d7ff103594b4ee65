"""The simulated home (assisted_living.sim.home): the Kinect's view from the robot, the
tracker frames only while the person is in view, the person's answers, the demo report."""
import math
import pathlib

import numpy as np
import pytest
import yaml

from assisted_living.sim import home
from assisted_living.navigation import RoomBounds
from assisted_living.skeleton import OPENNI15
from assisted_living.synthesis.motion import Box
from assisted_living.synthesis.sensor import SensorPose
from assisted_living.tracking import quaternion_matrix

REPO = pathlib.Path(__file__).resolve().parents[2]
TORSO = OPENNI15.torso_index

# A standing person in body coordinates (forward, left, up), feet on the floor.
STANDING = {
    "head": (0.0, 0.0, 1.65), "neck": (0.0, 0.0, 1.45), "torso": (0.0, 0.0, 1.17),
    "left_shoulder": (0.0, 0.19, 1.42), "left_elbow": (0.0, 0.22, 1.14), "left_hand": (0.02, 0.23, 0.88),
    "right_shoulder": (0.0, -0.19, 1.42), "right_elbow": (0.0, -0.22, 1.14),
    "right_hand": (0.02, -0.23, 0.88), "left_hip": (0.0, 0.10, 0.95), "left_knee": (0.0, 0.10, 0.52),
    "left_foot": (0.0, 0.10, 0.08), "right_hip": (0.0, -0.10, 0.95), "right_knee": (0.0, -0.10, 0.52),
    "right_foot": (0.0, -0.10, 0.08),
}


def standing(x, y, facing):
    """(15, 3) world joints of a person standing at (x, y) facing ``facing`` (rad)."""
    body = np.array([STANDING[j] for j in OPENNI15.joint_names])
    c, s = math.cos(facing), math.sin(facing)
    out = body.copy()
    out[:, 0] = c * body[:, 0] - s * body[:, 1] + x
    out[:, 1] = s * body[:, 0] + c * body[:, 1] + y
    return out


def level_view(x=0.0, y=0.0, yaw=0.0, height=1.1, tilt=0.0):
    return home.SensorView.from_sensor_pose(SensorPose(x, y, height, yaw, tilt))


def make_person(n=90, x=3.0, y=0.0, noise=0.0, labels=None, events=(), boxes=(), seed=0):
    """A person standing at (x, y) facing the origin for n frames (30 Hz); the 'observed'
    joints are the true ones plus ``noise``."""
    joints = np.repeat(standing(x, y, math.atan2(-y, -x))[None], n, axis=0)
    rng = np.random.default_rng(seed)
    observed = joints + rng.normal(0.0, noise, joints.shape) if noise else joints.copy()
    valid = np.ones(joints.shape[:2], dtype=bool)
    labels = labels if labels is not None else ["standing still"] * n
    return home.SimulatedPerson("test", joints, observed, valid, np.arange(n) / 30.0, labels,
                                events, boxes)


# -- the Kinect's view --------------------------------------------------------------------
def test_field_of_view_and_range():
    kinect = home.KinectSpec()
    assert (kinect.fov_h_deg, kinect.fov_v_deg, kinect.min_range, kinect.max_range) == (57.0, 43.0, 0.8, 4.5)

    def at(depth, bearing_deg=0.0, elevation_deg=0.0):
        return [depth, depth * math.tan(math.radians(bearing_deg)), depth * math.tan(math.radians(elevation_deg))]

    inside = [at(2.0), at(0.8), at(4.5), at(2.0, 28.0), at(2.0, -28.0), at(2.0, 0, 21.0), at(2.0, 0, -21.0)]
    outside = [at(0.79), at(4.51), at(2.0, 29.0), at(2.0, -29.0), at(2.0, 0, 22.0), at(2.0, 0, -22.0),
               [-2.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    assert kinect.in_view(inside).all()
    assert not kinect.in_view(outside).any()


def test_sees_needs_the_torso_and_a_third_of_the_joints():
    kinect = home.KinectSpec()
    person = standing(3.0, 0.0, math.pi)
    assert kinect.sees(person, level_view())
    assert not kinect.sees(person, level_view(yaw=math.pi))               # facing away
    assert not kinect.sees(person, level_view(x=-2.0))                     # 5 m away
    assert not kinect.sees(person, level_view(x=2.5))                      # 0.5 m away
    assert not kinect.sees(person, level_view(yaw=math.radians(35)))       # torso outside the view
    # only the head and shoulders in a steeply tilted view: the torso is out
    assert not kinect.sees(person, level_view(x=1.8, height=1.6, tilt=20.0))
    # and why, as home_sim logs it
    assert "farther than 4.5 m" in kinect.why_unseen(person, level_view(x=-2.0))
    assert "nearer than 0.8 m" in kinect.why_unseen(person, level_view(x=2.5))
    assert "to the side, outside the 57 deg view" in kinect.why_unseen(person, level_view(yaw=math.radians(35)))
    assert "below the optical axis" in kinect.why_unseen(person, level_view(x=1.8, height=1.6, tilt=20.0))


def test_furniture_hides_the_person_only_between_them_and_the_kinect():
    kinect = home.KinectSpec()
    person = standing(3.0, 0.0, math.pi)
    tall_box_between = Box("wardrobe", (1.5, 0.0), (0.6, 1.0), 0.0, 2.0)
    low_box_between = Box("coffee table", (1.5, 0.0), (0.6, 1.0), 0.0, 0.45)
    box_behind = Box("wardrobe", (4.0, 0.0), (0.6, 1.0), 0.0, 2.0)
    assert not kinect.sees(person, level_view(), [tall_box_between])
    assert kinect.sees(person, level_view(), [low_box_between])   # the line of sight passes above it
    assert kinect.sees(person, level_view(), [box_behind])
    assert kinect.why_unseen(person, level_view(), [box_behind]) == ""
    assert kinect.why_unseen(person, level_view(), [tall_box_between]) == "hidden by the wardrobe"
    assert home.segment_hits_box([0, 0, 1], [3, 0, 1], tall_box_between)
    assert not home.segment_hits_box([0, 0, 1], [3, 0, 1], Box("b", (1.5, 1.0), (0.6, 1.0), 0.0, 2.0))
    diagonal = Box("b", (1.5, 0.0), (2.0, 0.2), math.radians(45), 2.0)
    assert home.segment_hits_box([0, 0, 1], [3, 0, 1], diagonal)
    # the last `margin` of the line of sight is not checked (the seat under a sitting person)
    seat_at_end = Box("seat", (3.0, 0.0), (0.4, 0.4), 0.0, 1.2)
    assert not home.segment_hits_box([0, 0, 1], [3, 0, 1], seat_at_end, margin=0.25)
    assert home.segment_hits_box([0, 0, 1], [3, 0, 1], seat_at_end, margin=0.0)


def test_sensor_view_from_tf_matches_the_sensor_pose():
    pose = SensorPose(1.0, -2.0, 1.1, math.radians(30.0), -6.0)
    a = home.SensorView.from_sensor_pose(pose)
    from assisted_living.tracking import matrix_quaternion
    b = home.SensorView.from_transform(pose.origin, matrix_quaternion(pose.rotation()))
    points = np.array([[3.0, 1.0, 0.5], [0.0, 0.0, 2.0]])
    assert np.allclose(a.to_sensor(points), pose.world_to_sensor(points))
    assert np.allclose(b.to_sensor(points), pose.world_to_sensor(points))
    assert a.yaw == pytest.approx(math.radians(30.0))
    with pytest.raises(ValueError):
        home.SensorView.from_transform([0, 0, 0], [0, 0, 0, 2.0])
    with pytest.raises(ValueError):
        home.SensorView(np.diag([1.0, 1.0, -1.0]), [0, 0, 0])


# -- the tracker's frames -------------------------------------------------------------------
def test_frames_only_while_in_view_and_as_openni_tracker_names_them():
    person = make_person(noise=0.01)
    sim = home.HomeSimulator(person, home.KinectSpec(acquire_delay=0.0), start="at_start", user_id=3)
    away, towards = level_view(yaw=math.pi), level_view()
    for k in range(10):
        tick = sim.step(k / 30, away)
        assert not tick.in_view and not tick.tracked and tick.transforms == []
    tick = sim.step(10 / 30, None)                       # no Kinect pose: nothing is seen
    assert not tick.tracked and tick.transforms == [] and tick.torso_sensor is None
    tick = sim.step(11 / 30, towards)
    assert tick.tracked
    frames = {t.child: t for t in tick.transforms}
    assert set(frames) == {f"{j}_3" for j in OPENNI15.joint_names}
    assert {t.parent for t in tick.transforms} == {"openni_depth_frame"}
    expected = towards.to_sensor(person.sequence.positions[tick.frame])
    for j, name in enumerate(OPENNI15.joint_names):
        assert np.allclose(frames[f"{name}_3"].translation, expected[j], atol=1e-9)
    # the torso frame turns with the body: x the person's right, y up, z their back
    rot = quaternion_matrix(frames["torso_3"].rotation)
    facing_sensor_axes = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert np.allclose(rot, facing_sensor_axes, atol=1e-9)
    # turned away again: the frames stop at once
    assert sim.step(12 / 30, away).transforms == []


def test_moving_kinect_sees_the_person_where_they_are():
    person = make_person(x=2.0, y=2.0)
    sim = home.HomeSimulator(person, home.KinectSpec(acquire_delay=0.0), start="at_start")
    view = level_view(x=0.5, y=0.5, yaw=math.radians(45))
    tick = sim.step(0.0, view)
    torso = {t.child: t for t in tick.transforms}["torso_1"].translation
    assert torso[0] == pytest.approx(math.hypot(1.5, 1.5), abs=1e-9)
    assert torso[1] == pytest.approx(0.0, abs=1e-9)


def test_acquire_delay_and_start_when_found():
    events = [(0.5, "fall_onset")]
    labels = ["walking"] * 30 + ["falling down"] * 60
    person = make_person(labels=labels, events=events)
    sim = home.HomeSimulator(person, home.KinectSpec(acquire_delay=0.5), start="when_found")
    away, towards = level_view(yaw=math.pi), level_view()
    for k in range(30):                                  # a second unseen: the scenario waits
        tick = sim.step(k / 30, away)
        assert not tick.started and tick.scenario_time == 0.0 and tick.frame == 0
    seen = [sim.step(1.0 + k / 30, towards) for k in range(30)]
    assert all(t.in_view for t in seen)
    tracked = [t.tracked for t in seen]
    first = tracked.index(True)
    assert first == pytest.approx(15, abs=1) and all(tracked[first:])   # after 0.5 s in view
    assert seen[first].started and seen[first].scenario_time == 0.0
    passed = [e for t in seen for e in t.events]
    assert passed == []                                  # 0.5 s not reached yet
    later = [sim.step(2.0 + k / 30, towards) for k in range(30)]
    assert [e for t in later for e in t.events] == ["fall_onset"]          # once
    assert later[-1].label == "falling down"


def test_at_start_runs_unseen_and_the_last_frame_is_held():
    person = make_person(n=30, labels=["walking"] * 29 + ["lying"])
    sim = home.HomeSimulator(person, start="at_start")
    tick = sim.step(100.0, level_view(yaw=math.pi))
    assert tick.started and not tick.finished and tick.frame == 0
    tick = sim.step(105.0, level_view(yaw=math.pi))
    assert tick.finished and tick.frame == 29 and tick.label == "lying"
    assert not tick.tracked


def test_invalid_joints_of_the_observation_are_not_sent():
    person = make_person()
    person.sequence.valid[:, OPENNI15.index("left_hand")] = False
    person.sequence.positions[:, OPENNI15.index("left_hand")] = 0.0
    sim = home.HomeSimulator(person, home.KinectSpec(acquire_delay=0.0), start="at_start")
    names = {t.child for t in sim.step(0.0, level_view()).transforms}
    assert "left_hand_1" not in names and "torso_1" in names


def test_body_rotations_follow_the_person():
    for facing in (0.0, 1.0, math.pi, -2.0):
        rot = home.body_rotations(standing(0.0, 0.0, facing)[None])[0]
        forward = np.array([math.cos(facing), math.sin(facing), 0.0])
        assert np.allclose(rot @ [1, 0, 0], np.cross(forward, [0, 0, 1]), atol=1e-9)  # right
        assert np.allclose(rot @ [0, 1, 0], [0, 0, 1], atol=1e-9)                     # up
        assert np.allclose(rot @ [0, 0, 1], -forward, atol=1e-9)                      # back


# -- the person from a scenario ---------------------------------------------------------------
SCRIPT = {"name": "short", "seed": 3, "subject": {"seed": 904, "index": 0},
          "sensor": {"x": 0.0, "y": 0.0, "height": 1.1, "yaw_deg": 0.0, "tilt_deg": 0.0},
          "person": {"x": 3.0, "y": 0.0, "yaw_deg": 180.0},
          "segments": [{"activity": "standing still", "duration": 2.0}]}


def run_person(script, placement=home.Placement()):
    from assisted_living.synthesis import scenarios
    from assisted_living.synthesis.calibration import sensor_model
    model = sensor_model("calibrated")
    result = scenarios.run(script, noise_model=model)
    return result, home.SimulatedPerson.from_result(result, placement, model, seed=1)


def test_person_keeps_the_scenario_observation_and_is_placed():
    result, person = run_person(SCRIPT, home.Placement(1.0, -1.0, math.pi / 2))
    assert person.refilled_frames == 0 and person.noise_free_frames == 0
    truth = result.motion.joints("openni15")
    observed = result.sensor_pose.sensor_to_world(result.sequence.positions)
    place = home.Placement(1.0, -1.0, math.pi / 2)
    assert np.allclose(person.joints, place.apply(truth))
    ok = result.sequence.valid
    assert np.allclose(person.sequence.positions[ok], place.apply(observed)[ok])
    # rotated by 90 degrees about the origin, then moved: (3, 0) -> (1, 2)
    assert person.joints[0, TORSO, :2] == pytest.approx([1.0, 2.0], abs=0.3)
    assert list(person.labels) == list(result.motion.labels)


def test_frames_the_scenario_kinect_lost_out_of_its_view_are_observed_again():
    script = dict(SCRIPT, sensor=dict(SCRIPT["sensor"], yaw_deg=60.0))    # looking 60 degrees away
    result, person = run_person(script)
    assert not result.sequence.valid[:, TORSO].any()       # the scenario's own Kinect never saw them
    assert person.refilled_frames > 0.9 * len(person.times)
    ok = person.sequence.valid[:, TORSO]
    error = np.linalg.norm(person.sequence.positions[ok, TORSO] - person.joints[ok, TORSO], axis=-1)
    assert 0.0 < np.median(error) < 0.1                    # tracker noise, not zero, not garbage


def test_home_scenario_file_runs():
    cfg = yaml.safe_load((REPO / "config" / "home.yaml").read_text())["home_sim"]
    person = home.SimulatedPerson.from_scenario(REPO / cfg["person"]["scenario_file"])
    assert person.duration > 20.0
    assert any(name == "fall_onset" for _, name in person.events)


# -- the answers ------------------------------------------------------------------------
def test_reply_after_the_question_has_been_spoken():
    talk = home.Conversation(home.AnswerScript(replies=["yes"], delay=1.0))
    assert not talk.robot_said("Please do not run. Running is not allowed here.", 0.0)
    assert talk.robot_said("Do you need help?", 10.0)
    assert not talk.robot_said("do you need help", 10.1)       # the same utterance on two topics
    talk.robot_speaking(True, 10.05)
    assert talk.due(11.5) is None                              # still speaking
    talk.robot_speaking(False, 11.6)
    assert talk.due(12.5) is None                              # 0.9 s after the end
    assert talk.due(12.6) == "yes"
    assert talk.due(13.0) is None                              # once


def test_replies_in_order_last_repeats_and_silence():
    talk = home.Conversation(home.AnswerScript(replies=["no", ""], delay=0.5))
    answers = []
    for k in range(3):
        t = 100.0 * k
        assert talk.robot_said("Do you need help?", t)
        talk.robot_speaking(False, t + 1.0)
        answers.append(talk.due(t + 1.6))
    assert answers == ["no", None, None]
    assert talk.questions == 3


def test_the_second_question_is_answered_with_the_next_reply():
    """After a "no" the reaction asks again ("I want to be sure. Do you need help?"): a
    sentence ending in the question is the question, answered with the next reply."""
    talk = home.Conversation(home.AnswerScript(replies=["no", "yes"], delay=0.5))
    assert talk.robot_said("Do you need help?", 0.0)
    talk.robot_speaking(False, 1.0)
    assert talk.due(1.6) == "no"
    assert not talk.robot_said("OK, I will keep monitoring.", 3.0)
    assert talk.robot_said("I want to be sure. Do you need help?", 4.0)
    talk.robot_speaking(False, 5.5)
    assert talk.due(6.1) == "yes"
    assert not talk.robot_said("Do you need help with the shopping list today", 9.0)


def test_end_of_speech_estimated_when_say_reports_none():
    talk = home.Conversation(home.AnswerScript(delay=1.0), end_timeout=3.0, estimate=lambda text: 2.0)
    talk.robot_said("Do you need help?", 0.0)
    assert talk.due(4.9) is None                               # waiting for say/speaking
    assert talk.due(5.0) == "yes"                              # 0 + 2 (estimate) + 1, known at 2 + 3


def test_answer_script_validation():
    assert home.AnswerScript(replies="no").replies == ("no",)
    for bad in ({"replies": []}, {"replies": [1]}, {"delay": -1}, {"input": "telepathy"},
                {"question": "?!"}, {"speed": 5}):
        with pytest.raises(ValueError):
            home.AnswerScript(**bad)


# -- configuration --------------------------------------------------------------------------
def test_home_yaml_is_a_valid_configuration():
    data = yaml.safe_load((REPO / "config" / "home.yaml").read_text())
    cfg = home.HomeSimConfig.from_params(data["home_sim"])
    assert cfg.room == RoomBounds(-1.5, 5.0, -2.5, 2.5)
    assert cfg.kinect == home.KinectSpec(57.0, 43.0, 0.8, 4.5, cfg.kinect.acquire_delay)
    assert cfg.answers.replies == ("yes",)
    # the mock base and the exploration use the same room, and the robot starts inside it
    assert data["mock_move_base"]["bounds"] == data["home_sim"]["room"]
    assert data["simple_navigation_goals"]["bounds"] == data["home_sim"]["room"]
    start = data["mock_move_base"]["initial_pose"]
    assert cfg.room.contains(start["x"], start["y"])
    # the robot starts facing away from the person: it has to explore to find them
    person = home.SimulatedPerson.from_scenario(REPO / cfg.person.scenario_file, cfg.person.placement)
    view = home.SensorView.from_sensor_pose(SensorPose(start["x"], start["y"], 1.1, start["yaw"], -6.0))
    assert not cfg.kinect.sees(person.joints[0], view, cfg.furniture)


@pytest.mark.parametrize("change, message", [
    ({"rate": 0}, "rate"), ({"colour": "red"}, "unknown"), ({"room": {"x_min": 1}}, "room"),
    ({"person": {"scenario_file": ""}}, "scenario_file"),
    ({"person": {"scenario_file": "x.yaml", "start": "later"}}, "start"),
    ({"kinect": {"max_range": 0.5}}, "max_range"), ({"answers": {"delay": "soon"}}, "delay"),
    ({"furniture": [{"center": [0, 0], "size": [1, -1], "height": 1}]}, "furniture"),
    ({"sides": "both"}, "sides"),
])
def test_bad_parameters_are_named(change, message):
    params = {"room": {"x_min": -1, "x_max": 1, "y_min": -1, "y_max": 1},
              "person": {"scenario_file": "x.yaml"}}
    params.update(change)
    with pytest.raises(ValueError, match=message):
        home.HomeSimConfig.from_params(params)


def test_occupancy_grid_has_walls_and_furniture():
    room = RoomBounds(0.0, 2.0, 0.0, 1.0)
    cells, (x0, y0) = home.occupancy_grid(room, [Box("sofa", (1.5, 0.5), (0.4, 0.4), 0.0, 0.8)],
                                          resolution=0.1, border=0.2)
    assert (x0, y0) == (-0.2, -0.2) and cells.shape == (14, 24)

    def cell(x, y):
        return cells[int((y - y0) / 0.1), int((x - x0) / 0.1)]

    assert cell(0.5, 0.5) == 0 and cell(1.5, 0.5) == 100 and cell(-0.15, 0.5) == 100
    assert cell(1.0, 1.15) == 100


def test_reply_depends_on_whether_the_person_fell():
    talk = home.Conversation(home.AnswerScript(replies=["yes"], replies_when_fine=["no"], delay=0.0))
    assert talk.robot_said("Do you need help?", 0.0, fallen=False)      # a false alarm
    talk.robot_speaking(False, 1.0)
    assert talk.due(1.0) == "no"
    assert talk.robot_said("Do you need help?", 10.0, fallen=True)
    talk.robot_speaking(False, 11.0)
    assert talk.due(11.0) == "yes"


def test_when_found_request_waits_for_silence_and_repeats_until_answered():
    script = home.AnswerScript(when_found="follow me", when_found_delay=1.0, when_found_until="OK, I will follow you.",
                               when_found_retry=5.0, when_found_retries=2, when_found_again_after=4.0)
    talk = home.Conversation(script, quiet_s=0.8)
    talk.person_tracked(True, 0.0)
    talk.robot_speaking(True, 0.5)                     # the robot warns about something
    assert talk.due(1.0) is None                       # the person does not talk over it
    talk.robot_speaking(False, 3.0)
    assert talk.due(3.5) is None
    assert talk.due(3.9) == "follow me"
    assert talk.due(8.8) is None and talk.due(8.9) == "follow me"       # unanswered: again
    talk.robot_said("OK, I will follow you.", 9.5)
    assert talk.due(20.0) is None                      # answered: no more
    # lost briefly: nothing new; lost long enough: asked again when found
    talk.person_tracked(False, 21.0)
    talk.person_tracked(True, 22.0)
    assert talk.due(30.0) is None
    talk.person_tracked(False, 31.0)
    talk.person_tracked(True, 36.0)
    assert talk.due(36.9) is None and talk.due(37.0) == "follow me"


def test_when_found_retries_are_bounded_and_stop_when_lost():
    script = home.AnswerScript(when_found="follow me", when_found_delay=0.0, when_found_until="OK.",
                               when_found_retry=1.0, when_found_retries=1)
    talk = home.Conversation(script, quiet_s=0.0)
    talk.person_tracked(True, 0.0)
    said = [t for t in range(10) if talk.due(float(t)) == "follow me"]
    assert said == [0, 1]                               # once, plus one repeat
    talk2 = home.Conversation(script, quiet_s=0.0)
    talk2.person_tracked(True, 0.0)
    talk2.person_tracked(False, 0.5)                    # gone before the request was due
    assert talk2.due(5.0) is None


def test_lead_in_puts_standing_still_before_the_script():
    person = home.SimulatedPerson.from_scenario(REPO / "test" / "home_sim_scenario.yaml", lead_in_s=2.0)
    plain = home.SimulatedPerson.from_scenario(REPO / "test" / "home_sim_scenario.yaml")
    assert set(person.labels[:60]) == {"standing still"}
    assert person.duration == pytest.approx(plain.duration + 2.0, abs=0.1)
    onset = [t for t, e in person.events if e == "fall_onset"]
    assert onset and onset[0] == pytest.approx([t for t, e in plain.events if e == "fall_onset"][0] + 2.0, abs=0.1)
    with pytest.raises(ValueError):
        home.SimulatedPerson.from_scenario(REPO / "test" / "home_sim_scenario.yaml", lead_in_s=-1.0)


@pytest.mark.parametrize("scenario", ["test/home_sim_scenario.yaml", "config/home_day.yaml"])
def test_lead_in_keeps_the_scenarios_own_realisation(scenario):
    # Regression: the lead-in used to be a segment prepended to the script, which drew every
    # later segment and the sensor noise afresh; home_day's person then fell differently from
    # the scenario's own sequence (its fall was decided "running" online, "falling down"
    # offline). After the lead-in the person must be the scenario's own run, frame for frame.
    from assisted_living.synthesis import scenarios
    path = REPO / scenario
    person = home.SimulatedPerson.from_scenario(path, lead_in_s=2.0)
    own = scenarios.run_file(path)
    lead = len(person.times) - len(own.motion)
    assert lead == pytest.approx(2.0 * own.motion.rate_hz, abs=1)
    np.testing.assert_allclose(person.joints[lead:], own.motion.joints("openni15"), atol=1e-9)
    assert list(person.labels[lead:]) == list(own.motion.labels)
    assert set(person.labels[:lead]) == {"standing still"}
    # what the scenario's Kinect reported, carried into the world and back, is unchanged
    frames = np.round(own.sequence.times * own.motion.rate_hz).astype(int) + lead
    view = home.SensorView.from_sensor_pose(own.sensor_pose)
    seen = own.sequence.valid & person.sequence.valid[frames]
    # (enough frames to compare: home_day walks out of its own Kinect's view and range for a
    # quarter of the time, frames the home re-observes from a turned Kinect)
    torso = own.sequence.valid[:, OPENNI15.torso_index]
    assert seen.mean() > 0.5
    assert (person.sequence.valid[frames] == own.sequence.valid)[torso].mean() > 0.99
    np.testing.assert_allclose(view.to_sensor(person.sequence.positions[frames])[seen],
                               own.sequence.positions[seen], atol=1e-9)
    # the lead-in ends where the script starts: no jump bigger than standing sway
    assert np.abs(person.joints[lead] - person.joints[lead - 1]).max() < 0.01
    assert [t - lead / own.motion.rate_hz for t, _ in person.events] == \
        pytest.approx([t for t, _ in own.motion.events])




# -- what the node publishes --------------------------------------------------------------
def test_ground_truth_state_and_changes_of_tracking_and_truth():
    labels = ["walking"] * 3 + ["falling down"] * 87
    sim = home.HomeSimulator(make_person(labels=labels), home.KinectSpec(acquire_delay=0.0),
                             start="at_start", user_id=4)
    towards, away = level_view(), level_view(yaw=math.pi)
    first = sim.step(0.0, away)
    assert first.label_changed and not first.tracking_changed and not sim.person_fallen
    state = sim.state(first, away)
    assert (state.scenario, state.user_id, state.ground_truth) == ("test", 4, "walking")
    assert state.torso == pytest.approx(tuple(standing(3.0, 0.0, math.pi)[TORSO]))
    assert state.kinect == pytest.approx((0.0, 0.0, 1.1, math.pi)) and not state.in_view
    seen = sim.step(1 / 30, towards)
    assert seen.tracking_changed and not seen.label_changed
    state = sim.state(seen, towards)
    assert state.tracked and state.person_depth == pytest.approx(3.0) and state.person_bearing == pytest.approx(0.0)
    blind = sim.state(sim.step(2 / 30, None), None)
    assert blind.kinect is None and (blind.person_depth, blind.person_bearing) == (0.0, 0.0)
    fallen = sim.step(3 / 30, towards)
    assert fallen.label_changed and fallen.tracking_changed and sim.person_fallen


def test_conversation_step_takes_scripted_speech_and_the_tracking():
    talk = home.Conversation(home.AnswerScript(when_found="follow me", when_found_delay=0.5))
    assert talk.step(["fall_onset"], False, 0.0) is None
    assert talk.step([], True, 10.0) is None
    assert talk.step([], True, 10.6) == "follow me"
    assert talk.step(["say:hello robot"], True, 20.0) == "hello robot"


def test_simulator_description_and_output_rates():
    data = yaml.safe_load((REPO / "config" / "home.yaml").read_text())["home_sim"]
    cfg = home.HomeSimConfig.from_params({**data, "rate": 30.0, "state_rate": 10.0, "marker_rate": 5.0})
    sim = cfg.simulator(str(REPO))
    assert sim.person.duration > 20.0 and sim.user_id == cfg.person.user_id
    text, _ = cfg.describe(sim.person)
    assert text.startswith(f"scenario {sim.person.name} (") and "pieces of furniture" in text
    due = [cfg.outputs_due(k) for k in range(6)]
    assert [s for s, _ in due] == [True, False, False, True, False, False]
    assert [m for _, m in due] == [True, False, False, False, False, False]


def test_a_scenario_seat_hides_the_person_only_while_it_is_there():
    wardrobe_like_seat = Box("seat", (1.5, 0.0), (0.6, 1.0), 0.0, 2.0, since=1.0, until=2.0)
    person = make_person(n=120, boxes=[wardrobe_like_seat])
    sim = home.HomeSimulator(person, home.KinectSpec(acquire_delay=0.0), start="at_start")
    seen = {t: sim.step(t, level_view()).in_view for t in (0.0, 0.5, 1.5, 2.5, 3.5)}
    assert seen == {0.0: True, 0.5: True, 1.5: False, 2.5: True, 3.5: True}
    assert [b.kind for b in sim.furniture_at(1.5)] == ["seat"] and sim.furniture_at(2.5) == []
