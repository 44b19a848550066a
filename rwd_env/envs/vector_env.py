"""Native Gymnasium vector env: N robots in one ``WireDriveCore``, one physics call a step.

    envs = gymnasium.make_vec("rwd_env:RemoteWireDrive-v0", num_envs=32,
                              vectorization_mode="vector_entry_point", domain_randomization=True)

Sub-env ``i`` of a vector env reset with seed ``s`` behaves exactly like
``gymnasium.make(id)`` reset with seed ``s + i``: the same physics draw, observation noise,
rewards and terminations step for step, since both run the same core code with a
generator seeded the same way. Autoreset follows Gymnasium's ``NEXT_STEP`` mode by
default (the step after an episode ends resets that sub-env and returns its first
observation with reward 0); ``autoreset_mode=AutoresetMode.SAME_STEP`` resets in the same
step and puts the last observation and info under ``info["final_obs"]`` and
``info["final_info"]`` (what SB3's ``VecEnv`` needs).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from rwd_env.envs.config import EnvConfig, config_from
from rwd_env.envs.core import WireDriveCore, truncating


class RemoteWireDriveVectorEnv(VectorEnv):
    """``num_envs`` robots of one ``EnvConfig`` (each with its own randomised physics).

    Arguments: ``num_envs``; ``max_episode_steps`` (truncation, as the single env's
    ``TimeLimit``); ``stagger_episodes``: after each ``reset()`` sub-env i's first episode
    is truncated ``i / num_envs`` of the way short of ``max_episode_steps``, so that from
    then on the sub-envs are spread over the gait cycle and the episode instead of all
    being at the same instant of both (for training: a rollout shorter than the 4.4 s gait
    period otherwise shows the learner one slice of the cycle per update);
    ``num_threads`` for the physics (default: one per core);
    ``autoreset_mode``; ``config`` or its fields as keywords, as for the single env.
    Spaces, reset options and info keys are the single env's; info values are arrays
    with Gymnasium's ``_<key>`` masks.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, config: EnvConfig | None = None,
                 max_episode_steps: int | None = None, num_threads: int | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 render_mode: str | None = None, stagger_episodes: bool = False,
                 **overrides):
        if render_mode is not None:
            raise ValueError(f"the vector env does not render (render_mode={render_mode!r}); "
                             f"render a single env from gymnasium.make")
        mode = AutoresetMode(autoreset_mode)
        if mode == AutoresetMode.DISABLED:
            raise ValueError("autoreset_mode DISABLED is not supported; use NEXT_STEP or "
                             "SAME_STEP")
        if max_episode_steps is not None and not (isinstance(max_episode_steps, int)
                                                  and max_episode_steps > 0):
            raise ValueError(f"max_episode_steps must be an int > 0 or None, got "
                             f"{max_episode_steps!r}")
        if stagger_episodes and max_episode_steps is None:
            raise ValueError("stagger_episodes needs max_episode_steps (it shortens the "
                             "first episodes)")
        self.config = config_from(config, overrides)
        self.core = WireDriveCore(self.config, num_envs, num_threads)
        self.num_envs = self.core.n
        self.max_episode_steps = max_episode_steps
        self.stagger_episodes = bool(stagger_episodes)
        self._limit = np.full(num_envs, max_episode_steps or 0, dtype=np.int64)
        self.autoreset_mode = mode
        self.metadata = {**self.metadata, "autoreset_mode": mode,
                         "render_fps": int(round(1 / self.config.control_dt))}
        self.render_mode = None
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.core.act_dim,), np.float32)
        self.single_observation_space = spaces.Box(self.core.obs_low, self.core.obs_high,
                                                   dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.rngs = [seeding.np_random(None)[0] for _ in range(self.num_envs)]
        self._all = np.arange(self.num_envs)
        self._needs_reset = np.ones(self.num_envs, dtype=bool)
        self._obs = np.zeros((self.num_envs, self.core.obs_dim), np.float32)

    @property
    def num_threads(self) -> int:
        """Physics threads."""
        return self.core.sim.backend.nthread

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        """Reset every sub-env; ``seed`` s seeds sub-env i with s + i (a list: one each)."""
        if seed is not None:
            seeds = list(seed) if isinstance(seed, list | tuple) else \
                [int(seed) + i for i in range(self.num_envs)]
            if len(seeds) != self.num_envs:
                raise ValueError(f"need {self.num_envs} seeds, got {len(seeds)}")
            self.rngs = [seeding.np_random(s)[0] for s in seeds]
        obs, info = self.core.reset(self._all, self.rngs)
        if self.max_episode_steps is not None:
            self._limit[:] = self.max_episode_steps
            if self.stagger_episodes:
                self._limit -= (np.arange(self.num_envs) * self.max_episode_steps
                                // self.num_envs)
        self._needs_reset[:] = False
        self._obs = obs
        return obs.copy(), _with_masks(info, self.num_envs, self._all)

    def step(self, actions):
        """Step every sub-env; see the module docstring for the autoreset modes."""
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (self.num_envs, self.core.act_dim):
            raise ValueError(f"actions must have shape ({self.num_envs}, {self.core.act_dim}),"
                             f" got {a.shape}")
        n = self.num_envs
        obs = np.empty((n, self.core.obs_dim), np.float32)
        reward = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        info: dict = {}
        reset_rows = np.flatnonzero(self._needs_reset)  # NEXT_STEP: ended last step
        step_rows = np.flatnonzero(~self._needs_reset)
        if len(step_rows):
            o, r, term, inf = self.core.step(a[step_rows], step_rows,
                                             [self.rngs[i] for i in step_rows])
            obs[step_rows], reward[step_rows], terminated[step_rows] = o, r, term
            if self.max_episode_steps is not None:
                truncated[step_rows] = self.core.n_steps[step_rows] >= self._limit[step_rows]
            # the chain's end (floor), a goal episode's robot stood at its goal
            truncated[step_rows] |= truncating(inf) & ~term
            info = _with_masks(inf, n, step_rows)
        done = terminated | truncated
        if self.autoreset_mode == AutoresetMode.SAME_STEP and done.any():
            rows = np.flatnonzero(done)
            final_info = {k: v.copy() for k, v in info.items()}
            info["final_obs"] = np.full(n, None, dtype=object)
            for i in rows:
                info["final_obs"][i] = obs[i].copy()
            info["_final_obs"] = done.copy()
            info["final_info"] = final_info
            info["_final_info"] = done.copy()
            o, inf = self.core.reset(rows, [self.rngs[i] for i in rows])
            self._limit[rows] = self.max_episode_steps or 0
            obs[rows] = o
            _merge(info, _with_masks(inf, n, rows), rows)
            self._needs_reset[:] = False
        else:
            if len(reset_rows):
                o, inf = self.core.reset(reset_rows, [self.rngs[i] for i in reset_rows])
                self._limit[reset_rows] = self.max_episode_steps or 0
                obs[reset_rows] = o
                _merge(info, _with_masks(inf, n, reset_rows), reset_rows)
            self._needs_reset = done
        self._obs = obs
        return obs.copy(), reward, terminated, truncated, info

    def close_extras(self, **kwargs) -> None:
        """Nothing native to release beyond the physics backend, freed with the env."""


def _with_masks(info: dict, n: int, rows: np.ndarray) -> dict:
    """A batched info of ``rows`` spread to all ``n`` sub-envs, with ``_key`` masks."""
    out = {}
    if len(rows) == n:  # every sub-env: the arrays are already in order
        every = np.ones(n, dtype=bool)
        for k, v in info.items():
            out[k] = v
            out[f"_{k}"] = every.copy()  # a mask of its own per key, as gymnasium's
        return out
    mask = np.zeros(n, dtype=bool)
    mask[rows] = True
    for k, v in info.items():
        v = np.asarray(v)
        full = np.zeros((n, *v.shape[1:]), dtype=v.dtype) if v.dtype != object else \
            np.full((n, *v.shape[1:]), None, dtype=object)
        full[rows] = v
        out[k] = full
        out[f"_{k}"] = mask.copy()
    return out


def _merge(info: dict, other: dict, rows: np.ndarray) -> None:
    """Write ``other``'s rows into ``info`` (new keys are added whole)."""
    for k, v in other.items():
        if k.startswith("_"):
            continue
        if k in info and info[k].shape[1:] == v.shape[1:] and info[k].dtype == v.dtype:
            info[k][rows] = v[rows]
            info[f"_{k}"][rows] = True
        elif k in info:  # same key, other shape/dtype: keep the step's and the reset's apart
            merged = np.array(info[k], dtype=object) if info[k].ndim == 1 else info[k]
            merged[rows] = v[rows]
            info[k] = merged
            info[f"_{k}"][rows] = True
        else:
            info[k] = v
            info[f"_{k}"] = other[f"_{k}"]
