"""Physical checks of the motion synthesiser and its determinism."""
import numpy as np
import pytest

from assisted_living import activities as thesis
from assisted_living.skeleton import get_joint_model
from assisted_living.synthesis import (CONFOUNDER_ACTIVITIES, DEFAULT_MODEL_LABELS,
                                       SYNTHETIC_ACTIVITIES, draw_subject, draw_subjects,
                                       synthesize_motion, synthesize_sequence)
from assisted_living.synthesis.movements import FALL_DIRECTIONS, OTHER
from assisted_living.synthesis.body import LM, centre_of_mass
from assisted_living.synthesis.motion import FURNITURE_SLAB, support_height
from assisted_living.synthesis.subjects import HEIGHT_RANGE
from assisted_living.sequence_io import format_sequence

ALL = list(thesis.THESIS_ACTIVITIES) + list(CONFOUNDER_ACTIVITIES)
SUBJECTS = draw_subjects(3, seed=123)
DT = 1.0 / 30.0


def _motions(activity, joint_models=("openni15", "kinect20")):
    for i, subject in enumerate(SUBJECTS):
        yield synthesize_motion(subject, activity, seed=9, duration=7.0,
                                joint_model=joint_models[i % len(joint_models)], take=i)[0]


@pytest.mark.parametrize("activity", ALL)
def test_bone_lengths_are_constant_without_noise(activity):
    for i, subject in enumerate(SUBJECTS[:2]):
        model = ("openni15", "kinect20")[i]
        seq = synthesize_sequence(subject, activity, seed=9, duration=7.0, joint_model=model,
                                  noise="none")
        bones = get_joint_model(model).bone_indices()
        checked = 0
        for a, b in bones:
            both = seq.valid[:, a] & seq.valid[:, b]   # (a desk may hide the legs)
            if both.sum() < 30:
                continue
            length = np.linalg.norm(seq.positions[both, a] - seq.positions[both, b], axis=1)
            assert length.std() < 0.01, (activity, model, a, b, length.std())
            checked += 1
        assert checked >= len(bones) // 2


@pytest.mark.parametrize("activity", ALL)
def test_nothing_goes_through_the_floor_or_furniture(activity):
    for motion in _motions(activity):
        lm = motion.landmarks()
        bottom = lm[:, :, 2] - motion.body.radii()        # lowest point of each body part
        assert bottom.min() > -1e-6                        # the floor
        feet = lm[:, [LM["left_ankle"], LM["right_ankle"], LM["left_foot"], LM["right_foot"]], 2]
        assert feet.min() > 0.0
        for box in motion.boxes:                           # the solid top of seats and beds
            if not box.support:
                continue
            inside = box.contains_xy(lm[:, :, :2])
            top = support_height([box], lm[:, :, :2])      # bevelled top surface
            depth = np.where(inside & (bottom > box.height - FURNITURE_SLAB), top - bottom, 0.0)
            # the body's core never enters the furniture; a heel or a hand may brush
            # through a cushion's front for a few frames
            core = [LM[n] for n in ("pelvis", "spine", "torso", "neck", "head",
                                    "left_hip", "right_hip", "left_shoulder", "right_shoulder")]
            assert depth[:, core].max() < 1e-6, (activity, box.kind)
            assert depth.max() < 0.15, (activity, box.kind, depth.max())
            assert (depth > 1e-6).any(axis=1).sum() <= 5


def test_feet_stay_above_the_floor_within_the_sensor_noise():
    from assisted_living.synthesis.calibration import sensor_model
    from assisted_living.synthesis.sensor import observe
    model = sensor_model("calibrated").with_(self_occlusion=False, occlusion_mode="invalid")
    rng = np.random.default_rng(0)
    for activity in (thesis.WALKING, thesis.STANDING_STILL, thesis.JUMPING):
        motion, pose, _ = synthesize_motion(SUBJECTS[0], activity, seed=4, duration=6.0)
        obs = observe(motion.joints(), motion.times, "openni15", pose, model, rng, motion.boxes)
        world = pose.sensor_to_world(obs.positions)
        feet = [get_joint_model("openni15").index(n) for n in ("left_foot", "right_foot")]
        for j in feet:
            ok = obs.valid[:, j]
            distance = np.linalg.norm(obs.positions[ok, j], axis=1)
            sigma = (model.white_depth_a + (model.white_depth_b + model.corr_depth_b) * distance ** 2
                     + (model.white_lateral_b + model.corr_lateral_b) * distance) * model.extremity_scale
            true_height = motion.joints()[obs.keep][ok, j, 2]
            assert true_height.min() > 0
            assert np.all(world[ok, j, 2] > -5 * sigma - 1e-3), activity


