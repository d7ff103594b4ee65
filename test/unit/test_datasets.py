"""Dataset loaders: real-data slices (skipped when absent) and corrupt files in tmp_path."""
import numpy as np
import pytest

from assisted_living import datasets
from assisted_living.datasets import DatasetError
from assisted_living.skeleton import KINECT20, OPENNI15

from conftest import require_dataset


def _z_of(seq, joint):
    return seq.positions[:, seq.model.index(joint), 2]


# ---------------------------------------------------------------- UTKinect, real data

def test_utkinect_slice_axes_and_segments():
    folder = require_dataset("utkinect")
    seqs = datasets.load_utkinect(folder, recordings=["s01_e01"])
    assert [s.activity for s in seqs] == list(datasets.UTKINECT_ACTIONS)
    walk = seqs[0]
    assert walk.joint_model == "kinect20" and walk.subject == "s01"
    assert walk.extra["recording"] == "s01_e01"
    # actionLabel.txt: walk 252-390, ids are video frames at 30 fps
    assert walk.times[0] >= 252 / 30 and walk.times[-1] <= 390 / 30
    assert np.all(np.diff(walk.times) > 0)
    # REP 103: head above the feet, depth forward, left shoulder left of the right one
    # for a person facing the sensor (their left is the sensor's right: smaller y).
    assert np.all(_z_of(walk, "head") > _z_of(walk, "left_foot") + 1.0)
    assert np.all(walk.positions[:, :, 0] > 0.5)
    pos = walk.positions
    assert np.median(pos[:, KINECT20.index("left_shoulder"), 1]
                     - pos[:, KINECT20.index("right_shoulder"), 1]) < 0


def test_utkinect_all_segments_nan_skipped_and_15_joint_mapping():
    folder = require_dataset("utkinect")
    seqs = datasets.load_utkinect(folder, recordings=["s10_e02"])
    assert "carry" not in [s.activity for s in seqs] and len(seqs) == 9
    s15 = datasets.load_utkinect(folder, joints=15, recordings=["s10_e02"])
    assert s15[0].joint_model == "openni15" and s15[0].positions.shape[1] == 15
    np.testing.assert_array_equal(
        s15[0].positions[:, OPENNI15.index("left_foot")],
        seqs[0].positions[:, KINECT20.index("left_ankle")])


def test_utkinect_duplicate_frame_ids_removed():
    folder = require_dataset("utkinect")
    raw = np.loadtxt(folder / "joints_s01_e01.txt")[:, 0]
    assert len(np.unique(raw)) < len(raw)  # the file has duplicates
    ids, positions = datasets.read_utkinect_joints(folder / "joints_s01_e01.txt")
    assert np.all(np.diff(ids) > 0) and len(ids) == len(np.unique(raw))
    assert positions.shape == (len(ids), 20, 3)


# ---------------------------------------------------------------- UTKinect, corrupt files

def _utk_row(frame_id, n_values=60):
    return " ".join([str(frame_id)] + ["0.5"] * n_values)


def _write_utk(tmp_path, rows, labels="s01_e01\nwalk: 1 10\n"):
    (tmp_path / "actionLabel.txt").write_text(labels)
    (tmp_path / "joints_s01_e01.txt").write_text("\n".join(rows) + "\n")
    return tmp_path


def test_utkinect_synthetic_files_load(tmp_path):
    folder = _write_utk(tmp_path, [_utk_row(i) for i in (1, 4, 4, 8, 12)])
    (seq,) = datasets.load_utkinect(folder)
    assert len(seq) == 3  # ids 1, 4, 8 (duplicate 4 dropped; 12 outside the segment)
    np.testing.assert_allclose(seq.times, [1 / 30, 4 / 30, 8 / 30])


def test_utkinect_truncated_row_names_file_and_line(tmp_path):
    folder = _write_utk(tmp_path, [_utk_row(1), _utk_row(4), _utk_row(8, n_values=37)])
    with pytest.raises(DatasetError, match=r"joints_s01_e01\.txt:3: 38 values, expected 61"):
        datasets.load_utkinect(folder)


