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
