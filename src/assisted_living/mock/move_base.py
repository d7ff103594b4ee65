"""The logic of a stand-in for move_base (Debian has no navigation stack), without ROS.

``MockMoveBase`` owns a simulated base (``base_sim.DiffDriveBase``) and does what the
thesis's move_base does for the rest of the system (section 4.3): it takes one goal pose
at a time and drives the base there, reporting success, preemption (cancel or a newer
goal) or abortion (a goal outside the configured room bounds, or not reached within
``goal_timeout``). It has no planner and no costmaps: it drives a straight line with a
rotate-then-go controller. With no goal active it follows velocity commands (``cmd_vel``)
and stops when none has arrived for ``cmd_vel_timeout`` s. While a goal is active,
``cmd_vel`` is ignored (the real move_base would be the one publishing it).

``nodes/mock_move_base`` wraps this in an actionlib server and publishes odom and tf.
"""
import math
from dataclasses import dataclass, fields
from typing import Optional, Tuple

from ..params import reject_unknown
from ..navigation import Pose2D, RoomBounds, wrap_angle
from .base_sim import BaseLimits, DiffDriveBase

IDLE = "idle"
ACTIVE = "active"
SUCCEEDED = "succeeded"
ABORTED = "aborted"
PREEMPTED = "preempted"


@dataclass(frozen=True)
class MoveBaseParams:
    """Goal-following parameters (names after base_local_planner where they exist)."""

    xy_goal_tolerance: float = 0.1     # m
    yaw_goal_tolerance: float = 0.1    # rad
    heading_tolerance: float = 0.3     # rad, larger heading errors are fixed by turning in place
    linear_gain: float = 1.0           # 1/s
    angular_gain: float = 2.5          # 1/s
    goal_timeout: float = 60.0         # s, then the goal is aborted
    cmd_vel_timeout: float = 0.5       # s, no cmd_vel for this long: stop

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value <= 0:
                raise ValueError(f"move_base parameter {f.name} must be a finite number > 0, "
                                 f"got {value!r}")


class RotateThenGo:
    """Straight-line goal controller: turn to face the goal, drive with heading correction,
    then turn to the goal's yaw. Speeds are capped so the base can brake to rest on the
    goal within its acceleration limits."""

    def __init__(self, params: MoveBaseParams, base: DiffDriveBase):
        self.params = params
        self.base = base
        self.reset()

    def reset(self) -> None:
        self._at_position = False

    def _braking_cap(self, remaining: float, accel: float) -> float:
        return math.sqrt(2.0 * accel * max(remaining, 0.0))

    def command(self, goal: Pose2D) -> Tuple[float, float, bool]:
        """(linear, angular, reached) for the base's current pose."""
        p, pose, lim = self.params, self.base.pose, self.base.limits
        distance = pose.distance_to(goal.x, goal.y)
        if distance > 2.0 * p.xy_goal_tolerance:
            self._at_position = False
        if distance <= p.xy_goal_tolerance:
            self._at_position = True
        if not self._at_position:
            heading_error = wrap_angle(math.atan2(goal.y - pose.y, goal.x - pose.x) - pose.yaw)
            angular = self._turn(heading_error)
            if abs(heading_error) > p.heading_tolerance:
                return 0.0, angular, False
            linear = min(p.linear_gain * distance, self._braking_cap(distance, lim.max_linear_accel))
            return linear * math.cos(heading_error), angular, False
        yaw_error = wrap_angle(goal.yaw - pose.yaw)
        if abs(yaw_error) <= p.yaw_goal_tolerance:
            return 0.0, 0.0, True
        return 0.0, self._turn(yaw_error), False

    def _turn(self, error: float) -> float:
        cap = self._braking_cap(abs(error), self.base.limits.max_angular_accel)
        return math.copysign(min(self.params.angular_gain * abs(error), cap), error)


