"""What a policy sees: the observation layout, its one batched builder, and mirroring.

The contract with the robot. ``observation_layout`` names every piece of the observation
vector (slice, unit, bound, whether the motor unit can measure it); ``ObservationBuilder``
turns measurements into observation vectors for N robots at once: the measurement latency
buffer, the actor's memory (past measurements and actions), assembly in layout order,
the left/right mirror of the second half-cycle and the clip to the Box. The env core
calls it with N robots and the hardware runner with N = 1, so the two cannot drift apart.
"""

from __future__ import annotations

import numpy as np

from rwd_env.envs.config import EnvConfig, action_dim
from rwd_env.params import PhysicsParams, RandomizationRanges

N_MOTOR_OBS = 12  # drum position (4), drum velocity (4), wire tension (4)
# the randomised physics as the critic sees it, each value over a scale of its size: the
# nominal value where it is a size (PhysicsParams()), else the top of its randomisation
# range (floor friction, efficiency), or half of it where the nominal is 0 (latency,
# tying errors, which are spread about 0)
_NOMINAL = PhysicsParams()
_RANGES = RandomizationRanges()
PHYSICS_FEATURES = (("wire_stiffness", _NOMINAL.wire_stiffness),
                    ("servo_stiffness", _NOMINAL.servo_stiffness),
                    ("efficiency", 1.0), ("floor_friction", 1.0),
                    ("body_mass", _NOMINAL.body_mass),
                    ("command_latency", _RANGES.command_latency.high / 2),
                    ("rwd_link_mass", _NOMINAL.rwd_link_mass),
                    ("rwd_joint_damping", _NOMINAL.rwd_joint_damping))
TYING_ERROR_SCALE = 0.08  # rad, the scale of the 8 tying errors in the critic's slice
N_PHYSICS_OBS = len(PHYSICS_FEATURES) + len(_NOMINAL.tying_error)


def physics_features(p: PhysicsParams) -> np.ndarray:
    """(N_PHYSICS_OBS,) the randomised parameters of ``p``, each over its scale."""
    return np.array([getattr(p, k) / s for k, s in PHYSICS_FEATURES]
                    + [t / TYING_ERROR_SCALE for t in p.tying_error])


# what a robot-aware actor reads of the believed (identified) robot, each over the same
# scale as the critic's slice: what rwd_env.sysid identifies that the motor side depends on
ROBOT_FEATURES = (("wire_stiffness", _NOMINAL.wire_stiffness), ("efficiency", 1.0),
                  ("command_latency", _RANGES.command_latency.high / 2))
N_ROBOT_OBS = len(ROBOT_FEATURES) + len(_NOMINAL.tying_error)


def robot_features(p: PhysicsParams) -> np.ndarray:
    """(N_ROBOT_OBS,) the believed robot ``p``'s identified parameters, each over its
    scale (the observation piece "robot_params")."""
    return np.array([getattr(p, k) / s for k, s in ROBOT_FEATURES]
                    + [t / TYING_ERROR_SCALE for t in p.tying_error])


def observation_layout(config: EnvConfig) -> list[dict]:
    """Names, slices and units of the observation vector (the hardware runner uses it).

    Entries flagged ``deployable: False`` exist only in simulation; they come last.
    """
    act_dim = action_dim(config)
    pieces = [  # name, size, unit, deployable, (low, high) bound of the Box
        ("drum_position", 4, "m", True, (-1.0, 1.0)),  # drum angle x radius, per wire
        ("drum_velocity", 4, "m/s", True, (-10.0, 10.0)),  # over the last control period
        ("wire_tension", 4, "N", True, (-50.0, 300.0)),  # from motor current (+ noise)
        ("gait_phase", 2, "cos, sin", True, (-1.0, 1.0)),  # of the left side's phase
        ("open_loop_target", 4, "m", True, (-1.0, 1.0)),  # the open-loop command now
        ("previous_action", act_dim, "1", True, (-1.0, 1.0)),  # last action
    ]
    h = config.history_steps
    if h:  # the h observed measurements before the current one, then the actions before
        # the previous one; oldest first, each step as drum pos (4), vel (4), tension (4)
        pieces += [("motor_history", N_MOTOR_OBS * h, "m, m/s, N", True, (-300.0, 300.0)),
                   ("action_history", act_dim * h, "1", True, (-1.0, 1.0))]
    if config.robot_features:  # the believed robot (robot.json): ROBOT_FEATURES, then the
        # 8 tying errors (names.LEG_JOINTS order), each over its scale
        pieces += [("robot_params", N_ROBOT_OBS, "1", True, (-20.0, 20.0))]
    if config.commands:  # the walking command: forward speed m/s, yaw rate rad/s
        pieces += [("command", 2, "m/s, rad/s", True, (-1.0, 1.0))]
    if config.privileged:
        pieces += [
            ("torso_height", 1, "m", False, (-1.0, 2.0)),
            ("torso_rpy", 3, "rad", False, (-np.pi, np.pi)),
            ("torso_linear_velocity", 3, "m/s", False, (-50.0, 50.0)),
            ("torso_angular_velocity", 3, "rad/s", False, (-500.0, 500.0)),
            ("foot_contact", 4, "bool", False, (0.0, 1.0)),
            ("leg_joint_angles", 8, "rad", False, (-2 * np.pi, 2 * np.pi)),
            # the state the lateral and yaw rewards penalise: offset from the start heading
            # line (m) and heading error (rad); without it a critic cannot predict them
            ("start_frame", 2, "m, rad", False, (-10.0, 10.0)),
            # the episode's randomised physics over its scales (PHYSICS_FEATURES)
            ("physics_params", N_PHYSICS_OBS, "1", False, (-20.0, 20.0)),
        ]
    out, i = [], 0
    for name, n, unit, dep, (lo, hi) in pieces:
        out.append({"name": name, "start": i, "stop": i + n, "unit": unit, "deployable": dep,
                    "low": lo, "high": hi})
        i += n
    return out


