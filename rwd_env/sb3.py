"""Stable-Baselines3 ``VecEnv`` over the native vector env: a translation, not a second env.

    venv = RwdVecEnv("RemoteWireDrive-v0", num_envs=32, env_kwargs={...})
    venv = VecMonitor(venv, "results/run/monitor_0")  # episode stats, as Monitor
    venv = VecNormalize(venv)                          # works as on any VecEnv

The vector env runs in ``SAME_STEP`` autoreset mode, which is SB3's contract: ``step_wait``
returns the first observation of the new episode for a sub-env that just ended, with the
last one in ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``
set for a time-limit end (and, floor, for the chain's end, ``infos[i]["tether_taut"]``,
only with ``EnvConfig.chain_end_bootstrap``; without it the walk ends there and nothing is
bootstrapped). Other infos are empty dicts unless
``full_info=True`` (building N dicts of every key each step costs more than the env logic
itself); the env's own ``info`` arrays of the last step are in ``last_info``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

import rwd_env  # noqa: F401  (registers the envs)
from rwd_env.envs.vector_env import RemoteWireDriveVectorEnv


class RwdVecEnv(VecEnv):
    """``num_envs`` robots of ``env_id`` in one batched core, as an SB3 ``VecEnv``."""

    def __init__(self, env_id: str, num_envs: int, env_kwargs: dict | None = None,
                 num_threads: int | None = None, full_info: bool = False,
                 stagger_episodes: bool = False):
        if env_id not in gym.registry:
            raise ValueError(f"env id {env_id!r} is not registered")
        spec = gym.spec(env_id)
        kwargs = {**spec.kwargs, **(env_kwargs or {})}
        self.venv = RemoteWireDriveVectorEnv(num_envs=num_envs,
                                             max_episode_steps=spec.max_episode_steps,
                                             num_threads=num_threads,
                                             autoreset_mode=AutoresetMode.SAME_STEP,
                                             stagger_episodes=stagger_episodes, **kwargs)
        self.env_id, self.full_info = env_id, full_info
        super().__init__(num_envs, self.venv.single_observation_space,
                         self.venv.single_action_space)
        self._actions: np.ndarray | None = None
        self.last_info: dict = {}

    def reset(self) -> np.ndarray:
        """Reset every sub-env (with the seeds given to ``seed()``, if any)."""
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        obs, info = self.venv.reset(seed=seeds)
        self._reset_seeds()
        self.last_info = info
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        """Store the actions for ``step_wait``."""
        self._actions = np.asarray(actions)

    def step_wait(self):
        """(obs, rewards, dones, infos) in SB3's layout."""
        if self._actions is None:
            raise RuntimeError("step_async() must come before step_wait()")
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        self._actions = None
        self.last_info = info
        dones = term | trunc
        if self.full_info:
            infos = [{k: v[i] for k, v in info.items() if not k.startswith("_")
                      and k not in ("final_obs", "final_info")} for i in range(self.num_envs)]
        else:
            infos = [{} for _ in range(self.num_envs)]
        final = info.get("final_info", {})
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            # the chain's end (floor) is the end of the walk: no value beyond it is
            # bootstrapped, so the return is what the walk earned before the chain was
            # straight; with chain_end_bootstrap it is a truncation like a time limit, the
            # room an artefact of the tether (a time-limit end is bootstrapped as usual)
            taut = bool(final["tether_taut"][i]) if "tether_taut" in final else False
            infos[i]["tether_taut"] = taut
            infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i] and (
                not taut or self.venv.config.chain_end_bootstrap))
            infos[i]["termination"] = info["final_info"]["termination"][i] \
                if "termination" in info["final_info"] else None
        return obs, rew.astype(np.float32), dones, infos

    def close(self) -> None:
        """Release the vector env."""
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list:
        """The vector env's attribute, once per requested sub-env (they share it)."""
        return [getattr(self.venv, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        """Set an attribute of the vector env (shared by every sub-env)."""
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        """Call a method of the vector env once and hand its result to each sub-env."""
        r = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [r] * len(self._get_indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        """No sub-env is wrapped (episode statistics come from ``VecMonitor``)."""
        return [False] * len(self._get_indices(indices))

    def get_images(self):
        """The vector env does not render."""
        raise NotImplementedError("render a single env from gymnasium.make instead")
