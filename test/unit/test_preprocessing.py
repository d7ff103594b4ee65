"""Moving average (eq. 3.8) and min-max normalisation (eq. 3.9)."""
import numpy as np
import pytest

from assisted_living.preprocessing import MinMaxNormalizer, moving_average


def test_moving_average_interior_is_the_centred_mean():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(40, 3))
    out = moving_average(x, span=11)
    for i in range(5, 35):
        np.testing.assert_allclose(out[i], x[i - 5:i + 6].mean(axis=0), rtol=1e-12, atol=1e-12)


def test_moving_average_edges_shrink_symmetrically():
    x = np.arange(10, dtype=float) ** 2
    out = moving_average(x, span=5)
    assert out[0] == x[0]                          # no neighbour on the left: kept
    assert out[1] == pytest.approx(x[:3].mean())   # one on each side
    assert out[2] == pytest.approx(x[:5].mean())   # the full span
    assert out[-1] == x[-1]
    assert out[-2] == pytest.approx(x[-3:].mean())


def test_moving_average_keeps_constants_and_lines():
    const = np.full((7, 2), 3.5)
    np.testing.assert_allclose(moving_average(const), const)
    line = np.linspace(0, 1, 30)
    np.testing.assert_allclose(moving_average(line), line, atol=1e-12)   # symmetric: no lag


def test_moving_average_arguments():
    x = np.ones((4, 2))
    np.testing.assert_array_equal(moving_average(x, span=1), x)
    assert moving_average(np.zeros((0, 3))).shape == (0, 3)
    for bad in (0, 4, 2.5, -3, True):
        with pytest.raises(ValueError):
            moving_average(x, span=bad)
    with pytest.raises(ValueError):
        moving_average(np.zeros((2, 2, 2)))


def test_minmax_maps_training_range_to_unit_interval():
    train = np.array([[0.0, 10.0], [2.0, 20.0], [4.0, 30.0]])
    norm = MinMaxNormalizer().fit(train)
    np.testing.assert_allclose(norm.transform(train), [[0, 0], [0.5, 0.5], [1, 1]])
    np.testing.assert_allclose(norm.min_, [0, 10])
    np.testing.assert_allclose(norm.max_, [4, 30])


def test_minmax_clips_test_values_outside_the_training_range():
    norm = MinMaxNormalizer().fit(np.array([[0.0], [10.0]]))
    np.testing.assert_allclose(norm.transform(np.array([[-5.0], [5.0], [25.0]]))[:, 0],
                               [0.0, 0.5, 1.0])
    raw = MinMaxNormalizer(clip=False).fit(np.array([[0.0], [10.0]]))
    np.testing.assert_allclose(raw.transform(np.array([[-5.0], [25.0]]))[:, 0], [-0.5, 2.5])


def test_minmax_constant_features_map_to_zero():
    train = np.array([[1.0, 7.0], [2.0, 7.0]])
    norm = MinMaxNormalizer().fit(train)
    out = norm.transform(np.array([[1.5, 7.0], [1.5, 100.0]]))
    np.testing.assert_allclose(out[:, 1], 0.0)
    np.testing.assert_allclose(out[:, 0], 0.5)
    assert norm.constant_.tolist() == [False, True]


def test_minmax_rows_arrays_and_errors():
    train = np.random.default_rng(1).normal(size=(20, 4))
    norm = MinMaxNormalizer().fit(train)
    np.testing.assert_allclose(norm.transform(train[3]), norm.transform(train)[3])
    again = MinMaxNormalizer.from_arrays(norm.min_, norm.max_)
    np.testing.assert_array_equal(again.transform(train), norm.transform(train))
    with pytest.raises(ValueError):
        norm.transform(np.zeros((2, 3)))
    with pytest.raises(ValueError):
        MinMaxNormalizer().fit(np.array([[np.nan, 1.0]]))
    with pytest.raises(ValueError):
        norm.transform(np.array([[np.inf, 0, 0, 0]]))
    with pytest.raises(ValueError):
        MinMaxNormalizer.from_arrays([1.0], [0.0])
    with pytest.raises(RuntimeError):
        MinMaxNormalizer().transform(train)


def _irregular_sequence():
    from assisted_living.sequence_io import Sequence
    ids = np.array([0, 2, 5, 7, 9, 12, 14, 16, 19, 21, 60, 62, 64])   # frame ids at 30 Hz, a gap
    times = ids / 30.0
    positions = np.zeros((len(ids), 15, 3))
    positions[:, :, 0] = 2.0 + times[:, None]           # moving away at 1 m/s
    positions[:, :, 2] = np.arange(15)[None, :] * 0.1
    valid = np.ones((len(ids), 15), bool)
    valid[3, 4] = False
    labels = ["walk"] * 5 + ["sitDown"] * 8
    return Sequence.from_sensor_positions(positions, valid=valid, times=times, labels=labels,
                                          subject="s1", activity="walk", rate_hz=12.0)


def test_resample_to_a_steady_rate_interpolates_and_keeps_breaks():
    from assisted_living.preprocessing import resample
    seq = _irregular_sequence()
    out = resample(seq, 30.0, max_gap_s=0.5)
    assert out.rate_hz == 30.0
    # two blocks: ids 0..21 (22 frames at 30 Hz) and 60..64 (5 frames); the 1.3 s gap stays
    assert len(out) == 22 + 5
    np.testing.assert_allclose(np.diff(out.times[:22]), 1 / 30.0)
    assert out.times[22] == pytest.approx(2.0)
    np.testing.assert_allclose(out.positions[:, 0, 0], 2.0 + out.times)   # linear motion exact
    # a joint is valid only where both neighbours are: frame 7 (id 7) was invalid for joint 4
    assert not out.valid[5:10, 4].all() and out.valid[:, 3].all()
    assert (out.positions[~out.valid] == 0).all()
    assert list(out.labels[:8]) == ["walk"] * 8 and out.labels[-1] == "sitDown"
    assert seq.rate_hz == 12.0 and len(seq) == 13                          # input untouched
    with pytest.raises(ValueError, match="rate_hz"):
        resample(seq, 0.0, 0.5)
    with pytest.raises(ValueError, match="max_gap_s"):
        resample(seq, 30.0, 0.0)


def test_one_stream_break_test_for_frames_and_arrays():
    from assisted_living.preprocessing import stream_break, stream_breaks
    assert not stream_break(1.0, 1.5, 0.5) and stream_break(1.0, 1.51, 0.5)
    assert stream_break(1.0, 0.9, 0.5) and not stream_break(1.0, 1.0, 0.5)
    assert stream_break(1.0, 1.0, 0.5, repeated_breaks=True)
    times = [0.0, 0.1, 0.7, 0.6, 0.6, 0.7]
    assert stream_breaks(times, 0.5) == [(0, 2), (2, 3), (3, 6)]
    assert stream_breaks(times, 0.5, repeated_breaks=True) == [(0, 2), (2, 3), (3, 4), (4, 6)]
    assert stream_breaks([], 0.5) == [(0, 0)] and stream_breaks([3.0], 0.5) == [(0, 1)]
