"""Motion synthesiser: synthetic people doing the thesis activities in front of a Kinect.

Layers (docs/synthesis.md):

* :mod:`.body` - anthropometric body model and forward kinematics (joint angles ->
  landmarks), so bone lengths are constant by construction;
* :mod:`.subjects` - synthetic subjects drawn from documented distributions;
* :mod:`.motion` - contacts, support and the root path; segments chained into a
  :class:`~.motion.SyntheticMotion` in the world (room) frame;
* :mod:`.movements` - the 8 thesis activities, the fall confounders and transitions;
* :mod:`.sensor` - the Kinect pose and the tracker's errors, to the sensor frame;
* :mod:`.generate` - sequences and datasets (``Sequence``, the ``.alseq`` format);
* :mod:`.scenarios` - scripted streams from YAML (config/scenarios/);
* :mod:`.calibration` - fitted parameters (``calibration.json``) and literature priors.
"""
from .movements import (CONFOUNDER_ACTIVITIES, DEFAULT_MODEL_LABELS, OTHER,
                        SYNTHETIC_ACTIVITIES, TRANSITION_ACTIVITIES)
from .generate import (ViewSampler, dataset, motion_to_sequence, resolve_activities,
                       synthesize_motion, synthesize_sequence)
from .motion import SyntheticMotion
from .sensor import SensorModel, SensorPose
from .subjects import Subject, draw_subject, draw_subjects

__all__ = ["CONFOUNDER_ACTIVITIES", "TRANSITION_ACTIVITIES", "SYNTHETIC_ACTIVITIES",
           "DEFAULT_MODEL_LABELS", "OTHER", "ViewSampler", "dataset", "motion_to_sequence",
           "resolve_activities", "synthesize_motion", "synthesize_sequence", "SyntheticMotion",
           "SensorModel", "SensorPose", "Subject", "draw_subject", "draw_subjects"]