def test_utkinect_non_number_names_line(tmp_path):
    rows = [_utk_row(1), _utk_row(4).replace("0.5", "abc", 1)]
    folder = _write_utk(tmp_path, rows)
    with pytest.raises(DatasetError, match=r"joints_s01_e01\.txt:2: not a number"):
        datasets.load_utkinect(folder)


def test_utkinect_bad_label_line(tmp_path):
    folder = _write_utk(tmp_path, [_utk_row(1)], labels="s01_e01\nwalk: 10 1\n")
    with pytest.raises(DatasetError, match=r"actionLabel\.txt:2: end frame 1 before start frame 10"):
        datasets.load_utkinect(folder)
    folder = _write_utk(tmp_path, [_utk_row(1)], labels="s01_e01\nwalk 1 10\n")
    with pytest.raises(DatasetError, match=r"actionLabel\.txt:2:"):
        datasets.load_utkinect(folder)


def test_missing_dataset_folder_is_clear(tmp_path):
    with pytest.raises(FileNotFoundError, match="dataset utkinect not found"):
        datasets.load_utkinect(tmp_path / "nowhere")


# ---------------------------------------------------------------- CAD-60

def test_cad60_slice_labels_axes_and_anatomical_sides():
    folder = require_dataset("cad60")
    seqs = datasets.load_cad60(folder, subjects=["s2"], activities=["talking on the phone", "still"])
    assert sorted(s.activity for s in seqs) == ["still", "talking on the phone"]
    phone = [s for s in seqs if s.activity == "talking on the phone"][0]
    assert phone.joint_model == "openni15" and phone.subject == "s2" and phone.rate_hz == 30.0
    pos = phone.positions
    assert np.all(pos[:, OPENNI15.index("head"), 2] > pos[:, OPENNI15.index("left_foot"), 2] + 1.0)
    assert 1.0 < np.median(pos[:, OPENNI15.index("torso"), 0]) < 4.5  # depth in metres
    head = pos[:, OPENNI15.index("head")]
    # subject 2 is right-handed: after swapping NiTE's mirrored names the phone hand is "right"
    right = np.median(np.linalg.norm(pos[:, OPENNI15.index("right_hand")] - head, axis=1))
    left = np.median(np.linalg.norm(pos[:, OPENNI15.index("left_hand")] - head, axis=1))
    assert right < 0.3 < left
    # facing the sensor, the anatomical left shoulder is on the sensor's right (smaller y)
    assert np.median(pos[:, OPENNI15.index("left_shoulder"), 1]
                     - pos[:, OPENNI15.index("right_shoulder"), 1]) < 0


def test_cad60_confidence_option_marks_joints_invalid():
    folder = require_dataset("cad60")
    (plain,) = datasets.load_cad60(folder, subjects=["s1"], activities=["working on computer"])
    (conf,) = datasets.load_cad60(folder, subjects=["s1"], activities=["working on computer"],
                                  use_confidence=True)
    assert plain.valid.all() and not conf.valid.all()
    assert np.all(conf.positions[~conf.valid] == 0)


def _cad60_row(frame, n_values=170):
    return ",".join([str(frame)] + ["1"] * n_values) + ","


def _write_cad60(tmp_path, rows, frames=None, end=True):
    seq_id = "0510160858"
    (tmp_path / "labels_all_subjects.csv").write_text(
        "subject,folder,sequence_id,activity,frames\n"
        f"2,data2,{seq_id},still,{len(rows) if frames is None else frames}\n")
    (tmp_path / f"{seq_id}.txt").write_text("\n".join(rows) + ("\nEND\n" if end else "\n"))
    return tmp_path


def test_cad60_synthetic_file_converts_millimetres(tmp_path):
    (seq,) = datasets.load_cad60(_write_cad60(tmp_path, [_cad60_row(1), _cad60_row(2)]))
    np.testing.assert_allclose(seq.positions[0, 0], [0.001, -0.001, 0.001])
    np.testing.assert_allclose(seq.times, [0.0, 1 / 30])