@pytest.mark.parametrize("activity", ALL)
def test_hand_speed_and_centre_of_mass_are_physical(activity):
    for motion in _motions(activity):
        lm = motion.landmarks()
        for hand in ("left_hand", "right_hand"):
            speed = np.linalg.norm(np.diff(lm[:, LM[hand]], axis=0), axis=1) / DT
            assert speed.max() < 8.0, (activity, hand, speed.max())
        com = centre_of_mass(lm)
        com_speed = np.linalg.norm(np.diff(com, axis=0), axis=1) / DT
        limit = 6.0 if activity in (thesis.FALLING_DOWN, thesis.RUNNING, thesis.JUMPING) else 3.0
        assert com_speed.max() < limit, (activity, com_speed.max())
        # continuous: no frame moves the centre of mass much more than its neighbours do
        # (at 30 fps an impact stops the body within a frame: a fall's up to ~12 g, a
        # landing from a jump or a running stride up to ~9 g)
        acc = np.linalg.norm(np.diff(com, n=2, axis=0), axis=1) / DT ** 2
        impact = {thesis.FALLING_DOWN: 120.0, thesis.RUNNING: 90.0, thesis.JUMPING: 90.0}
        assert acc.max() < impact.get(activity, 60.0), (activity, acc.max())


@pytest.mark.parametrize("direction", FALL_DIRECTIONS)
def test_falls_lose_height_quickly_and_end_on_the_floor(direction):
    for subject in SUBJECTS:
        motion, _, _ = synthesize_motion(subject, thesis.FALLING_DOWN, seed=5, duration=6.0,
                                         options={"direction": direction})
        events = dict((name, t) for t, name in motion.events)
        onset, impact = events["fall_onset"], events["fall_impact"]
        assert 0.5 - 1e-9 <= impact - onset <= 1.5 + 1e-9
        lm = motion.landmarks()
        head = lm[:, LM["head"], 2]
        start = int(round(onset * 30))
        standing_head = head[start]
        below = np.flatnonzero(head[start:] < 0.5 * standing_head)
        assert len(below), "the head never came down"
        assert below[0] * DT <= 1.5
        # lying at the end, on the floor
        assert lm[-1, LM["torso"], 2] < 0.35
        assert lm[-1, LM["head"], 2] < 0.45
        assert np.all(motion.labels[start:] == thesis.FALLING_DOWN)
        assert np.all(motion.labels[:start] != thesis.FALLING_DOWN)


def test_deliberate_lying_down_ends_on_furniture_and_is_slower_than_a_fall():
    motion, _, _ = synthesize_motion(SUBJECTS[1], "lying down", seed=3, duration=8.0)
    lm = motion.landmarks()
    assert any(box.kind in ("sofa", "bed") for box in motion.boxes)
    assert lm[-1, LM["torso"], 2] > 0.35
    head = lm[:, LM["head"], 2]
    drop = np.flatnonzero(head < head[0] - 0.5 * (head[0] - head[-1]))[0]
    assert drop * DT > 1.5


def test_running_has_flight_and_a_faster_cadence_than_walking():
    def contacts_and_steps(activity):
        motion, _, _ = synthesize_motion(SUBJECTS[0], activity, seed=2, duration=8.0)
        lm = motion.landmarks()
        radii = motion.body.radii()
        feet = [LM[n] for n in ("left_ankle", "left_foot", "left_heel", "right_ankle",
                                "right_foot", "right_heel")]
        touching = (lm[:, feet, 2] - radii[feet]) < 0.01
        airborne = ~touching.any(axis=1)
        left = touching[:, :3].any(axis=1).astype(int)
        strikes = np.sum(np.diff(left) == 1)
        return airborne[30:].mean(), strikes / (len(lm) * DT)
    run_air, run_rate = contacts_and_steps(thesis.RUNNING)
    walk_air, walk_rate = contacts_and_steps(thesis.WALKING)
    assert walk_air < 0.02
    assert run_air > 0.08
    assert run_rate > 1.2 * walk_rate


