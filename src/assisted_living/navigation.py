"""Random exploration goals (thesis section 4.3, the ``simple_navigation_goals`` node).

The thesis's robot "randomly navigates until a person is detected": it sends a random goal
(x, y and yaw) to move_base every five seconds and stops once a skeleton is tracked. This
module holds that behaviour without ROS:

* planar geometry shared by the navigation side (``Pose2D``, angle helpers, quaternions);
* ``RoomBounds`` and ``FreeCells`` (the free cells of an occupancy grid) where goals may lie;
* ``RandomGoalGenerator``: a random (x, y, yaw) inside the room / on a free cell;
* ``ExplorationScheduler``: when to send a goal, when to cancel (person tracked), and how
  to search once the person is lost (``SearchPlan``: look at the spot where they went down
  from elsewhere, face their predicted position, look around, then explore);
* ``spot_viewpoint``: where to look at that spot from, with the map's line of sight.

Frames follow REP 105: goals are in a world-fixed frame (``map`` when a map exists, else
``odom``); yaw is about z, counter-clockwise from x, in radians.
"""
import math
from collections import deque
from dataclasses import dataclass, fields, replace
from typing import Optional, Sequence as SequenceType, Tuple

import numpy as np

from .params import ParameterError, check_number, config_from_params, reject_unknown