def test_cad60_corrupt_files(tmp_path):
    with pytest.raises(DatasetError, match=r"0510160858\.txt:2: 101 values, expected 171"):
        datasets.load_cad60(_write_cad60(tmp_path, [_cad60_row(1), _cad60_row(2, 100)]))
    with pytest.raises(DatasetError, match=r"0510160858\.txt:2: no 'END' line: the file is truncated"):
        datasets.load_cad60(_write_cad60(tmp_path, [_cad60_row(1), _cad60_row(2)], end=False))
    with pytest.raises(DatasetError, match=r"2 frames, but labels_all_subjects\.csv line 2 says 5"):
        datasets.load_cad60(_write_cad60(tmp_path, [_cad60_row(1), _cad60_row(2)], frames=5))
    with pytest.raises(DatasetError, match=r"0510160858\.txt:2: frame number 1 does not increase"):
        datasets.load_cad60(_write_cad60(tmp_path, [_cad60_row(1), _cad60_row(1)]))


def test_cad60_has_no_20_joint_version(tmp_path):
    with pytest.raises(ValueError, match="15 OpenNI joints only"):
        datasets.load_cad60(tmp_path, joints=20)


# ---------------------------------------------------------------- MSR-Action3D

def test_msr_slice_versions_agree_and_sides_are_anatomical():
    folder = require_dataset("msr_action3d")
    (real,) = datasets.load_msr_action3d(folder, subjects=[1], actions=[1], file_list="all",
                                         joints=20)[:1]
    (screen,) = datasets.load_msr_action3d(folder, subjects=[1], actions=[1], file_list="all",
                                           version="screen")[:1]
    assert real.activity == "high arm wave" and real.rate_hz == 15.0 and real.subject == "s01"
    # the screen release back-projects onto the real-world one within pixel rounding
    assert np.abs(real.positions - screen.positions).max() < 0.02
    pos = real.positions
    # subjects wave their right arm (the MSR protocol): highest hand is the anatomical right
    assert pos[:, KINECT20.index("right_hand"), 2].max() > pos[:, KINECT20.index("left_hand"), 2].max()
    assert np.all(pos[:, KINECT20.index("head"), 2] > pos[:, KINECT20.index("left_foot"), 2] + 1.0)


def test_msr_file_list_and_all_zero_file():
    folder = require_dataset("msr_action3d")
    names = datasets.msr_file_list(folder)
    assert len(names) == 557 and "a13_s09_e02" not in names
    positions, valid = datasets.read_msr_file(
        folder / "real_world_skeleton3D" / "a13_s09_e02_skeleton3D.txt")
    assert not valid.any() and np.all(positions == 0)
    seqs = datasets.load_msr_action3d(folder, actions=[13], subjects=[9], file_list="all")
    assert [s.extra["recording"] for s in seqs] == ["a13_s09_e01", "a13_s09_e03"]
    as1 = datasets.load_msr_action3d(folder, action_set="AS1", subjects=[1], joints=15)
    assert {s.extra["action_number"] for s in as1} <= {"02", "03", "05", "06", "10", "13", "18", "20"}
    assert as1[0].joint_model == "openni15"


def test_msr_screen_overflow_joints_are_invalid():
    """The screen release stores a hand raised above the image as v = 2.1474800e+009; such a
    joint is invalid, and every valid screen joint back-projects onto the real-world one."""
    folder = require_dataset("msr_action3d")
    for name in ("a06_s03_e02", "a18_s04_e01"):   # high throw, tennis serve: hands above the image
        real, real_valid = datasets.read_msr_file(
            folder / "real_world_skeleton3D" / f"{name}_skeleton3D.txt")
        screen, screen_valid = datasets.read_msr_file(
            folder / "screen_skeleton_20joints" / f"{name}_skeleton.txt", version="screen")
        raw = np.loadtxt(folder / "screen_skeleton_20joints" / f"{name}_skeleton.txt").reshape(-1, 20, 4)
        overflow = (raw[:, datasets._MSR_ORDER, 1] > datasets.MSR_SCREEN_LIMIT_PX)
        assert overflow.any() and not screen_valid[overflow].any()
        assert real_valid[overflow].all()
        both = screen_valid & real_valid
        assert np.abs(screen[both] - real[both]).max() < 0.02


