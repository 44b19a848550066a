"""The physics seam on MuJoCo Warp: N robots as N worlds of one ``mujoco_warp`` model.

``WarpBackend`` implements ``rwd_env.physics.MujocoBackend``'s interface (``reset``,
``run``, ``fields``, ``data``, ``refresh_models``, ``set_tendon_frictionloss``, pickling),
so everything above the seam (drum command path, efficiency, rewards, observations,
randomisation) is the same code for both backends. Select it with the env keyword
``backend="warp"`` (``gymnasium.make`` and ``gymnasium.make_vec``) or ``env: backend: warp``
in a training config. Needs the optional extra: ``pip install -e ".[gpu]"``.

How the robots' own models become one batched model: the fields that
``rwd_env.model.apply_params`` writes (``PARAM_FIELDS``: masses, wire gains and offsets,
damping, friction, ranges) are uploaded with a leading world dimension (``put_model``'s
``batch_sizes``), row ``i`` from ``models[i]``; every other field must be equal across the
models (checked). The per-step efficiency friction goes straight into the batched
``tendon_frictionloss``. As with the C backend, editing a model takes effect at the next
``refresh_models``/reset (the C backend reads models live; here they are copied).

Differences from the C backend, on purpose or unavoidable:

* precision: Warp computes in float32 (MuJoCo C in float64); state and controls are
  rounded to float32 on the way in, measurements come back as float64 arrays;
* contacts and constraints live in fixed-size buffers (``nconmax`` contacts and ``njmax``
  constraint rows per world, sized from the model with a margin); a world that overflows
  them is reported failed instead of silently dropping contacts;
* MuJoCo C resets a world whose acceleration blows up (a warning counter the C backend
  reads); Warp does not, so a blow-up shows as a non-finite state, also reported failed;
* robots that are not stepped (``ids``, failed robots) hold their state as in the C
  backend: Warp steps every world, so their integration state and last measurements are
  put back afterwards.

On a CUDA device the ``nsub`` substeps of one control period run as one captured CUDA
graph; on Warp's CPU device they are plain kernel launches (slow, for testing).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import mujoco
import numpy as np

from rwd_env.model import PARAM_FIELDS
from rwd_env.seam import READ_FIELDS, STATE_FIELDS, check_models

# the integration state a held robot gets back (with ctrl): MuJoCo's mjSTATE_INTEGRATION
# for this model (no activations, mocap bodies or plugins are used, but act is kept)
_HOLD_FIELDS = ("qpos", "qvel", "act", "qacc_warmstart", "time")
CONTACT_MARGIN = 2  # contact and constraint buffers: this many times the bound
MIN_CONTACTS = 16  # per world, at least
MIN_CONSTRAINTS = 64  # rows per world, at least


def _import_warp():
    try:
        import mujoco_warp as mjw
        import warp as wp
    except ImportError as e:  # the optional extra is missing
        raise ImportError(
            "backend='warp' needs MuJoCo Warp: pip install -e \".[gpu]\" (mujoco-warp and "
            f"warp-lang); import failed with: {e}") from e
    return wp, mjw


def warp_available() -> bool:
    """True if ``mujoco_warp`` and ``warp`` import."""
    try:
        _import_warp()
    except ImportError:
        return False
    return True


# most contacts MuJoCo makes between a primitive and the floor plane
_CONTACTS_ON_PLANE = {int(mujoco.mjtGeom.mjGEOM_BOX): 4, int(mujoco.mjtGeom.mjGEOM_CYLINDER): 4,
                      int(mujoco.mjtGeom.mjGEOM_CAPSULE): 2}


def peak_contacts(model: mujoco.MjModel) -> tuple[int, int]:
    """(contacts, constraint rows) one robot of ``model`` can have at most: every geom
    pair the collision filter admits, with as many contacts as MuJoCo makes for it on a
    plane (box 4, capsule 2, others 1), each 4 rows (condim 3, pyramidal), plus every
    equality, friction and limit row."""
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    rows = int(d.nefc - 4 * d.ncon) + model.njnt + model.ntendon  # all limits active
    contacts = 0
    for a in range(model.ngeom):
        for b in range(a + 1, model.ngeom):
            if model.geom_bodyid[a] == model.geom_bodyid[b]:
                continue
            if not ((model.geom_contype[a] & model.geom_conaffinity[b])
                    or (model.geom_contype[b] & model.geom_conaffinity[a])):
                continue
            contacts += max(_CONTACTS_ON_PLANE.get(int(model.geom_type[g]), 1) for g in (a, b))
    return contacts, rows + 4 * contacts


class WarpBackend:
    """MuJoCo Warp on ``device`` ("cpu", "cuda", "cuda:0"; None: Warp's default);
    robot ``i`` runs on ``models[i]``'s parameters.

    ``nconmax`` / ``njmax``: contact and constraint-row buffers per world (None: sized
    from the model, see ``peak_contacts``). ``graph``: capture each control period as a
    CUDA graph (None: on CUDA devices only).
    """

    name = "warp"

    def __init__(self, models: Sequence[mujoco.MjModel], device: str | None = None,
                 nconmax: int | None = None, njmax: int | None = None,
                 graph: bool | None = None, quiet: bool = True):
        wp, mjw = _import_warp()
        self._wp, self._mjw = wp, mjw
        models = check_models(models)
        self.models = models
        self.nsim = n = len(models)
        self.nthread = 1  # the C backend's attribute; the device does the parallel work
        if quiet:  # no line per kernel module loaded (hundreds on the first call)
            wp.config.quiet = True
            if hasattr(wp, "LOG_WARNING"):
                wp.config.log_level = wp.LOG_WARNING
        wp.init()
        self.device = wp.get_device(device)
        m0 = models[0]
        for i, m in enumerate(models[1:], 1):
            if (m.nq, m.nv, m.nu, m.nbody, m.ngeom, m.ntendon, m.nsensordata) != (
                    m0.nq, m0.nv, m0.nu, m0.nbody, m0.ngeom, m0.ntendon, m0.nsensordata):
                raise ValueError(f"model {i} has another layout than model 0; a Warp batch "
                                 f"needs one layout")
        spec = {f.name: f.type for f in dataclasses.fields(mjw.Model)}
        self._batched = tuple(f for f in PARAM_FIELDS
                              if getattr(spec.get(f), "shape", ("",))[0] == "*")
        self._shared = tuple(f for f in PARAM_FIELDS if f not in self._batched)
        if nconmax is None or njmax is None:
            c, r = peak_contacts(m0)
            nconmax = nconmax or max(MIN_CONTACTS, CONTACT_MARGIN * c)
            njmax = njmax or max(MIN_CONSTRAINTS, CONTACT_MARGIN * r)
        self.nconmax, self.njmax = int(nconmax), int(njmax)
        self.graph = self.device.is_cuda if graph is None else bool(graph)
        if self.graph and not self.device.is_cuda:
            raise ValueError("graph capture needs a CUDA device")
        with wp.ScopedDevice(self.device):
            self.m = mjw.put_model(m0, batch_sizes={f: n for f in self._batched})
            self.d = mjw.make_data(m0, nworld=n, nconmax=self.nconmax, njmax=self.njmax)
            self._ctrl_seq: list = []
            self._mask = wp.zeros(n, dtype=bool)
        self._host = {f: np.stack([np.asarray(getattr(m, f)) for m in models])
                      for f in self._batched}
        self._held = np.zeros(n, dtype=bool)  # failed: steps no more until reset
        self._graphs: dict[int, object] = {}
        self.fields: dict[str, np.ndarray] = {}
        self.refresh_models()
        self._pull()

    # ---- models ------------------------------------------------------------------------
    def refresh_models(self, ids: np.ndarray | None = None) -> None:
        """Copy the parameter fields of ``models[ids]`` (all if None) to the device."""
        rows = range(self.nsim) if ids is None else np.asarray(ids, dtype=np.int64)
        m0 = self.models[0]
        for i in rows:
            m = self.models[i]
            for f in self._shared:
                if not np.array_equal(getattr(m, f), getattr(m0, f)):
                    raise ValueError(f"model {i} differs from model 0 in {f}, which MuJoCo "
                                     f"Warp shares across worlds")
            for f in self._batched:
                self._host[f][i] = getattr(m, f)
        for f in self._batched:
            self._upload(f)

    def _upload(self, f: str) -> None:
        """Host rows of ``f`` to the device, zero-padded where Warp's vector is longer
        (``eq_data``: 11 values in MuJoCo, a 12-vector in Warp)."""
        arr = getattr(self.m, f)
        shape = arr.shape + tuple(getattr(arr.dtype, "_shape_", ()))
        src = self._host[f]
        if src.shape != shape:
            if src.ndim != len(shape) or src.shape[:-1] != shape[:-1] or src.shape[-1] > shape[-1]:
                raise ValueError(f"{f}: host rows {src.shape} do not fit Warp's {shape}")
            pad = np.zeros(shape)
            pad[..., :src.shape[-1]] = src
            src = pad
        arr.assign(np.ascontiguousarray(src, dtype=np.float32))

    def set_tendon_frictionloss(self, rows: np.ndarray, tendons: np.ndarray,
                                values: np.ndarray) -> None:
        """Frictionloss ``values`` (n, k) N on ``tendons`` (k,) of robots ``rows`` (n,), on
        the device only (``models[i]`` keeps its own value; ``refresh_models`` overwrites
        the device rows with it, as a reset does before the sim sets it again)."""
        h = self._host["tendon_frictionloss"]
        h[np.asarray(rows)[:, None], np.asarray(tendons)[None, :]] = values
        self._upload("tendon_frictionloss")  # the host models are not written: per robot,
        # that is a Python loop over thousands of worlds every control period

    # ---- state -------------------------------------------------------------------------
    def reset(self, ids: np.ndarray, qpos: np.ndarray, ctrl: np.ndarray) -> None:
        """Robots ``ids``: MuJoCo defaults, then ``qpos`` (n, nq), ``ctrl`` (n, nu), forward.
        The other robots keep their state and their last measurements."""
        wp, mjw = self._wp, self._mjw
        ids = np.asarray(ids, dtype=np.int64)
        mask = np.zeros(self.nsim, dtype=bool)
        mask[ids] = True
        keep = {f: self.fields[f].copy() for f in READ_FIELDS} if self.fields else None
        with wp.ScopedDevice(self.device):
            self._mask.assign(mask)
            mjw.reset_data(self.m, self.d, reset=self._mask)
            q = self.d.qpos.numpy()
            q[ids] = qpos
            self.d.qpos.assign(q)
            c = self.d.ctrl.numpy()
            c[ids] = ctrl
            self.d.ctrl.assign(c)
            mjw.forward(self.m, self.d)
        self._held[ids] = False
        self._pull()
        if keep is not None:  # forward ran in every world: put the others' fields back
            for f, v in keep.items():
                self.fields[f][~mask] = v[~mask]

    def run(self, control: np.ndarray, ids: np.ndarray | None = None) -> np.ndarray:
        """One control period for robots ``ids`` (all if None): ``control`` (n, nsub, nu)
        sets ctrl before each substep; the other robots and failed ones hold their state.

        Returns (N,) bool, True where a robot failed: a non-finite state, or its contacts
        or constraints overflowed their buffers. A failed robot steps no more until reset.
        """
        wp = self._wp
        control = np.asarray(control, dtype=np.float32)
        nsub = control.shape[1]
        rows = np.arange(self.nsim) if ids is None else np.asarray(ids, dtype=np.int64)
        if control.shape != (len(rows), nsub, self.models[0].nu):
            raise ValueError(f"control must be ({len(rows)}, nsub, {self.models[0].nu}), "
                             f"got {control.shape}")
        hold = self._held.copy()
        if ids is not None:
            hold[np.setdiff1d(np.arange(self.nsim), rows)] = True
        if ids is None:
            full = control
        else:  # robots not stepped get their current ctrl (their state is put back)
            full = np.repeat(self.fields["ctrl"].astype(np.float32)[:, None], nsub, axis=1)
            full[rows] = control
        saved = None
        if hold.any():
            saved = {f: getattr(self.d, f).numpy()[hold] for f in _HOLD_FIELDS}
            saved["ctrl"] = self.fields["ctrl"][hold]
            saved_read = {f: self.fields[f][hold].copy() for f in READ_FIELDS}
        with wp.ScopedDevice(self.device):
            seq = self._sequence(nsub)
            for j in range(nsub):
                seq[j].assign(full[:, j])
            if self.graph:
                g = self._graphs.get(nsub)
                if g is None:
                    with wp.ScopedCapture() as cap:
                        self._substeps(seq)
                    g = self._graphs[nsub] = cap.graph
                wp.capture_launch(g)
            else:
                self._substeps(seq)
            if saved is not None:
                for f, v in saved.items():
                    a = getattr(self.d, f)
                    h = a.numpy()
                    h[hold] = v
                    a.assign(h)
        self._pull()
        if saved is not None:
            for f, v in saved_read.items():
                self.fields[f][hold] = v
        overflow = self.d.overflow.numpy() != 0
        f = self.fields
        bad = ~np.isfinite(f["qpos"].sum(axis=1) + f["qvel"].sum(axis=1))
        self._held |= (overflow | bad) & ~hold
        return self._held.copy()

    def _sequence(self, nsub: int) -> list:
        if len(self._ctrl_seq) != nsub:
            self._ctrl_seq = [self._wp.zeros_like(self.d.ctrl) for _ in range(nsub)]
            self._graphs.clear()
        return self._ctrl_seq

    def _substeps(self, seq) -> None:
        for c in seq:
            self._wp.copy(self.d.ctrl, c)
            self._mjw.step(self.m, self.d)

    def _pull(self) -> None:
        """Host copies (float64, the C backend's shapes) of the fields the sim reads."""
        d, n = self.d, self.nsim
        out = {}
        for f in (*STATE_FIELDS, *READ_FIELDS, "ctrl"):
            v = getattr(d, f).numpy().astype(np.float64)
            if f == "xmat":
                v = v.reshape(n, -1, 9)
            out[f] = v
        self.fields = out

    def data(self, i: int, out: mujoco.MjData | None = None) -> mujoco.MjData:
        """Robot ``i``'s whole ``MjData`` (a copy, float64), to render it or call mj_
        functions. Its derived fields are Warp's at the last call."""
        out = out if out is not None else mujoco.MjData(self.models[i])
        self._mjw.get_data_into(out, self.models[i], self.d, world_id=int(i))
        return out

    # ---- pickling ------------------------------------------------------------------------
    def __getstate__(self):
        return {"models": self.models, "device": str(self.device),
                "nconmax": self.nconmax, "njmax": self.njmax, "graph": self.graph,
                "state": {f: getattr(self.d, f).numpy().copy() for f in (*_HOLD_FIELDS,
                                                                         "ctrl")},
                "friction": self._host["tendon_frictionloss"].copy(),
                "read": {f: self.fields[f].copy() for f in READ_FIELDS},
                "held": self._held.copy()}

    def __setstate__(self, st) -> None:
        self.__init__(st["models"], st["device"], st["nconmax"], st["njmax"], st["graph"])
        self._host["tendon_frictionloss"][...] = st["friction"]
        self._upload("tendon_frictionloss")
        for f, v in st["state"].items():
            getattr(self.d, f).assign(v)
        self._held[...] = st["held"]
        self._pull()
        self.fields.update({f: v.copy() for f, v in st["read"].items()})

