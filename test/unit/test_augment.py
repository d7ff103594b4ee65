"""Augmented copies of recorded sequences: rigid turns and tilts keep the body, the scale
scales it, the mirror swaps the sides, and the copies are reproducible."""
import numpy as np

from assisted_living.augment import Augmentation, augmented_copies, transform_sequence
from assisted_living.sequence_io import Sequence
from assisted_living.skeleton import OPENNI15


def _person(frames=6):
    rng = np.random.default_rng(3)
    base = np.array([[0, 0, 1.6], [0, 0, 1.4], [0, 0, 1.1], [0, 0.2, 1.4], [0, 0.25, 1.1],
                     [0.1, 0.3, 0.9], [0, -0.2, 1.4], [0, -0.25, 1.1], [0.3, -0.3, 1.3],
                     [0, 0.1, 0.9], [0, 0.1, 0.5], [0, 0.1, 0.1], [0, -0.1, 0.9],
                     [0, -0.1, 0.5], [0, -0.1, 0.1]], dtype=float) + [3.0, 0.5, 0.0]
    pos = base + rng.normal(0, 0.01, (frames, 15, 3)) + np.linspace(0, 0.3, frames)[:, None, None] * [1, 0, 0]
    valid = np.ones((frames, 15), dtype=bool)
    valid[2, 5] = False
    return Sequence.from_sensor_positions(pos, valid=valid, subject="s1", activity="walking",
                                          labels=["walking"] * frames)


def _bones(seq):
    idx = OPENNI15.bone_indices()
    return np.linalg.norm(seq.positions[:, idx[:, 0]] - seq.positions[:, idx[:, 1]], axis=-1)


def test_turn_and_tilt_are_rigid_and_keep_the_labels():
    seq = _person()
    out = transform_sequence(seq, heading=np.radians(50), tilt=np.radians(8), scale=1.0, mirror=False)
    ok = seq.valid.all(axis=1)
    np.testing.assert_allclose(_bones(out)[ok], _bones(seq)[ok], atol=1e-9)
    assert out.labels.tolist() == seq.labels.tolist()
    np.testing.assert_array_equal(out.valid, seq.valid)
    np.testing.assert_array_equal(out.positions[~out.valid], 0.0)
    # the torso moves: a 50 degree turn about the vertical sends the walk along another axis
    path = out.positions[-1, 2] - out.positions[0, 2]
    assert abs(path[1]) > 0.15


def test_scale_scales_the_body_about_the_torso():
    seq = _person()
    out = transform_sequence(seq, heading=0.0, tilt=0.0, scale=1.1, mirror=False)
    ok = seq.valid.all(axis=1)
    np.testing.assert_allclose(_bones(out)[ok], 1.1 * _bones(seq)[ok], rtol=1e-9)
    np.testing.assert_allclose(out.positions[:, 2], seq.positions[:, 2])


def test_mirror_swaps_the_sides():
    seq = _person()
    out = transform_sequence(seq, heading=0.0, tilt=0.0, scale=1.0, mirror=True)
    lh, rh = OPENNI15.index("left_hand"), OPENNI15.index("right_hand")
    # the raised right hand (x 0.3 nearer the sensor, z 1.3) is now the left one
    np.testing.assert_allclose(out.positions[0, lh, 2], seq.positions[0, rh, 2])
    assert not out.valid[2, rh] and out.valid[2, lh]
    np.testing.assert_allclose(_bones(out)[seq.valid.all(axis=1)].sum(axis=1),
                               _bones(seq)[seq.valid.all(axis=1)].sum(axis=1))


def test_copies_are_seeded():
    seqs = [_person(), _person(4)]
    aug = Augmentation(copies=2)
    a, b = augmented_copies(seqs, aug, 5), augmented_copies(seqs, aug, 5)
    assert len(a) == 4
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.positions, y.positions)
        assert x.extra["augmented"] == y.extra["augmented"]
    c = augmented_copies(seqs, aug, 6)
    assert not np.allclose(a[0].positions, c[0].positions)
    assert augmented_copies(seqs, Augmentation(copies=0), 5) == []