def test_msr_screen_synthetic_overflow(tmp_path):
    path = tmp_path / "a01_s01_e01_skeleton.txt"
    rows = ["160 120 500 1"] * 20
    rows[11] = "150 2.1474800e+009 500 1"        # the file's 12th row, the loaders' "R hand"
    path.write_text("\n".join(rows) + "\n")
    positions, valid = datasets.read_msr_file(path, version="screen")
    assert valid.sum() == 19 and not valid[0, KINECT20.index("left_hand")]
    assert np.all(positions[~valid] == 0)
    np.testing.assert_allclose(positions[0, KINECT20.index("head")], [2.0, 0.0, 0.0])


def test_msr_truncated_file(tmp_path):
    path = tmp_path / "a01_s01_e01_skeleton3D.txt"
    path.write_text("\n".join(["0.1 0.2 2.0 1"] * 25) + "\n")
    with pytest.raises(DatasetError, match=r"a01_s01_e01_skeleton3D\.txt:25: 25 rows is not a multiple"):
        datasets.read_msr_file(path)
    path.write_text("\n".join(["0.1 0.2 2.0 1"] * 19 + ["0.1 0.2"]) + "\n")
    with pytest.raises(DatasetError, match=r"\.txt:20: 2 values, expected 4"):
        datasets.read_msr_file(path)


# ---------------------------------------------------------------- project format

def _synthetic_sequence(n=12, joints="kinect20", label="walking", subject="p1"):
    from assisted_living.sequence_io import Sequence
    model = KINECT20 if joints == "kinect20" else OPENNI15
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(n, model.n_joints, 3)) + [2.0, 0.0, 1.0]
    return Sequence.from_sensor_positions(pos, subject=subject, activity=label, joint_model=joints)


def test_project_loader_and_20_to_15(tmp_path):
    from assisted_living.sequence_io import write_sequence
    write_sequence(tmp_path / "a" / "one.alseq", _synthetic_sequence())
    write_sequence(tmp_path / "two.alseq", _synthetic_sequence(joints="openni15", subject="p2"))
    seqs = datasets.load_dataset("project", tmp_path)
    assert [s.subject for s in seqs] == ["p1", "p2"]
    assert seqs[0].extra["recording"] == "a/one.alseq"
    mapped = datasets.load_project(tmp_path, joints=15)
    assert {s.joint_model for s in mapped} == {"openni15"}
    np.testing.assert_array_equal(mapped[0].positions[:, OPENNI15.index("left_foot")],
                                  seqs[0].positions[:, KINECT20.index("left_ankle")])
    with pytest.raises(ValueError, match="cannot turn 15 joints into 20"):
        datasets.load_project(tmp_path, joints=20)


def test_project_corrupt_file_names_line(tmp_path):
    from assisted_living.sequence_io import format_sequence
    text = format_sequence(_synthetic_sequence(n=3)).splitlines()
    (tmp_path / "bad.alseq").write_text("\n".join(text[:-1] + [text[-1][:40]]) + "\n")
    with pytest.raises(ValueError, match=r"bad\.alseq:\d+: .*truncated"):
        datasets.load_project(tmp_path)


def test_data_dir_resolution(tmp_path, monkeypatch):
    (tmp_path / "utkinect").mkdir()
    (tmp_path / "utkinect" / "actionLabel.txt").write_text("")
    monkeypatch.setenv(datasets.DATA_ENV, str(tmp_path))
    assert datasets.dataset_dir("utkinect") == tmp_path / "utkinect"
    assert datasets.dataset_dir("utkinect", tmp_path / "utkinect") == tmp_path / "utkinect"
    monkeypatch.delenv(datasets.DATA_ENV)
    assert datasets.data_root().name == "datasets"


