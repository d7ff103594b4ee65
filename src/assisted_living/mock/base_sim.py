"""A simulated differential-drive base: the stand-in for the robot's wheels and odometry.

The thesis's Nomad Scout takes velocity commands (``cmd_vel``) and reports wheel odometry.
``DiffDriveBase`` does the same in software: it clamps the commanded velocities to the
speed limits, slews its actual velocities at most at the acceleration limits, and
integrates the unicycle kinematics exactly (arcs of constant v and w) into a pose in
``odom``. The odometry is perfect (no slip, no noise).
"""
import math
from dataclasses import dataclass, fields

from ..navigation import Pose2D, wrap_angle


@dataclass(frozen=True)
class BaseLimits:
    """Speed and acceleration limits of the simulated base (SI units)."""

    max_linear_speed: float = 0.6      # m/s forward
    max_reverse_speed: float = 0.2     # m/s backward (the base can; the follower never asks)
    max_angular_speed: float = 1.5     # rad/s
    max_linear_accel: float = 1.0      # m/s^2
    max_angular_accel: float = 3.0     # rad/s^2

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value) or value < 0 \
                    or (value == 0 and f.name != "max_reverse_speed"):
                raise ValueError(f"base limit {f.name} must be a finite number > 0, got {value!r}")


def _approach(current: float, target: float, max_step: float) -> float:
    return current + max(-max_step, min(max_step, target - current))


class DiffDriveBase:
    """Unicycle kinematics with speed and acceleration limits.

    ``step(dt, linear, angular)`` applies a command for ``dt`` seconds and returns the new
    pose; ``linear``/``angular`` are the actual velocities (what odometry reports)."""

    def __init__(self, limits: BaseLimits = BaseLimits(), pose: Pose2D = Pose2D(0.0, 0.0, 0.0)):
        self.limits = limits
        self.reset(pose)

    def reset(self, pose: Pose2D = Pose2D(0.0, 0.0, 0.0)) -> None:
        self.pose = pose
        self.linear = 0.0
        self.angular = 0.0

    def clamp(self, linear: float, angular: float):
        """A command within the speed limits (non-finite values become 0)."""
        lim = self.limits
        linear = linear if math.isfinite(linear) else 0.0
        angular = angular if math.isfinite(angular) else 0.0
        return (max(-lim.max_reverse_speed, min(lim.max_linear_speed, linear)),
                max(-lim.max_angular_speed, min(lim.max_angular_speed, angular)))

    def step(self, dt: float, linear: float, angular: float) -> Pose2D:
        if not dt > 0:
            return self.pose
        target_v, target_w = self.clamp(linear, angular)
        v0, w0 = self.linear, self.angular
        v1 = _approach(v0, target_v, self.limits.max_linear_accel * dt)
        w1 = _approach(w0, target_w, self.limits.max_angular_accel * dt)
        # Mean velocities over the step (linear ramp), then the exact arc.
        v, w = 0.5 * (v0 + v1), 0.5 * (w0 + w1)
        x, y, yaw = self.pose.x, self.pose.y, self.pose.yaw
        if abs(w) < 1e-9:
            x += v * dt * math.cos(yaw)
            y += v * dt * math.sin(yaw)
        else:
            new_yaw = yaw + w * dt
            x += v / w * (math.sin(new_yaw) - math.sin(yaw))
            y -= v / w * (math.cos(new_yaw) - math.cos(yaw))
            yaw = new_yaw
        self.pose = Pose2D(x, y, wrap_angle(yaw))
        self.linear, self.angular = v1, w1
        return self.pose
