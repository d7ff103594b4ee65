"""When to tilt the Kinect down, and back: keeping a fallen person in view.

The Kinect rides ``height`` m up, pitched ``default_deg`` (kinect_aux's convention: degrees
above the horizon, so -6 looks 6 degrees down) with ``vertical_fov_deg`` of view. Its lower
edge then meets a point ``z`` m above the floor at (:func:`nearest_visible`)

    d = (height - z) / tan(-default_deg + vertical_fov_deg / 2)

1.82 m for a lying torso (z = 0.15) at 1.1 m, -6 and 43 degrees: a person followed at 2.5 m
who falls towards the robot lands below the view, and a person found close by lies unseen.

:class:`TiltPolicy` looks down when the tracker loses the person low or going down (the torso
``descent_drop_m`` below its highest point of the last ``descent_within_s``, or under
``low_torso_m``), or close by (nearer than a lying torso would be in view) with the torso
``close_drop_m`` down or within ``front_half_angle_deg`` of the optical axis (close up the
legs and head are already cut off, so a fall leaves the view before the torso has come down
far; a person walking out of the view sideways does neither), at the angle that puts a lying torso at the last seen distance in the
middle of the view (:func:`look_down_angle`), and stays there while the person is seen
low (lying, sitting on the floor). Lost, the person is looked for at the *spot* where the
torso was last seen, kept in a fixed frame: as the robot moves (simple_navigation_goals
goes to look at the spot from elsewhere) the angle follows the spot's distance, and the
Kinect looks back up once the spot has been in view (:func:`spot_in_view`) for ``hold_s``
on end from one place with no one found, or ``hold_max_s`` after the loss. It also looks back up once the
person is seen up for ``up_s`` or lost getting up. No one tracked for ``search_after_s``
(not a flap of the tracker), it tilts to ``search_deg`` for the search: -15 degrees shows a
standing torso at any distance and a lying one from 1.4 m (at -6: from 1.8 m), and it
looks level again once someone is found up; a person who left the view sideways too close
for that to show them lying is first looked for at the angle that would, for
``close_search_s`` (the search's turn in place). The tilt motor is slow and not made for
constant use (Kinect for Windows SDK: at most one change a second, and 20 s of rest after
15 changes), so the policy only moves on those events, when the spot's angle changed by
``follow_step_deg``, and never twice within ``min_interval_s``.
"""
import math
import pathlib
from collections import deque
from dataclasses import dataclass, fields
from typing import Dict, Mapping, Optional, Tuple

from .navigation import wrap_angle
from .params import check_number, config_from_params, reject_unknown
from .synthesis.sensor import FOV_H_DEG, FOV_V_DEG

LYING_TORSO_M = 0.15     # m above the floor: a lying person's torso joint
CONFIG_FILE = pathlib.Path(__file__).resolve().parents[2] / "config" / "kinect_tilt.yaml"
NODE_DEFAULTS = {"fixed_frame": "odom", "tilt_frame": "kinect_base",
                 "sensor_frame": "openni_depth_frame", "rate": 10.0}
"""The node's own parameters (config/kinect_tilt.yaml), beside the policy's."""


def nearest_visible(height: float, tilt_deg: float, vertical_fov_deg: float, z: float) -> float:
    """The distance (m, along the floor) from which a point ``z`` m above the floor is in
    the view of a camera ``height`` m up, tilted ``tilt_deg`` (up positive); inf when the
    lower edge of the view is at or above the horizon."""
    lower_edge = math.radians(-tilt_deg + vertical_fov_deg / 2.0)
    if lower_edge <= 0:
        return math.inf
    return max(0.0, (height - z) / math.tan(lower_edge))


@dataclass(frozen=True)
class Camera:
    """The Kinect's mount in a fixed, floor-level frame (z up from the floor): its position
    (m), the heading of its optical axis (rad) and its height (m)."""

    x: float
    y: float
    yaw: float
    height: float

    def distance_to(self, x: float, y: float) -> float:
        return math.hypot(x - self.x, y - self.y)

    def bearing_to(self, x: float, y: float) -> float:
        """The point's direction from the optical axis (rad, counter-clockwise)."""
        return wrap_angle(math.atan2(y - self.y, x - self.x) - self.yaw)