def test_utkinect_recordings_hold_the_segments():
    folder = require_dataset("utkinect")
    (rec,) = datasets.load_utkinect_recordings(folder, recordings=["s01_e01"]).values()
    segments = datasets.load_utkinect(folder, recordings=["s01_e01"])
    assert len(rec) == 560 - 15  # rows minus duplicate ids
    for seg in segments:
        rows = np.isin(rec.times, seg.times)
        assert rows.sum() == len(seg)
        np.testing.assert_array_equal(rec.positions[rows], seg.positions)
    assert rec.labels[0] == datasets.UTKINECT_UNLABELLED  # frame 190, before 'walk' at 252
    assert set(rec.labels) == set(datasets.UTKINECT_ACTIONS) | {datasets.UTKINECT_UNLABELLED}


# ---------------------------------------------------------------- Florence 3D, real data

def test_florence3d_axes_sides_and_rate():
    folder = require_dataset("florence3d")
    seqs = datasets.load_florence3d(folder)
    assert len(seqs) == 215
    assert {s.activity for s in seqs} == set(datasets.FLORENCE_ACTIONS)
    assert {s.subject for s in seqs} == {f"s{i}" for i in range(1, 11)}
    seq = seqs[0]
    assert seq.joint_model == "openni15" and seq.rate_hz == datasets.FLORENCE_RATE_HZ
    np.testing.assert_allclose(np.diff(seq.times), 1.0 / datasets.FLORENCE_RATE_HZ)
    pos = np.concatenate([s.positions for s in seqs])
    head, foot = OPENNI15.index("head"), OPENNI15.index("left_foot")
    assert np.median(pos[:, head, 2] - pos[:, foot, 2]) > 1.2        # z up
    assert 2.0 < np.median(pos[:, 0, 0]) < 4.0                        # x is depth, metres
    ls, rs = OPENNI15.index("left_shoulder"), OPENNI15.index("right_shoulder")
    assert np.median(pos[:, ls, 1] - pos[:, rs, 1]) < 0              # facing the sensor
    # the phone is answered with the right hand by most subjects (anatomical names)
    phone = [s for s in seqs if s.activity == "answer phone"]
    lh, rh = OPENNI15.index("left_hand"), OPENNI15.index("right_hand")
    right_up = [np.max(s.positions[:, rh, 2]) > np.max(s.positions[:, lh, 2]) for s in phone]
    assert np.mean(right_up) > 0.7


def test_florence3d_rate_estimate_matches_the_constant():
    require_dataset("florence3d")
    require_dataset("utkinect")
    estimate = datasets.estimate_florence_rate()
    assert set(estimate["per_action_hz"]) == {"sit down", "stand up"}
    assert all(2.0 < r < 15.0 for r in estimate["per_action_hz"].values())
    assert abs(estimate["rate_hz"] - datasets.FLORENCE_RATE_HZ) < 0.05


def test_florence3d_corrupt_file(tmp_path):
    (tmp_path / "a01_s1_id1.txt").write_text("1 2 3\n" * 14)
    with pytest.raises(DatasetError, match="multiple of 15"):
        datasets.load_florence3d(tmp_path)
    (tmp_path / "a01_s1_id1.txt").write_text("1 2 3\n" * 14 + "1 2\n")
    with pytest.raises(DatasetError, match=r"a01_s1_id1.txt:15: 2 values"):
        datasets.load_florence3d(tmp_path)


