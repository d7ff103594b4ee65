"""Exploration goals (thesis section 4.3): geometry, the goal generator, the scheduler."""
import math

import numpy as np
import pytest

from assisted_living.navigation import (ExplorationScheduler, FreeCells, Pose2D, SearchPlan, face_goal,
                                        look_around_goal,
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


def test_scheduler_sends_every_period_cancels_on_person():
    s = ExplorationScheduler(goal_period=5.0)
    assert s.step(0.0) == "send"; s.goal_sent(0.0)
    assert s.step(4.9) is None
    assert s.step(5.0) == "send"; s.goal_sent(5.0)
    s.on_person(6.0, True)
    assert s.state == s.PERSON_TRACKED
    assert s.step(6.0) == "cancel"
    assert [s.step(t) for t in (6.1, 11.0, 20.0)] == [None, None, None]
    s.on_person(20.0, True)                 # still tracked: no second cancel
    assert s.step(20.1) is None


def test_scheduler_first_goal_waits_first_goal_after():
    s = ExplorationScheduler(goal_period=5.0, first_goal_after=2.0)
    assert [s.step(t) for t in (10.0, 11.0, 11.9)] == [None, None, None]   # from the first step
    assert s.step(12.0) == "send"; s.goal_sent(12.0)
    assert s.step(16.9) is None and s.step(17.0) == "send"
    found = ExplorationScheduler(first_goal_after=2.0)
    found.step(0.0)
    found.on_person(1.0, True)              # picked up while waiting: no goal at all
    assert "send" not in [found.step(t) for t in (1.0, 2.0, 8.0)]
    with pytest.raises(ValueError, match="first_goal_after"):
        ExplorationScheduler(first_goal_after=-1.0)


def test_scheduler_after_the_clock_went_back_counts_its_waits_from_now():
    s = ExplorationScheduler(goal_period=5.0)
    assert s.step(100.0) == "send"; s.goal_sent(100.0)
    s.clock_went_back(3.0)                  # without it: no goal before t = 105
    assert s.step(7.9) is None and s.step(8.0) == "send"
    s.on_person(9.0, True)
    s.step(9.0)
    s.on_person(50.0, False)                # lost at 50, then the clock goes back to 10
    s.clock_went_back(10.0)
    assert s.state == s.SEARCHING
    actions = [s.step(10.0 + 0.1 * k) for k in range(100)]
    assert any(a in ("face", "look") for a in actions)  # the search starts, not 40 s later


def _search(s, t0, t1, dt=0.1):
    """Step the scheduler from t0 to t1, sending every goal it asks for: [(t, action, state)]."""
    out = []
    for k in range(int(round((t1 - t0) / dt)) + 1):
        t = t0 + k * dt
        action = s.step(t)
        if action in ("send", "look", "face"):
            s.goal_sent(t)
        if action:
            out.append((round(t, 3), action, s.state))
    return out


def test_search_faces_the_prediction_then_looks_around_then_explores():
    plan = SearchPlan(start_after=0.5, turn_timeout=2.0, look_around_turns=3)
    s = ExplorationScheduler(goal_period=5.0, search=plan)
    s.step(0.0); s.goal_sent(0.0)
    s.on_person(1.0, True); assert s.step(1.0) == "cancel"
    s.on_prediction(9.5, 2.0, -1.0)
    s.on_person(10.0, False)
    assert s.state == s.SEARCHING and s.target == (2.0, -1.0)
    assert s.step(10.4) is None                       # start_after not yet over
    actions = _search(s, 10.5, 30.0)
    assert actions[0] == (10.5, "face", s.LOOKING_AT_PREDICTION)
    assert [a for _, a, _ in actions[1:4]] == ["look"] * 3
    assert [t for t, _, _ in actions[:4]] == [10.5, 12.5, 14.5, 16.5]   # turn_timeout apart
    assert actions[4] == (18.5, "send", s.EXPLORING)
    assert actions[5][0] == 23.5                      # then every goal_period
    s.on_person(30.0, True)
    assert s.step(30.0) == "cancel" and s.state == s.PERSON_TRACKED


def test_search_skips_a_stale_prediction_and_follows_the_configured_order():
    plan = SearchPlan(order=("look_around", "predicted"), start_after=0.0, turn_timeout=1.0,
                      look_around_turns=1, prediction_max_age=2.0)
    s = ExplorationScheduler(goal_period=5.0, search=plan)
    s.on_person(0.0, True); s.step(0.0)
    s.on_prediction(1.0, 1.0, 1.0)
    s.on_person(5.0, False)                           # the prediction is 4 s old: not used
    assert s.target is None
    assert [a for _, a, _ in _search(s, 5.0, 20.0)] == ["look"]   # no explore: then still
    assert s.state == s.SEARCHING
    s.on_person(21.0, True); s.step(21.0)
    s.on_prediction(21.5, 3.0, 0.0)
    s.on_person(22.0, False)
    assert [(a, st) for _, a, st in _search(s, 22.0, 30.0)] == [
        ("look", s.LOOKING_AROUND), ("face", s.LOOKING_AT_PREDICTION)]


def test_the_search_waits_while_the_kinect_looks_down_at_most_looking_down_max():
    plan = SearchPlan(start_after=0.5, turn_timeout=2.0, looking_down_max=10.0)
    for looks_up_at, first in ((3.0, 3.0), (None, 10.0)):   # looks up after 3 s; never (died)
        s = ExplorationScheduler(goal_period=5.0, search=plan)
        s.on_person(0.0, True); s.step(0.0)
        s.on_prediction(-0.5, 2.0, 0.0)
        s.on_person(0.0, False)
        s.on_looking_down(True)                           # a fall-like loss: kinect_tilt looks down
        t, acted = 0.0, None
        while acted is None and t < 20.0:
            t = round(t + 0.1, 1)
            if looks_up_at is not None and t >= looks_up_at:
                s.on_looking_down(False)
            acted = s.step(t)
        assert (t, acted) == (first, "face")


def test_search_is_cut_short_when_the_person_is_found():
    s = ExplorationScheduler(search=SearchPlan(start_after=0.0, turn_timeout=2.0))
    s.on_person(0.0, True); s.step(0.0)
    s.on_person(1.0, False)
    assert s.step(1.0) == "look"; s.goal_sent(1.0)
    s.on_person(1.5, True)
    assert s.step(1.5) == "cancel" and s.step(4.0) is None


def test_search_plan_checks_its_keys():
    assert SearchPlan.from_dict(None) == SearchPlan()
    for bad, match in ((dict(order=["predicted", "wander"]), "order"),
                       (dict(order="explore"), "order"),
                       (dict(order=["explore", "explore"]), "order"),
                       (dict(turn_timeout=0), "turn_timeout"),
                       (dict(look_around_turns=0), "look_around_turns"),
                       (dict(start_after=-1), "start_after"),
                       (dict(spin=True), "spin")):
        with pytest.raises(ValueError, match=match):
            SearchPlan.from_dict(bad)
    with pytest.raises(ValueError, match="search"):
        SearchPlan.from_dict([1])


def test_look_around_follows_the_way_the_person_moved_round_the_robot_and_keeps_it():
    robot = Pose2D(0.0, 0.0, 0.0)
    assert look_around_goal(robot, 4).yaw == pytest.approx(math.pi / 2)
    assert look_around_goal(robot, 4, side=-1.0).yaw == pytest.approx(-math.pi / 2)
    s = ExplorationScheduler()
    assert s.look_side(robot) == 1.0                 # nothing known: counter-clockwise
    s.reset()
    # Passing on the robot's left (y = 1), walking towards -x: round the robot
    # counter-clockwise, although the newest prediction is behind it.
    s.on_person(0.0, True)
    for k in range(21):
        s.on_prediction(k * 0.05, 0.5 - 0.4 * k * 0.05, 1.0)
    s.on_person(1.0, False)
    assert s.look_side(Pose2D(0.0, 0.0, math.pi)) == 1.0
    assert s.look_side(Pose2D(0.0, 0.0, -2.0)) == 1.0    # kept for the whole search
    # The same walk on the right (y = -1): clockwise.
    s.on_person(2.0, True)
    for k in range(21):
        s.on_prediction(2.0 + k * 0.05, 0.5 - 0.4 * k * 0.05, -1.0)
    s.on_person(3.0, False)
    assert s.look_side(Pose2D(0.0, 0.0, math.pi)) == -1.0
    # Standing still on the right, too old to face: still the side to look to first.
    s.on_person(4.0, True)
    s.on_prediction(4.0, 3.0, -1.0)
    s.on_person(100.0, False)
    assert s.target is None and s.last_seen == (3.0, -1.0)
    assert s.look_side(robot) == -1.0


def test_face_goal_turns_in_place_towards_the_point():
    goal = face_goal(Pose2D(1.0, 1.0, 0.0), 1.0, 3.0)
    assert (goal.x, goal.y) == (1.0, 1.0) and goal.yaw == pytest.approx(math.pi / 2)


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
    with pytest.raises(ValueError, match="look_around_turns"):
        SearchPlan(look_around_turns=1.5)


def test_shipped_config_loads_and_node_config_is_checked():
    import yaml
    from conftest import REPO
    from assisted_living.navigation import NavigationGoalsConfig

    shipped = yaml.safe_load((REPO / "config" / "navigation.yaml").read_text())
    cfg = NavigationGoalsConfig.from_params(shipped)
    assert cfg.goal_period == 5.0 and cfg.goal_frame == "map"
    assert cfg.scheduler().first_goal_after == NavigationGoalsConfig.first_goal_after == 0.0
    assert cfg.search_plan().order[:3] == ("spot", "back_off", "predicted")   # where they went down, back from too close, then the Kalman prediction
    assert cfg.search_plan() == SearchPlan()           # the YAML states the library defaults
    assert isinstance(cfg.generator().sample(), Pose2D)
    for bad, match in ((dict(goal_period=0.0), "goal_period"), (dict(bounds=None), "bounds"),
                       (dict(bounds={"x_min": 0}), "missing"), (dict(margin=5.0), "no room"),
                       (dict(use_map="yes"), "use_map"), (dict(map_free_threshold=101), "<= 100"),
                       (dict(first_goal_after=-1.0), "first_goal_after"),
                       (dict(goal_periode=1.0), "unknown")):
        with pytest.raises(ValueError, match=match):
            NavigationGoalsConfig.from_params({**shipped, **bad})


def test_the_goal_of_each_action():
    s = ExplorationScheduler(goal_period=5.0, search=SearchPlan(look_around_turns=4))
    generator = RandomGoalGenerator(ROOM, seed=3)
    robot = Pose2D(0.0, 0.0, 0.0)
    faced = s.goal("face", robot, generator, target=(0.0, 1.0))
    assert (faced.x, faced.y) == (0.0, 0.0) and faced.yaw == pytest.approx(math.pi / 2)
    looked = s.goal("look", robot, generator)                 # nothing known: counter-clockwise
    assert (looked.x, looked.y) == (0.0, 0.0) and looked.yaw == pytest.approx(math.pi / 2)
    assert s.goal("face", robot, generator).yaw == pytest.approx(math.pi / 2)  # no target: a look
    sent = s.goal("send", robot, generator)
    assert ROOM.contains(sent.x, sent.y) and robot.distance_to(sent.x, sent.y) >= 0.5
    unknown = s.goal("face", None, generator, target=(0.0, 1.0))   # robot pose unknown: explore
    assert ROOM.contains(unknown.x, unknown.y)
    cornered = RandomGoalGenerator(RoomBounds(0.0, 1.0, 0.0, 1.0), margin=0.3, min_distance=5.0)
    with pytest.raises(RuntimeError):
        s.goal("send", Pose2D(0.5, 0.5, 0.0), cornered)


def _room_with_table(resolution=0.05):
    """A 6 x 5 m room, corner at (-1, -2.5), with a 1.2 x 0.8 m table at (2, 0)."""
    width, height = int(6 / resolution), int(5 / resolution)
    grid = np.zeros((height, width), dtype=int)
    xs = -1 + (np.arange(width) + 0.5) * resolution
    ys = -2.5 + (np.arange(height) + 0.5) * resolution
    table = (np.abs(ys[:, None] - 0.0) <= 0.4) & (np.abs(xs[None, :] - 2.0) <= 0.6)
    grid[table] = 100
    return FreeCells(grid.reshape(-1).tolist(), width, height, resolution, Pose2D(-1.0, -2.5, 0.0),
                     clearance=0.3)


def test_the_maps_line_of_sight_is_blocked_by_furniture_but_for_its_last_part():
    cells = _room_with_table()
    assert cells.line_is_clear((0.0, 1.0), (4.0, 1.0))            # beside the table
    assert not cells.line_is_clear((0.0, 0.0), (4.0, 0.0))        # through it
    assert cells.line_is_clear((0.0, 0.0), (2.0, 0.0), ignore_last=0.7)   # ends under its edge
    assert not cells.line_is_clear((0.0, 0.0), (9.0, 0.0), ignore_last=0.5)  # off the map


def _generator(cells=None):
    from assisted_living.navigation import RandomGoalGenerator, RoomBounds
    return RandomGoalGenerator(RoomBounds(-1.0, 5.0, -2.5, 2.5), margin=0.3, free_cells=cells, seed=1)


def test_a_spot_hidden_behind_furniture_is_looked_at_from_another_side():
    from assisted_living.navigation import SIGHT_SLACK_M, spot_viewpoint
    plan = SearchPlan()
    cells = _room_with_table()
    robot = Pose2D(0.3, 0.0, 0.0)
    spot = (3.0, 0.0)                    # on the floor just past the table, seen through it
    view = spot_viewpoint(spot, robot, _generator(cells), plan, [(robot.x, robot.y)])
    distance = math.hypot(view.x - spot[0], view.y - spot[1])
    assert plan.spot_min_m - 1e-9 <= distance <= plan.spot_max_m + 1e-9
    assert cells.line_is_clear((view.x, view.y), spot, SIGHT_SLACK_M)
    round_the_spot = abs(wrap_angle(math.atan2(view.y, view.x - 3.0) - math.pi))
    assert round_the_spot >= math.radians(plan.spot_apart_deg) - 1e-9
    assert view.yaw == pytest.approx(math.atan2(spot[1] - view.y, spot[0] - view.x))
    second = spot_viewpoint(spot, robot, _generator(cells), plan, [(robot.x, robot.y), (view.x, view.y)])
    apart = abs(wrap_angle(math.atan2(second.y, second.x - 3.0) - math.atan2(view.y, view.x - 3.0)))
    assert apart >= math.radians(plan.spot_apart_deg) - 1e-9


def test_a_person_lying_too_close_is_looked_at_from_farther_back_not_across_them():
    from assisted_living.navigation import SPOT_CLEAR_M, spot_viewpoint
    plan = SearchPlan()
    robot = Pose2D(1.0, 0.0, 0.0)
    spot = (1.7, 1.0)                    # 1.2 m away, below the view
    for cells in (None, _room_with_table()):
        view = spot_viewpoint(spot, robot, _generator(cells), plan)
        assert math.hypot(view.x - spot[0], view.y - spot[1]) >= plan.spot_min_m - 1e-9
        assert robot.distance_to(view.x, view.y) < 1.0            # the nearest such place
        # the way there keeps clear of the person: the spot is not between
        assert math.hypot(view.x - spot[0], view.y - spot[1]) > robot.distance_to(*spot)
    assert spot_viewpoint(spot, robot, _generator(), SearchPlan(spot_min_m=9.0, spot_max_m=9.5)) is None


def _search_with_goals(s, t0, t1, robot, generator, done_after=2.0, dt=0.1):
    """Like _search, with "view" goals made and finished done_after s after they are sent."""
    out, pending = [], None
    for k in range(int(round((t1 - t0) / dt)) + 1):
        t = round(t0 + k * dt, 3)
        if pending is not None and t >= pending:
            s.goal_finished(t)
            pending = None
        action = s.step(t)
        if action in ("send", "look", "face", "view", "back_off"):
            s.goal_sent(t)
            goal = s.goal(action, robot, generator, s.target)
            if action in ("view", "back_off"):
                pending = t + done_after
            out.append((t, action, s.state, goal))
    return out


def test_lost_going_down_the_robot_looks_at_the_spot_from_two_places_then_searches_on():
    plan = SearchPlan(start_after=0.5, looking_down_max=3.0, spot_views=2, spot_look_s=3.0,
                      turn_timeout=2.0, look_around_turns=3)
    s = ExplorationScheduler(goal_period=5.0, search=plan)
    robot = Pose2D(0.3, 0.0, 0.0)
    s.on_person(0.0, True); s.step(0.0)
    s.on_prediction(-0.5, 3.0, 0.0)
    s.on_person(0.0, False)
    s.on_looking_down(True)
    s.on_spot(3.0, 0.0)
    steps = _search_with_goals(s, 0.1, 20.0, robot, _generator(_room_with_table()))
    actions = [(t, a, st) for t, a, st, _ in steps]
    assert actions[:3] == [(3.0, "view", s.VIEWING_SPOT),          # looking_down_max, then go
                           (8.0, "view", s.VIEWING_SPOT),          # reached at 5, looked 3 s
                           (13.0, "face", s.LOOKING_AT_PREDICTION)]
    first, second = steps[0][3], steps[1][3]
    assert math.hypot(first.x - second.x, first.y - second.y) > 1.0


def test_without_a_spot_or_once_the_kinect_looks_up_the_spot_step_is_skipped():
    plan = SearchPlan(start_after=0.5, looking_down_max=3.0)
    for spot in (False, True):
        s = ExplorationScheduler(goal_period=5.0, search=plan)
        s.on_person(0.0, True); s.step(0.0)
        s.on_prediction(-0.5, 3.0, 0.0)
        s.on_person(0.0, False)
        s.on_looking_down(True)
        if spot:
            s.on_spot(3.0, 0.0)
        s.on_looking_down(False)         # kinect_tilt gave up (or never had a spot)
        assert s.spot is None
        assert _search(s, 0.1, 1.0)[0][1:] == ("face", s.LOOKING_AT_PREDICTION)


def test_spot_parameters_are_checked():
    for bad in (dict(spot_views=-1), dict(spot_min_m=0.0), dict(spot_min_m=2.0, spot_max_m=1.0),
                dict(spot_apart_deg=200.0), dict(spot_look_s=0.0), dict(spot_timeout=0.0)):
        with pytest.raises(ValueError, match=list(bad)[-1] if "max" in list(bad)[-1] else list(bad)[0]):
            SearchPlan.from_dict(bad)


def test_the_spot_step_keeps_its_spot_when_the_kinect_looks_back_up():
    plan = SearchPlan(start_after=0.5, looking_down_max=3.0, spot_views=2, spot_look_s=3.0)
    s = ExplorationScheduler(goal_period=5.0, search=plan)
    robot = Pose2D(0.3, 0.0, 0.0)
    s.on_person(0.0, True); s.step(0.0)
    s.on_person(0.0, False)
    s.on_looking_down(True)
    s.on_spot(3.0, 0.0)
    generator = _generator(_room_with_table())
    steps = _search_with_goals(s, 0.1, 5.0, robot, generator)
    assert [a for _, a, _, _ in steps] == ["view"]
    s.on_looking_down(False)           # kinect_tilt gave up at the first viewpoint
    later = _search_with_goals(s, 5.1, 12.0, robot, generator)
    assert later and later[0][1] == "view" and later[0][3] != steps[0][3]


def test_a_person_lost_too_close_is_looked_at_from_farther_back_first():
    """Seen in the 5-minute soak: the person walked up to the robot, nearer than the Kinect's
    0.8 m, and was lost; turning in place where it stood could not find them (30 s lost)."""
    plan = SearchPlan(start_after=0.5, turn_timeout=2.0, look_around_turns=3, spot_look_s=3.0)
    s = ExplorationScheduler(goal_period=5.0, search=plan)
    robot = Pose2D(0.5, 1.5, 0.0)                    # beside the table
    s.on_person(0.0, True); s.step(0.0)
    s.on_prediction(-0.2, 1.3, 1.7)                  # 0.82 m in front
    s.on_person(0.0, False, robot)
    steps = _search_with_goals(s, 0.1, 12.0, robot, _generator(_room_with_table()))
    actions = [(t, a, st) for t, a, st, _ in steps]
    assert actions[:2] == [(0.5, "back_off", s.BACKING_OFF),      # start_after, then back
                           (5.5, "face", s.LOOKING_AT_PREDICTION)]  # reached at 2.5, looked 3 s
    goal = steps[0][3]
    centre = (0.9, 1.6)                               # between the robot and the prediction
    assert s.back_off_target == pytest.approx(centre)
    distance = math.hypot(goal.x - centre[0], goal.y - centre[1])
    assert plan.back_off_min_m - 1e-9 <= distance <= plan.back_off_max_m + 1e-9
    assert goal.yaw == pytest.approx(math.atan2(centre[1] - goal.y, centre[0] - goal.x))
    assert goal.x < robot.x                           # away from the person, not past them


def _torso_seen(pose, torso, tilt_deg):
    from assisted_living.sim.home import KinectSpec, SensorView
    from assisted_living.synthesis.sensor import SensorPose
    view = SensorView.from_sensor_pose(SensorPose(pose.x, pose.y, 1.1, pose.yaw, tilt_deg))
    return bool(KinectSpec().in_view(view.to_sensor(np.array([torso])))[0])


def test_a_person_fallen_at_the_robots_side_during_a_step_aside_is_seen_from_the_back_off():
    """The hour soak's one missed fall, as measured: the person walked at the robot, it
    stepped aside, and they fell beside it (torso 0.58 m from the Kinect, too close for any
    turn in place). The loss counted at the step aside's end, 0.8 m from the prediction.
    From the back-off's viewpoint of the midpoint the torso is in view at both of
    kinect_tilt's search tilts (-15 and -27 degrees), 17-19 degrees to the side; from a
    viewpoint of the prediction it is not at -15 (and 25 of the view's 28.5 at -27)."""
    robot = Pose2D(0.92, 0.95, math.radians(-84.0))     # after the step aside
    prediction, torso = (1.56, 0.49), (1.02, 1.52, 0.22)
    s = ExplorationScheduler(goal_period=5.0, search=SearchPlan(start_after=0.5))
    s.on_person(0.0, True); s.step(0.0)
    s.on_prediction(-1.6, *prediction)                   # the last, as tracking was lost
    s.on_person(0.0, False, robot)
    generator = _generator()
    assert _search_with_goals(s, 0.1, 1.0, robot, generator)[0][1] == "back_off"
    view = s.goal("back_off", robot, generator, s.target)
    assert _torso_seen(view, torso, -15.0) and _torso_seen(view, torso, -27.0)
    from assisted_living.navigation import spot_viewpoint
    by_prediction = spot_viewpoint(prediction, robot, generator, s.search.backing_off())
    assert not _torso_seen(by_prediction, torso, -15.0)


@pytest.mark.parametrize("prediction, robot_known", [((3.0, 0.0), True),     # 2 m away: not too close
                                                      ((1.8, 0.2), False)])  # robot pose unknown
def test_no_back_off_for_a_person_lost_farther_away_or_with_the_robot_unknown(prediction, robot_known):
    s = ExplorationScheduler(goal_period=5.0, search=SearchPlan(start_after=0.5))
    robot = Pose2D(1.0, 0.0, 0.0)
    s.on_person(0.0, True); s.step(0.0)
    s.on_prediction(-0.2, *prediction)
    s.on_person(0.0, False, robot if robot_known else None)
    assert _search(s, 0.1, 1.0)[0][1:] == ("face", s.LOOKING_AT_PREDICTION)


def test_back_off_parameters_are_checked():
    for bad, key in ((dict(back_off_within_m=0.0), "back_off_within_m"),
                     (dict(back_off_within_m=2.0, back_off_min_m=1.5), "back_off_min_m"),
                     (dict(back_off_max_m=1.9), "back_off_max_m")):
        with pytest.raises(ValueError, match=key):
            SearchPlan.from_dict(bad)