def spot_in_view(camera: Camera, spot, tilt_deg: float, params: "TiltParams") -> bool:
    """Whether a lying torso at ``spot`` (x, y of the fixed frame) is inside the view of the
    Kinect tilted ``tilt_deg``: within the horizontal and vertical fields of view and
    ``max_range_m``."""
    distance = camera.distance_to(*spot)
    if distance > params.max_range_m:
        return False
    if abs(math.degrees(camera.bearing_to(*spot))) > params.horizontal_fov_deg / 2.0:
        return False
    below = math.degrees(math.atan2(camera.height - LYING_TORSO_M, max(distance, 1e-6)))
    return abs(below + tilt_deg) <= params.vertical_fov_deg / 2.0


def look_down_angle(height: float, distance: float, min_deg: float) -> float:
    """The tilt (up positive) that centres a lying torso ``distance`` m away, not below
    ``min_deg``. (An angle midway to a standing torso, so that a person who did not fall is
    found at once, missed more falls: docs/navigation.md.)"""
    return max(min_deg, -math.degrees(math.atan2(height - LYING_TORSO_M, max(distance, 0.1))))


@dataclass
class TiltParams:
    """config/kinect_tilt.yaml; degrees up positive (kinect_aux), m, s."""

    default_deg: float = -6.0
    min_deg: float = -27.0
    max_deg: float = 27.0
    vertical_fov_deg: float = FOV_V_DEG    # the Kinect's depth camera
    horizontal_fov_deg: float = FOV_H_DEG
    max_range_m: float = 4.5
    descent_drop_m: float = 0.15
    descent_within_s: float = 1.0
    low_torso_m: float = 0.45
    front_half_angle_deg: float = 18.5
    close_drop_m: float = 0.05
    search_deg: float = -15.0
    search_after_s: float = 2.0
    close_search_s: float = 16.0
    hold_s: float = 5.0
    hold_max_s: float = 30.0
    hold_place_m: float = 0.3
    follow_step_deg: float = 3.0
    up_s: float = 2.0
    min_interval_s: float = 1.0
    settle_s: float = 5.0

    def __post_init__(self):
        for name in ("descent_drop_m", "descent_within_s", "low_torso_m", "hold_s", "up_s",
                     "min_interval_s", "settle_s", "vertical_fov_deg", "horizontal_fov_deg",
                     "max_range_m", "hold_max_s", "hold_place_m", "follow_step_deg", "front_half_angle_deg", "close_drop_m",
                     "search_after_s", "close_search_s"):
            check_number(name, getattr(self, name), 0, strict=True)
        if self.hold_max_s < self.hold_s:
            raise ValueError(f"hold_max_s ({self.hold_max_s}) must be at least hold_s ({self.hold_s})")
        for name in ("default_deg", "min_deg", "max_deg", "search_deg"):
            check_number(name, getattr(self, name), -31.0, 31.0)   # the motor's range
        if not self.min_deg <= self.search_deg <= self.max_deg:
            raise ValueError(f"search_deg ({self.search_deg}) must be within min_deg "
                             f"({self.min_deg}) and max_deg ({self.max_deg})")
        if not self.min_deg <= self.default_deg <= self.max_deg:
            raise ValueError(f"default_deg ({self.default_deg}) must be within min_deg "
                             f"({self.min_deg}) and max_deg ({self.max_deg})")

    @classmethod
    def from_file(cls, path=CONFIG_FILE) -> "TiltParams":
        import yaml
        return split_params(yaml.safe_load(pathlib.Path(path).read_text(encoding="utf-8")) or {})[0]


def split_params(params: Mapping) -> Tuple[TiltParams, Dict]:
    """(the policy's parameters, the node's) of a ``~`` dict; unknown or bad ones raise
    ValueError naming them."""
    policy = {f.name for f in fields(TiltParams)}
    reject_unknown(params, policy | set(NODE_DEFAULTS))
    node = dict(NODE_DEFAULTS, **{k: v for k, v in params.items() if k not in policy})
    check_number("rate", node["rate"], 0, strict=True)
    return config_from_params(TiltParams, {k: v for k, v in params.items() if k in policy}), node


