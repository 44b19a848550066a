"""Gymnasium environments: a residual on the paper's open-loop wire trajectory."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from rwd_env.envs.core import N_PHYSICS_OBS, WireDriveCore, gait_phase
from rwd_env.params import (
    MOTOR_NO_LOAD_SPEED,
    PhysicsParams,
    RandomizationRanges,
    check_keys,
)
from rwd_env.sim import WireDriveSim


@dataclass(frozen=True)
class RewardWeights:
    """Weight of each unweighted reward term (reward = sum of weight x term)."""

    forward: float = 200.0  # x torso speed along the heading, m/s (0.005 m/s -> +1/step)
    lateral: float = 2.0  # x -|lateral offset from the start heading line|, m
    alive: float = 1.0  # x 1 on every step that does not end in a failure
    fall: float = 50.0  # x -1 on the step that ends in a failure (flip, torso down, wire)
    yaw: float = 0.5  # x -|heading error|, rad
    attitude: float = 1.0  # x -(roll^2 + pitch^2), rad^2: balance in two-leg support
    drag: float = 0.5  # x -(swing feet touching the floor) / 4
    tension: float = 2.0  # x -sum(max(0, T - safe)) / T_max over the 4 wires
    residual: float = 0.05  # x -|a|^2 / dim
    action_rate: float = 0.1  # x -|a - a_prev|^2 / dim
    drum_speed: float = 1.0  # x -sum(max(0, |v_drum| - limit)) / limit, drum rad/s, with
    # limit = EnvConfig.drum_speed_penalty_limit
    tracking: float = 100.0  # midair only: x -foot_error, m

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"reward weight {f.name} must be a finite number, got {v!r}")


FLOOR_TERMS = ("forward", "lateral", "yaw", "attitude", "drag", "tension", "residual",
               "action_rate", "drum_speed", "alive", "fall")
MIDAIR_TERMS = ("tracking", "tension", "residual", "action_rate", "drum_speed")


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an env instance; saved next to every policy."""

    task: str = "floor"  # "floor" or "midair"
    control_dt: float = 0.02  # s; 50 Hz, above the Dynamixel bus's sync read/write time
    residual_scale: float = 0.005  # m of wire per unit action
    gait_modulation: bool = False  # add 2 action dims: walking scale and turn (PMTG)
    modulation_scale: float = 0.5  # walking scale = base (1 + 0.5 a4), turn = 0.5 a5
    walking_scale: float = 1.0  # base walking-scale command
    turn: float = 0.0  # base turn command in [-1, 1]
    privileged: bool = False  # append simulation-only state (documented slice)
    domain_randomization: bool = False  # draw PhysicsParams from `ranges` at reset
    wire_margin: float = 0.015  # m: commands clamped to the planned envelope +- this
    safe_tension_fraction: float = 0.6  # of 200 N; tension above is penalised
    # rad/s at the drum; above it the drum_speed term penalises. Half the XM430's no-load
    # speed: on its linear speed-torque line half the stall torque is left there, the
    # least that still holds the wire's working tension. (The gait's own 1 rad/s time-
    # insertion threshold is a planning margin, not a motor limit.)
    drum_speed_penalty_limit: float = 0.5 * MOTOR_NO_LOAD_SPEED
    obs_noise_drum_pos: float = 5e-5  # m, std (encoder: 0.088 deg x 30 mm = 4.6e-5 m)
    obs_noise_drum_vel: float = 1e-3  # m/s, std
    obs_noise_tension: float = 1.0  # N, std (current-based estimate)
    obs_latency_steps: int = 0  # control steps between measurement and observation
    # the actor's memory: this many past observed motor measurements (12 each) and actions
    # join the observation, so that stretch and tying errors can be inferred over time
    history_steps: int = 0
    # a left/right-equivariant policy: in the second half of each gait cycle the policy
    # sees the observation mirrored (left and right wires swapped, gait phase moved on by
    # half a period, turn negated) and its action is mirrored back, so that one network
    # acts in both halves. The gait is exactly symmetric so (the right wires run the left
    # wires' trajectory half a period later); the robot with its tether is only nearly
    # so (training/probes.py mirror). A privileged slice is not mirrored (the critic's).
    mirror_half_cycle: bool = False
    max_tilt: float = 1.0  # rad; |roll| or |pitch| beyond it terminates (flipped)
    # physics backend (rwd_env.physics): "mujoco" (MuJoCo C on CPU threads) or "warp"
    # (MuJoCo Warp, the optional extra .[gpu]); backend_device is Warp's device ("cuda",
    # "cuda:1", "cpu"; None: Warp's default). Neither changes what a policy sees.
    backend: str = "mujoco"
    backend_device: str | None = None
    rewards: RewardWeights = field(default_factory=RewardWeights)
    physics: PhysicsParams = field(default_factory=PhysicsParams)
    ranges: RandomizationRanges = field(default_factory=RandomizationRanges)

    def __post_init__(self) -> None:
        if self.task not in ("floor", "midair"):
            raise ValueError(f"task must be 'floor' or 'midair', got {self.task!r}")
        for name in ("control_dt", "residual_scale", "walking_scale", "max_tilt",
                     "drum_speed_penalty_limit"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("wire_margin", "obs_noise_drum_pos", "obs_noise_drum_vel",
                     "obs_noise_tension", "modulation_scale"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not 0 < self.safe_tension_fraction <= 1:
            raise ValueError(f"safe_tension_fraction must be in (0, 1], got "
                             f"{self.safe_tension_fraction}")
        if not (isinstance(self.obs_latency_steps, int) and self.obs_latency_steps >= 0):
            raise ValueError(f"obs_latency_steps must be an int >= 0, got "
                             f"{self.obs_latency_steps!r}")
        if not (isinstance(self.history_steps, int) and not isinstance(self.history_steps, bool)
                and 0 <= self.history_steps <= 50):
            raise ValueError(f"history_steps must be an int in [0, 50], got "
                             f"{self.history_steps!r}")
        if not -1 <= self.turn <= 1:
            raise ValueError(f"turn must be in [-1, 1], got {self.turn}")
        if self.modulation_scale >= 1:
            raise ValueError(f"modulation_scale must be < 1, got {self.modulation_scale}")
        from rwd_env.physics import BACKENDS
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        if self.backend_device is not None and not (isinstance(self.backend_device, str)
                                                    and self.backend_device):
            raise ValueError(f"backend_device must be a device name such as 'cuda' or "
                             f"'cpu', or None, got {self.backend_device!r}")

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> EnvConfig:
        """Inverse of ``to_dict``; unknown keys raise ValueError by name."""
        d = check_keys(cls, d)
        if isinstance(d.get("rewards"), dict):
            d["rewards"] = RewardWeights(**check_keys(RewardWeights, d["rewards"]))
        if isinstance(d.get("physics"), dict):
            d["physics"] = PhysicsParams.from_dict(d["physics"])
        if isinstance(d.get("ranges"), dict):
            from rwd_env.params import Interval

            d["ranges"] = RandomizationRanges(**{k: Interval(**v) if isinstance(v, dict)
                                                 else Interval(*v) for k, v in
                                                 d["ranges"].items()})
        return cls(**d)


def observation_layout(config: EnvConfig) -> list[dict]:
    """Names, slices and units of the observation vector (the hardware runner uses it).

    Entries flagged ``deployable: False`` exist only in simulation.
    """
    act_dim = 6 if config.gait_modulation else 4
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
        pieces += [("motor_history", 12 * h, "m, m/s, N", True, (-300.0, 300.0)),
                   ("action_history", act_dim * h, "1", True, (-1.0, 1.0))]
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
            # the episode's randomised physics over nominal (rwd_env.envs.core)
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


def motor_pieces(period: float, drum_pos, drum_vel, tension, tau: float, open_loop,
                 prev_action) -> dict:
    """The deployable observation pieces by layout name, for gait time ``tau`` of a gait
    with ``period`` s and its open-loop command; the env and the hardware runner both
    build them here, from their own measurements."""
    return {"drum_position": drum_pos, "drum_velocity": drum_vel, "wire_tension": tension,
            "gait_phase": gait_phase(period, tau), "open_loop_target": open_loop,
            "previous_action": prev_action}


class ObservationHistory:
    """The ``motor_history`` and ``action_history`` pieces for one robot, built exactly as
    ``WireDriveCore`` builds them, for the hardware runner."""

    def __init__(self, steps: int, act_dim: int):
        self.steps = steps
        self.motor = np.zeros((steps, 12))
        self.actions = np.zeros((steps, act_dim))
        self.count = 0

    def on_new_action(self, previous: np.ndarray) -> None:
        """A new action replaces ``previous``, which joins the action history."""
        self.actions[:-1] = self.actions[1:]
        self.actions[-1] = previous

    def pieces(self, motor: np.ndarray) -> dict:
        """History pieces for the observation of measurement ``motor`` (12,)."""
        self.count += 1
        if self.count == 1:
            self.motor[:] = motor
        past = self.motor.copy()
        self.motor[:-1] = self.motor[1:]
        self.motor[-1] = motor
        return {"motor_history": past.ravel(), "action_history": self.actions.ravel()}


def assemble_observation(layout: list[dict], pieces: dict) -> np.ndarray:
    """float32 observation with each named piece in its layout slice (unclipped)."""
    obs = np.empty(layout[-1]["stop"], np.float32)
    for p in layout:
        obs[p["start"]:p["stop"]] = pieces[p["name"]]
    return obs


class RemoteWireDriveEnv(gym.Env):
    """The remotely wire-driven quadruped with the paper's gait as base controller.

    Action (``Box(-1, 1, (4,))``, or 6 with ``gait_modulation``): a residual on the four
    drive-wire displacements, ``left_1, left_2, right_1, right_2``, each x ``residual_scale``
    m, added to the open-loop command ``wire_length_at(t)`` and clamped to the planned
    envelope +- ``wire_margin`` (``info["clamped"]``). With modulation, a[4] sets the
    walking scale to ``walking_scale (1 + modulation_scale a[4])`` (the gait clock advances
    at that rate) and a[5] the turn to ``turn + modulation_scale a[5]``, clipped to [-1, 1].
    A zero action reproduces the open-loop gait exactly.

    Observation (float32), see ``observation_layout``: drum positions (4, m), drum
    velocities (4, m/s), wire tensions (4, N) with configurable noise and latency; gait
    phase (cos, sin); open-loop target (4, m); previous action. All measurable at the motor
    unit. With ``privileged`` a simulation-only slice follows: torso height, roll/pitch/yaw,
    linear and angular velocity, foot contacts, leg angles, the offset from the start
    heading line and the heading error, and the randomised physics (40 values). With
    ``history_steps`` h the actor also sees the h observed measurements and the h actions
    before the current ones (memory, to infer stretch and tying errors). With
    ``mirror_half_cycle`` the second half of each gait cycle is seen, and acted on,
    mirrored left for right (``mirror_observation``, ``mirror_action``).

    Reward: sum over terms of ``RewardWeights`` x term; the weighted terms are in
    ``info["reward_<name>"]``. Floor terms: forward, lateral, yaw, attitude, drag, tension,
    residual, action_rate, drum_speed, alive, fall. Midair: tracking, tension, residual,
    action_rate, drum_speed. See ``RewardWeights`` for each formula.

    Start: the ``home`` keyframe (legs in the gait pose at t = 0), drums at the plan's
    t = 0 command; with ``domain_randomization`` the physics and tether start angles are
    drawn from ``self.np_random``. Terminated: flipped (|roll| or |pitch| > ``max_tilt``),
    torso on the floor, a wire at its 200 N limit, or a simulation error. The time limit is
    the registration's ``max_episode_steps``.

    Arguments: ``config`` (``EnvConfig``) or its fields as keywords, ``render_mode``.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    def __init__(self, config: EnvConfig | None = None, render_mode: str | None = None,
                 **overrides):
        """Build from ``config`` with keyword overrides of its fields."""
        config = config_from(config, overrides)
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or "
                             f"None, got {render_mode!r}")
        self.config, self.render_mode = config, render_mode
        self.metadata = {**self.metadata, "render_fps": int(round(1 / config.control_dt))}
        self.core = WireDriveCore(config, 1, num_threads=1)
        self.variant = self.core.variant
        self.plan = self.core.plan
        self.wire_low, self.wire_high = self.core.wire_low, self.core.wire_high
        self.act_dim = self.core.act_dim
        self.action_space = spaces.Box(-1.0, 1.0, (self.act_dim,), np.float32)
        self.layout = self.core.layout
        self.obs_dim = self.core.obs_dim
        self.observation_space = spaces.Box(self.core.obs_low, self.core.obs_high,
                                            dtype=np.float32)
        self.terms = self.core.terms
        self._renderer = None
        self._viewer = None
        self._render_data = None
        self.sim: WireDriveSim | None = None

    # ---- MujocoEnv conventions -------------------------------------------------------
    @property
    def model(self) -> mujoco.MjModel:
        """The robot's ``MjModel`` (randomised physics written into it at reset)."""
        return self.core.models[0]

    @property
    def data(self) -> mujoco.MjData:
        """A copy of the robot's ``MjData`` at the current state (synced on each access)."""
        return self.core.sim.data(0)

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self.config.control_dt

    @property
    def frame_skip(self) -> int:
        """Physics substeps per control period."""
        return self.core.sim.n_substeps

    @property
    def params(self):
        """``PhysicsParams`` of the current episode."""
        return self.core.sim.params[0]

    @property
    def heading(self) -> float:
        """Start heading of the episode, rad (the torso's yaw at reset)."""
        return float(self.core.heading[0])

    def _planned_feet(self) -> np.ndarray:
        """(4, 2) m planned feet at the current gait time."""
        return self.core.planned_feet(_ROW0)[0]

    @property
    def tau(self) -> float:
        """Gait-clock time, s at walking scale 1."""
        return float(self.core.tau[0])

    # ---- API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode at ``home`` (randomised physics if configured)."""
        super().reset(seed=seed)
        obs, info = self.core.reset(_ROW0, [self.np_random])
        self.sim = WireDriveSim.view(self.core.sim)
        return obs[0], _row(info)

    def step(self, action):
        """Apply one residual action for ``control_dt`` s."""
        if self.sim is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self.act_dim,):
            raise ValueError(f"action must have shape ({self.act_dim},), got {a.shape}")
        obs, reward, terminated, info = self.core.step(a[None], _ROW0, [self.np_random])
        info = _row(info)
        if info["sim_error"]:  # the state is unusable until reset
            self.sim = None
            info["sim_error"] = ("simulation became unstable (non-finite state or a bad "
                                 "qpos/qvel/qacc warning); reset before stepping again")
        else:
            del info["sim_error"]
        if self.render_mode == "human":
            self.render()
        return obs[0], float(reward[0]), bool(terminated[0]), False, info

    # ---- rendering ------------------------------------------------------------------
    def render(self):
        """rgb_array: an (H, W, 3) uint8 frame; human: the MuJoCo viewer."""
        if self.sim is None:
            return None
        self._render_data = self.core.sim.data(0, self._render_data)
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.model, 240, 320)
                self._cam = mujoco.MjvCamera()
                self._cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
                self._cam.trackbodyid = self.core.sim.torso_id
                self._cam.distance, self._cam.azimuth, self._cam.elevation = 1.0, 120, -20
            self._renderer.update_scene(self._render_data, self._cam)
            return self._renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                import threading

                from mujoco import viewer as mj_viewer

                before = set(threading.enumerate())
                self._viewer = mj_viewer.launch_passive(self.model, self._render_data)
                # the viewer's own thread, joined on close: exiting while it still tears
                # down its GL context crashes the interpreter (measured under Xvfb)
                self._viewer_threads = [t for t in threading.enumerate() if t not in before]
            self._viewer.sync()
        return None

    def close(self):
        """Release the renderer and viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            for t in self._viewer_threads:
                t.join(timeout=10.0)
            self._viewer = None

    def __getstate__(self):
        """Pickle everything but the native render handles."""
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_viewer"] = None
        state["_render_data"] = None
        return state


_ROW0 = np.zeros(1, dtype=np.int64)


def _row(info: dict, i: int = 0) -> dict:
    """Row ``i`` of a batched info dict, with Python scalars where a value is one number."""
    out = {}
    for k, v in info.items():
        x = v[i]
        if isinstance(x, np.ndarray):
            out[k] = x.copy()
        elif isinstance(x, np.bool_):
            out[k] = bool(x)
        elif isinstance(x, np.integer):
            out[k] = int(x)
        elif isinstance(x, np.floating):
            out[k] = float(x)
        else:
            out[k] = x
    return out


def config_from(config: EnvConfig | None, overrides: dict) -> EnvConfig:
    """``config`` (default ``EnvConfig()``) with keyword overrides of its fields; unknown
    keywords raise ValueError by name."""
    config = config or EnvConfig()
    if overrides:
        known = {f.name for f in fields(EnvConfig)}
        bad = sorted(set(overrides) - known)
        if bad:
            raise ValueError(f"unknown env option(s) {bad}; known: {sorted(known)}")
        # through from_dict, so nested dicts (rewards, physics, ranges from a YAML
        # config) become their dataclasses
        config = EnvConfig.from_dict({**config.to_dict(), **overrides})
    return config