def observation_bounds(layout: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bound of every observation entry, from the layout."""
    low = np.concatenate([np.full(p["stop"] - p["start"], p["low"]) for p in layout])
    high = np.concatenate([np.full(p["stop"] - p["start"], p["high"]) for p in layout])
    return low.astype(np.float32), high.astype(np.float32)


def gait_phase(period: float, tau) -> np.ndarray:
    """(..., 2) cos and sin of the left side's gait phase at gait time(s) ``tau``."""
    ph = 2 * np.pi * np.asarray(tau, dtype=float) / period
    out = np.empty(ph.shape + (2,))
    np.cos(ph, out=out[..., 0])
    np.sin(ph, out=out[..., 1])
    return out


class ObservationBuilder:
    """Observations of ``n`` robots of ``config`` from their motor measurements.

    Per robot it keeps the measurement latency buffer (``latency_steps``, default the
    config's ``obs_latency_steps``; the hardware runner passes 0, its latency is physical),
    the memory (``history_steps`` past measurements and actions), the previous action and
    whether the last observation was mirrored. ``reset`` starts robots afresh, ``act``
    records the action just taken, ``observe`` builds the next observation. ``config``
    with ``privileged`` appends the simulation-only slice, which the caller supplies.
    """

    def __init__(self, config: EnvConfig, n: int, period: float,
                 latency_steps: int | None = None):
        self.config, self.n, self.period = config, int(n), float(period)
        self.layout = observation_layout(config)
        self.dim = self.layout[-1]["stop"]
        self.low, self.high = observation_bounds(self.layout)
        self.act_dim = action_dim(config)
        self.latency = config.obs_latency_steps if latency_steps is None else int(latency_steps)
        self.history = config.history_steps
        self.mirror = config.mirror_half_cycle
        n, L, h = self.n, self.latency, self.history
        self._lag = np.zeros((n, L + 1, N_MOTOR_OBS))  # the last L + 1 measurements
        self._count = np.zeros(n, dtype=np.int64)  # measurements since reset
        self._motor_hist = np.zeros((n, h, N_MOTOR_OBS))
        self._action_hist = np.zeros((n, h, self.act_dim))
        self.prev_action = np.zeros((n, self.act_dim))
        self.mirrored = np.zeros(n, dtype=bool)  # the last observation was mirrored

    def reset(self, rows: np.ndarray) -> None:
        """Robots ``rows`` start an episode: nothing measured, no action taken."""
        self._count[rows] = 0
        self._action_hist[rows] = 0.0
        self.prev_action[rows] = 0.0

    def act(self, rows: np.ndarray, a: np.ndarray) -> None:
        """Robots ``rows`` took actions ``a`` (n, act_dim) as applied, in the robot's frame
        (``WireCommand.action``, which the env core and the hardware runner pass): the
        next observation shows them, mirrored with the rest of it where it is mirrored,
        and the action before joins the memory."""
        if self.history:
            ah = self._action_hist[rows]
            ah[:, :-1] = ah[:, 1:]
            ah[:, -1] = self.prev_action[rows]
            self._action_hist[rows] = ah
        self.prev_action[rows] = a

    def observe(self, rows: np.ndarray, motor: np.ndarray, tau: np.ndarray,
                open_loop: np.ndarray, privileged: dict | None = None,
                robot: np.ndarray | None = None,
                command: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(obs (n, dim) float32 clipped to the Box, non-finite (n,) bool) of robots
        ``rows`` after measuring ``motor`` (n, 12: drum position, velocity, tension) at gait
        time ``tau`` (n,) s with the open-loop command ``open_loop`` (n, 4) m in force;
        ``privileged``: the simulation-only pieces by layout name (with ``privileged``);
        ``robot`` (n, N_ROBOT_OBS): the believed robots' ``robot_features`` (with
        ``robot_features``); ``command`` (n, 2): the walking commands, forward m/s and yaw
        rate rad/s (with ``commands``)."""
        n = len(rows)
        L = self.latency
        if L:  # the measurement L steps ago, or the first one since reset
            lag = self._lag[rows]
            lag[:, :-1] = lag[:, 1:]
            lag[:, -1] = motor
            self._lag[rows] = lag
        count = self._count[rows] = self._count[rows] + 1
        if L:
            motor = lag[np.arange(n), L + 1 - np.minimum(count, L + 1)]
        pieces = {"drum_position": motor[:, :4], "drum_velocity": motor[:, 4:8],
                  "wire_tension": motor[:, 8:],
                  "gait_phase": gait_phase(self.period, tau),
                  "open_loop_target": open_loop,
                  "previous_action": self.prev_action[rows]}
        if self.history:  # the h observed measurements before this one (the first one,
            # repeated, right after reset), oldest first
            mh = self._motor_hist[rows]
            first = count == 1
            mh[first] = motor[first, None]
            pieces["motor_history"] = mh.reshape(n, -1).copy()
            mh[:, :-1] = mh[:, 1:]
            mh[:, -1] = motor
            self._motor_hist[rows] = mh
            pieces["action_history"] = self._action_hist[rows].reshape(n, -1)
        if self.config.robot_features:
            if robot is None:
                raise ValueError("this observation reads the believed robot's parameters "
                                 "(robot_features): pass robot=")
            pieces["robot_params"] = robot
        if self.config.commands:
            if command is None:
                raise ValueError("this observation shows the walking command (commands): "
                                 "pass command=")
            pieces["command"] = command
        if privileged:
            pieces.update(privileged)
        obs = np.empty((n, self.dim), np.float32)
        for p in self.layout:
            obs[:, p["start"]:p["stop"]] = pieces[p["name"]]
        if self.mirror:
            m = self.mirrored[rows] = in_mirrored_half(self.period, tau)
            if m.any():
                obs[m] = mirror_observation(self.layout, obs[m])
        bad = ~np.isfinite(obs).all(axis=1)
        return np.minimum(np.maximum(obs, self.low), self.high), bad


WIRE_MIRROR = [2, 3, 0, 1]  # left_1, left_2, right_1, right_2 -> right_1, right_2, left_1, ..
# robot_params: the three drive values stay, the tying errors of the left legs (joints 0-3:
# front_left, back_left) and the right legs (4-7) swap
ROBOT_MIRROR = [0, 1, 2] + [len(ROBOT_FEATURES) + j for j in (4, 5, 6, 7, 0, 1, 2, 3)]


def in_mirrored_half(period: float, tau) -> np.ndarray:
    """Whether gait time(s) ``tau`` lie in the second half of the gait cycle, where a
    ``mirror_half_cycle`` policy sees the mirrored observation."""
    return np.asarray(tau, dtype=float) % period >= period / 2


def mirror_action(a: np.ndarray) -> np.ndarray:
    """The left/right mirror of actions (..., 4 or 6): wire residuals swapped side for
    side, the walking scale kept and the turn negated. An involution."""
    a = np.array(a, copy=True)
    a[..., :4] = a[..., WIRE_MIRROR]
    if a.shape[-1] == 6:
        a[..., 5] = -a[..., 5]
    return a


def mirror_observation(layout: list[dict], obs: np.ndarray) -> np.ndarray:
    """The left/right mirror of observations (..., dim) half a gait period on: every
    per-wire quantity swapped side for side, the gait phase moved by pi, actions mirrored
    (``mirror_action``). An involution. The simulation-only (privileged) slice is left
    physical, so that a critic that reads it knows which half it is in."""
    out = np.array(obs, copy=True)
    for p in layout:
        sl = slice(p["start"], p["stop"])
        x = obs[..., sl]
        name = p["name"]
        if name in ("drum_position", "drum_velocity", "wire_tension", "open_loop_target"):
            out[..., sl] = x[..., WIRE_MIRROR]
        elif name == "gait_phase":
            out[..., sl] = -x
        elif name == "previous_action":
            out[..., sl] = mirror_action(x)
        elif name == "motor_history":  # steps of drum pos (4), vel (4), tension (4)
            y = x.reshape(*x.shape[:-1], x.shape[-1] // N_MOTOR_OBS, 3, 4)
            out[..., sl] = y[..., WIRE_MIRROR].reshape(x.shape)
        elif name == "robot_params":  # the tying errors' legs swapped side for side
            out[..., sl] = x[..., ROBOT_MIRROR]
        elif name == "command":  # forward speed stays, the yaw rate turns the other way
            out[..., sl] = x * np.array([1.0, -1.0])
        elif name == "action_history":
            k = _action_dim(layout)
            y = x.reshape(*x.shape[:-1], x.shape[-1] // k, k)
            out[..., sl] = mirror_action(y).reshape(x.shape)
        elif p["deployable"]:
            raise ValueError(f"observation piece {name!r} has no left/right mirror")
        # the simulation-only slice stays as it is: the critic sees the physical state
    return out


def _action_dim(layout: list[dict]) -> int:
    p = next(p for p in layout if p["name"] == "previous_action")
    return p["stop"] - p["start"]