class MockMoveBase:
    """One goal at a time, or cmd_vel, driving a ``DiffDriveBase``.

    ``state`` is ``idle``, ``active``, ``succeeded``, ``aborted`` or ``preempted`` (the last
    goal's outcome); ``status_text`` says why. Call ``step(t)`` at the simulation rate."""

    def __init__(self, base: DiffDriveBase, params: MoveBaseParams = MoveBaseParams(),
                 bounds: Optional[RoomBounds] = None):
        self.base = base
        self.params = params
        self.bounds = bounds
        self.controller = RotateThenGo(params, base)
        self.state = IDLE
        self.status_text = ""
        self.goal: Optional[Pose2D] = None
        self._goal_start = None
        self._cmd = (0.0, 0.0)
        self._cmd_time: Optional[float] = None
        self._last_step: Optional[float] = None
        self.ignored_cmd_vel = 0

    @property
    def active(self) -> bool:
        return self.state == ACTIVE

    def set_goal(self, t: float, goal: Pose2D) -> bool:
        """Start driving to ``goal`` (preempting any active goal); False when aborted at once."""
        if self.active:
            self._finish(PREEMPTED, "preempted by a newer goal")
        if not all(math.isfinite(v) for v in (goal.x, goal.y, goal.yaw)):
            self._finish(ABORTED, f"goal is not finite: {goal}")
            return False
        if self.bounds is not None and not self.bounds.contains(goal.x, goal.y):
            self._finish(ABORTED, f"goal ({goal.x:.2f}, {goal.y:.2f}) is outside the room bounds "
                                  f"x [{self.bounds.x_min}, {self.bounds.x_max}], "
                                  f"y [{self.bounds.y_min}, {self.bounds.y_max}]")
            return False
        self.goal = goal
        self._goal_start = t
        self.controller.reset()
        self.state = ACTIVE
        self.status_text = "driving to the goal"
        return True

    def cancel(self) -> None:
        if self.active:
            self._finish(PREEMPTED, "goal cancelled")

    def _finish(self, state: str, text: str) -> None:
        self.state = state
        self.status_text = text
        self.goal = None

    def on_cmd_vel(self, t: float, linear: float, angular: float) -> bool:
        """A velocity command; False (ignored) while a goal is active."""
        if self.active:
            self.ignored_cmd_vel += 1
            return False
        self._cmd = (linear, angular)
        self._cmd_time = t
        return True

    def reset_clock(self) -> None:
        """Forget the last step time (after the clock jumped back)."""
        self._last_step = None

    def step(self, t: float) -> Pose2D:
        """Advance the simulation to time ``t`` (steps over 0.2 s are capped)."""
        dt = 0.0 if self._last_step is None else min(max(t - self._last_step, 0.0), 0.2)
        self._last_step = t
        if self.active:
            if t - self._goal_start > self.params.goal_timeout:
                self._finish(ABORTED, f"goal not reached within {self.params.goal_timeout:.1f} s")
                linear, angular = 0.0, 0.0
            else:
                linear, angular, reached = self.controller.command(self.goal)
                if reached:
                    self._finish(SUCCEEDED, "goal reached")
            self._cmd_time = None     # a goal ends with a stop, not with an old cmd_vel
        elif self._cmd_time is not None and t - self._cmd_time <= self.params.cmd_vel_timeout:
            linear, angular = self._cmd
        else:
            linear, angular = 0.0, 0.0
        return self.base.step(dt, linear, angular)


@dataclass(frozen=True)
class MockBaseConfig:
    """``nodes/mock_move_base``'s parameters (config/mock_base.yaml)."""

    rate: float = 30.0                 # Hz of the simulation, odom and tf
    odom_frame: str = "odom"           # goals are transformed into it; bounds are in it
    base_frame: str = "base_link"
    publish_tf: bool = True            # odom -> base_link (REP 105)
    transform_timeout: float = 0.5     # s to wait for a goal's frame -> odom transform
    initial_pose: Pose2D = Pose2D(0.0, 0.0, 0.0)
    bounds: Optional[RoomBounds] = None
    limits: BaseLimits = BaseLimits()
    controller: MoveBaseParams = MoveBaseParams()

    @classmethod
    def from_params(cls, values: dict) -> "MockBaseConfig":
        """From the ``~`` dict: flat node keys plus the dicts ``initial_pose`` {x, y, yaw},
        ``bounds`` {x_min, x_max, y_min, y_max} (omit for none), ``limits`` (BaseLimits)
        and ``controller`` (MoveBaseParams). Unknown or bad values raise ValueError."""
        reject_unknown(values, {f.name for f in fields(cls)})
        values = dict(values)
        try:
            pose = values.pop("initial_pose", {}) or {}
            values["initial_pose"] = Pose2D(float(pose.get("x", 0.0)), float(pose.get("y", 0.0)),
                                            float(pose.get("yaw", 0.0)))
            if values.get("bounds") is not None:
                values["bounds"] = RoomBounds.from_dict(values["bounds"])
            values["limits"] = BaseLimits(**(values.pop("limits", {}) or {}))
            values["controller"] = MoveBaseParams(**(values.pop("controller", {}) or {}))
        except (TypeError, AttributeError) as exc:
            raise ValueError(f"bad nested parameter: {exc}") from None
        cfg = cls(**values)
        if isinstance(cfg.rate, bool) or not isinstance(cfg.rate, (int, float)) or not cfg.rate > 0:
            raise ValueError(f"~rate must be a number > 0, not {cfg.rate!r}")
        if not isinstance(cfg.transform_timeout, (int, float)) or not cfg.transform_timeout > 0:
            raise ValueError(f"~transform_timeout must be a number > 0, not {cfg.transform_timeout!r}")
        if not isinstance(cfg.publish_tf, bool):
            raise ValueError(f"~publish_tf must be true or false, not {cfg.publish_tf!r}")
        for name in ("odom_frame", "base_frame"):
            if not isinstance(getattr(cfg, name), str) or not getattr(cfg, name):
                raise ValueError(f"~{name} must be a non-empty string")
        p = cfg.initial_pose
        if not all(math.isfinite(v) for v in (p.x, p.y, p.yaw)):
            raise ValueError(f"~initial_pose must be finite, not {p}")
        if cfg.bounds is not None and not cfg.bounds.contains(p.x, p.y):
            raise ValueError(f"~initial_pose {p} is outside ~bounds {cfg.bounds}")
        return cfg

    def make(self) -> MockMoveBase:
        return MockMoveBase(DiffDriveBase(self.limits, self.initial_pose), self.controller,
                            self.bounds)
