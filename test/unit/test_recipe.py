"""Training recipes: parsing and its one-line errors, leave-dataset-out splits, the data a
recipe yields, and deterministic training (small synthetic recipes, no public data)."""
import textwrap

import numpy as np
import pytest

from assisted_living import cross_dataset, recipe as recipes
from assisted_living.recipe import RecipeError, UNMAPPED

from conftest import require_dataset

SMALL = """
classes: [walking, standing still, sitting down, falling down, other]
frame_stride: 3
seed: 2
knn_max_samples: 200
datasets:
  utkinect:
    map: {walk: walking, sitDown: sitting down, pickUp: other}
  florence3d:
    map: {sit down: sitting down, bow: other}
synthetic:
  subjects: 2
  duration_s: 3.0
  activities: [falling down, bending]
  map: {falling down: falling down, bending: other, standing still: standing still}
"""


def write(tmp_path, text, name="recipe.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_default_recipe_parses_and_names_every_real_dataset():
    recipe = recipes.load_recipe()
    assert recipe.path.endswith("config/training/default.yaml")
    assert set(recipe.dataset_names()) == {"cad60", "utkinect", "florence3d", "msr_action3d"}
    assert recipe.window == 10 and recipe.rate_hz == 30.0
    targets = {c for d in recipe.datasets for c in d.label_map.values()}
    targets |= set(recipe.synthetic.label_map.values())
    assert targets == set(recipe.classes)  # every class is learnt from something


@pytest.mark.parametrize("edit, key", [
    ("seed: 2\n", None),
    ("sede: 2\n", "sede"),
    ("datasets:\n  utkinect:\n    mapp: {walk: walking}\n", "datasets.utkinect.mapp"),
    ("datasets:\n  kard:\n    map: {walk: walking}\n", "datasets.kard"),
    ("datasets:\n  utkinect:\n    map: {walk: strolling}\n", "datasets.utkinect.map.walk"),
    ("frame_stride: 0\n", "frame_stride"),
    ("frame_stride: 1.5\n", "frame_stride"),
    ("synthetic:\n  subjects: 2\n  activities: [flying]\n  map: {flying: walking}\n",
     "synthetic.activities"),
    ("synthetic:\n  subjects: 2\n  activities: [walking]\n  map: {walking: walking}\n  seeds: 3\n",
     "synthetic.seeds"),
])
def test_a_bad_key_is_one_line_naming_the_file_and_the_key(tmp_path, edit, key):
    text = "classes: [walking]\n"
    if not edit.startswith("datasets"):
        text += "datasets:\n  utkinect:\n    map: {walk: walking}\n"
    text += edit
    path = write(tmp_path, text)
    if key is None:
        assert recipes.load_recipe(path).seed == 2
        return
    with pytest.raises(RecipeError) as info:
        recipes.load_recipe(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {key}:"), message
    assert info.value.key == key


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(RecipeError, match=r"missing.yaml: \(file\): cannot read"):
        recipes.load_recipe(tmp_path / "missing.yaml")
    with pytest.raises(RecipeError, match=r"\(file\): not valid YAML"):
        recipes.load_recipe(write(tmp_path, "classes: [a\n"))
    with pytest.raises(RecipeError, match=r": datasets: missing"):
        recipes.load_recipe(write(tmp_path, "classes: [walking]\n"))


def test_leave_dataset_out_splits_cover_each_dataset_and_fill_lost_classes(tmp_path):
    recipe = recipes.load_recipe(write(tmp_path, SMALL))
    splits = cross_dataset.leave_dataset_out_splits(recipe)
    assert [name for name, _ in splits] == ["utkinect", "florence3d"]
    without_utk = dict(splits)["utkinect"]
    assert without_utk.dataset_names() == ["florence3d"]
    # walking exists only in UTKinect: leaving it out learns the synthesiser's walking
    assert "walking" in without_utk.synthetic.activities
    assert without_utk.synthetic.label_map["walking"] == "walking"
    without_flo = dict(splits)["florence3d"]
    assert without_flo.dataset_names() == ["utkinect"]
    assert "sitting down" not in without_flo.synthetic.activities  # UTKinect still has it
    with pytest.raises(ValueError, match="kard"):
        cross_dataset.leave_dataset_out_splits(recipe, ["kard"])


def test_pooled_new_person_folds_leave_out_each_person_once():
    from assisted_living.sequence_io import Sequence
    seqs = [Sequence.from_sensor_positions(np.zeros((2, 15, 3)), subject=subj, activity="walking",
                                           extra={"dataset": ds})
            for ds, subj in [("utkinect", "s01"), ("utkinect", "s02"), ("florence3d", "s01"),
                             ("utkinect", "s01")]]
    folds = cross_dataset.pooled_new_person_folds(seqs)
    assert [p for p, _, _ in folds] == ["florence3d/s01", "utkinect/s01", "utkinect/s02"]
    people = dict((p, (tr.tolist(), te.tolist())) for p, tr, te in folds)
    assert people["utkinect/s01"] == ([1, 2], [0, 3])  # the same subject number elsewhere stays


def test_relabel_marks_unlisted_labels_unmapped():
    from assisted_living.sequence_io import Sequence
    seq = Sequence.from_sensor_positions(np.zeros((3, 15, 3)), subject="s1", activity="carry",
                                         labels=["walk", "carry", "wave"])
    out, = recipes.relabel([seq], {"walk": "walking", "carry": "walking"})
    assert out.labels.tolist() == ["walking", "walking", UNMAPPED]
    assert out.activity == "walking" and out.extra["dataset_label"] == "carry"
    assert seq.labels.tolist() == ["walk", "carry", "wave"]  # the input is not changed


def test_synthetic_only_recipe_trains_deterministically(tmp_path):
    text = """
    classes: [walking, falling down, other]
    frame_stride: 4
    knn_max_samples: 150
    datasets: {}
    synthetic:
      subjects: 2
      duration_s: 3.0
      activities: [falling down, bending]
      map: {falling down: falling down, bending: other, walking: walking}
    """
    recipe = recipes.load_recipe(write(tmp_path, text))
    a = recipes.train(recipe, recipes.training_sequences(recipe))
    b = recipes.train(recipe, recipes.training_sequences(recipe))
    assert a.classes == ["falling down", "other", "walking"]
    state_a, state_b = a.ensemble.get_state(), b.ensemble.get_state()
    assert state_a[0] == state_b[0]
    assert sorted(state_a[1]) == sorted(state_b[1])
    for key in state_a[1]:
        np.testing.assert_array_equal(state_a[1][key], state_b[1][key])
    np.testing.assert_array_equal(a.normalizer.min_, b.normalizer.min_)
    # the stride: every 4th frame of each sequence, per class
    counts = a.manifest["training_data"]["frames_per_class"]
    assert sum(counts.values()) == a.manifest["training_data"]["frames"]
    full = sum(int(np.isin(s.labels, list(recipe.classes)).sum())
               for s in recipes.training_sequences(recipe))
    assert a.manifest["training_data"]["frames"] < full / 3


def test_extra_recordings_must_use_the_recipes_classes(tmp_path):
    from assisted_living.sequence_io import Sequence
    recipe = recipes.load_recipe(write(tmp_path, SMALL))
    own = Sequence.from_sensor_positions(np.zeros((3, 15, 3)), subject="ana", activity="dancing")
    with pytest.raises(ValueError, match="dancing"):
        recipes.training_sequences(recipe, extra=[own], loaded={"utkinect": [], "florence3d": [],
                                                                 "synthetic": []})


def test_recipe_data_from_the_real_datasets(tmp_path):
    require_dataset("utkinect")
    require_dataset("florence3d")
    recipe = recipes.load_recipe(write(tmp_path, SMALL))
    seqs = recipes.training_sequences(recipe)
    assert {s.rate_hz for s in seqs} == {30.0}
    assert {s.joint_model for s in seqs} == {"openni15"}
    sources = {s.extra["dataset"] for s in seqs}
    assert sources == {"utkinect", "florence3d", "synthetic"}
    # subjects are unique per source: UTKinect's s01 and Florence's s1 are other people
    assert {s.subject for s in seqs if s.extra["dataset"] == "florence3d"} >= {"florence3d/s1"}
    labels = {str(l) for s in seqs for l in s.labels}
    assert labels <= set(recipe.classes) | {UNMAPPED}
    walk = [s for s in seqs if s.extra.get("dataset_label") == "walk"]
    assert len(walk) == 20 and all((s.labels == "walking").all() for s in walk)


def test_pooled_rows_are_counts_not_means_of_means():
    from assisted_living.cmd_cross_dataset import _pool
    people = [
        {"cells": {"walking": {"sequences": 1, "windows": 4, "frames": 100, "sequence_accuracy": 1.0,
                               "sequence_accuracy_majority": 1.0, "window_accuracy": 0.5,
                               "recall": 0.9}},
         "hours": 0.5, "false_alarms": {"falling down": 1}},
        {"cells": {"walking": {"sequences": 3, "windows": 0, "frames": 300, "sequence_accuracy": 0.0,
                               "sequence_accuracy_majority": 1 / 3, "window_accuracy": None,
                               "recall": 0.1}},
         "hours": 1.5, "false_alarms": {"falling down": 0}},
    ]
    pooled = _pool(people, ["walking", "sitting down"], ["falling down"])
    cell = pooled["cells"]["walking"]
    assert cell["sequences"] == 4 and cell["frames"] == 400
    assert cell["sequence_accuracy"] == pytest.approx(0.25)
    assert cell["sequence_accuracy_majority"] == pytest.approx(0.5)
    assert cell["window_accuracy"] == pytest.approx(0.5)        # the person with windows only
    assert cell["recall"] == pytest.approx(0.3)
    assert "sitting down" not in pooled["cells"]
    assert pooled["false_alarms_per_hour"]["falling down"] == pytest.approx(0.5)
