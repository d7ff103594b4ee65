import numpy as np
import pytest

from assisted_living.sequence_io import (Sequence, SequenceFormatError, read_sequence,
                                         write_sequence)
from assisted_living.skeleton import KINECT20, KINECT20_TO_OPENNI15_INDEX, OPENNI15


def _random_sequence(n=7, seed=0):
    rng = np.random.default_rng(seed)
    positions = rng.normal(size=(n, 15, 3))
    valid = rng.random((n, 15)) > 0.1
    valid[:, OPENNI15.torso_index] = True
    labels = ["standing still"] * 3 + ["falling down"] * (n - 3)
    return Sequence.from_sensor_positions(positions, valid=valid, labels=labels, subject="s1",
                                          activity="falling down", source="unit test")


def test_round_trip_is_exact(tmp_path):
    seq = _random_sequence()
    path = tmp_path / "a.alseq"
    write_sequence(path, seq)
    back = read_sequence(path)
    np.testing.assert_array_equal(back.positions, seq.positions)
    np.testing.assert_array_equal(back.positions_torso, seq.positions_torso)
    np.testing.assert_array_equal(back.valid, seq.valid)
    np.testing.assert_array_equal(back.times, seq.times)
    assert list(back.labels) == list(seq.labels)
    assert (back.subject, back.activity, back.source) == ("s1", "falling down", "unit test")


def test_invalid_joints_are_zeroed_and_torso_relative():
    seq = _random_sequence()
    assert np.all(seq.positions[~seq.valid] == 0.0)
    torso = seq.positions[:, OPENNI15.torso_index]
    ok = seq.valid
    np.testing.assert_allclose(seq.positions_torso[ok],
                               (seq.positions - torso[:, None, :])[ok], atol=1e-12)


def test_nan_input_is_marked_invalid():
    positions = np.zeros((2, 15, 3))
    positions[1, 4] = np.nan
    seq = Sequence.from_sensor_positions(positions, subject="s", activity="a")
    assert not seq.valid[1, 4] and seq.valid[0, 4]
    assert np.isfinite(seq.positions).all()


def test_truncated_file_names_file_and_line(tmp_path):
    path = tmp_path / "t.alseq"
    write_sequence(path, _random_sequence())
    text = path.read_text().splitlines()
    text[-1] = text[-1][: len(text[-1]) // 2]
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(SequenceFormatError) as err:
        read_sequence(path)
    assert f"{path}:{len(text)}:" in str(err.value)


def test_not_a_sequence_file(tmp_path):
    path = tmp_path / "x.alseq"
    path.write_text("hello\n")
    with pytest.raises(SequenceFormatError, match=":1:"):
        read_sequence(path)


def test_kinect20_mapping_names_match():
    assert len(KINECT20_TO_OPENNI15_INDEX) == 15
    assert KINECT20.joint_names[KINECT20_TO_OPENNI15_INDEX[OPENNI15.torso_index]] == "spine"
    assert (OPENNI15.mirror_permutation()[OPENNI15.mirror_permutation()] == np.arange(15)).all()