# ---------------------------------------------------------------- body measures, every loader
#
# Anatomical ranges of datasets.body_measures (metres). Segment lengths as fractions of
# stature H: Drillis, Contini & Bluestein (1964), as tabulated in Winter, "Biomechanics and
# Motor Control of Human Movement" (4th ed., 2009), fig. 4.1: thigh (hip to knee) 0.245 H,
# leg (knee to ankle) 0.246 H, upper arm 0.186 H, shoulder width (biacromial) 0.259 H, hip
# width (body breadth at the hips) 0.191 H; heights of the shoulder 0.818 H, the hip
# (greater trochanter) 0.530 H, the chin 0.870 H, the ankle 0.039 H. Adults: H 1.50-1.95 m
# (small women to tall men). Each range is the fraction times that stature band, widened by
# TOLERANCE_M for where a tracker puts a joint centre inside the body.
TOLERANCE_M = 0.03
ADULT_STATURE_M = (1.50, 1.95)


def _band(fraction, stature, offset=0.0):
    return (fraction * stature[0] + offset - TOLERANCE_M, fraction * stature[1] + offset + TOLERANCE_M)


def _ranges(stature):
    return {
        "thigh": _band(0.245, stature),
        "shin": _band(0.246, stature),                 # the project's 15-joint "foot" is the ankle
        "upper_arm": _band(0.186, stature),
        # trackers' shoulders are the glenohumeral joint centres, inside the acromia the
        # biacromial breadth is measured on: 0.04 m each side is this file's estimate (the
        # humeral head's radius, 0.02-0.025 m, plus the acromion's overhang), not a table's
        "shoulder_width": _band(0.259, stature, offset=-0.08),
        # the hip joint centres lie 14% of the inter-ASIS distance medial of each anterior
        # superior iliac spine (Bell, Brand & Pedersen 1989, Human Movement Science 8:3-16),
        # so 0.72 x that distance apart; adult inter-ASIS distances taken as 0.20-0.28 m
        "hip_width": (0.72 * 0.20 - TOLERANCE_M, 0.72 * 0.28 + TOLERANCE_M),
        "trunk": _band(0.818 - 0.530, stature),        # neck (shoulder height) to the hips
        # head joint at the middle of the head (chin 0.870 H, vertex 1.0 H) above the ankle
        "standing_height": _band((0.870 + 1.0) / 2 - 0.039, stature),
    }


BODY_RANGES = {name: _ranges(ADULT_STATURE_M) for name in datasets.DATASETS}
# CAD-60: NiTE's skeleton there is not the subjects' size. Its bones are rigid (a bone's
# length varies by a median 0.24 mm within a recording; Florence 6 mm, UTKinect 19 mm) and
# differ by 2-10% between the four subjects, two men and two women (Sung et al. 2012): a fixed
# body, which measures like a person of 1.35-1.60 m (standing height 1.31 m, hip to foot
# 0.70 m standing still). docs/dataset-format.md.
BODY_RANGES["cad60"] = _ranges((1.35, 1.60))
# MSR-Action3D: its tracker (2010, before the Kinect SDK) puts the hip joints at the waist's
# outer contour, not at the hip joint centres: the hips sit at the hip centre's height (the
# SDK's in UTKinect 0.074 m below it) and 0.35 m apart, the body's hip breadth (0.191 H), while
# its shin (0.43 m), arms and shoulders are as anatomical as the others'. The thigh is
# therefore measured from up to 0.10 m above the hip joint centre (which lies about 0.07 m
# below the iliac spines, 30% of the inter-ASIS distance, Bell et al. 1989).
BODY_RANGES["msr_action3d"]["thigh"] = _band(0.245, ADULT_STATURE_M, offset=0.10)
BODY_RANGES["msr_action3d"]["hip_width"] = _band(0.191, ADULT_STATURE_M)


def _out_of_range(name, measures):
    """The measures of dataset ``name`` outside BODY_RANGES, as readable strings."""
    return [f"{key} {measures[key]:.3f} not in [{lo:.3f}, {hi:.3f}]"
            for key, (lo, hi) in BODY_RANGES[name].items()
            if not lo <= measures[key] <= hi]  # NaN (no standing frame) is out of range too


