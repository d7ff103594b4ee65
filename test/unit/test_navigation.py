"""Exploration goals (thesis section 4.3): geometry, the goal generator, the scheduler."""
import math

import numpy as np
import pytest

from assisted_living.navigation import (ExplorationScheduler, FreeCells, Pose2D,
                                        RandomGoalGenerator, RoomBounds, quaternion_from_yaw,
                                        wrap_angle, yaw_from_quaternion)

ROOM = RoomBounds(-2.0, 3.0, -1.0, 2.0)


def test_angles_and_quaternions():
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert -math.pi <= wrap_angle(math.pi) < math.pi
    for yaw in np.linspace(-3.1, 3.1, 13):
        assert yaw_from_quaternion(*quaternion_from_yaw(yaw)) == pytest.approx(yaw)


def test_pose_local_world_round_trip():
    pose = Pose2D(1.0, 2.0, math.pi / 2)
    assert pose.to_local(1.0, 3.0) == pytest.approx((1.0, 0.0))    # 1 m ahead
    assert pose.to_local(0.0, 2.0) == pytest.approx((0.0, 1.0))    # 1 m to the left
    assert pose.to_world(*pose.to_local(-4.0, 0.5)) == pytest.approx((-4.0, 0.5))


@pytest.mark.parametrize("bad", [(1, 0, 0, 1), (0, 1, 1, 1), (0, float("nan"), 0, 1)])
def test_bad_bounds(bad):
    with pytest.raises(ValueError):
        RoomBounds(*bad)


def test_bounds_from_dict_and_margin():
    assert RoomBounds.from_dict(dict(x_min=-1, x_max=1, y_min=0, y_max=2)) == RoomBounds(-1, 1, 0, 2)
    with pytest.raises(ValueError, match="missing"):
        RoomBounds.from_dict(dict(x_min=-1, x_max=1, y_min=0))
    with pytest.raises(ValueError, match="leaves no room"):
        RandomGoalGenerator(RoomBounds(0, 1, 0, 1), margin=0.6)


def test_goals_lie_inside_the_shrunk_room_with_uniform_yaw():
    gen = RandomGoalGenerator(ROOM, margin=0.3, min_distance=0.0, seed=1)
    goals = [gen.sample() for _ in range(2000)]
    xs = np.array([g.x for g in goals]); ys = np.array([g.y for g in goals])
    yaws = np.array([g.yaw for g in goals])
    assert xs.min() >= -1.7 and xs.max() <= 2.7 and ys.min() >= -0.7 and ys.max() <= 1.7
    assert xs.max() - xs.min() > 4.0 and ys.max() - ys.min() > 2.0   # covers the room
    assert yaws.min() >= -math.pi and yaws.max() < math.pi
    assert abs(np.mean(np.cos(yaws))) < 0.1 and abs(np.mean(np.sin(yaws))) < 0.1


def test_goals_keep_min_distance_from_the_robot_and_are_seeded():
    robot = Pose2D(0.5, 0.5, 0.0)
    gen = RandomGoalGenerator(ROOM, min_distance=1.5, seed=3)
    assert all(robot.distance_to(g.x, g.y) >= 1.5 for g in (gen.sample(robot) for _ in range(300)))
    again = RandomGoalGenerator(ROOM, min_distance=1.5, seed=3)
    assert again.sample(robot) == RandomGoalGenerator(ROOM, min_distance=1.5, seed=3).sample(robot)
    tiny = RandomGoalGenerator(RoomBounds(0, 1, 0, 1), margin=0.0, min_distance=5.0, seed=0)
    with pytest.raises(RuntimeError, match="no goal"):
        tiny.sample(Pose2D(0.5, 0.5, 0.0))


def _grid_with_wall():
    """A 6 x 4 m grid at 0.1 m, origin (-2, -1): free but a wall at x in [0, 0.3) and
    an unknown strip y >= 2.5 (outside ROOM anyway)."""
    width, height, res = 60, 40, 0.1
    grid = np.zeros((height, width), dtype=int)
    grid[:, 20:23] = 100                     # x in [0.0, 0.3)
    grid[35:, :] = -1
    return FreeCells(grid.ravel().tolist(), width, height, res, Pose2D(-2.0, -1.0, 0.0),
                     clearance=0.25)


def test_free_cells_respect_obstacles_unknown_and_clearance():
    cells = _grid_with_wall()
    xs, ys = cells.centres[:, 0], cells.centres[:, 1]
    assert len(cells) > 0
    # Centres more than the clearance (plus half a cell of jitter room) from the wall.
    assert not np.any((xs > -0.3) & (xs < 0.6))
    assert ys.max() < 2.5 - 0.3 + 1e-9               # unknown cells count as obstacles
    assert xs.min() > -2.0 + 0.3 - 1e-9              # so does the grid edge


