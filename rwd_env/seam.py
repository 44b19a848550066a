"""The physics seam's contract: what every physics backend is, and the fields it binds.

Everything above the seam (drum command path, measurements, rewards, observations) talks
to a backend only through ``PhysicsBackend``. ``rwd_env.physics.MujocoBackend`` (MuJoCo C
on CPU threads) and ``rwd_env.physics_warp.WarpBackend`` (MuJoCo Warp) both satisfy it;
``rwd_env.physics.make_backend`` picks one by name. This module imports neither, so both
can import it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import mujoco
import numpy as np

# derived fields the measurements read; refreshed after every call, and (as after
# mj_step) describing the state before the last substep
READ_FIELDS = ("actuator_force", "xpos", "xmat", "site_xpos", "sensordata")
STATE_FIELDS = ("qpos", "qvel", "time")
BACKENDS = ("mujoco", "warp")


@runtime_checkable
class PhysicsBackend(Protocol):
    """N robots stepped at once, arrays in, arrays out; robot ``i`` on ``models[i]``."""

    name: str  # one of BACKENDS
    nsim: int  # robots
    models: list[mujoco.MjModel]
    # (N, ...) arrays by MjData field name: STATE_FIELDS, READ_FIELDS and "ctrl"
    fields: dict[str, np.ndarray]

    def refresh_models(self, ids: np.ndarray | None = None) -> None:
        """The models of robots ``ids`` (all if None) were edited: use them from now."""

    def set_tendon_frictionloss(self, rows: np.ndarray, tendons: np.ndarray,
                                values: np.ndarray) -> None:
        """Frictionloss ``values`` (n, k) N on ``tendons`` (k,) of robots ``rows`` (n,)."""

    def reset(self, ids: np.ndarray, qpos: np.ndarray, ctrl: np.ndarray) -> None:
        """Robots ``ids``: MuJoCo defaults, then ``qpos`` (n, nq), ``ctrl`` (n, nu), forward."""

    def run(self, control: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """One control period of ``control`` (n, nsub, nu) for robots ``ids`` (all if None);
        (N,) bool, True where a robot failed."""

    def data(self, i: int, out: mujoco.MjData | None = None) -> mujoco.MjData:
        """Robot ``i``'s whole ``MjData`` (a copy)."""


def check_models(models: Sequence[mujoco.MjModel]) -> list[mujoco.MjModel]:
    """``models`` as a non-empty list (every backend needs at least one robot)."""
    models = list(models)
    if not models:
        raise ValueError("need at least one model")
    return models