def wrap_angle(angle: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Yaw (rotation about z) of a quaternion, in radians."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw: float) -> Tuple[float, float, float, float]:
    """(x, y, z, w) of a pure rotation by ``yaw`` about z."""
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position (m) and heading ``yaw`` (rad) in some fixed frame."""

    x: float
    y: float
    yaw: float

    def to_local(self, x: float, y: float) -> Tuple[float, float]:
        """A point of the fixed frame in this pose's frame (x forward, y left)."""
        dx, dy = x - self.x, y - self.y
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return c * dx + s * dy, -s * dx + c * dy

    def to_world(self, x: float, y: float) -> Tuple[float, float]:
        """A point of this pose's frame in the fixed frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return self.x + c * x - s * y, self.y + s * x + c * y

    def distance_to(self, x: float, y: float) -> float:
        return math.hypot(x - self.x, y - self.y)


@dataclass(frozen=True)
class RoomBounds:
    """An axis-aligned rectangle of the goal frame where the robot may go (metres)."""

    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def __post_init__(self):
        values = (self.x_min, self.x_max, self.y_min, self.y_max)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"room bounds must be finite, got {values}")
        if not (self.x_min < self.x_max and self.y_min < self.y_max):
            raise ValueError(f"room bounds need x_min < x_max and y_min < y_max, got {values}")

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return (self.x_min + margin <= x <= self.x_max - margin
                and self.y_min + margin <= y <= self.y_max - margin)

    def shrunk(self, margin: float) -> "RoomBounds":
        """The bounds moved inwards by ``margin``; a clear error if nothing is left."""
        try:
            return RoomBounds(self.x_min + margin, self.x_max - margin,
                              self.y_min + margin, self.y_max - margin)
        except ValueError:
            raise ValueError(f"a margin of {margin} m leaves no room inside {self}") from None

    @classmethod
    def from_dict(cls, values: dict) -> "RoomBounds":
        try:
            return cls(*(float(values[k]) for k in ("x_min", "x_max", "y_min", "y_max")))
        except KeyError as exc:
            raise ValueError(f"room bounds need x_min, x_max, y_min, y_max; missing {exc}") from None
        except (TypeError, ValueError) as exc:
            raise ValueError(f"bad room bounds {values!r}: {exc}") from None


class FreeCells:
    """Centres of the free cells of an occupancy grid, more than ``clearance`` from obstacles.

    ``data`` is nav_msgs/OccupancyGrid's row-major int8 list (-1 unknown, 0..100 occupancy);
    a cell is free when 0 <= value <= ``free_threshold``. Unknown cells count as obstacles.
    The grid origin is the pose of cell (0, 0)'s corner, as in OccupancyGrid.info.origin.
    """

    def __init__(self, data: SequenceType[int], width: int, height: int, resolution: float,
                 origin: Pose2D = Pose2D(0.0, 0.0, 0.0), free_threshold: int = 20,
                 clearance: float = 0.0):
        from scipy.ndimage import distance_transform_edt

        if width <= 0 or height <= 0 or not resolution > 0:
            raise ValueError(f"bad grid geometry: {width}x{height} cells of {resolution} m")
        grid = np.asarray(data, dtype=np.int16)
        if grid.size != width * height:
            raise ValueError(f"grid has {grid.size} cells, expected {width}x{height}")
        free = ((grid >= 0) & (grid <= free_threshold)).reshape(height, width)
        # Distance (m) from each free cell's centre to the nearest edge of a non-free cell
        # (or of the grid): centre-to-centre distance minus half a cell.
        padded = np.pad(free, 1, constant_values=False)
        distance = distance_transform_edt(padded)[1:-1, 1:-1] * resolution - 0.5 * resolution
        rows, cols = np.nonzero(free & (distance > clearance + 1e-9))
        local_x = (cols + 0.5) * resolution
        local_y = (rows + 0.5) * resolution
        c, s = math.cos(origin.yaw), math.sin(origin.yaw)
        self.centres = np.column_stack([origin.x + c * local_x - s * local_y,
                                        origin.y + s * local_x + c * local_y])
        self.resolution = float(resolution)
        self._free, self._origin = free, origin

    def __len__(self) -> int:
        return len(self.centres)

    def line_is_clear(self, start, end, ignore_last: float = 0.0) -> bool:
        """Whether the straight line ``start -> end`` (x, y) crosses only free cells, but for
        its last ``ignore_last`` m (a person lying against furniture is still seen); a
        point off the grid is not free."""
        (x0, y0), (x1, y1) = start, end
        length = math.hypot(x1 - x0, y1 - y0)
        usable = length - ignore_last
        if usable <= 0:
            return True
        steps = max(2, int(math.ceil(usable / (0.5 * self.resolution))) + 1)
        f = np.linspace(0.0, usable / length if length else 0.0, steps)
        local_x, local_y = self._origin.to_local(x0 + f * (x1 - x0), y0 + f * (y1 - y0))
        cols = np.floor(local_x / self.resolution).astype(int)
        rows = np.floor(local_y / self.resolution).astype(int)
        height, width = self._free.shape
        inside = (rows >= 0) & (rows < height) & (cols >= 0) & (cols < width)
        return bool(inside.all() and self._free[rows, cols].all())


class RandomGoalGenerator:
    """Random exploration goals (x, y, yaw), thesis section 4.3.

    Goals are uniform inside ``bounds`` shrunk by ``margin`` (or uniform over ``free_cells``
    inside those bounds when a map is given), with a uniform yaw, and at least
    ``min_distance`` from the robot when its position is known, so each goal makes it move.
    """

    def __init__(self, bounds: RoomBounds, margin: float = 0.3, min_distance: float = 0.5,
                 free_cells: Optional[FreeCells] = None, max_attempts: int = 200,
                 seed: Optional[int] = None):
        if margin < 0 or min_distance < 0:
            raise ValueError(f"margin and min_distance must be >= 0, got {margin}, {min_distance}")
        self.bounds = bounds
        self.margin = margin
        self.min_distance = min_distance
        self.max_attempts = max_attempts
        self._inner = bounds.shrunk(margin)
        self._rng = np.random.default_rng(seed)
        self._candidates = None
        self.free_cells = None
        if free_cells is not None:
            self.set_free_cells(free_cells)

    def set_free_cells(self, free_cells: Optional[FreeCells]) -> None:
        """Restrict goals to these free cells (None: the whole room)."""
        self.free_cells = free_cells
        if free_cells is None:
            self._candidates = None
            return
        inside = np.array([self._inner.contains(x, y) for x, y in free_cells.centres], dtype=bool)
        candidates = free_cells.centres[inside] if len(free_cells) else np.empty((0, 2))
        if len(candidates) == 0:
            raise ValueError("the map has no free cell inside the room bounds")
        self._candidates = candidates
        self._cell = free_cells.resolution

    def places(self) -> np.ndarray:
        """Where the robot may go, ``(N, 2)``: the free cells inside the bounds (with a map),
        else a 0.1 m lattice of the bounds shrunk by the margin."""
        if self._candidates is not None:
            return self._candidates
        b = self._inner
        xs, ys = np.arange(b.x_min, b.x_max + 1e-9, 0.1), np.arange(b.y_min, b.y_max + 1e-9, 0.1)
        return np.array(np.meshgrid(xs, ys)).reshape(2, -1).T

    def _draw_xy(self) -> Tuple[float, float]:
        if self._candidates is None:
            b = self._inner
            return float(self._rng.uniform(b.x_min, b.x_max)), float(self._rng.uniform(b.y_min, b.y_max))
        x, y = self._candidates[self._rng.integers(len(self._candidates))]
        # Jitter within the cell so goals are not quantised to cell centres.
        half = 0.5 * self._cell
        return (float(np.clip(x + self._rng.uniform(-half, half), self._inner.x_min, self._inner.x_max)),
                float(np.clip(y + self._rng.uniform(-half, half), self._inner.y_min, self._inner.y_max)))

    def sample(self, robot: Optional[Pose2D] = None) -> Pose2D:
        """One goal; raises RuntimeError if no goal far enough from the robot is found."""
        for _ in range(self.max_attempts):
            x, y = self._draw_xy()
            if robot is None or robot.distance_to(x, y) >= self.min_distance:
                return Pose2D(x, y, float(self._rng.uniform(-math.pi, math.pi)))
        raise RuntimeError(f"no goal at least {self.min_distance} m from the robot at "
                           f"({robot.x:.2f}, {robot.y:.2f}) after {self.max_attempts} draws")


SEARCH_STEPS = ("spot", "back_off", "predicted", "look_around", "explore")
SPOT_CLEAR_M = 0.5
"""m round the spot where a person lies that the robot's straight way to a viewpoint keeps
clear of (not over the person)."""
SIGHT_SLACK_M = 0.2
"""m at the spot's end of the map's line of sight that may cross furniture (a person lying
against it; the spot is the torso last seen, a few cm from where it comes to rest). More
would hide a seat: a 0.45 m seat hides a lying torso from a Kinect 1.1 m up 1.5 m away when
it stands within 0.5 m of the torso."""


@dataclass(frozen=True)
class SearchPlan:
    """What the robot does once the person is lost (config/navigation.yaml, ``search``).

    After ``start_after`` s lost, the steps of ``order`` run in turn:

    * ``spot``: when the Kinect looks down at the spot where the person was lost going down
      or low (kinect_tilt's ``spot``) and has not found them there within
      ``looking_down_max`` s, the robot goes to look at that spot from elsewhere: up to
      ``spot_views`` viewpoints (:func:`spot_viewpoint`), ``spot_min_m`` to ``spot_max_m``
      from it, with the map's line of sight to it, each at least ``spot_apart_deg`` round
      it from the ones already tried (furniture may hide a person on the floor from one
      side only; a person lying too close to be seen is looked at from farther back), each
      looked from for ``spot_look_s`` s once reached (or ``spot_timeout`` s after the goal).
      Skipped without a spot;
    * ``back_off``: when the person was lost nearer than ``back_off_within_m`` to the robot
      (the follower's prediction at the loss; the Kinect sees no depth nearer than 0.8 m,
      and at 1.2 m its view cuts off a standing person's head and feet), they may be
      anywhere from the robot's feet to the prediction: go to a place ``back_off_min_m`` to
      ``back_off_max_m`` from the midpoint of the two, facing it (:func:`spot_viewpoint`
      with those distances), and look from it as from a spot's viewpoint. Skipped when the
      person was farther, with no fresh prediction, or with the robot's pose unknown;
    * ``predicted``: turn in place to face where the follower's Kalman filter predicted the
      person (``follower/predicted_person``, one second ahead, thesis section 4.5), if
      that prediction is at most ``prediction_max_age`` s old at the loss (else skipped);
    * ``look_around``: ``look_around_turns`` turns in place, of a full turn's share each,
      towards the side where the person was last predicted;
    * ``explore``: random exploration (thesis section 4.3), until the person is found.

    Each turn has ``turn_timeout`` s (the turn and a look) to find the person before the
    next one. Without ``explore`` the robot stays still after the last step. While the
    Kinect looks down at where the person was lost (kinect_tilt), the search does not start,
    for at most ``looking_down_max`` s: turning away would take the floor there out of view.
    """

    order: Tuple[str, ...] = SEARCH_STEPS
    start_after: float = 0.5
    turn_timeout: float = 2.0
    look_around_turns: int = 7          # 51 degrees each: less than the Kinect's 57
    prediction_max_age: float = 2.0
    looking_down_max: float = 3.0
    spot_views: int = 2
    spot_min_m: float = 1.5
    spot_max_m: float = 2.5
    spot_apart_deg: float = 60.0
    spot_look_s: float = 3.0
    spot_timeout: float = 20.0
    back_off_within_m: float = 1.2
    back_off_min_m: float = 2.0
    back_off_max_m: float = 2.8

    def __post_init__(self):
        order = self.order
        if isinstance(order, str) or not isinstance(order, (list, tuple)) or not order \
                or any(step not in SEARCH_STEPS for step in order) or len(set(order)) != len(order):
            raise ValueError(f"~search/order must list some of {list(SEARCH_STEPS)} once each, "
                             f"not {order!r}")
        object.__setattr__(self, "order", tuple(order))
        check_number("search/start_after", self.start_after, 0)
        check_number("search/turn_timeout", self.turn_timeout, 0, strict=True)
        check_number("search/look_around_turns", self.look_around_turns, 1, integer=True)
        check_number("search/prediction_max_age", self.prediction_max_age, 0, strict=True)
        check_number("search/looking_down_max", self.looking_down_max, 0)
        check_number("search/spot_views", self.spot_views, 0, integer=True)
        check_number("search/spot_min_m", self.spot_min_m, 0, strict=True)
        check_number("search/spot_max_m", self.spot_max_m, self.spot_min_m, strict=True)
        check_number("search/spot_apart_deg", self.spot_apart_deg, 0, 180)
        check_number("search/spot_look_s", self.spot_look_s, 0, strict=True)
        check_number("search/spot_timeout", self.spot_timeout, 0, strict=True)
        check_number("search/back_off_within_m", self.back_off_within_m, 0, strict=True)
        check_number("search/back_off_min_m", self.back_off_min_m, self.back_off_within_m, strict=True)
        check_number("search/back_off_max_m", self.back_off_max_m, self.back_off_min_m, strict=True)

    def backing_off(self) -> "SearchPlan":
        """This plan with the back-off's distances as a viewpoint's (for spot_viewpoint)."""
        return replace(self, spot_min_m=self.back_off_min_m, spot_max_m=self.back_off_max_m)

    @classmethod
    def from_dict(cls, values) -> "SearchPlan":
        if values is None:
            return cls()
        if not isinstance(values, dict):
            raise ValueError(f"~search must be a mapping, not {values!r}")
        reject_unknown(values, {f.name for f in fields(cls)}, "keys of ~search:")
        return cls(**values)


class ExplorationScheduler:
    """When ``simple_navigation_goals`` explores, stops and searches (thesis section 4.3).

    States: ``exploring`` (a new random goal every ``goal_period`` s, the first
    ``first_goal_after`` s after the first ``step``: a person already in view is picked up
    by the tracker before the robot drives off),
    ``person_tracked`` (a person is tracked, or the follower is stepping aside: goals are
    cancelled and none is sent), and once the person is lost the steps of ``search``
    (:class:`SearchPlan`): ``searching`` (waiting ``start_after``), ``viewing_spot``,
    ``backing_off``, ``looking_at_prediction``, ``looking_around``, then ``exploring`` again.

    ``step(t)`` returns ``"send"`` (a random goal), ``"view"`` (go to look at the spot),
    ``"back_off"`` (go to look at where the person was lost close by from farther),
    ``"face"`` (turn to :attr:`target`), ``"look"`` (turn by a full turn's share),
    ``"cancel"`` or ``None``; call ``goal_sent(t)`` after sending and ``goal_finished(t)``
    when move_base is done with it. ``on_prediction`` gives the person's predicted
    position, ``on_spot`` kinect_tilt's spot. Times are seconds on one clock.
    """

    EXPLORING = "exploring"
    PERSON_TRACKED = "person_tracked"
    SEARCHING = "searching"
    LOOKING_AT_PREDICTION = "looking_at_prediction"
    LOOKING_AROUND = "looking_around"
    VIEWING_SPOT = "viewing_spot"
    BACKING_OFF = "backing_off"
    _STEP_STATES = {"spot": VIEWING_SPOT, "back_off": BACKING_OFF, "predicted": LOOKING_AT_PREDICTION,
                    "look_around": LOOKING_AROUND, "explore": EXPLORING}

    def __init__(self, goal_period: float = 5.0, search: SearchPlan = SearchPlan(),
                 first_goal_after: float = 0.0):
        check_number("goal_period", goal_period, 0, strict=True)
        check_number("first_goal_after", first_goal_after, 0)
        self.goal_period = goal_period
        self.search = search
        self.first_goal_after = first_goal_after
        self.reset()

    def reset(self) -> None:
        self.state = self.EXPLORING
        self.target: Optional[Tuple[float, float]] = None
        self.back_off_target: Optional[Tuple[float, float]] = None
        self._prediction: Optional[Tuple[float, float, float]] = None
        self._last_goal_time = None
        self._started = None
        self._lost_since = None
        self._cancel_pending = False
        self._steps: list = []
        self._turns_left = 0
        self._look_side: Optional[float] = None
        self._track = deque(maxlen=60)        # the newest predictions (about 3 s at 20 Hz)
        self._looking_down = False
        self._spot: Optional[Tuple[float, float]] = None
        self._search_spot: Optional[Tuple[float, float]] = None   # the spot step's, kept
        self._viewpoints: list = []            # where the spot was looked at from
        self._goal_done_at: Optional[float] = None

    def clock_went_back(self, t: float) -> None:
        """ROS time moved back to ``t`` (a replayed bag or simulation restarted): every time
        kept from the old timeline that is now in the future is taken as ``t``, so each wait
        (the goal period, the search's start and turns) counts again from now; the state and
        the person's last position are kept, their motion track is not."""
        def clamp(kept):
            return kept if kept is None or kept <= t else t
        self._started, self._last_goal_time = clamp(self._started), clamp(self._last_goal_time)
        if self._lost_since is not None and math.isfinite(self._lost_since):
            self._lost_since = clamp(self._lost_since)
        self._goal_done_at = clamp(self._goal_done_at)
        if self._prediction is not None:
            self._prediction = (clamp(self._prediction[0]),) + self._prediction[1:]
        self._track.clear()

    def on_prediction(self, t: float, x: float, y: float) -> None:
        """The person's predicted position (goal frame), as of time ``t``."""
        if math.isfinite(x) and math.isfinite(y):
            if self._prediction is not None and t - self._prediction[0] > self.search.prediction_max_age:
                self._track.clear()            # a new stretch of predictions
            self._prediction = (t, float(x), float(y))
            self._track.append(self._prediction)

    @property
    def last_seen(self) -> Optional[Tuple[float, float]]:
        """The newest predicted position whatever its age."""
        return None if self._prediction is None else self._prediction[1:]

    def look_side(self, robot: Pose2D) -> float:
        """Which way this search looks around: +1 counter-clockwise, -1 clockwise. The way the
        person was last moving round the robot (the sign of r x v, r from the robot to their
        newest prediction, v from the predictions of the last second) when they moved at 0.1
        m/s or more, else the side of the robot they were last predicted on; counter-clockwise
        when nothing is known. Chosen at the search's first look and kept (turning past that
        point must not reverse the sweep)."""
        if self._look_side is None:
            side = 1.0
            if self._prediction is not None:
                t1, x1, y1 = self._prediction
                old = [p for p in self._track if t1 - p[0] >= 0.3]
                rx, ry = x1 - robot.x, y1 - robot.y
                if old and math.hypot(x1 - old[-1][1], y1 - old[-1][2]) >= 0.1 * (t1 - old[-1][0]):
                    t0, x0, y0 = old[-1]
                    side = -1.0 if rx * (y1 - y0) - ry * (x1 - x0) < 0 else 1.0
                else:
                    side = -1.0 if robot.to_local(x1, y1)[1] < 0 else 1.0
            self._look_side = side
        return self._look_side

    def on_looking_down(self, looking_down: bool) -> None:
        """The Kinect looks down at where the person was lost (kinect_tilt), or no longer."""
        self._looking_down = bool(looking_down)
        if not looking_down:
            self._spot = None

    def on_spot(self, x: float, y: float) -> None:
        """Where the Kinect looks for the person lost going down or low (goal frame)."""
        if math.isfinite(x) and math.isfinite(y):
            self._spot = (float(x), float(y))

    @property
    def spot(self) -> Optional[Tuple[float, float]]:
        return self._spot

    def goal_finished(self, t: float) -> None:
        """move_base is done with the last goal (reached, aborted or preempted)."""
        self._goal_done_at = t

    def on_person(self, t: float, present: bool, robot: Optional[Pose2D] = None) -> None:
        """A person is tracked (or the follower steps aside) / no longer is; ``robot``: its
        pose then (goal frame), None when unknown (no back-off)."""
        if present:
            if self.state != self.PERSON_TRACKED:
                self._cancel_pending = True
                self._track.clear()             # found (again): their motion from now on
            self.state = self.PERSON_TRACKED
            self._lost_since = None
        elif self.state == self.PERSON_TRACKED:
            self.state = self.SEARCHING
            self._lost_since = t
            fresh = (self._prediction is not None
                     and t - self._prediction[0] <= self.search.prediction_max_age)
            self.target = self._prediction[1:] if fresh else None
            self.back_off_target = None
            if fresh and robot is not None and \
                    robot.distance_to(*self.target) < self.search.back_off_within_m:
                # nearer than the Kinect sees: anywhere from the robot to the prediction
                self.back_off_target = ((robot.x + self.target[0]) / 2.0,
                                        (robot.y + self.target[1]) / 2.0)
            self._steps = [s for s in self.search.order if (s != "predicted" or fresh)
                           and (s != "back_off" or self.back_off_target is not None)]
            self._last_goal_time = None
            self._look_side = None
            self._viewpoints, self._search_spot = [], None

    def _next_step(self) -> None:
        step = self._steps.pop(0) if self._steps else None
        while step == "spot" and (self._spot is None or self.search.spot_views == 0):
            step = self._steps.pop(0) if self._steps else None      # no spot: skipped
        if step == "spot":
            self._search_spot = self._spot     # kept to the step's end, whatever kinect_tilt does
        self.state = self._STEP_STATES.get(step, self.SEARCHING)
        self._turns_left = {"predicted": 1, "look_around": self.search.look_around_turns,
                            "spot": self.search.spot_views, "back_off": 1}.get(step, 0)
        self._last_goal_time = None
        if step is None:
            self._lost_since = math.inf        # the plan is over: stay still

    def _viewed(self, t: float) -> bool:
        """Whether the spot has been looked at from the last viewpoint long enough."""
        sent = self._last_goal_time
        if t - sent >= self.search.spot_timeout:
            return True
        done = self._goal_done_at
        return done is not None and done >= sent and t - done >= self.search.spot_look_s

    def step(self, t: float) -> Optional[str]:
        if self._started is None:
            self._started = t
        if self._cancel_pending:
            self._cancel_pending = False
            return "cancel"
        if self.state == self.PERSON_TRACKED:
            return None
        if self.state == self.SEARCHING:
            if t - self._lost_since < self.search.start_after or (
                    self._looking_down and t - self._lost_since < self.search.looking_down_max):
                return None
            self._next_step()
        if self.state in (self.VIEWING_SPOT, self.BACKING_OFF):
            if self._last_goal_time is not None and not self._viewed(t):
                return None
            if self._turns_left == 0:
                self._next_step()
                return self.step(t)
            return "view" if self.state == self.VIEWING_SPOT else "back_off"
        if self.state in (self.LOOKING_AT_PREDICTION, self.LOOKING_AROUND):
            if self._last_goal_time is not None and t - self._last_goal_time < self.search.turn_timeout:
                return None
            if self._turns_left == 0:
                self._next_step()
                return self.step(t)
            return "face" if self.state == self.LOOKING_AT_PREDICTION else "look"
        if self.state == self.EXPLORING:
            if self._last_goal_time is None:
                return "send" if t - self._started >= self.first_goal_after else None
            if t - self._last_goal_time >= self.goal_period:
                return "send"
        return None

    def goal_sent(self, t: float) -> None:
        self._last_goal_time = t
        self._turns_left = max(0, self._turns_left - 1)

    def goal(self, action: str, robot: Optional[Pose2D], generator: "RandomGoalGenerator",
             target: Optional[Tuple[float, float]] = None) -> Pose2D:
        """The goal of a ``step`` action: ``view`` goes to :func:`spot_viewpoint` (or, with
        none, faces the spot), ``back_off`` goes to :func:`spot_viewpoint` of
        :attr:`back_off_target` at the back-off's distances (or, with none, faces it),
        ``face`` turns to ``target`` (the prediction, when known),
        ``look`` (or ``face`` without a target) turns by a full turn's share towards
        :meth:`look_side`, ``send`` (or a turn with the robot's pose unknown) is a random
        goal. Raises RuntimeError when no random goal far enough from the robot is found."""
        spot = self._search_spot
        if action == "view" and robot is not None and spot is not None:
            plan = self.search
            if not self._viewpoints and \
                    plan.spot_min_m <= robot.distance_to(*spot) <= plan.spot_max_m + SPOT_CLEAR_M:
                self._viewpoints.append((robot.x, robot.y))     # it looked from here already
            view = spot_viewpoint(spot, robot, generator, plan, self._viewpoints)
            if view is None:
                return face_goal(robot, *spot)
            self._viewpoints.append((view.x, view.y))
            return view
        centre = self.back_off_target
        if action == "back_off" and robot is not None and centre is not None:
            view = spot_viewpoint(centre, robot, generator, self.search.backing_off())
            return view if view is not None else face_goal(robot, *centre)
        if action == "face" and robot is not None and target is not None:
            return face_goal(robot, *target)
        if action in ("face", "look") and robot is not None:
            return look_around_goal(robot, self.search.look_around_turns, self.look_side(robot))
        return generator.sample(robot)


def spot_viewpoint(spot, robot: Pose2D, generator: "RandomGoalGenerator", plan: SearchPlan,
                   viewpoints=()) -> Optional[Pose2D]:
    """Where to look at a person lying at ``spot`` (x, y) from, facing it: the place the
    robot may go (``generator.places()``) nearest to the robot, ``plan.spot_min_m`` to
    ``plan.spot_max_m`` from the spot, at least ``plan.spot_apart_deg`` round the spot from
    each of ``viewpoints`` (where it was looked at from already), whose line of sight to the
    spot is clear on the map (but for its last ``SIGHT_SLACK_M``) and whose straight way from
    the robot keeps ``SPOT_CLEAR_M`` from the spot (not over the person; a robot nearer than
    that already may still move away). None if no place qualifies."""
    sx, sy = spot
    places = generator.places()
    offset = places - np.array([sx, sy])
    distance = np.hypot(offset[:, 0], offset[:, 1])
    ok = (distance >= plan.spot_min_m) & (distance <= plan.spot_max_m)
    direction = np.arctan2(offset[:, 1], offset[:, 0])
    for vx, vy in viewpoints:
        apart = np.abs(wrap_angle(direction - math.atan2(vy - sy, vx - sx)))
        ok &= apart >= math.radians(plan.spot_apart_deg)
    travel = places - np.array([robot.x, robot.y])
    length = np.hypot(travel[:, 0], travel[:, 1])
    # the straight way robot -> place: its point nearest the spot
    along = np.clip(((sx - robot.x) * travel[:, 0] + (sy - robot.y) * travel[:, 1])
                    / np.maximum(length, 1e-9) ** 2, 0.0, 1.0)
    near = np.hypot(robot.x + along * travel[:, 0] - sx, robot.y + along * travel[:, 1] - sy)
    ok &= near >= min(SPOT_CLEAR_M, math.hypot(robot.x - sx, robot.y - sy) - 1e-6)
    sight = generator.free_cells
    for k in np.flatnonzero(ok)[np.argsort(length[ok], kind="stable")]:
        x, y = (float(v) for v in places[k])
        if sight is None or sight.line_is_clear((x, y), spot, SIGHT_SLACK_M):
            return Pose2D(x, y, math.atan2(sy - y, sx - x))
    return None


def look_around_goal(robot: Pose2D, turns: int, side: float = 1.0) -> Pose2D:
    """The robot's own position, turned by 1/``turns`` of a full turn, counter-clockwise
    (``side`` +1) or clockwise (-1)."""
    if turns < 1:
        raise ValueError(f"turns must be >= 1, got {turns}")
    return Pose2D(robot.x, robot.y, wrap_angle(robot.yaw + math.copysign(2.0 * math.pi / turns, side)))


def face_goal(robot: Pose2D, x: float, y: float) -> Pose2D:
    """The robot's own position, turned to face the point (x, y)."""
    return Pose2D(robot.x, robot.y, math.atan2(y - robot.y, x - robot.x))


@dataclass(frozen=True)
class NavigationGoalsConfig:
    """``nodes/simple_navigation_goals``'s parameters (config/navigation.yaml)."""

    goal_period: float = 5.0           # s between random goals (thesis: five seconds)
    first_goal_after: float = 0.0      # s from start to the first random goal
    goal_frame: str = "map"            # frame of the goals and of `bounds`
    robot_frame: str = "base_link"     # for the minimum goal distance (skipped if no tf)
    bounds: dict = None                # {x_min, x_max, y_min, y_max} in goal_frame
    margin: float = 0.3                # m kept from the bounds
    min_goal_distance: float = 0.5     # m from the robot
    seed: int = -1                     # < 0: a random seed
    use_map: bool = False              # goals on free cells of the nav_msgs/OccupancyGrid `map`
    map_clearance: float = 0.3         # m from occupied / unknown cells
    map_free_threshold: int = 20       # occupancy (0..100) at or below which a cell is free
    move_base_action: str = "move_base"
    search: dict = None                # SearchPlan: what to do once the person is lost

    @classmethod
    def from_params(cls, values: dict) -> "NavigationGoalsConfig":
        cfg = config_from_params(cls, values)
        if cfg.bounds is None:
            raise ValueError("~bounds is required: {x_min, x_max, y_min, y_max} in ~goal_frame")
        cfg.room()
        check_number("goal_period", cfg.goal_period, 0, strict=True)
        for name in ("first_goal_after", "margin", "min_goal_distance", "map_clearance"):
            check_number(name, getattr(cfg, name), 0)
        if not isinstance(cfg.use_map, bool):
            raise ParameterError("use_map", f"~use_map must be true or false, not {cfg.use_map!r}")
        check_number("seed", cfg.seed, integer=True)
        check_number("map_free_threshold", cfg.map_free_threshold, 0, 100, integer=True)
        for name in ("goal_frame", "robot_frame", "move_base_action"):
            if not isinstance(getattr(cfg, name), str) or not getattr(cfg, name):
                raise ValueError(f"~{name} must be a non-empty string")
        cfg.generator()        # checks the margin leaves room
        cfg.search_plan()
        return cfg

    def search_plan(self) -> SearchPlan:
        return SearchPlan.from_dict(self.search)

    def room(self) -> RoomBounds:
        if not isinstance(self.bounds, dict):
            raise ValueError(f"~bounds must be a dict {{x_min, x_max, y_min, y_max}}, not {self.bounds!r}")
        return RoomBounds.from_dict(self.bounds)

    def generator(self) -> RandomGoalGenerator:
        return RandomGoalGenerator(self.room(), self.margin, self.min_goal_distance,
                                   seed=None if self.seed < 0 else self.seed)

    def scheduler(self) -> ExplorationScheduler:
        return ExplorationScheduler(self.goal_period, self.search_plan(), self.first_goal_after)
