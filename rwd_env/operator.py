"""Steering from outside: an overhead tracker's view of the torso and an operator that
turns it into walking commands toward a goal.

The robot carries no sensor, so nothing on board knows where it heads. On the real robot
an overhead camera (an AprilTag on the body, motion capture) reports the torso's pose at
a few hertz, late and noisy; ``PoseTracker`` simulates that report from the simulator's
true pose (``Tracker``: rate, latency, noise). ``GoalOperator`` is what a person with a
gamepad would do, written down: turn toward the goal at a yaw rate proportional to the
heading error (a P law on the bearing, saturated at the command range), walk forward at
a speed that falls with the heading error (cos, none while facing away) and near the goal
(linearly inside ``slow_radius``), and stop inside ``stop_radius``. Commands are the env's
(``EnvConfig.commands``): forward m/s along the torso's heading, yaw rate rad/s.

The hardware runner uses the same ``GoalOperator`` on the poses a tracker sends it over
UDP (``python -m rwd_env.deploy run --commands udp:PORT --goal X Y``).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

# where goals lie, for the goal walk (rwd_env.experiments.goal_walk) and the env's goal
# episodes (EnvConfig.command_goal_probability): GOAL_NEAR-GOAL_FAR of the chain's room
# ahead of the start (goal_room), within GOAL_LATERAL m to either side; a robot within
# ARRIVED_M m of its goal has reached it (issue 28's target radius)
GOAL_NEAR, GOAL_FAR = 0.3, 0.8
GOAL_LATERAL = 0.05  # m
ARRIVED_M = 0.03  # m


def goal_room() -> float:
    """m the chain lets the torso walk ahead within GOAL_LATERAL of its start line (the
    nominal floor model's, ``rwd_env.tether.walking_room``)."""
    from rwd_env.envs.config import TAUT_SLACK
    from rwd_env.model import load_model
    from rwd_env.tether import walking_room

    return float(walking_room(load_model("floor"), TAUT_SLACK, lateral=GOAL_LATERAL)["room_m"])


def planar_pose(sim) -> np.ndarray:
    """(N, 3) the torsos' true poses on the floor (x, y m, yaw rad) of a batched
    ``rwd_env.sim`` simulation: what an overhead tracker sees, before its noise."""
    return np.concatenate([sim.torso_pos()[:, :2], sim.torso_rpy()[:, 2:3]], axis=1)


def to_world(xy: np.ndarray, heading) -> np.ndarray:
    """Offsets ``xy`` (..., 2) in a frame whose +x is ``heading`` (rad; scalar or (n,)
    for (n, 2) offsets) rotated into the world's."""
    xy = np.asarray(xy, dtype=float)
    c, s = np.cos(heading), np.sin(heading)
    return np.stack([c * xy[..., 0] - s * xy[..., 1], s * xy[..., 0] + c * xy[..., 1]],
                    axis=-1)


def wrap(angle):
    """Angle(s) in rad wrapped to [-pi, pi)."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class Tracker:
    """An overhead camera's report of the torso pose: ``rate_hz`` reports a second, each
    ``latency_s`` old when it arrives, with Gaussian noise of ``position_noise_m`` on x and
    y and ``yaw_noise_rad`` on the yaw (an AprilTag at ~1 m: a few mm and ~1 deg) [est]."""

    rate_hz: float = 10.0
    latency_s: float = 0.1
    position_noise_m: float = 0.005
    yaw_noise_rad: float = 0.02

    def __post_init__(self) -> None:
        for name in ("rate_hz",):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0, got {v}")
        for name in ("latency_s", "position_noise_m", "yaw_noise_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0, got {v}")


class PoseTracker:
    """``Tracker`` reports of N robots, simulated from their true poses: call ``observe``
    every control step with the time and the true poses (n, 3: x, y, yaw); it returns the
    newest report that has arrived by then per robot (None before the first) and whether
    a new one arrived this step."""

    def __init__(self, tracker: Tracker, n: int, rng: np.random.Generator):
        self.tracker, self.n, self.rng = tracker, int(n), rng
        self._pending: deque = deque()  # (arrival time, poses (n, 3))
        self._next_sample = 0.0
        self.latest: np.ndarray | None = None

    def observe(self, t: float, poses: np.ndarray) -> tuple[np.ndarray | None, bool]:
        tr = self.tracker
        poses = np.asarray(poses, dtype=float)
        if t >= self._next_sample - 1e-9:  # the camera takes a frame now
            noise = self.rng.standard_normal((self.n, 3)) * [tr.position_noise_m,
                                                             tr.position_noise_m,
                                                             tr.yaw_noise_rad]
            seen = poses + noise
            seen[:, 2] = wrap(seen[:, 2])
            self._pending.append((t + tr.latency_s, seen))
            self._next_sample += 1.0 / tr.rate_hz
        new = False
        while self._pending and self._pending[0][0] <= t + 1e-9:
            self.latest = self._pending.popleft()[1]
            new = True
        return self.latest, new


# the least forward command (of forward_max) of a robot kept walking by
# GoalOperator.switch_band: 1 mm/s of the command policies' 4 cm/s, which their clock floor
# walks at its floor
SWITCH_CREEP = 0.025


@dataclass(frozen=True)
class GoalOperator:
    """Walking commands toward ``goal`` (x, y) m from a torso pose (x, y, yaw).

    Yaw rate: ``yaw_gain`` x the bearing error, saturated at +-``yaw_rate_max``. Forward:
    ``forward_max`` x max(0, cos(bearing error)) x min(1, distance / ``slow_radius``);
    zero (and no turn) inside ``stop_radius``: arrived. With ``ramp_to_stop`` the forward
    command falls to zero at ``stop_radius`` instead of at the goal: ``forward_max`` x
    max(0, cos(bearing error)) x clip((distance - ``stop_radius``) / (``slow_radius`` -
    ``stop_radius``), 0, 1), so the robot is not still walking at ``stop_radius`` /
    ``slow_radius`` of its top speed when it is stopped. With ``heading`` (rad, the heading
    to arrive with), the turn inside ``slow_radius`` blends from the bearing error to the
    heading's error as the distance falls (weights d / slow_radius and 1 - d /
    slow_radius): near the goal the bearing to it swings with every millimetre, the
    heading does not."""

    goal: tuple[float, float]
    forward_max: float
    yaw_rate_max: float
    # chosen on 100 validation goals of policies/floor_command (results/goal_walk/
    # operator_sweep/): yaw gain 0.2 -> 1.0 and the stop 1 -> 2 cm took the robots ending
    # within 3 cm from 32 % to 48 %; slowing from 3 or 10 cm, a gain of 2 or a top speed
    # of 2.5-3 cm/s did worse
    yaw_gain: float = 1.0  # rad/s per rad of bearing error
    slow_radius: float = 0.05  # m
    stop_radius: float = 0.02  # m
    heading: float | None = None  # rad: hold it near the goal; None: the bearing only
    ramp_to_stop: bool = False  # the forward command reaches zero at stop_radius
    # off by default, so every earlier walk and the env's goal episodes stand; the
    # deployable stack's 3 cm was chosen on the 200 validation goals of the backing stack
    # among 2.5, 3, 4 and 5 cm (results/goal_walk/stop_behind/val/)
    stop_behind: float = 0.0  # m: a goal this near and behind stops the robot; 0: off
    # off by default as well; the stack's 0.35 rad was chosen on the same goals, with
    # stop_behind 3 cm, among 0.175, 0.35 and 0.525 (results/goal_walk/switch_band/val/)
    switch_band: float = 0.0  # rad: the forward/backward switch's hysteresis; 0: off
    # which side of the switch each pose row is on (True: a turn on the spot), kept
    # between calls while switch_band is on
    _backing: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        g = tuple(float(v) for v in self.goal)
        if len(g) != 2 or not all(math.isfinite(v) for v in g):
            raise ValueError(f"goal must be two finite numbers (x, y) m, got {self.goal!r}")
        object.__setattr__(self, "goal", g)
        for name in ("forward_max", "yaw_rate_max", "yaw_gain", "slow_radius"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0, got {v}")
        if not 0 <= self.stop_radius < self.slow_radius:
            raise ValueError(f"stop_radius must be in [0, slow_radius), got {self.stop_radius}")
        if self.heading is not None and not (isinstance(self.heading, int | float)
                                             and math.isfinite(self.heading)):
            raise ValueError(f"heading must be None or a finite angle in rad, got "
                             f"{self.heading!r}")
        if not (isinstance(self.stop_behind, int | float) and math.isfinite(self.stop_behind)
                and 0 <= self.stop_behind <= 1.0):
            raise ValueError(f"stop_behind must be in [0, 1] m, got {self.stop_behind!r}")
        if not (isinstance(self.switch_band, int | float) and math.isfinite(self.switch_band)
                and 0 <= self.switch_band < math.pi / 2):
            raise ValueError(f"switch_band must be in [0, pi/2) rad, got {self.switch_band!r}")
        if not isinstance(self.ramp_to_stop, bool):
            raise ValueError(f"ramp_to_stop must be True or False, got {self.ramp_to_stop!r}")

    def distance(self, pose) -> np.ndarray:
        """(n,) m from the pose(s) (n, 3) to the goal."""
        p = np.atleast_2d(np.asarray(pose, dtype=float))
        return np.hypot(self.goal[0] - p[:, 0], self.goal[1] - p[:, 1])

    def command(self, pose) -> np.ndarray:
        """(n, 2) commands (forward m/s, yaw rate rad/s) for pose(s) (n, 3) or (3,)."""
        p = np.atleast_2d(np.asarray(pose, dtype=float))
        if p.shape[1] != 3 or not np.all(np.isfinite(p)):
            raise ValueError(f"pose must be finite (x, y, yaw), got {p.tolist()}")
        backing = None
        if self.switch_band:
            if not self._backing or len(self._backing[0]) != len(p):
                self._backing[:] = [np.zeros(len(p), dtype=bool)]
            backing = self._backing[0]
        return goal_commands(np.asarray(self.goal, dtype=float)[None], p, self.forward_max,
                             self.yaw_rate_max, None if self.heading is None else
                             np.asarray([self.heading], dtype=float), self.yaw_gain,
                             self.slow_radius, self.stop_radius, self.ramp_to_stop,
                             self.stop_behind, self.switch_band, backing)

    def reset(self) -> None:
        """Forget which side of the forward/backward switch each robot was on
        (``switch_band``): the next call starts every robot walking forward."""
        self._backing.clear()


def goal_commands(goals: np.ndarray, poses: np.ndarray, forward_max: float,
                  yaw_rate_max: float, headings: np.ndarray | None = None,
                  yaw_gain: float = GoalOperator.yaw_gain,
                  slow_radius: float = GoalOperator.slow_radius,
                  stop_radius: float = GoalOperator.stop_radius,
                  ramp_to_stop: bool = GoalOperator.ramp_to_stop,
                  stop_behind: float = GoalOperator.stop_behind,
                  switch_band: float = GoalOperator.switch_band,
                  backing: np.ndarray | None = None) -> np.ndarray:
    """``GoalOperator``'s law for n robots at once: (n, 2) commands (forward m/s, yaw rate
    rad/s) from poses (n, 3: x, y m, yaw rad) toward ``goals`` (n, 2) m, arriving with
    ``headings`` (n,) rad (None: the bearing only), stopped inside ``stop_radius`` and, with
    the goal more than 90 degrees off, inside ``stop_behind``; ``goals`` and ``headings``
    of one row apply to every pose. With ``switch_band`` (rad), ``backing`` (n,) bool is
    which side of the forward/backward switch each robot was on (True: a turn on the
    spot), updated in place (``GoalOperator.switch_band``). The env's goal episodes
    (``EnvConfig.command_goal_probability``) steer with it, on the true pose or on the
    tracker's reports (``EnvConfig.command_goal_tracker``)."""
    p = np.asarray(poses, dtype=float)
    g = np.asarray(goals, dtype=float)
    d = np.hypot(g[:, 0] - p[:, 0], g[:, 1] - p[:, 1])
    bearing = np.arctan2(g[:, 1] - p[:, 1], g[:, 0] - p[:, 0])
    err = wrap(bearing - p[:, 2])
    near = np.minimum(d / slow_radius, 1.0)
    turn = err if headings is None else \
        near * err + (1.0 - near) * wrap(np.asarray(headings, dtype=float) - p[:, 2])
    yaw = np.clip(yaw_gain * turn, -yaw_rate_max, yaw_rate_max)
    slowing = np.clip((d - stop_radius) / (slow_radius - stop_radius), 0.0, 1.0) \
        if ramp_to_stop else near
    fwd = forward_max * np.maximum(np.cos(err), 0.0) * slowing
    # passed: the goal lies behind, this near (its closest approach is behind it)
    arrived = (d <= stop_radius) | ((d <= stop_behind) & (np.abs(err) > np.pi / 2))
    if switch_band:
        if backing is None or np.shape(backing) != d.shape:
            raise ValueError(f"switch_band needs backing, one bool per pose ({len(d)}), got "
                             f"{None if backing is None else np.shape(backing)}")
        off = np.abs(err)
        backing[:] = np.where(off > np.pi / 2 + switch_band, True,
                              np.where(off < np.pi / 2 - switch_band, False, backing))
        moving = ~arrived & ((fwd != 0.0) | (yaw != 0.0))
        # the law asks for a turn on the spot, the robot walks on: creep forward
        fwd = np.where(moving & ~backing & (fwd == 0.0), SWITCH_CREEP * forward_max, fwd)
        # the law asks forward, the robot keeps backing: a turn on the spot to the goal's side
        keep = moving & backing & (fwd > 0.0)
        fwd = np.where(keep, 0.0, fwd)
        yaw = np.where(keep & (yaw == 0.0), np.copysign(SWITCH_CREEP * yaw_rate_max, err), yaw)
    return np.stack([np.where(arrived, 0.0, fwd), np.where(arrived, 0.0, yaw)], axis=1)
