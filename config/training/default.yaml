# The training data of the shipped default model (models/default). scripts/train_default_model
# reads this file and nothing else; `assisted-living cross-dataset` leaves each real dataset
# out of it in turn. Format: src/assisted_living/recipe.py. The public datasets are research
# data under their authors' terms (../shared/datasets/README.md): a model trained on them is
# for research use.
description: >-
  real people wherever a public dataset has the activity (CAD-60, UTKinect-Action3D,
  Florence 3D, MSR-Action3D), with two augmented copies of each real sequence; synthetic
  people for what none has (falls, runs, jumps and the floor-level fall confounders) and
  for the walking and standing still their runs and jumps are told from; `other` = real
  bends to the floor and the synthetic confounders
classes: [walking, standing still, working on computer, talking on the phone, sitting down,
          jumping, falling down, running, other]
joints: 15            # the 15 OpenNI joints openni_tracker publishes; 20-joint sets are mapped
rate_hz: 30.0         # every sequence is resampled to the robot's skeleton rate
window_s: 0.3333333333333333   # t_w, the thesis's 10 frames at 30 Hz
frame_stride: 2       # train on every 2nd frame (features use all frames)
seed: 1               # kNN subset and everything random in training
knn_max_samples: 3000 # bounds kNN's memory and per-frame cost online
max_class_frames: 4000 # no class swamps the others (after the stride)

augment:              # augmented copies of every real sequence (assisted_living.augment)
  copies: 2
  heading_deg: 60.0
  tilt_deg: 10.0
  scale: [0.9, 1.1]
  mirror: true

datasets:
  cad60:
    map:
      still: standing still
      talking on the phone: talking on the phone
      working on computer: working on computer
  utkinect:
    map:
      walk: walking
      carry: walking      # walking while carrying a box: the legs and torso walk
      sitDown: sitting down
      pickUp: other       # a real bend to the floor: a hard negative for falls
  florence3d:
    map:
      sit down: sitting down
      answer phone: talking on the phone
      bow: other          # hard negatives for falls: the torso goes down and forward
      tight lace: other
  msr_action3d:
    map:
      bend: other
      pick up & throw: other
      # jogging is running on the spot: no displacement, so not the risk `running` (whose
      # kinematic evidence is the torso's horizontal speed); left out of training.

synthetic:
  subjects: 16
  seed: 1
  takes: 1
  duration_s: 10.0
  activities: [falling down, running, jumping, lying down, kneeling, squatting, bending,
               tying a shoe, walking, standing still]   # walking, standing still: so that a
                                                        # synthetic walker is not a runner
  map:
    walking: walking
    standing still: standing still
    falling down: falling down
    running: running
    jumping: jumping
    lying down: other
    kneeling: other
    squatting: other
    bending: other
    tying a shoe: other
    getting up: other
    standing up: other
