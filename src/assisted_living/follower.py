"""Person following (thesis section 4.5, the ``follower_kalman`` node), without ROS.

* ``PersonPredictor``: a constant-velocity Kalman filter of the person's torso on the floor
  plane (eq. 4.1-4.7, filterpy's ``KalmanFilter``) that predicts the person one second ahead.
* ``PersonFollower``: the control law and its safety rules. It keeps ``follow_distance``
  (2.5 m) and faces the person within ``angle_tolerance`` (+-0.2 rad); it never reverses
  (the robot has no rear sensor): closer than 2.5 m it only turns in place; when the
  prediction one second ahead comes within ``collision_distance`` (1 m) it runs a
  pre-defined step-aside manoeuvre so the person can pass, which ends facing the person's
  predicted position. With ``watch``, a robot that is not following turns in place to keep
  the tracked person in view. It never moves on stale data: tracking lost, or a newest
  measurement older than ``measurement_timeout``, gives zero velocity at once. The one
  exception is a step aside already under way, which completes (forward only, at most
  ``step_aside_distance``): stopping half-way would leave the robot in the person's path.
* ``FollowedUser``: which tracked user is followed (the tracker's, or a pinned user id).
* ``FollowerOutput``: what the node sends for a command (velocity, or throttled move_base
  goals with ``GoalThrottle``), and ``ModeAnnouncer``: when it repeats its mode.

Positions are metres in one world-fixed frame (``odom`` by default, REP 105); the robot's
pose in that frame turns them into ``base_link`` coordinates (x forward, y left). Times are
seconds on one clock (ROS time in the node).
"""
import math
from collections import deque
from dataclasses import dataclass, fields
from typing import Optional, Tuple

import numpy as np

from .params import reject_unknown
from .navigation import Pose2D
from .tracking import repeat_due

DISABLED = "disabled"
HOLD = "hold"
FACING = "facing"
FOLLOWING = "following"
STEP_ASIDE = "step_aside"
WATCHING = "watching"
MODES = (DISABLED, HOLD, FACING, FOLLOWING, STEP_ASIDE, WATCHING)


def follower_enabled(mode: str) -> bool:
    """Whether a published follower mode is one of an enabled follower (watching is the
    disabled follower keeping the person in view)."""
    if mode not in MODES:
        raise ValueError(f"unknown follower mode {mode!r}; expected one of {MODES}")
    return mode not in (DISABLED, WATCHING)


def finite_difference_velocity(position, previous_position, dt: float) -> np.ndarray:
    """Eq. 4.7, corrected: ``v(k) = (p(k) - p(k-1)) / dt``.

    The thesis prints ``(x_torso(k) - x_torso(k-1)) x dt``. A velocity is a displacement
    *divided* by the time step; multiplying gives m*s, a value that shrinks as the frame
    rate rises (at 30 Hz a 1 m/s walk would read 0.001).
    """
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    return (np.asarray(position, dtype=float) - np.asarray(previous_position, dtype=float)) / dt


