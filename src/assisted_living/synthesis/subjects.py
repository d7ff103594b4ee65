"""Synthetic subjects: who moves (stature, proportions, handedness, speed, style).

A subject is a pure function of ``(population seed, index)``: subject ``i`` of seed ``S``
has the id ``synS-iiii`` and its own random stream ``SeedSequence(S, spawn_key=(i,))``,
independent of how many subjects are drawn. Held-out subjects are therefore either other
indices of the same seed (``first_index``) or another seed; their ids never collide.

Distributions (documented in docs/synthesis.md):

* sex 1:1; stature normal, female mean 1.63 m, male 1.77 m, sd 0.07 m (adult European
  statures, NCD Risk Factor Collaboration, eLife 2016), truncated to 1.50-1.95 m;
* segment lengths = stature x tracker profile fraction (Winter 2009) x an individual
  factor, normal with a coefficient of variation of 3% (clipped at 2 sd), the same for
  both sides, so bone lengths are constant within a subject;
* handedness: left with probability 0.106 (Papadatou-Pastou et al., Psychol. Bull. 2020);
* speed: one tempo factor, normal(1, 0.10) clipped to 0.75-1.25, scaling cadences;
* movement style: arm-swing, stride, sway, fidget and trunk-lean factors (see ``Style``).
"""
from dataclasses import asdict, dataclass
from typing import Dict, List

import numpy as np

from .body import LENGTH_KEYS, Body, make_body

HEIGHT_RANGE = (1.50, 1.95)
HEIGHT_MEAN = {"female": 1.63, "male": 1.77}
HEIGHT_SD = 0.07
PROPORTION_CV = 0.03
LEFT_HANDED_P = 0.106


@dataclass(frozen=True)
class Style:
    """Per-subject movement style factors (1 = average)."""

    arm_swing: float      # walking/running arm-swing amplitude
    stride: float         # step length relative to the height-based norm
    sway: float           # postural sway amplitude
    fidget: float         # amount of small idle movements
    trunk_lean_deg: float  # habitual forward lean of the trunk
    elbow_carry_deg: float  # habitual elbow flexion when the arms hang


@dataclass(frozen=True)
class Subject:
    subject_id: str
    seed: int
    index: int
    sex: str
    height: float
    handedness: str
    tempo: float
    style: Style
    proportions: Dict[str, float]

    @property
    def dominant(self) -> str:
        return self.handedness

    @property
    def non_dominant(self) -> str:
        return "left" if self.handedness == "right" else "right"

    def body(self, profile: Dict[str, float]) -> Body:
        """This subject's segment lengths under a tracker profile (fractions of H)."""
        return make_body(self.height, profile, self.proportions)

    def metadata(self) -> Dict[str, str]:
        """Flat text metadata for the .alseq header."""
        meta = {"subject_seed": str(self.seed), "subject_index": str(self.index),
                "sex": self.sex, "height_m": f"{self.height:.3f}", "handedness": self.handedness,
                "tempo": f"{self.tempo:.3f}"}
        meta.update({f"style_{k}": f"{v:.3f}" for k, v in asdict(self.style).items()})
        return meta


def subject_id(seed: int, index: int) -> str:
    return f"syn{int(seed)}-{int(index):04d}"


def _truncated_normal(rng, mean, sd, low, high):
    for _ in range(1000):
        x = rng.normal(mean, sd)
        if low <= x <= high:
            return float(x)
    return float(np.clip(mean, low, high))


def draw_subject(seed: int, index: int) -> Subject:
    """Subject ``index`` of the population with seed ``seed`` (deterministic)."""
    if int(seed) < 0 or int(index) < 0:
        raise ValueError("subject seed and index must be non-negative integers")
    rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(index),)))
    sex = "female" if rng.random() < 0.5 else "male"
    height = _truncated_normal(rng, HEIGHT_MEAN[sex], HEIGHT_SD, *HEIGHT_RANGE)
    proportions = {k: float(np.clip(rng.normal(1.0, PROPORTION_CV), 1 - 2 * PROPORTION_CV,
                                    1 + 2 * PROPORTION_CV)) for k in LENGTH_KEYS}
    handedness = "left" if rng.random() < LEFT_HANDED_P else "right"
    tempo = float(np.clip(rng.normal(1.0, 0.10), 0.75, 1.25))
    style = Style(
        arm_swing=float(np.clip(rng.lognormal(0.0, 0.25), 0.5, 1.8)),
        stride=float(np.clip(rng.normal(1.0, 0.08), 0.8, 1.2)),
        sway=float(np.clip(rng.lognormal(0.0, 0.35), 0.4, 2.5)),
        fidget=float(np.clip(rng.lognormal(0.0, 0.4), 0.3, 3.0)),
        trunk_lean_deg=float(np.clip(rng.normal(3.0, 2.5), -3.0, 10.0)),
        elbow_carry_deg=float(np.clip(rng.normal(12.0, 5.0), 2.0, 30.0)),
    )
    return Subject(subject_id=subject_id(seed, index), seed=int(seed), index=int(index), sex=sex,
                   height=height, handedness=handedness, tempo=tempo, style=style,
                   proportions=proportions)


def draw_subjects(n: int, seed: int, first_index: int = 0) -> List[Subject]:
    """Subjects ``first_index .. first_index + n - 1`` of population ``seed``."""
    if n < 0:
        raise ValueError("number of subjects must be >= 0")
    return [draw_subject(seed, first_index + i) for i in range(n)]
