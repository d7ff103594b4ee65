"""Scenario scripts, the sensor model and the `synthesize` command."""
import pathlib

import numpy as np
import pytest

from assisted_living import activities as thesis
from assisted_living.cli import main
from assisted_living.sequence_io import read_sequence
from assisted_living.synthesis import SensorModel, SensorPose, draw_subject, synthesize_motion
from assisted_living.synthesis.body import LM, centre_of_mass
from assisted_living.synthesis.scenarios import ScenarioError, run, run_file, segment_table
from assisted_living.synthesis.sensor import observe

REPO = pathlib.Path(__file__).resolve().parents[2]
SCENARIOS = sorted((REPO / "config" / "scenarios").glob("*.yaml"))


@pytest.fixture(scope="module")
def results():
    return {path.stem: run_file(path) for path in SCENARIOS}


def test_every_shipped_scenario_runs_continuously_with_labels(results):
    assert len(results) >= 4
    for name, result in results.items():
        seq, motion = result.sequence, result.motion
        assert len(seq) == len(seq.labels) and len(seq) > 100
        assert set(seq.labels) <= set(thesis.THESIS_ACTIVITIES) | {
            "bending", "squatting", "sitting down fast", "lying down", "kneeling",
            "tying a shoe", "standing up", "getting up"}
        lm = motion.landmarks()
        step = np.linalg.norm(np.diff(lm, axis=0), axis=2)
        assert step.max() < 0.3, (name, step.max())           # no joint teleports
        com_speed = np.linalg.norm(np.diff(centre_of_mass(lm), axis=0), axis=1) * 30
        assert com_speed.max() < 6.0, (name, com_speed.max())
        assert np.all(np.diff(seq.times) > 0)


def test_daily_fall_goes_through_the_scripted_activities_in_order(results):
    seq = results["daily_fall"].sequence
    order = [row["label"] for row in segment_table(seq)]
    assert order == ["walking", "standing still", "sitting down", "working on computer",
                     "standing up", "standing still", "walking", "falling down"]
    onset = float(seq.extra["events"].split(";")[0].split("@")[1])
    first_fall = seq.times[np.flatnonzero(seq.labels == thesis.FALLING_DOWN)[0]]
    assert abs(onset - first_fall) < 0.05
    assert seq.activity == thesis.FALLING_DOWN
    motion = results["daily_fall"].motion
    assert motion.landmarks()[-1, LM["torso"], 2] < 0.35      # lying on the floor at the end


def test_scenario_written_as_alseq_reads_back_for_every_loader(results, tmp_path):
    from assisted_living.sequence_io import write_sequence
    seq = results["smoke"].sequence
    write_sequence(tmp_path / "s" / "smoke.alseq", seq)
    back = read_sequence(tmp_path / "s" / "smoke.alseq")
    np.testing.assert_array_equal(back.positions, seq.positions)
    assert list(back.labels) == list(seq.labels)
    datasets = pytest.importorskip("assisted_living.datasets")
    loaded = datasets.load_dataset("project", data_dir=tmp_path / "s")
    assert len(loaded) == 1 and len(loaded[0]) == len(seq)


def test_bad_scripts_are_refused_with_the_place_named():
    good = {"segments": [{"activity": "walking", "duration": 2.0}]}
    run(good)
    cases = [
        ({"segments": []}, "segments"),
        ({"segments": [{"activity": "flying", "duration": 2}]}, "unknown activity"),
        ({"segments": [{"activity": "walking"}]}, "duration"),
        ({"segments": [{"activity": "walking", "duration": -1}]}, "must be a number >= 0.1"),
        ({"segments": [{"activity": "falling down", "duration": 5, "direction": "up"}]}, "direction"),
        ({"segments": [{"activity": "jumping", "duration": 5, "hand": "left"}]}, "no option"),
        ({"sensor": {"height": 9.0}, **good}, "sensor"),
        ({"colour": "red", **good}, "unknown keys"),
    ]
    for script, words in cases:
        with pytest.raises(ScenarioError, match=words):
            run(script, where="test.yaml")


