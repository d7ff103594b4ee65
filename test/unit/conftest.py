"""Shared pytest fixtures: where the real datasets are, and where tests may write."""
import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def dataset_root() -> pathlib.Path:
    """$ASSISTED_LIVING_DATA, else ../shared/datasets beside the repository."""
    return pathlib.Path(os.environ.get("ASSISTED_LIVING_DATA", REPO.parent / "shared" / "datasets"))


def require_dataset(name: str) -> pathlib.Path:
    """The dataset folder, or a skip that says where it was looked for."""
    path = dataset_root() / name
    if not path.is_dir():
        pytest.skip(f"dataset {name} not found at {path} (set ASSISTED_LIVING_DATA)")
    return path


@pytest.fixture
def artifacts_dir() -> pathlib.Path:
    path = pathlib.Path(os.environ.get("ASSISTED_LIVING_ARTIFACTS", REPO / "artifacts"))
    path.mkdir(parents=True, exist_ok=True)
    return path