class TiltPolicy:
    """The wanted tilt from the followed person's torso, in a fixed, floor-level frame (x, y
    along the floor, z up from it) where the Kinect is at :class:`Camera`.

    ``on_torso`` for each skeleton frame, ``on_lost`` when the tracker loses the person,
    ``wanted(now, camera)`` the tilt to command (None: no change now). :attr:`spot` is where
    the Kinect looks for a person lost low or going down (None when it does not)."""

    def __init__(self, params: TiltParams = TiltParams()):
        self.params = params
        self.reset()

    def reset(self) -> None:
        self._torso = deque()            # (t, x, y, z) of the last descent_within_s
        self._looking_down_since: Optional[float] = None
        self._lost_at: Optional[float] = None
        self._up_since: Optional[float] = None
        self._spot_in_view_since: Optional[float] = None
        self._viewed_from: Optional[Tuple[float, float]] = None
        self._missing_since: Optional[float] = None   # no one tracked since
        self._searching = False
        self._close_search_deg: Optional[float] = None   # lost close by: the search looks down first
        self.spot: Optional[Tuple[float, float]] = None
        self._target = self.params.default_deg
        self._commanded: Optional[float] = None
        self._commanded_at: Optional[float] = None
        self._motor: Optional[float] = None       # the motor's last reported angle
        self.reason = "default"

    @property
    def looking_down(self) -> bool:
        return self._looking_down_since is not None

    def on_torso(self, t: float, torso, camera: Camera) -> None:
        """A skeleton frame's torso (x, y, z) in the fixed frame."""
        p = self.params
        x, y, z = (float(v) for v in torso)
        if self._torso and t < self._torso[-1][0]:
            self._torso.clear()                 # time went back
        self._torso.append((t, x, y, z))
        while self._torso and self._torso[0][0] < t - p.descent_within_s:
            self._torso.popleft()
        self._lost_at = self._spot_in_view_since = self._missing_since = None
        self._close_search_deg = None
        distance = camera.distance_to(x, y)
        if self._searching and z >= p.low_torso_m:
            self._back(f"found up ({z:.2f} m) at {distance:.2f} m")
        elif self.looking_down:
            if z >= p.low_torso_m:
                self._up_since = t if self._up_since is None else self._up_since
                if t - self._up_since >= p.up_s:
                    self._back(f"the person is up ({z:.2f} m)")
            else:
                self._up_since = None
                self.spot = (x, y)
        elif z < p.low_torso_m and distance < nearest_visible(
                camera.height, self._target, p.vertical_fov_deg, 0.0) + 0.5:
            # seen low close by: the rest of the body is probably below the view
            self._down(t, (x, y), camera, f"the person is low ({z:.2f} m) at {distance:.2f} m")

    def on_lost(self, t: float, camera: Camera) -> None:
        p = self.params
        if self._missing_since is None:
            self._missing_since = t
        if not self._torso:
            return
        _, x, y, z = self._torso[-1]
        drop = max(h for *_txy, h in self._torso) - z
        distance = camera.distance_to(x, y)
        if self.looking_down and z >= p.low_torso_m:
            self._back(f"lost getting up ({z:.2f} m): the view's top cut them off")
        elif drop >= p.descent_drop_m or z < p.low_torso_m:
            how = (f"going down ({drop:.2f} m in {p.descent_within_s:.1f} s)"
                   if drop >= p.descent_drop_m else f"low ({z:.2f} m)")
            self._down(t, (x, y), camera, f"lost {how} at {distance:.2f} m")
        elif not self.looking_down and distance < nearest_visible(
                camera.height, self._target, p.vertical_fov_deg, LYING_TORSO_M) and (
                drop >= p.close_drop_m or abs(math.degrees(camera.bearing_to(x, y))) <= p.front_half_angle_deg):
            # close by, coming down or in front: had they fallen, they would lie below the view
            how = f"{drop:.2f} m down" if drop >= p.close_drop_m else "in front"
            self._down(t, (x, y), camera, f"lost close by ({distance:.2f} m), {how}")
        elif not self.looking_down and distance < nearest_visible(
                camera.height, p.search_deg, p.vertical_fov_deg, LYING_TORSO_M):
            # walked out sideways close by: had they fallen there, even the search tilt would
            # not show them lying, so the search looks down first
            self._close_search_deg = look_down_angle(camera.height, distance, p.min_deg)
        if self.looking_down:
            self._lost_at = t
        self._torso.clear()

    def _down(self, t: float, spot, camera: Camera, why: str) -> None:
        self.spot = spot
        self._target = look_down_angle(camera.height, camera.distance_to(*spot), self.params.min_deg)
        self._looking_down_since, self._up_since, self._spot_in_view_since = t, None, None
        self._searching = False
        self.reason = f"looking down: {why}"

    def _back(self, why: str) -> None:
        self._target = self.params.default_deg
        self._looking_down_since = self._up_since = self._lost_at = self._spot_in_view_since = None
        self._searching = False
        self.spot = None
        self.reason = f"back to {self.params.default_deg:.0f} deg: {why}"

    def _look_for_the_lost(self, now: float, camera: Optional[Camera]) -> None:
        """Lost while looking down: follow the spot's distance; give up once it has been in
        view ``hold_s`` on end from one place (the Kinect moved less than ``hold_place_m``;
        or, with no camera pose, ``hold_s`` after the loss), or ``hold_max_s`` after the
        loss."""
        p = self.params
        if now - self._lost_at >= p.hold_max_s:
            return self._back(f"not found in {p.hold_max_s:.0f} s")
        if camera is None:
            if now - self._lost_at >= p.hold_s:
                self._back(f"not seen for {p.hold_s:.0f} s")
            return
        tilt = self._motor if self._motor is not None else self._target
        if spot_in_view(camera, self.spot, tilt, p):
            moved = self._viewed_from is not None and \
                camera.distance_to(*self._viewed_from) >= p.hold_place_m
            if self._spot_in_view_since is None or moved:    # a new viewpoint: count again
                self._spot_in_view_since, self._viewed_from = now, (camera.x, camera.y)
            elif now - self._spot_in_view_since >= p.hold_s:
                return self._back(f"no one at the spot, in view for {p.hold_s:.0f} s")
        else:
            self._spot_in_view_since = None
        angle = look_down_angle(camera.height, camera.distance_to(*self.spot), p.min_deg)
        if abs(angle - self._target) >= p.follow_step_deg:
            self._target = angle
            self.reason = f"looking down: the spot is {camera.distance_to(*self.spot):.2f} m away"

    def on_motor(self, angle: float) -> None:
        """The motor's reported angle (kinect_aux's cur_tilt_angle)."""
        self._motor = float(angle)

    def wanted(self, now: float, camera: Optional[Camera] = None) -> Optional[float]:
        """The tilt to command now, or None (no change, or too soon after the last one);
        ``camera``: the Kinect's mount now (None: unknown). A command the motor has not
        reached ``settle_s`` after it was sent (lost before the driver subscribed, or the
        driver restarted) is sent again."""
        p = self.params
        before = self.reason
        if self.looking_down and self._lost_at is not None:
            self._look_for_the_lost(now, camera)
        missing = None if self._missing_since is None else now - self._missing_since
        if not self.looking_down and missing is not None and missing >= p.search_after_s:
            close = (self._close_search_deg is not None
                     and missing < p.search_after_s + p.close_search_s)
            angle = self._close_search_deg if close else p.search_deg
            if not self._searching or self._target != angle:
                self._searching, self._target = True, angle
                why = (f"searching close by first (lost sideways, too close for {p.search_deg:.0f} deg)"
                       if close else f"searching: no one tracked for {missing:.1f} s")
                self.reason = f"{self.reason}; {why}" if self.reason != before else why  # gave up now
        if self._commanded is not None and abs(self._target - self._commanded) < 0.5:
            unreached = self._motor is not None and abs(self._motor - self._target) > 1.0
            if not (unreached and now - self._commanded_at >= p.settle_s):
                return None
            self.reason = f"sent again: the motor is at {self._motor:.1f} deg"
        if self._commanded_at is not None and 0 <= now - self._commanded_at < p.min_interval_s:
            return None
        self._commanded, self._commanded_at = self._target, now
        return self._target
