"""Gymnasium environments: a residual on the paper's open-loop wire trajectory."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from rwd_env.envs.config import (  # noqa: F401  (re-exported: this module's old home)
    FLOOR_TERMS,
    MIDAIR_TERMS,
    EnvConfig,
    RewardWeights,
    config_from,
)
from rwd_env.envs.core import WireDriveCore, truncating
from rwd_env.envs.observation import (  # noqa: F401  (re-exported, as above)
    observation_bounds,
    observation_layout,
)
from rwd_env.model import torso_camera
from rwd_env.sim import WireDriveSim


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
        # the chain's end is the end of the walk (floor), and a goal episode's robot that
        # has stood at its goal (EnvConfig.command_goal_settle): truncations, not failures
        truncated = bool(truncating(info)) and not bool(terminated[0])
        return obs[0], float(reward[0]), bool(terminated[0]), truncated, info

    # ---- rendering ------------------------------------------------------------------
    def render(self):
        """rgb_array: an (H, W, 3) uint8 frame; human: the MuJoCo viewer."""
        if self.sim is None:
            return None
        self._render_data = self.core.sim.data(0, self._render_data)
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(self.model, 240, 320)
                self._cam = torso_camera(self.model, 1.0, 120, -20)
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
        if v.ndim > 1:
            out[k] = v[i].copy()
        else:  # .item(): numpy bool, int and float become Python's; objects stay
            out[k] = v[i].item() if v.dtype != object else v[i]
    return out