@pytest.mark.parametrize("name, options", [
    ("cad60", {}), ("utkinect", {}), ("msr_action3d", {"version": "real_world"}),
    ("msr_action3d", {"version": "screen"}), ("florence3d", {}), ("project", {})])
def test_bone_lengths_are_human(name, options):
    """Every loader's skeleton has human proportions (medians over all its frames): a wrong
    unit, axis or joint order shows here first (see test_body_ranges_catch_loader_defects)."""
    if name == "project":
        folder = datasets.data_root() / "project"
        if not folder.is_dir():
            pytest.skip(f"no real recordings in the project format at {folder} to measure "
                        "(the synthesiser's files have the body sizes it was given, not data)")
    else:
        require_dataset(name)
    seqs = datasets.load_dataset(name, **options)
    measures = datasets.body_measures(seqs, datasets.BEND_ACTIVITIES[name])
    assert _out_of_range(name, measures) == [], measures


def test_body_measure_table_lists_absent_datasets(tmp_path):
    table = datasets.body_measure_table(tmp_path).splitlines()
    assert table[0].split(" | ")[1:3] == ["thigh", "shin"]
    assert len(table) == 2 + len(datasets.BODY_MEASURE_SOURCES)
    assert all(row.count("absent") == len(datasets.BODY_MEASURES) for row in table[2:])


def _altered(seqs, change):
    from assisted_living.sequence_io import Sequence
    return [Sequence.from_sensor_positions(change(s.positions.copy()), valid=s.valid, times=s.times,
                                           subject=s.subject, activity=s.activity,
                                           joint_model=s.joint_model) for s in seqs]


def test_body_ranges_catch_loader_defects():
    """The ranges fail on the defects they are there for: millimetres left as metres, a
    swapped up axis, hips and knees swapped, the skeleton read at a 10% wrong scale."""
    folder = require_dataset("utkinect")
    seqs = datasets.load_utkinect(folder, recordings=["s01_e01", "s05_e02", "s09_e01"])
    assert _out_of_range("utkinect", datasets.body_measures(seqs)) == []
    hip = [KINECT20.index("left_hip"), KINECT20.index("right_hip")]
    knee = [KINECT20.index("left_knee"), KINECT20.index("right_knee")]

    def swap_hips_knees(p):
        p[:, hip + knee] = p[:, knee + hip]
        return p

    defects = {"millimetres": lambda p: p * 1000.0, "y up": lambda p: p[..., [0, 2, 1]],
               "hips and knees": swap_hips_knees, "scale 0.9": lambda p: p * 0.9}
    for what, change in defects.items():
        assert _out_of_range("utkinect", datasets.body_measures(_altered(seqs, change))), what


def test_msr_hips_are_at_the_waist_and_versions_agree():
    """The reason for MSR-Action3D's long thigh: its hip joints are at the hip centre's
    height and at the body's hip breadth (UTKinect's SDK hips: 0.07 m lower, 0.15 m apart),
    while its shin is anatomical; and the screen release measures as the real-world one."""
    folder = require_dataset("msr_action3d")
    real = datasets.load_msr_action3d(folder, subjects=[1, 2, 3])
    pos = np.concatenate([s.positions[s.valid.all(axis=1)] for s in real])
    hips = (pos[:, KINECT20.index("left_hip")] + pos[:, KINECT20.index("right_hip")]) / 2
    assert abs(np.median(pos[:, KINECT20.index("hip_center"), 2] - hips[:, 2])) < 0.03
    assert 0.26 < np.median(np.linalg.norm(pos[:, KINECT20.index("left_hip")]
                                           - pos[:, KINECT20.index("right_hip")], axis=1)) < 0.40
    screen = datasets.load_msr_action3d(folder, subjects=[1, 2, 3], version="screen")
    a, b = datasets.body_measures(real), datasets.body_measures(screen)
    for key in ("thigh", "shin", "upper_arm", "shoulder_width", "hip_width", "trunk"):
        assert abs(a[key] - b[key]) < 0.01, (key, a[key], b[key])
