"""The physics seam: N robots stepped at once, arrays in, arrays out.

Everything above this module (drum command path, measurements, rewards, observations)
talks to a backend only through ``rwd_env.seam.PhysicsBackend`` (a Protocol that both
backends satisfy): set the state of some robots, run one control period of ``nsub``
substeps with a per-substep control sequence (N, nsub, nu), read the fields it bound as
(N, ...) arrays. ``MujocoBackend`` runs MuJoCo C on a
thread pool (``mujoco.batch.Batch``, one persistent ``MjData`` per robot, so each robot's
trajectory is bit-identical to a loop of ``mj_step`` on its own data).
``rwd_env.physics_warp.WarpBackend`` (MuJoCo Warp, the optional extra ``.[gpu]``)
implements the same methods; ``make_backend`` picks one by name.

Each robot may have its own ``MjModel`` (domain randomisation); all share one layout.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import mujoco
import numpy as np
from mujoco import batch as mj_batch

from rwd_env.seam import (  # noqa: F401  (BACKENDS, PhysicsBackend: re-exported)
    BACKENDS,
    READ_FIELDS,
    STATE_FIELDS,
    PhysicsBackend,
    check_models,
)

_BAD_STATE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                       mujoco.mjtWarning.mjWARN_BADQPOS)


def make_backend(name: str, models: Sequence[mujoco.MjModel], nthread: int | None = None,
                 device: str | None = None) -> PhysicsBackend:
    """The physics backend ``name`` ("mujoco": MuJoCo C on ``nthread`` threads; "warp":
    MuJoCo Warp on ``device``, the optional extra ``.[gpu]``) over ``models``."""
    if name == "mujoco":
        return MujocoBackend(models, nthread)
    if name == "warp":
        from rwd_env.physics_warp import WarpBackend
        return WarpBackend(models, device)
    raise ValueError(f"unknown physics backend {name!r}; expected one of {BACKENDS}")


def default_threads(nsim: int) -> int:
    """Threads for ``nsim`` robots: one per core, never more than robots."""
    return max(1, min(nsim, os.cpu_count() or 1))


class MujocoBackend:
    """MuJoCo C on a thread pool; robot ``i`` runs on ``models[i]``.

    ``models`` are read live: writing a field of ``models[i]`` (a randomised mass, the
    efficiency friction) takes effect at robot ``i``'s next call.
    """

    name = "mujoco"

    def __init__(self, models: Sequence[mujoco.MjModel], nthread: int | None = None):
        models = check_models(models)
        self.models = models
        self.nsim = len(models)
        self.nthread = default_threads(self.nsim) if nthread is None else int(nthread)
        if self.nthread < 1:
            raise ValueError(f"nthread must be >= 1, got {nthread!r}")
        # the Batch counts the caller's thread as one of nthread
        self._b = mj_batch.Batch(models[0], self.nsim, nthread=self.nthread, persistent=True)
        self._b.set_models(models)
        self.fields = {f: self._b.bind(f) for f in (*STATE_FIELDS, *READ_FIELDS, "ctrl")}
        self._warn = np.array([int(w) for w in _BAD_STATE_WARNINGS])
        self._stale = False  # fields restored from a pickle until the next call

    def refresh_models(self, ids: np.ndarray | None = None) -> None:
        """Tell the batch that models were edited structurally-equal (after a reset);
        ``ids``, the robots whose models changed, is for backends that copy models."""
        self._b.set_models(self.models)

    def set_tendon_frictionloss(self, rows: np.ndarray, tendons: np.ndarray,
                                values: np.ndarray) -> None:
        """Frictionloss ``values`` (n, k) N on ``tendons`` (k,) of robots ``rows`` (n,),
        from their next call on (models are read live)."""
        for k, i in enumerate(rows):
            self.models[i].tendon_frictionloss[tendons] = values[k]

    def reset(self, ids: np.ndarray, qpos: np.ndarray, ctrl: np.ndarray) -> None:
        """Robots ``ids``: MuJoCo defaults, then ``qpos`` (n, nq), ``ctrl`` (n, nu), forward."""
        ids = np.asarray(ids, dtype=np.int64)
        self._b.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        self.fields["qpos"][ids] = qpos
        self.fields["ctrl"][ids] = ctrl
        self._b.forward(ids)
        if self._stale:
            self.fields.update({f: self._b.bind(f) for f in READ_FIELDS})
            self._stale = False

    def run(self, control: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """One control period for robots ``ids`` (all if None): ``control`` (n, nsub, nu)
        sets ctrl before each substep; the other robots hold their state.

        Returns (N,) bool, True where a robot failed: MuJoCo raised, a bad qpos/qvel/qacc
        warning was counted (MuJoCo resets such a state itself, which would hide it), or
        the state is not finite. A failed robot steps no more until it is reset."""
        nsub = control.shape[1]
        if self._stale:  # after unpickling: back to the live bound fields
            self.fields.update({f: self._b.bind(f) for f in READ_FIELDS})
            self._stale = False
        failed = np.zeros(self.nsim, dtype=bool)
        try:
            self._b.rollout(nsub, control=control, record=(), ids=ids)
        except mj_batch.SimulationError as e:
            failed[e.ids] = True
        warned = self._b.warning[:, self._warn, 1].sum(axis=1) > 0  # (lastinfo, number)
        f = self.fields
        bad = ~np.isfinite(f["qpos"].sum(axis=1) + f["qvel"].sum(axis=1))
        return failed | warned | bad

    def data(self, i: int, out: mujoco.MjData | None = None) -> mujoco.MjData:
        """Robot ``i``'s whole ``MjData`` (a copy), to render it or call any mj_ function."""
        return self._b.get_data(i, out)

    def get_state(self, rows: np.ndarray) -> dict:
        """Copies of robots ``rows``' integration state (MuJoCo's mjSTATE_INTEGRATION rows:
        time, qpos, qvel, act, warm start, ctrl, ...) and of the derived fields last read,
        for ``set_state``."""
        rows = np.asarray(rows, dtype=np.int64)
        return {"state": np.array(self._b.state[rows], copy=True),
                "read": {f: np.array(self.fields[f][rows], copy=True) for f in READ_FIELDS}}

    def set_state(self, rows: np.ndarray, saved: dict) -> None:
        """Robots ``rows`` continue from ``saved`` (``get_state`` of as many robots, of this
        or another backend over models of the same layout) exactly as the saved robots
        would: the state rows, the warning counters cleared (a failed planning rollout
        must not mark the restored robot failed), and the derived fields as they were
        read (they describe the state before the last substep, so recomputing them at the
        restored state would shift them by one substep; the next call reads live ones)."""
        rows = np.asarray(rows, dtype=np.int64)
        width = saved["state"].shape[1]
        if width != self._b.state.shape[1]:
            raise ValueError(f"a saved state restores into a batch of the same scene: its "
                             f"rows have {width} numbers, this batch's "
                             f"{self._b.state.shape[1]}")
        self._b.state[rows] = saved["state"]
        self._b.warning[rows] = 0
        if not self._stale:  # patched copies of the live fields until the next call
            self.fields.update({f: np.array(self.fields[f], copy=True) for f in READ_FIELDS})
            self._stale = True
        for f in READ_FIELDS:
            self.fields[f][rows] = saved["read"][f]

    def __getstate__(self):
        """Models, thread count, each robot's integration state and the derived fields
        last read (the thread pool itself does not pickle)."""
        return {"models": self.models, "nthread": self.nthread,
                "state": np.array(self._b.state, copy=True),
                "read": {f: np.array(self.fields[f], copy=True) for f in READ_FIELDS}}

    def __setstate__(self, st) -> None:
        self.__init__(st["models"], st["nthread"])
        self._b.state[...] = st["state"]
        # the derived fields describe the state before the last substep, as after a step;
        # recomputing them at the restored state would shift them by one substep
        for f, v in st["read"].items():
            self.fields[f] = v
        self._stale = True