def test_walking_swings_the_arms_opposite_to_the_legs():
    motion, _, _ = synthesize_motion(SUBJECTS[2], thesis.WALKING, seed=6, duration=8.0)
    lm = motion.landmarks()
    yaw = motion.heading()
    fwd = np.stack([np.cos(yaw), np.sin(yaw)], 1)

    def forward(name):
        return np.sum((lm[:, LM[name], :2] - lm[:, LM["pelvis"], :2]) * fwd, axis=1)[30:]
    hand, foot = forward("left_hand"), forward("left_ankle")
    assert hand.std() > 0.05
    assert np.corrcoef(hand, foot)[0, 1] < -0.3


def test_phone_hand_at_the_ear_and_computer_hands_forward():
    motion, _, _ = synthesize_motion(SUBJECTS[0], thesis.TALKING_ON_THE_PHONE, seed=1,
                                     duration=6.0, options={"hand": "left", "posture": "standing"})
    lm = motion.landmarks()[45:]
    assert np.median(np.linalg.norm(lm[:, LM["left_hand"]] - lm[:, LM["head"]], axis=1)) < 0.15
    motion, _, _ = synthesize_motion(SUBJECTS[0], thesis.WORKING_ON_COMPUTER, seed=1,
                                     duration=6.0, options={"posture": "seated"})
    lm = motion.landmarks()[45:]
    yaw = motion.heading()[45:]
    fwd = np.stack([np.cos(yaw), np.sin(yaw)], 1)
    for hand in ("left_hand", "right_hand"):
        ahead = np.sum((lm[:, LM[hand], :2] - lm[:, LM["torso"], :2]) * fwd, axis=1)
        assert np.median(ahead) > 0.2
    assert any(box.kind == "desk" for box in motion.boxes)


def test_subjects_follow_their_distributions_and_ids_do_not_collide():
    people = draw_subjects(200, seed=7)
    heights = np.array([p.height for p in people])
    assert heights.min() >= HEIGHT_RANGE[0] and heights.max() <= HEIGHT_RANGE[1]
    assert 1.62 < heights.mean() < 1.76
    left = np.mean([p.handedness == "left" for p in people])
    assert 0.03 < left < 0.2
    assert len({p.subject_id for p in people}) == 200
    other_seed = {p.subject_id for p in draw_subjects(50, seed=8)}
    assert not other_seed & {p.subject_id for p in people}
    # a subject is a pure function of (seed, index)
    assert draw_subject(7, 42) == people[42]
    assert draw_subjects(3, seed=7, first_index=42)[0] == people[42]
    assert draw_subject(7, 1).height != draw_subject(8, 1).height


def test_bone_lengths_are_a_property_of_the_subject():
    subject = SUBJECTS[0]
    lengths = []
    for activity in (thesis.WALKING, thesis.SITTING_DOWN, thesis.FALLING_DOWN):
        motion, _, _ = synthesize_motion(subject, activity, seed=3, duration=5.0)
        lm = motion.landmarks()
        lengths.append(np.linalg.norm(lm[:, LM["left_knee"]] - lm[:, LM["left_hip"]], axis=1))
    values = np.concatenate(lengths)
    assert values.std() < 1e-9
    other = synthesize_motion(SUBJECTS[1], thesis.WALKING, seed=3, duration=5.0)[0].landmarks()
    assert abs(np.linalg.norm(other[0, LM["left_knee"]] - other[0, LM["left_hip"]]) - values[0]) > 1e-3


def test_same_seed_same_bytes_other_seed_other_motion():
    a = format_sequence(synthesize_sequence(SUBJECTS[0], thesis.JUMPING, seed=11, duration=4.0))
    b = format_sequence(synthesize_sequence(SUBJECTS[0], thesis.JUMPING, seed=11, duration=4.0))
    c = format_sequence(synthesize_sequence(SUBJECTS[0], thesis.JUMPING, seed=12, duration=4.0))
    assert a == b
    assert a != c


def test_every_synthetic_class_is_labelled_and_mapped_for_the_default_model():
    assert set(DEFAULT_MODEL_LABELS) == set(SYNTHETIC_ACTIVITIES)
    assert set(DEFAULT_MODEL_LABELS.values()) <= set(thesis.THESIS_ACTIVITIES) | {OTHER}
    for confounder in CONFOUNDER_ACTIVITIES:
        assert DEFAULT_MODEL_LABELS[confounder] != thesis.FALLING_DOWN
        seq = synthesize_sequence(SUBJECTS[0], confounder, seed=1, duration=6.0)
        assert seq.activity == confounder
        assert confounder in set(seq.labels)
        assert thesis.FALLING_DOWN not in set(seq.labels)