def test_world_frame_motion_can_be_placed_in_a_room():
    motion, _, _ = synthesize_motion(draw_subject(1, 1), thesis.WALKING, seed=2, duration=3.0)
    moved = motion.placed(2.0, -1.0, np.pi / 2)
    a, b = motion.landmarks(), moved.landmarks()
    expect = np.stack([-a[..., 1] + 2.0, a[..., 0] - 1.0, a[..., 2]], -1)
    np.testing.assert_allclose(b, expect, atol=1e-9)


def test_a_moving_sensor_sees_the_same_person_from_each_pose():
    motion, pose, _ = synthesize_motion(draw_subject(1, 2), thesis.STANDING_STILL, seed=2,
                                        duration=2.0)
    n = len(motion)
    poses = [SensorPose(pose.x - 0.01 * k, pose.y, pose.height, pose.yaw, pose.tilt_deg)
             for k in range(n)]
    model = SensorModel.noiseless()
    obs = observe(motion.joints(), motion.times, "openni15", poses, model, np.random.default_rng(0))
    fixed = observe(motion.joints(), motion.times, "openni15", pose, model, np.random.default_rng(0))
    # the robot backs away 1 cm a frame: the person moves away along the (tilted) axis
    depth_gain = obs.positions[:, 2, 0] - fixed.positions[:, 2, 0]
    np.testing.assert_allclose(depth_gain, 0.01 * np.arange(n) * pose.rotation()[0, 0], atol=1e-9)


def _static_points(distance, n=3000):
    pts = np.zeros((n, 15, 3))
    pts[:, :, 0] = distance
    pts[:, :, 2] = 1.0 + np.linspace(-0.3, 0.3, 15)
    return pts


def test_depth_noise_grows_with_the_square_of_the_distance():
    model = SensorModel(white_depth_b=0.002, white_lateral_b=0.0005, self_occlusion=False)
    pose = SensorPose(height=1.0)
    spread = []
    for d in (1.5, 3.5):
        obs = observe(_static_points(d), np.arange(3000) / 30, "openni15", pose, model,
                      np.random.default_rng(1))
        spread.append(obs.positions[..., 0].std())
    ratio = spread[1] / spread[0]
    assert abs(ratio - (3.5 / 1.5) ** 2) < 0.15 * (3.5 / 1.5) ** 2


def test_tracking_artefacts_field_of_view_dropouts_and_invalid_joints():
    pose = SensorPose(height=1.0)
    points = _static_points(2.5, 1800)
    model = SensorModel(invalid_rate_hz=0.5, invalid_mean_s=0.2, dropout_per_min=6.0,
                        dropout_mode="invalid", self_occlusion=False)
    obs = observe(points, np.arange(1800) / 30, "openni15", pose, model, np.random.default_rng(2))
    lost = ~obs.valid.any(axis=1)
    assert 0.02 < lost.mean() < 0.5
    assert 0.0 < (~obs.valid[~lost]).mean() < 0.2
    assert np.all(obs.positions[~obs.valid] == 0.0)
    gap = observe(points, np.arange(1800) / 30, "openni15", pose,
                  model.with_(dropout_mode="gap"), np.random.default_rng(2))
    assert len(gap.times) < 1800 and np.all(np.diff(gap.times) > 0)
    behind = points.copy()
    behind[:, :, 0] = -2.0                          # behind the sensor: nothing tracked
    obs = observe(behind, np.arange(1800) / 30, "openni15", pose, SensorModel(),
                  np.random.default_rng(3))
    assert not obs.valid.any()