class PersonPredictor:
    """Constant-velocity Kalman filter of the torso (x, y) in a world-fixed frame.

    The state is ``[x, y, vx, vy]``; the measurement is the torso position ``[x, y]``.

    * eq. 4.1, ``x(k) = x(k-1) + vx(k-1) dt``: the transition ``F(dt) = [[I, dt I], [0, I]]``.
      The thesis keeps a position-only state (its ``phi`` is the identity) and adds the
      velocity of eq. 4.7 outside the filter; carrying the velocity in the state is the same
      motion model written as one filter, and lets the filter smooth the velocity too.
    * eq. 4.2, the a priori estimate ``x_e(k) = phi x_e(k-1)``: ``KalmanFilter.predict``.
    * eq. 4.3, ``P(k) = phi P(k-1) phi^T``, plus a process noise ``Q`` (white acceleration
      of standard deviation ``acceleration_std``). Printed without ``Q``, ``P`` decays to 0
      and the filter would end up ignoring the measurements.
    * eq. 4.4, ``x_e(k) = x_e(k) + K (y(k) - H x_e(k))``: ``KalmanFilter.update``. The thesis
      writes ``K(k-1)``; the gain of the current step, eq. 4.5, is the correct one.
    * eq. 4.5, ``K = P H^T (H P H^T + R)^-1``: the thesis's ``P (P + R)^-1`` once ``H = [I 0]``
      picks the position out of the state; ``R = measurement_std^2 I``.
    * eq. 4.6, the Joseph form ``P = (I - KH) P (I - KH)^T + K R K^T``: exactly what
      filterpy's ``KalmanFilter.update`` computes.
    * eq. 4.7 (corrected, ``finite_difference_velocity``): the velocity from the first two
      measurements initialises the state; from then on the filter estimates it.

    A measurement more than ``max_gap`` s after the previous one restarts the filter (the
    person may have done anything meanwhile), and so does one more than ``max_gap`` s before
    it (time went backwards, or the previous one was stamped in the future: otherwise every
    later measurement would be ignored until the clock caught up); one not newer than the
    previous, within ``max_gap``, is ignored.
    """

    def __init__(self, measurement_std: float = 0.05, acceleration_std: float = 0.5,
                 max_gap: float = 1.0):
        if not (measurement_std > 0 and acceleration_std > 0 and max_gap > 0):
            raise ValueError("measurement_std, acceleration_std and max_gap must be > 0, got "
                             f"{measurement_std}, {acceleration_std}, {max_gap}")
        self.measurement_std = measurement_std
        self.acceleration_std = acceleration_std
        self.max_gap = max_gap
        self.reset()

    def reset(self) -> None:
        # filterpy (and scipy with it) loads with the first filter: the mode names and the
        # rules of this module import in no time (simple_navigation_goals reads the modes)
        from filterpy.kalman import KalmanFilter
        self.kf = KalmanFilter(dim_x=4, dim_z=2)
        self.kf.H = np.hstack([np.eye(2), np.zeros((2, 2))])
        self.kf.R = np.eye(2) * self.measurement_std ** 2
        self.last_time: Optional[float] = None
        self.n_updates = 0
        self._first_position = None

    @property
    def initialized(self) -> bool:
        """True once the filter holds a position (one measurement or more)."""
        return self.n_updates > 0

    @staticmethod
    def transition(dt: float) -> np.ndarray:
        """Eq. 4.1 as a matrix: position += velocity * dt, velocity constant."""
        F = np.eye(4)
        F[0, 2] = F[1, 3] = dt
        return F

    def update(self, t: float, x: float, y: float) -> bool:
        """Add one torso measurement; False (and no change) when it is ignored."""
        if not (math.isfinite(t) and math.isfinite(x) and math.isfinite(y)):
            return False
        z = np.array([x, y], dtype=float)
        if self.last_time is not None:
            dt = t - self.last_time
            if dt < -self.max_gap:
                self.reset()         # time went back (a bag looped), or the last was from the future
            elif dt <= 0:
                return False
            elif dt > self.max_gap:
                self.reset()
        r = self.measurement_std ** 2
        if self.n_updates == 0:
            self.kf.x = np.array([x, y, 0.0, 0.0])
            # Velocity unknown: a person walks at up to ~2 m/s.
            self.kf.P = np.diag([r, r, 4.0, 4.0])
            self._first_position = z
        elif self.n_updates == 1:
            dt = t - self.last_time
            velocity = finite_difference_velocity(z, self._first_position, dt)   # eq. 4.7
            self.kf.x = np.concatenate([z, velocity])
            # Two-point initialisation: var(v) = 2 r / dt^2, cov(p, v) = r / dt.
            P = np.zeros((4, 4))
            for i in range(2):
                P[i, i] = r
                P[i, i + 2] = P[i + 2, i] = r / dt
                P[i + 2, i + 2] = 2.0 * r / dt ** 2
            self.kf.P = P
        else:
            from filterpy.common import Q_discrete_white_noise
            dt = t - self.last_time
            self.kf.F = self.transition(dt)
            self.kf.Q = Q_discrete_white_noise(dim=2, dt=dt, var=self.acceleration_std ** 2,
                                               block_size=2, order_by_dim=False)
            self.kf.predict()        # eq. 4.2, 4.3
            self.kf.update(z)        # eq. 4.4, 4.5, 4.6
        self.last_time = t
        self.n_updates += 1
        return True

    @property
    def position(self) -> np.ndarray:
        return self.kf.x[:2].copy()

    @property
    def velocity(self) -> np.ndarray:
        return self.kf.x[2:].copy()

    @property
    def velocity_std(self) -> float:
        """The larger standard deviation of the velocity estimate (m/s)."""
        return float(math.sqrt(max(self.kf.P[2, 2], self.kf.P[3, 3])))

    def position_at(self, t: float) -> np.ndarray:
        """The person's position predicted at time ``t`` (eq. 4.1 from the last estimate)."""
        if not self.initialized:
            raise RuntimeError("no measurement yet")
        return self.position + self.velocity * (t - self.last_time)


