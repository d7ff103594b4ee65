"""The realism report's measures (synthesis/realism.py) on data whose answer is known."""
import numpy as np
import pytest

from assisted_living.synthesis import realism


def _parts(rng, n_seq, shift):
    return [rng.normal(shift, 1.0, size=(40, 4)) for _ in range(n_seq)]


def test_domain_auc_is_chance_for_one_domain_and_high_for_separable_ones():
    rng = np.random.default_rng(0)
    same = realism.domain_auc(_parts(rng, 4, 0.0), _parts(rng, 4, 0.0), seed=1)
    apart = realism.domain_auc(_parts(rng, 4, 0.0), _parts(rng, 4, 3.0), seed=1)
    assert 0.35 < same < 0.65
    assert apart > 0.97


def test_domain_auc_needs_two_sequences_per_domain():
    rng = np.random.default_rng(1)
    with pytest.raises(ValueError, match="two sequences"):
        realism.domain_auc(_parts(rng, 1, 0.0), _parts(rng, 4, 0.0))


def test_range_agreement_coverage_and_shift():
    rng = np.random.default_rng(2)
    real = rng.normal(0.0, 1.0, size=(5000, 2))
    synth = np.column_stack([rng.normal(0.0, 1.0, 5000), rng.normal(5.0, 0.1, 5000)])
    out = realism.range_agreement(real, synth)
    assert out["coverage"][0] > 0.95 and out["coverage"][1] < 0.01
    assert abs(out["shift"][0]) < 0.1 and out["shift"][1] == pytest.approx(5.0 / 1.349, rel=0.1)


def test_bone_lengths_of_a_rigid_skeleton():
    from assisted_living.sequence_io import Sequence
    from assisted_living.skeleton import OPENNI15
    rng = np.random.default_rng(3)
    base = rng.normal(0.0, 0.3, size=(OPENNI15.n_joints, 3))
    positions = base[None] + np.linspace(0, 1, 40)[:, None, None] * np.array([1.0, 0.0, 0.0])
    seq = Sequence.from_sensor_positions(positions, subject="s", activity="a")
    table = realism.bone_lengths([seq])
    a, b = OPENNI15.index("head"), OPENNI15.index("neck")
    median, sd = table["head-neck"][0]
    assert median == pytest.approx(np.linalg.norm(base[a] - base[b])) and sd < 1e-9