def test_goals_on_free_cells_only():
    gen = RandomGoalGenerator(ROOM, margin=0.3, min_distance=0.0, free_cells=_grid_with_wall(),
                              seed=0)
    for _ in range(500):
        g = gen.sample()
        assert not (-0.25 < g.x < 0.55)              # wall [0, 0.3) plus 0.25 m clearance
        assert ROOM.contains(g.x, g.y, margin=0.3)


def test_map_with_no_free_cell_in_the_room_is_an_error():
    occupied = FreeCells([100] * 100, 10, 10, 0.1)
    with pytest.raises(ValueError, match="no free cell"):
        RandomGoalGenerator(ROOM, free_cells=occupied)
    with pytest.raises(ValueError, match="cells"):
        FreeCells([0] * 5, 10, 10, 0.1)


def test_scheduler_sends_every_period_cancels_on_person_and_resumes():
    s = ExplorationScheduler(goal_period=5.0, resume_after_lost=3.0)
    assert s.step(0.0) == "send"; s.goal_sent(0.0)
    assert s.step(4.9) is None
    assert s.step(5.0) == "send"; s.goal_sent(5.0)
    s.on_person(6.0, True)
    assert s.state == s.PERSON_TRACKED
    assert s.step(6.0) == "cancel"
    assert [s.step(t) for t in (6.1, 11.0, 20.0)] == [None, None, None]
    s.on_person(20.0, True)                 # still tracked: no second cancel
    assert s.step(20.1) is None
    s.on_person(21.0, False)
    assert s.state == s.WAITING_TO_RESUME
    assert s.step(23.9) is None
    s.on_person(23.0, False)                # repeated LOST does not restart the wait
    assert s.step(24.0) == "send" and s.state == s.EXPLORING


def test_scheduler_person_back_while_waiting():
    s = ExplorationScheduler(goal_period=5.0, resume_after_lost=3.0)
    s.step(0.0); s.goal_sent(0.0)
    s.on_person(1.0, True); assert s.step(1.0) == "cancel"
    s.on_person(2.0, False)
    s.on_person(3.0, True)
    assert s.step(10.0) is None and s.state == s.PERSON_TRACKED


def test_scheduler_looks_around_after_losing_a_person_only():
    s = ExplorationScheduler(goal_period=5.0, resume_after_lost=3.0, look_around_turns=3)
    assert s.step(0.0) == "send"; s.goal_sent(0.0)          # the very first search: wander
    s.on_person(1.0, True); s.step(1.0)
    s.on_person(2.0, False)
    kinds = []
    for t in (5.0, 10.0, 15.0, 20.0, 25.0):
        kinds.append(s.step(t)); s.goal_sent(t)
    assert kinds == ["look", "look", "look", "send", "send"]
    s.on_person(26.0, True); s.step(26.0)                   # found, lost again: look again
    s.on_person(27.0, False)
    assert s.step(30.0) == "look"


def test_look_around_goal_turns_in_place():
    from assisted_living.navigation import look_around_goal
    goal = look_around_goal(Pose2D(1.0, -2.0, 3.0), 3)
    assert (goal.x, goal.y) == (1.0, -2.0)
    assert goal.yaw == pytest.approx(3.0 + 2 * math.pi / 3 - 2 * math.pi)   # wrapped
    with pytest.raises(ValueError):
        look_around_goal(Pose2D(0.0, 0.0, 0.0), 0)


def test_scheduler_bad_params():
    with pytest.raises(ValueError):
        ExplorationScheduler(goal_period=0.0)
    with pytest.raises(ValueError):
        ExplorationScheduler(resume_after_lost=-1.0)
    with pytest.raises(ValueError, match="look_around_turns"):
        ExplorationScheduler(look_around_turns=1.5)


def test_shipped_config_loads_and_node_config_is_checked():
    import yaml
    from conftest import REPO
    from assisted_living.navigation import NavigationGoalsConfig

    shipped = yaml.safe_load((REPO / "config" / "navigation.yaml").read_text())
    cfg = NavigationGoalsConfig.from_params(shipped)
    assert cfg.goal_period == 5.0 and cfg.goal_frame == "map"
    assert cfg.resume_after_lost >= 5.0                 # >= reaction's following lost_timeout
    assert isinstance(cfg.generator().sample(), Pose2D)
    for bad, match in ((dict(goal_period=0.0), "goal_period"), (dict(bounds=None), "bounds"),
                       (dict(bounds={"x_min": 0}), "missing"), (dict(margin=5.0), "no room"),
                       (dict(use_map="yes"), "use_map"), (dict(map_free_threshold=101), "0..100"),
                       (dict(goal_periode=1.0), "unknown")):
        with pytest.raises(ValueError, match=match):
            NavigationGoalsConfig.from_params({**shipped, **bad})
