"""Every launch file (and rostest file) parses, and every node of this package it starts exists."""
import os
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
LAUNCH_FILES = sorted((REPO / "launch").glob("*.launch")) + sorted((REPO / "test").glob("*.test"))
REQUIRED_ARGS = {"skeleton_stream.launch": ["sequence_file:=/tmp/x.alseq"],
                 "record_skeleton.launch": ["output:=/tmp/x.alseq"]}


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_file_parses_and_names_existing_nodes(path):
    roslaunch = pytest.importorskip("roslaunch")
    if not os.environ.get("ROS_PACKAGE_PATH"):
        pytest.skip("ROS environment not sourced (source scripts/env.sh)")
    config = roslaunch.config.load_config_default(
        [(str(path), REQUIRED_ARGS.get(path.name, []))], None, verbose=False)
    nodes = list(config.nodes) + list(config.tests)
    assert nodes, f"{path.name} starts nothing"
    for node in nodes:
        if node.package == "assisted_living":
            assert (REPO / "nodes" / node.type).is_file() or (REPO / "test" / node.type).is_file(), \
                f"{path.name}: no executable {node.type}"