@dataclass(frozen=True)
class FollowerParams:
    """Parameters of the follower (config/follower.yaml); SI units."""

    follow_distance: float = 2.5        # m, distance kept to the person (thesis)
    distance_tolerance: float = 0.1     # m, dead band of the distance loop beyond follow_distance
    angle_tolerance: float = 0.2        # rad, orientation margin (thesis: +-0.2 rad)
    collision_distance: float = 1.0     # m, predicted distance that triggers the step aside
    prediction_horizon: float = 1.0     # s, how far ahead the person is predicted (thesis)
    linear_gain: float = 0.8            # 1/s, forward speed per metre of distance error
    angular_gain: float = 1.5           # 1/s, turn rate per radian of bearing
    velocity_feedforward: bool = True   # add the person's speed along the robot's heading
    turn_before_drive_angle: float = 0.8  # rad, beyond this bearing the robot only turns
    max_linear_speed: float = 0.5       # m/s
    max_angular_speed: float = 1.5      # rad/s
    max_linear_accel: float = 0.5       # m/s^2
    max_angular_accel: float = 3.0      # rad/s^2
    measurement_timeout: float = 0.5    # s, older newest measurement = stale: stop
    measurement_std: float = 0.05       # m, torso measurement noise (R)
    acceleration_std: float = 0.5       # m/s^2, person's white acceleration (Q)
    max_gap: float = 1.0                # s, a longer gap restarts the filter
    max_velocity_std: float = 0.3       # m/s, velocity trusted (prediction, feed-forward) below
    step_aside_angle: float = 1.2       # rad, turn of the step-aside manoeuvre
    step_aside_distance: float = 0.6    # m, forward drive of the step-aside manoeuvre
    step_aside_linear_speed: float = 0.4   # m/s
    step_aside_angular_speed: float = 1.5  # rad/s, also the turn back
    step_aside_max_drop: float = 0.1    # m the torso may have come down in prediction_horizon s
    watch: bool = True                  # not following: turn in place to keep the person in view

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.type in (bool, "bool"):
                if not isinstance(value, bool):
                    raise ValueError(f"follower parameter {f.name} must be true or false, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"follower parameter {f.name} must be a finite number, got {value!r}")
            if value < 0 or (value == 0 and f.name not in ("distance_tolerance", "angle_tolerance")):
                raise ValueError(f"follower parameter {f.name} must be > 0, got {value!r}")
        if self.collision_distance >= self.follow_distance:
            raise ValueError(f"collision_distance ({self.collision_distance}) must be below "
                             f"follow_distance ({self.follow_distance})")
        if self.step_aside_linear_speed > self.max_linear_speed or \
                self.step_aside_angular_speed > self.max_angular_speed:
            raise ValueError("step-aside speeds must not exceed max_linear_speed / max_angular_speed")

    @classmethod
    def from_dict(cls, values: dict) -> "FollowerParams":
        """Params from a dict (e.g. rospy.get_param('~')); unknown keys are an error."""
        reject_unknown(values, {f.name for f in fields(cls)}, "follower parameter(s)")
        return cls(**values)


@dataclass(frozen=True)
class FollowerCommand:
    """One control output: velocities in base_link (m/s, rad/s), the mode and why.

    ``goal`` (FOLLOWING only) is the pose ``follow_distance`` short of the person, facing
    them, for the move_base output."""

    linear: float
    angular: float
    mode: str
    reason: str
    goal: Optional[Pose2D] = None

    @property
    def is_stop(self) -> bool:
        return self.linear == 0.0 and self.angular == 0.0


class StepAsideManoeuvre:
    """The pre-defined step aside: turn ``angle`` away from the person, drive forward, then
    turn back to face the person's predicted position.

    Forward only (no rear sensor). ``direction`` is +1 to turn left, -1 to turn right. The
    first two segments are timed from their nominal speeds; the turn back, proportional to
    the bearing of ``look_at`` (capped at the step-aside turn rate), ends within
    ``angle_tolerance / 2`` of it, or after ``turn_back_time`` (half a turn at that rate, and
    half as long again to speed up and slow down)."""

    def __init__(self, params: FollowerParams, direction: int, start: float):
        self.direction = 1 if direction >= 0 else -1
        self.start = start
        self.turn_time = params.step_aside_angle / params.step_aside_angular_speed
        self.drive_time = params.step_aside_distance / params.step_aside_linear_speed
        self.turn_back_time = 1.5 * math.pi / params.step_aside_angular_speed
        self.turn_rate = params.step_aside_angular_speed
        self._v = params.step_aside_linear_speed
        self._gain = params.angular_gain
        self._done_within = 0.5 * params.angle_tolerance

    @property
    def duration(self) -> float:
        """The turn away and the drive (the turn back lasts until it faces ``look_at``)."""
        return self.turn_time + self.drive_time

    def command(self, t: float, robot: Optional[Pose2D] = None,
                look_at: Optional[Tuple[float, float]] = None) -> Optional[Tuple[float, float]]:
        """(v, w) at time t, or None once the manoeuvre is over. ``look_at``: the person's
        predicted position (fixed frame), faced at the end; None ends after the drive."""
        elapsed = t - self.start
        if elapsed < self.turn_time:
            return 0.0, self.direction * self.turn_rate
        if elapsed < self.duration:
            return self._v, 0.0
        if robot is None or look_at is None or elapsed >= self.duration + self.turn_back_time:
            return None
        x, y = robot.to_local(*look_at)
        bearing = math.atan2(y, x)
        if abs(bearing) <= self._done_within:
            return None
        return 0.0, float(np.clip(self._gain * bearing, -self.turn_rate, self.turn_rate))


def approach_goal(person_xy, robot: Pose2D, follow_distance: float) -> Optional[Pose2D]:
    """The pose ``follow_distance`` short of the person on the robot-person line, facing the
    person (the move_base output); None when the robot is already that close."""
    px, py = float(person_xy[0]), float(person_xy[1])
    distance = robot.distance_to(px, py)
    if distance <= follow_distance:
        return None
    ux, uy = (px - robot.x) / distance, (py - robot.y) / distance
    return Pose2D(px - follow_distance * ux, py - follow_distance * uy, math.atan2(uy, ux))


class PersonFollower:
    """The follower's state and control law (thesis section 4.5).

    Feed it ``on_tracking`` or ``on_tracking_state`` (tracking state; a pinned user id
    follows only that user, :class:`FollowedUser`) and ``on_measurement`` (torso in the fixed
    frame, stamped with its sensor time), then call ``command(now, robot_pose)`` at the
    control rate. Order of the rules in ``command``:

    1. disabled -> zero (``disabled``);
    2. a step aside in progress continues while the robot pose is known, even if the
       person is lost meanwhile (``step_aside``), and ends facing the person's predicted
       position (eq. 4.1 with the filter's velocity, at most ``prediction_horizon`` plus
       the manoeuvre's turn and drive past the newest measurement);
    3. tracking LOST, no measurement yet, newest measurement older than
       ``measurement_timeout`` (or from the future by more), or robot pose unknown -> zero at
       once, no ramp (``hold``): never move on stale data;
    4. the person predicted ``prediction_horizon`` s ahead within ``collision_distance`` of
       the robot, and closer than now (coming towards it) -> a step aside starts, turning
       away from the side the person is on; not while their torso has come down more than
       ``step_aside_max_drop`` in the last ``prediction_horizon`` s (falling towards the
       robot: the turn would take the fall out of view);
    5. farther than ``follow_distance``: drive forward (proportional to the distance error
       past the dead band, plus the person's own speed along the robot's heading), slowed
       by the bearing and zero beyond ``turn_before_drive_angle`` (``following``);
       closer: forward speed zero, never negative (``facing``);
       in both, turn towards the person when the bearing leaves +-``angle_tolerance`` and
       keep turning until it is within half of it.
    Velocity and acceleration limits apply to every moving command. Not enabled: with
    ``watch``, fresh data and a known pose, the robot turns in place towards the person as in
    rule 5 (``watching``), else it is ``disabled``.
    """

    def __init__(self, params: FollowerParams = FollowerParams(), pinned_user_id: int = 0):
        self.params = params
        self.predictor = PersonPredictor(params.measurement_std, params.acceleration_std,
                                         params.max_gap)
        self.followed = FollowedUser(pinned_user_id)
        self.enabled = False
        self.tracking: Optional[bool] = None     # None: no tracking state heard yet
        self.user_id: Optional[int] = None
        self.reset()

    def reset(self) -> None:
        """Forget the person, the manoeuvre and the command history."""
        self.predictor.reset()
        self._heights: deque = deque()          # (t, torso height) over the last prediction_horizon s
        self._manoeuvre: Optional[StepAsideManoeuvre] = None
        self._turning = False
        self._last_linear = 0.0
        self._last_angular = 0.0
        self._last_time: Optional[float] = None

    def enable(self) -> None:
        if not self.enabled:
            self.reset()
        self.enabled = True

    def disable(self) -> None:
        self.enabled = False
        self.reset()

    def on_tracking(self, tracked: bool, user_id: Optional[int] = None) -> None:
        """A tracking state: LOST stops everything but a step aside under way; a new user
        restarts the filter."""
        self.tracking = bool(tracked)
        if tracked:
            self._set_user(user_id)

    def on_tracking_state(self, status) -> None:
        """A ``tracking_state`` (tracking.TrackingStatus: tracked?, its user, the visible
        users), read through the pinned-user rule (:class:`FollowedUser`)."""
        tracked = self.followed.on_tracking(status.tracked, status.user_id, status.visible_user_ids)
        self.on_tracking(tracked, self.followed.user_id if tracked else None)

    def _set_user(self, user_id: Optional[int]) -> None:
        if user_id is not None and user_id != self.user_id:
            if self.user_id is not None:
                self.reset()
            self.user_id = user_id

    def on_measurement(self, t: float, x: float, y: float, user_id: Optional[int] = None,
                       z: Optional[float] = None) -> bool:
        """A torso measurement in the fixed frame (``z``: its height, when known); False
        when ignored (NaN, not newer)."""
        self._set_user(user_id)
        if not self.predictor.update(t, x, y):
            return False
        if z is not None and math.isfinite(z):
            self._heights.append((t, float(z)))
            while self._heights[0][0] < t - self.params.prediction_horizon:
                self._heights.popleft()
        return True

    def going_down(self) -> Optional[float]:
        """How far the torso came down (m) over the last ``prediction_horizon`` s of
        measurements, when more than ``step_aside_max_drop``; else None."""
        if not self._heights:
            return None
        drop = max(z for _, z in self._heights) - self._heights[-1][1]
        return drop if drop > self.params.step_aside_max_drop else None

    def _stop(self, now: float, mode: str, reason: str) -> FollowerCommand:
        self._manoeuvre = None
        self._turning = False
        self._last_linear = self._last_angular = 0.0
        self._last_time = now
        return FollowerCommand(0.0, 0.0, mode, reason)

    def _limited(self, now: float, linear: float, angular: float, mode: str, reason: str,
                 goal: Optional[Pose2D] = None) -> FollowerCommand:
        p = self.params
        dt = 0.0 if self._last_time is None else min(max(now - self._last_time, 0.0), 0.2)
        linear = float(np.clip(linear, 0.0, p.max_linear_speed))
        angular = float(np.clip(angular, -p.max_angular_speed, p.max_angular_speed))
        dv, dw = p.max_linear_accel * dt, p.max_angular_accel * dt
        linear = float(np.clip(linear, self._last_linear - dv, self._last_linear + dv))
        angular = float(np.clip(angular, self._last_angular - dw, self._last_angular + dw))
        linear = max(linear, 0.0)
        self._last_linear, self._last_angular, self._last_time = linear, angular, now
        return FollowerCommand(linear, angular, mode, reason, goal)

    def stale_reason(self, now: float) -> Optional[str]:
        """Why the person data cannot be used now, or None when it can."""
        if self.tracking is False:
            return "tracking lost"
        if not self.predictor.initialized:
            return "no person measurement yet"
        age = now - self.predictor.last_time
        timeout = self.params.measurement_timeout
        if age > timeout:
            return f"stale: newest torso measurement is {age:.2f} s old (timeout {timeout:.2f} s)"
        if age < -timeout:
            return f"newest torso measurement is stamped {-age:.2f} s in the future"
        return None

    def estimates(self, now: float, mode: str) -> Optional[Tuple[np.ndarray, np.ndarray]]:
        """The person's filtered position at ``now`` and predicted ``prediction_horizon`` s
        ahead, for a command of ``mode``; None while disabled or holding, or on stale data
        (a step aside under way: never a prediction from stale data)."""
        if mode in (DISABLED, HOLD) or self.stale_reason(now) is not None:
            return None
        return (self.predictor.position_at(now),
                self.predictor.position_at(now + self.params.prediction_horizon))

    def _predicted_person(self, now: float, beyond: float = 0.0) -> Optional[np.ndarray]:
        """The person's position at ``now``, extrapolated at most ``prediction_horizon`` +
        ``beyond`` s past the newest measurement, and only with a trusted velocity (None
        before the first measurement)."""
        if not self.predictor.initialized:
            return None
        if self.predictor.velocity_std > self.params.max_velocity_std:
            return self.predictor.position
        return self.predictor.position_at(
            min(now, self.predictor.last_time + self.params.prediction_horizon + beyond))

    def _turn_back_target(self, now: float, robot: Pose2D) -> Optional[np.ndarray]:
        """Where the step aside's turn back aims: the person's predicted position (they are
        lost from view meanwhile) when the turn would end, at the turn rate, from here. A
        walking person is led, not chased: aiming at where they are now ends the turn behind
        them, at the edge of the view."""
        m = self._manoeuvre
        beyond = m.duration + m.turn_back_time
        now_at = self._predicted_person(now, beyond)
        if now_at is None:
            return None
        x, y = robot.to_local(*now_at)
        return self._predicted_person(now + abs(math.atan2(y, x)) / m.turn_rate, beyond)

    def _bearing_turn(self, bearing: float) -> float:
        """The turn rate towards a bearing, with the +-angle_tolerance hysteresis."""
        p = self.params
        if abs(bearing) > p.angle_tolerance:
            self._turning = True
        elif abs(bearing) <= 0.5 * p.angle_tolerance:
            self._turning = False
        return p.angular_gain * bearing if self._turning else 0.0

    def command(self, now: float, robot: Optional[Pose2D]) -> FollowerCommand:
        p = self.params
        reason = self.stale_reason(now)
        if reason is None and robot is None:
            reason = "robot pose unknown"
        if not self.enabled:
            if not p.watch or reason is not None:
                return self._stop(now, DISABLED, f"not following ({reason})" if p.watch
                                  else "disabled")
            x, y = robot.to_local(*self.predictor.position_at(now))
            return self._limited(now, 0.0, self._bearing_turn(math.atan2(y, x)), WATCHING,
                                 f"not following: keeping the person in view, "
                                 f"{math.hypot(x, y):.2f} m away")

        if self._manoeuvre is not None and robot is not None:
            step = self._manoeuvre.command(now, robot, self._turn_back_target(now, robot))
            if step is not None:
                return self._limited(now, step[0], step[1], STEP_ASIDE, "stepping aside")
            self._manoeuvre = None
        if reason is not None:
            return self._stop(now, HOLD, reason)

        person = self.predictor.position_at(now)
        local_x, local_y = robot.to_local(*person)
        velocity_trusted = self.predictor.velocity_std <= p.max_velocity_std
        if velocity_trusted:
            ahead = self.predictor.position_at(now + p.prediction_horizon)
            ahead_x, ahead_y = robot.to_local(*ahead)
            predicted_distance = math.hypot(ahead_x, ahead_y)
            # "a person coming in the robot direction": predicted close, and coming closer (a
            # person who already passed, or stands near, is faced, not stepped away from)
            # a person coming down is falling, not walking past: turning away loses the fall
            if predicted_distance < min(p.collision_distance, math.hypot(local_x, local_y)) \
                    and self.going_down() is None:
                direction = -1 if local_y >= 0 else 1       # turn away from the person's side
                self._manoeuvre = StepAsideManoeuvre(p, direction, now)
                v, w = self._manoeuvre.command(now)
                return self._limited(now, v, w, STEP_ASIDE,
                                     f"person predicted {predicted_distance:.2f} m away in "
                                     f"{p.prediction_horizon:.1f} s")

        distance = math.hypot(local_x, local_y)
        bearing = math.atan2(local_y, local_x)
        angular = self._bearing_turn(bearing)

        error = distance - p.follow_distance
        if error <= 0.0:
            return self._limited(now, 0.0, angular, FACING,
                                 f"person {distance:.2f} m away (inside {p.follow_distance} m): "
                                 "turning only")
        linear = p.linear_gain * max(0.0, error - p.distance_tolerance)
        if p.velocity_feedforward and velocity_trusted:
            vx, vy = self.predictor.velocity
            linear += max(0.0, vx * math.cos(robot.yaw) + vy * math.sin(robot.yaw))
        if abs(bearing) > p.turn_before_drive_angle:
            linear = 0.0
        else:
            linear *= max(0.0, math.cos(bearing))
        goal = approach_goal(person, robot, p.follow_distance)
        return self._limited(now, linear, angular, FOLLOWING,
                             f"person {distance:.2f} m away, bearing {bearing:+.2f} rad", goal)


class FollowedUser:
    """Which openni_tracker user the follower follows.

    ``pinned_user_id`` 0: whichever user ``tracking_state`` says is tracked (the tracker's
    user policy), kept when it is lost until another one is tracked. A pinned id (> 0): only
    that user, tracked while it is the tracker's user or, when the tracker follows someone
    else, while it is among the visible users."""

    def __init__(self, pinned_user_id: int = 0):
        if int(pinned_user_id) < 0:
            raise ValueError(f"user_id must be >= 0 (0: the tracker's user), not {pinned_user_id}")
        self.pinned = int(pinned_user_id)
        self.user_id: Optional[int] = self.pinned or None

    def on_tracking(self, tracked: bool, user_id: int, visible_user_ids=()) -> bool:
        """A tracking state; True when the followed user is tracked."""
        if tracked and not self.pinned:
            self.user_id = user_id
        if self.pinned and user_id != self.pinned:
            return self.pinned in visible_user_ids
        return bool(tracked)

    def accepts(self, user_id: int) -> bool:
        """A skeleton of ``user_id`` is the followed user's (any before the first user)."""
        return self.user_id is None or user_id == self.user_id


class GoalThrottle:
    """When the move_base output (re)sends its approach goal: at once when none is active,
    then only once the goal moved ``update_distance`` m and at most every
    ``update_period`` s (a goal per control tick would keep move_base re-planning)."""

    def __init__(self, update_distance: float = 0.3, update_period: float = 1.0):
        if not (update_distance > 0 and update_period > 0):
            raise ValueError(f"goal update distance and period must be > 0, got "
                             f"{update_distance}, {update_period}")
        self.update_distance = update_distance
        self.update_period = update_period
        self.cleared()

    @property
    def active(self) -> bool:
        """A goal was sent and not cancelled since."""
        return self.last_goal is not None

    def due(self, goal: Pose2D, now: float) -> bool:
        if not self.active:
            return True
        moved = math.hypot(goal.x - self.last_goal.x, goal.y - self.last_goal.y)
        return moved >= self.update_distance and repeat_due(self.last_time, now, self.update_period)

    def sent(self, goal: Pose2D, now: float) -> None:
        self.last_goal, self.last_time = goal, now

    def cleared(self) -> None:
        """The goal was cancelled (or none was sent yet)."""
        self.last_goal: Optional[Pose2D] = None
        self.last_time = 0.0


@dataclass(frozen=True)
class Output:
    """What to send for one command: ``cancel`` the active move_base goal, send a move_base
    ``goal``, send a ``twist`` (v, w) on cmd_vel; none of them: nothing."""

    cancel: bool = False
    goal: Optional[Pose2D] = None
    twist: Optional[Tuple[float, float]] = None


class FollowerOutput:
    """Routes commands to the outputs. Velocity commands go on ``cmd_vel`` (after cancelling
    an active goal); with ``move_base``, following with a goal sends the goal instead, when
    ``throttle`` lets it. Disabled: one stop when it was active, then nothing, so other
    nodes may drive the base. Call :meth:`goal_sent` once a goal is out."""

    def __init__(self, move_base: bool, throttle: GoalThrottle):
        self.move_base = move_base
        self.throttle = throttle
        self.was_active = False

    def stop(self) -> Output:
        """Cancel any goal and send zero velocity."""
        cancel = self.throttle.active
        self.throttle.cleared()
        return Output(cancel=cancel, twist=(0.0, 0.0))

    def route(self, cmd: FollowerCommand, now: float) -> Output:
        if cmd.mode == DISABLED:
            out = self.stop() if self.was_active else Output()
            self.was_active = False
            return out
        self.was_active = True
        if self.move_base and cmd.mode == FOLLOWING and cmd.goal is not None:
            return Output(goal=cmd.goal if self.throttle.due(cmd.goal, now) else None)
        return Output(cancel=self.stop().cancel, twist=(cmd.linear, cmd.angular))

    def goal_sent(self, goal: Pose2D, now: float) -> None:
        self.throttle.sent(goal, now)


class ModeAnnouncer:
    """The mode is published at every change and repeated every ``period`` s; a clock that
    went back (a replayed bag's loop) repeats it at once and counts from there."""

    def __init__(self, period: float = 1.0):
        self.period = period
        self.mode: Optional[str] = None
        self.last_time: Optional[float] = None

    def update(self, mode: str, now: float) -> Tuple[bool, bool]:
        """(publish now, the mode changed)."""
        changed = mode != self.mode
        publish = changed or repeat_due(self.last_time, now, self.period)
        if publish:
            self.last_time = now
        self.mode = mode
        return publish, changed


@dataclass(frozen=True)
class FollowerNodeConfig:
    """``nodes/follower_kalman``'s parameters (config/follower.yaml): the node's own keys plus
    every ``FollowerParams`` field, all in the node's private namespace."""

    input: str = "skeleton"            # skeleton: assisted_living/Skeleton; tf: torso_<uid> frames
    output: str = "cmd_vel"            # cmd_vel: Twist only; move_base: goals while following
    fixed_frame: str = "odom"          # world-fixed frame of the Kalman filter (REP 105)
    base_frame: str = "base_link"
    torso_frame_prefix: str = "torso_"  # input tf: openni_tracker's torso frame is <prefix><uid>
    user_id: int = 0                   # 0: the user of tracking_state; >0: pin this user
    rate: float = 20.0                 # Hz of the control loop and cmd_vel
    tf_timeout: float = 0.05           # s to wait for the transform at a measurement's stamp
    max_tf_skew: float = 0.1           # s; else the newest transform is used if this close
    max_pose_age: float = 0.5          # s; an older fixed_frame -> base_frame pose = unknown
    state_period: float = 1.0          # s between repeats of follower/state
    enabled: bool = False              # start enabled (normally the reaction node enables it)
    move_base_action: str = "move_base"
    goal_update_distance: float = 0.3  # m the goal must move before it is re-sent
    goal_update_period: float = 1.0    # s between goal updates at most
    params: FollowerParams = FollowerParams()

    @classmethod
    def from_params(cls, values: dict) -> "FollowerNodeConfig":
        """From the ``~`` parameter dict; unknown or bad values raise ValueError naming them."""
        node_keys = {f.name for f in fields(cls)} - {"params"}
        law_keys = {f.name for f in fields(FollowerParams)}
        reject_unknown(values, node_keys | law_keys)
        node = {k: v for k, v in values.items() if k in node_keys}
        law = FollowerParams(**{k: v for k, v in values.items() if k in law_keys})
        cfg = cls(params=law, **node)
        if cfg.input not in ("skeleton", "tf"):
            raise ValueError(f"~input must be 'skeleton' or 'tf', not {cfg.input!r}")
        if cfg.output not in ("cmd_vel", "move_base"):
            raise ValueError(f"~output must be 'cmd_vel' or 'move_base', not {cfg.output!r}")
        for name in ("fixed_frame", "base_frame", "torso_frame_prefix", "move_base_action"):
            if not isinstance(getattr(cfg, name), str) or not getattr(cfg, name):
                raise ValueError(f"~{name} must be a non-empty string, not {getattr(cfg, name)!r}")
        if isinstance(cfg.user_id, bool) or not isinstance(cfg.user_id, int) or cfg.user_id < 0:
            raise ValueError(f"~user_id must be an integer >= 0, not {cfg.user_id!r}")
        if not isinstance(cfg.enabled, bool):
            raise ValueError(f"~enabled must be true or false, not {cfg.enabled!r}")
        for name in ("rate", "tf_timeout", "max_tf_skew", "max_pose_age", "state_period",
                     "goal_update_distance", "goal_update_period"):
            value = getattr(cfg, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or not value > 0:
                raise ValueError(f"~{name} must be a finite number > 0, not {value!r}")
        if cfg.fixed_frame == cfg.base_frame and law.velocity_feedforward:
            raise ValueError("~velocity_feedforward needs a world-fixed ~fixed_frame: in "
                             f"{cfg.base_frame} the filter's velocity is relative to the robot")
        return cfg

    def describe(self) -> str:
        return (f"torso from {self.input}, output {self.output}, filter in {self.fixed_frame}, "
                f"keeping {self.params.follow_distance} m; "
                + ("enabled" if self.enabled else "call follower/enable to start"))

    def make_output(self) -> FollowerOutput:
        return FollowerOutput(self.output == "move_base",
                              GoalThrottle(self.goal_update_distance, self.goal_update_period))
