"""Gymnasium environments: a residual on the paper's open-loop wire trajectory."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from rwd_env import kinematics as kin
from rwd_env.gait import PAPER_FINAL_DESIGN, open_loop_command, plan_gait
from rwd_env.model import apply_params, home_qpos, load_model, sample_params
from rwd_env.params import (
    GROUND_DEPTH,
    MOTOR_NO_LOAD_SPEED,
    PhysicsParams,
    RandomizationRanges,
    check_keys,
)
from rwd_env.sim import SimulationError, WireDriveSim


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
    max_tilt: float = 1.0  # rad; |roll| or |pitch| beyond it terminates (flipped)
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
        if not -1 <= self.turn <= 1:
            raise ValueError(f"turn must be in [-1, 1], got {self.turn}")
        if self.modulation_scale >= 1:
            raise ValueError(f"modulation_scale must be < 1, got {self.modulation_scale}")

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
    if config.privileged:
        pieces += [
            ("torso_height", 1, "m", False, (-1.0, 2.0)),
            ("torso_rpy", 3, "rad", False, (-np.pi, np.pi)),
            ("torso_linear_velocity", 3, "m/s", False, (-50.0, 50.0)),
            ("torso_angular_velocity", 3, "rad/s", False, (-500.0, 500.0)),
            ("foot_contact", 4, "bool", False, (0.0, 1.0)),
            ("leg_joint_angles", 8, "rad", False, (-2 * np.pi, 2 * np.pi)),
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
    ph = 2 * math.pi * tau / period
    return {"drum_position": drum_pos, "drum_velocity": drum_vel, "wire_tension": tension,
            "gait_phase": [math.cos(ph), math.sin(ph)], "open_loop_target": open_loop,
            "previous_action": prev_action}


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
    linear and angular velocity, foot contacts, leg angles (22 values).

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
        config = config or EnvConfig()
        if overrides:
            known = {f.name for f in fields(EnvConfig)}
            bad = sorted(set(overrides) - known)
            if bad:
                raise ValueError(f"unknown env option(s) {bad}; known: {sorted(known)}")
            # through from_dict, so nested dicts (rewards, physics, ranges from a YAML
            # config) become their dataclasses
            config = EnvConfig.from_dict({**config.to_dict(), **overrides})
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or "
                             f"None, got {render_mode!r}")
        self.config, self.render_mode = config, render_mode
        self.metadata = {**self.metadata, "render_fps": int(round(1 / config.control_dt))}
        self.variant = "floor" if config.task == "floor" else "midair"
        self.model = load_model(self.variant, config.physics)
        self.plan = plan_gait(PAPER_FINAL_DESIGN, walking_scale=1.0, turn=0.0)
        self.wire_low, self.wire_high = self.plan.wire_envelope(config.wire_margin)
        self.act_dim = 6 if config.gait_modulation else 4
        self.action_space = spaces.Box(-1.0, 1.0, (self.act_dim,), np.float32)
        self.layout = observation_layout(config)
        self.obs_dim = self.layout[-1]["stop"]
        low, high = observation_bounds(self.layout)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._obs_low, self._obs_high = self.observation_space.low, self.observation_space.high
        self.terms = FLOOR_TERMS if config.task == "floor" else MIDAIR_TERMS
        self._renderer = None
        self._viewer = None
        self._feet_cache = (None, None)
        self._wire_cache = (None, None)
        self.sim: WireDriveSim | None = None

    # ---- gait clock -----------------------------------------------------------------
    def _plan_wire(self, tau: float) -> np.ndarray:
        """Plan's wire command (4,) m at gait time ``tau``, cached for the current step."""
        if self._wire_cache[0] != tau:
            self._wire_cache = (tau, self.plan.wire_length_at(tau))
        return self._wire_cache[1]

    def _open_loop(self, tau: float, turn: float) -> np.ndarray:
        """Open-loop command (4,) m at gait-clock time ``tau`` (s at walking scale 1)."""
        if turn == 0.0:
            return self._plan_wire(tau).copy()
        return open_loop_command(self.plan, tau, turn)

    def _modulation(self, action: np.ndarray) -> tuple[float, float]:
        c = self.config
        if not c.gait_modulation:
            return c.walking_scale, c.turn
        s = c.walking_scale * (1.0 + c.modulation_scale * float(action[4]))
        turn = float(np.clip(c.turn + c.modulation_scale * float(action[5]), -1.0, 1.0))
        return s, turn

    # ---- API ------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode at ``home`` (randomised physics if configured)."""
        super().reset(seed=seed)
        c = self.config
        rwd_offset = None
        if c.domain_randomization:
            params, rwd_offset = sample_params(self.np_random, c.physics, c.ranges)
        else:
            params = c.physics
        apply_params(self.model, params)
        self.params = params
        self.sim = WireDriveSim(self.model, params, c.control_dt)
        qpos = home_qpos(self.model)
        if rwd_offset is not None and self.variant == "floor":
            qpos[self.sim.rwd_qadr] += rwd_offset
        self.tau = 0.0
        self.n_steps = 0
        self._feet_cache = (None, None)
        self.turn_now = c.turn
        self.sim.reset(qpos, self._open_loop(0.0, c.turn))
        self.prev_action = np.zeros(self.act_dim)
        self.start_pos = self.sim.torso_pos()
        self.heading = float(self.sim.torso_rpy()[2])  # commanded heading: where it faces
        self._obs_buffer = []
        return self._observation(), self._info_base()

    def step(self, action):
        """Apply one residual action for ``control_dt`` s."""
        if self.sim is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self.act_dim,):
            raise ValueError(f"action must have shape ({self.act_dim},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        action_clipped = bool(np.any(np.abs(a) > 1.0))
        a = np.clip(a, -1.0, 1.0)
        c = self.config
        s, turn = self._modulation(a)
        self.n_steps += 1
        if c.gait_modulation:  # the clock rate changes from step to step
            self.tau += c.control_dt * s
        else:  # exact: no accumulated rounding, so a zero action is the open loop exactly
            self.tau = self.n_steps * c.control_dt * s
        self.turn_now = turn
        ol = self._open_loop(self.tau, turn)
        raw = ol + c.residual_scale * a[:4]
        cmd = np.clip(raw, self.wire_low, self.wire_high)
        clamped = raw != cmd
        pos0 = self.sim.torso_pos()
        sim_error = None
        try:
            self.sim.step(cmd)
        except SimulationError as e:
            sim_error = str(e)
        if sim_error is not None:  # a failure: terminate, never observe a NaN state
            weighted = {k: 0.0 for k in self.terms}
            if "fall" in weighted:
                weighted["fall"] = -self.config.rewards.fall
            info = {"x_position": float("nan"), "y_position": float("nan"),
                    "foot_error": float("nan"), "sim_error": sim_error, "clamped": clamped,
                    "wire_command": cmd, "termination": "simulation_error",
                    **{f"reward_{k}": v for k, v in weighted.items()}}
            self.sim = None  # the state is unusable until reset
            return (np.zeros(self.obs_dim, np.float32), float(sum(weighted.values())), True,
                    False, info)
        terminated, why = self._failure()
        terms = self._reward_terms(a, pos0, terminated)
        w = self.config.rewards
        weighted = {k: getattr(w, k) * v for k, v in terms.items()}
        reward = float(sum(weighted.values()))
        self.prev_action = a
        obs = self._observation()
        info = self._info_base()
        info.update({f"reward_{k}": v for k, v in weighted.items()})
        info.update(clamped=clamped, action_clipped=action_clipped, wire_command=cmd,
                    open_loop_command=ol, walking_scale=s, turn=turn, termination=why)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    # ---- pieces ---------------------------------------------------------------------
    def _planned_feet(self) -> np.ndarray:
        """(4, 2) m planned feet at the current gait time (cached per step)."""
        if self._feet_cache[0] != self.tau:
            q = self.plan.joint_angles_from_wire(self._plan_wire(self.tau))
            self._feet_cache = (self.tau, kin.fk(q))
        return self._feet_cache[1]

    def _foot_error(self) -> float:
        err = self.sim.feet_in_body() - self._planned_feet()
        return float(np.sqrt((err**2).sum(axis=1).mean()))

    def _reward_terms(self, a: np.ndarray, pos0: np.ndarray, failed: bool) -> dict:
        """Unweighted terms; plain floats on 4-element lists (cheaper than numpy here)."""
        c, sim, p = self.config, self.sim, self.params
        safe = c.safe_tension_fraction * p.wire_max_tension
        vlim = c.drum_speed_penalty_limit
        vdrum = (sim.drum_velocity() / p.drum_radius).tolist()
        al, pl = a.tolist(), self.prev_action.tolist()
        terms = {
            "tension": -sum(max(0.0, t - safe) for t in sim.wire_tension().tolist())
            / p.wire_max_tension,
            "residual": -sum(x * x for x in al) / len(al),
            "action_rate": -sum((x - y) ** 2 for x, y in zip(al, pl, strict=True)) / len(al),
            "drum_speed": -sum(max(0.0, abs(v) - vlim) for v in vdrum) / vlim,
        }
        if c.task == "midair":
            terms["tracking"] = -self._foot_error()
            return {k: terms[k] for k in MIDAIR_TERMS}
        x, y, _ = sim.torso_pos().tolist()
        hx, hy = math.cos(self.heading), math.sin(self.heading)
        dx, dy = x - self.start_pos[0], y - self.start_pos[1]
        roll, pitch, yaw = sim.torso_rpy().tolist()
        swing = self._planned_feet()[:, 1] > -GROUND_DEPTH + 0.005
        err = (yaw - self.heading + math.pi) % (2 * math.pi) - math.pi
        terms.update(
            forward=((x - pos0[0]) * hx + (y - pos0[1]) * hy) / c.control_dt,
            lateral=-abs(-dx * hy + dy * hx),
            yaw=-abs(err),
            attitude=-(roll * roll + pitch * pitch),
            drag=-float((swing & sim.foot_contacts()).sum()) / 4.0,
            alive=0.0 if failed else 1.0,
            fall=-1.0 if failed else 0.0,
        )
        return {k: terms[k] for k in FLOOR_TERMS}

    def _failure(self) -> tuple[bool, str | None]:
        sim = self.sim
        if np.any(sim.wire_tension() >= self.params.drum_force_limit - 1e-6):
            return True, "wire_limit"
        if self.config.task == "floor":
            rpy = sim.torso_rpy()
            if abs(rpy[0]) > self.config.max_tilt or abs(rpy[1]) > self.config.max_tilt:
                return True, "flipped"
            if sim.torso_on_floor():
                return True, "torso_on_floor"
        return False, None

    def _measure(self) -> np.ndarray:
        c, sim, rng = self.config, self.sim, self.np_random
        return np.concatenate([
            sim.drum_position() + rng.normal(0, c.obs_noise_drum_pos, 4),
            sim.drum_velocity() + rng.normal(0, c.obs_noise_drum_vel, 4),
            sim.wire_tension() + rng.normal(0, c.obs_noise_tension, 4),
        ])

    def _observation(self) -> np.ndarray:
        c, sim = self.config, self.sim
        self._obs_buffer.append(self._measure())
        if len(self._obs_buffer) > c.obs_latency_steps + 1:
            self._obs_buffer.pop(0)
        motor = self._obs_buffer[0]  # 12: drum pos (4), drum vel (4), tension (4)
        pieces = motor_pieces(self.plan.period, motor[:4], motor[4:8], motor[8:], self.tau,
                              self._open_loop(self.tau, self.turn_now), self.prev_action)
        if c.privileged:
            vel = sim.torso_velocity()
            pieces.update(torso_height=[sim.torso_pos()[2]], torso_rpy=sim.torso_rpy(),
                          torso_linear_velocity=vel[:3], torso_angular_velocity=vel[3:],
                          foot_contact=sim.foot_contacts().astype(float),
                          leg_joint_angles=sim.leg_angles())
        obs = assemble_observation(self.layout, pieces)
        if not np.all(np.isfinite(obs)):
            raise SimulationError("non-finite observation")
        return np.clip(obs, self._obs_low, self._obs_high)

    def _info_base(self) -> dict:
        sim = self.sim
        pos = sim.torso_pos()
        return {"x_position": float(pos[0]), "y_position": float(pos[1]),
                "foot_error": self._foot_error(), "wire_tension": sim.wire_tension(),
                "gait_time": self.tau}

    # ---- rendering ------------------------------------------------------------------
    def render(self):
        """rgb_array: an (H, W, 3) uint8 frame; human: the MuJoCo viewer."""
        if self.sim is None:
            return None
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.model, 240, 320)
                self._cam = mujoco.MjvCamera()
                self._cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
                self._cam.trackbodyid = self.sim.torso_id
                self._cam.distance, self._cam.azimuth, self._cam.elevation = 1.0, 120, -20
            self._renderer.update_scene(self.sim.data, self._cam)
            return self._renderer.render()
        if self.render_mode == "human":
            if self._viewer is None:
                from mujoco import viewer as mj_viewer

                self._viewer = mj_viewer.launch_passive(self.model, self.sim.data)
            self._viewer.sync()
        return None

    def close(self):
        """Release the renderer and viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __getstate__(self):
        """Pickle everything but the native render handles (MjModel/MjData pickle)."""
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_viewer"] = None
        return state