def test_a_desk_hides_the_legs_from_a_sensor_in_front_only():
    subject = draw_subject(2, 0)
    motion, pose, _ = synthesize_motion(subject, thesis.WORKING_ON_COMPUTER, seed=1,
                                        duration=4.0, options={"posture": "seated"})
    desk = [b for b in motion.boxes if b.kind.startswith("desk")]
    model = SensorModel(self_occlusion=False)
    yaw = motion.heading()[-1]
    person = motion.root[-1, :2]
    knees = [1, 1]
    for k, sign in enumerate((1.0, -1.0)):   # in front of the person, then behind
        xy = person + sign * 3.0 * np.array([np.cos(yaw), np.sin(yaw)])
        look = np.arctan2(person[1] - xy[1], person[0] - xy[0])
        sensor = SensorPose(xy[0], xy[1], 1.0, look, -5.0)
        obs = observe(motion.joints(), motion.times, "openni15", sensor, model,
                      np.random.default_rng(0), desk)
        knees[k] = obs.occluded[:, [10, 13]].mean()
    assert knees[0] > 0.8 and knees[1] < 0.05


def test_synthesize_command_is_reproducible(tmp_path, capsys):
    args = ["synthesize", "dataset", "--subjects", "1", "--seed", "3", "--duration", "3",
            "--activities", "walking,falling down,bending"]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    files = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    assert len(files) == 4                           # 3 sequences + manifest.json
    for rel in files:
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes()
    # and in a fresh interpreter (memory layout differs): still the same bytes
    import subprocess
    import sys
    code = ("import sys; from assisted_living.cli import main; "
            f"sys.exit(main({args + ['--out', str(tmp_path / 'c')]!r}))")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    for rel in files:
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "c" / rel).read_bytes()
    seq = read_sequence(tmp_path / "a" / "syn3-0000" / "falling_down_00.alseq")
    assert seq.activity == thesis.FALLING_DOWN and "fall_onset" in seq.extra["events"]
    assert main(["synthesize", "dataset", "--subjects", "0", "--out", str(tmp_path / "c")]) == 2
    assert main(["synthesize", "dataset", "--activities", "flying", "--out", str(tmp_path / "c")]) == 2
    out = tmp_path / "smoke.alseq"
    assert main(["synthesize", "scenario", str(REPO / "config/scenarios/smoke.yaml"),
                 "--out", str(out)]) == 0
    assert read_sequence(out).extra["scenario"] == "smoke"
    capsys.readouterr()


def test_a_seat_is_there_from_its_segment_until_the_person_has_stood_up():
    """The synthesiser makes a seat wherever the person sits; in an hour of daily life
    seats there all along filled the room, and a fall landed inside one not yet sat on."""
    script = {"name": "sit_and_walk", "seed": 4, "subject": {"seed": 100, "index": 0},
              "sensor": {"x": 0.0, "y": 0.0, "height": 1.1, "yaw_deg": 0.0, "tilt_deg": -5.0},
              "person": {"x": 3.0, "y": 0.0, "yaw_deg": 180.0},
              "segments": [{"activity": "walking", "duration": 3.0, "waypoints": [[2.5, 0.5]]},
                           {"activity": "sitting down", "duration": 5.0},
                           {"activity": "walking", "duration": 4.0, "waypoints": [[3.5, -0.5]]}]}
    motion = run(script).motion
    seats = [b for b in motion.boxes if b.kind == "seat"]
    assert len(seats) == 1
    seat = seats[0]
    labels = np.asarray(motion.labels)
    times = np.asarray(motion.times)
    assert seat.since == pytest.approx(times[labels == thesis.SITTING_DOWN][0], abs=0.5)
    walking_after = times[(labels == thesis.WALKING) & (times > seat.since)]
    assert seat.since < seat.until <= walking_after[0] + 1e-9
    assert not seat.present(seat.since - 0.1) and seat.present(seat.since) and not seat.present(seat.until)
    # the sensor is not hidden by a seat that is not there
    assert seat.moved(0.0, 0.0, 0.0).until == seat.until
