"""Stepping the wire-driven robots: drum command path, efficiency, measurements.

``BatchedWireDriveSim`` steps N robots at once. Each control period it turns wire
commands (N, 4) m into the drums' targets for every substep, as arrays: command latency
(rounded to substeps, per robot) -> drum slew limit (the XM430's no-load speed) -> the
drum actuators' ``ctrl`` (N, nsub, nu), handed to the physics backend
(``rwd_env.physics``) in one call. Before each period it refreshes the efficiency friction
on every drive tendon from its tension. Its measurements are (N, ...) arrays: what the
motor unit measures (drum positions, velocities, wire tensions) and the simulation-only
state (torso pose and velocity, feet, contacts, joint angles).

``WireDriveSim`` is the same code for one robot, with (4,)-shaped results, for scripts,
tests and the emulated motor bus.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from rwd_env import names
from rwd_env.gait import PAPER_FINAL_DESIGN, GaitDesign
from rwd_env.model import apply_params
from rwd_env.params import MOTOR_NO_LOAD_SPEED, PhysicsParams
from rwd_env.physics import make_backend
from rwd_env.tether import chain_length, joint_names


class SimulationError(RuntimeError):
    """The physics produced a non-finite state or a MuJoCo instability warning."""


def _ids(model: mujoco.MjModel, obj: mujoco.mjtObj, names_: Sequence[str]) -> np.ndarray:
    return np.array([mujoco.mj_name2id(model, obj, n) for n in names_], dtype=np.int64)


def rpy_from_xmat(xmat: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (..., 3) rad (ZYX) of rotation matrices given as (..., 9)."""
    out = np.empty(xmat.shape[:-1] + (3,))
    np.arctan2(xmat[..., 7], xmat[..., 8], out=out[..., 0])
    out[..., 1] = np.arcsin(np.minimum(np.maximum(-xmat[..., 6], -1.0), 1.0))
    np.arctan2(xmat[..., 3], xmat[..., 0], out=out[..., 2])
    return out


def _slew(start: np.ndarray, target: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """Position after moving from ``start`` toward ``target`` by at most ``reach``."""
    gap = target - start
    return np.where(np.abs(gap) <= reach, target,
                    start + np.minimum(np.maximum(gap, -reach), reach))


class DrumPath:
    """The command half of the physics path for N drums: latency, then the slew limit.

    A command reaches its drum ``latency`` substeps after it is issued; the drum then moves
    toward it at no more than ``rate`` m of wire per substep. ``advance`` gives each
    substep's drum target for one control period. Pure numpy: the system identification
    replays logged commands through it without any physics.
    """

    def __init__(self, n: int, n_substeps: int):
        self.n, self.n_substeps = n, n_substeps
        self._rate = np.zeros((n, 1))  # m of wire per substep
        self._whole = np.zeros(n, dtype=np.int64)  # latency: whole periods, substeps
        self._part = np.zeros(n, dtype=np.int64)
        self._hist = np.zeros((n, 2, 4))  # last commands issued, newest last
        self._issued = np.zeros(n, dtype=np.int64)
        self._ago = np.zeros((n, n_substeps), dtype=np.int64)  # see configure
        self._first = np.zeros((n, n_substeps), dtype=bool)
        self._k = np.arange(1, n_substeps + 1, dtype=float)[None, :, None]
        self.drum_target = np.zeros((n, 4))
        self._every = None  # advance's constants of the whole batch (_constants)

    def configure(self, i: int, latency_steps: int, rate: float) -> None:
        """Drum ``i``: ``latency_steps`` substeps of latency, ``rate`` m per substep."""
        if latency_steps < 0 or not rate > 0:
            raise ValueError(f"latency must be >= 0 substeps and rate > 0, got "
                             f"{latency_steps}, {rate}")
        self._every = None
        self._rate[i] = rate
        self._whole[i], self._part[i] = divmod(int(latency_steps), self.n_substeps)
        # periods ago that the command in force at substep j was issued: the latest one
        # issued at least `latency` substeps before it; and the substeps before the split
        j = np.arange(self.n_substeps)
        self._ago[i] = self._whole[i] + (j < self._part[i])
        self._first[i] = j < self._part[i]
        need = int(self._whole.max()) + 2
        if need > self._hist.shape[1]:  # a longer latency than any before: keep more
            grow = np.zeros((self.n, need - self._hist.shape[1], 4))
            self._hist = np.concatenate([grow, self._hist], axis=1)

    def reset(self, rows, wire_cmd: np.ndarray) -> None:
        """Drums ``rows`` at ``wire_cmd`` (n, 4) m, nothing issued yet."""
        self.drum_target[rows] = wire_cmd
        self._hist[rows] = 0.0
        self._issued[rows] = 0

    def get_state(self, rows: np.ndarray) -> dict:
        """Copies of drums ``rows``' command state: the commands issued and not yet
        reached (newest last), how many were issued, and the drum targets."""
        return {"hist": self._hist[rows].copy(), "issued": self._issued[rows].copy(),
                "drum_target": self.drum_target[rows].copy()}

    def set_state(self, rows: np.ndarray, saved: dict) -> None:
        """Drums ``rows`` continue from ``saved`` (``get_state`` of as many drums,
        configured alike, of this path or another: the newest commands are kept where the
        two keep histories of different lengths, each long enough for its latency)."""
        k = min(saved["hist"].shape[1], self._hist.shape[1])
        self._hist[rows] = 0.0
        self._hist[rows, -k:] = saved["hist"][:, -k:]
        self._issued[rows] = saved["issued"]
        self.drum_target[rows] = saved["drum_target"]

    def _constants(self, rows: np.ndarray, every: bool) -> dict:
        """What ``advance`` reads of drums ``rows`` that only ``configure`` changes (their
        latency and rate), kept between calls for the whole batch (``every``)."""
        if every and self._every is not None:
            return self._every
        n, H = len(rows), self._hist.shape[1]
        ago = self._ago[rows]  # (n, nsub)
        rate = self._rate[rows][:, :, None]  # (n, 1, 1)
        part = self._part[rows]
        c = {"ago": ago, "pick": (np.arange(n)[:, None], np.maximum(H - 1 - ago, 0)),
             "reach": self._k * rate, "split": bool(part.any())}
        if c["split"]:
            c.update(first=self._first[rows][:, :, None],
                     end=(np.arange(n), np.maximum(part - 1, 0)),
                     has_part=part[:, None, None] > 0,
                     reach2=(self._k - part[:, None, None]) * rate)
        if every:
            self._every = c
        return c

    def advance(self, cmd: np.ndarray, rows: np.ndarray, every: bool = False) -> np.ndarray:
        """Issue ``cmd`` (n, 4) m to drums ``rows``; (n, nsub, 4) targets of the period.
        ``every``: ``rows`` is every drum in order (``np.arange(n)``)."""
        c = self._constants(rows, every)
        hist = self._hist[rows]
        hist[:, :-1] = hist[:, 1:]
        hist[:, -1] = cmd
        self._hist[rows] = hist
        issued = self._issued[rows] = self._issued[rows] + 1
        valid = c["ago"] < issued[:, None]
        targets = hist[c["pick"]]  # (n, nsub, 4)
        # each drum slews toward the target in force at no more than `rate` per substep:
        # within a stretch of constant target T from d0 it is at d0 + clip(T - d0, +-k rate)
        # after k substeps (T itself once reached). Two stretches at most per period.
        drum0 = self.drum_target[rows]
        if not valid.all():  # none issued long enough ago yet: hold
            targets = np.where(valid[:, :, None], targets, drum0[:, None])
        drum = _slew(drum0[:, None], targets, c["reach"])
        if c["split"]:  # the latency splits the period: the second stretch starts where
            # the first one ended, counting its substeps from there
            d_mid = np.where(c["has_part"], drum[c["end"]][:, None], drum0[:, None])
            second = _slew(d_mid, targets, c["reach2"])
            drum = np.where(c["first"], drum, second)
        self.drum_target[rows] = drum[:, -1]
        return drum


class BatchedWireDriveSim:
    """N robots, robot ``i`` on ``models[i]`` with ``params[i]``; indices resolved once."""

    def __init__(self, models: Sequence[mujoco.MjModel], params: Sequence[PhysicsParams],
                 control_dt: float, nthread: int | None = None, backend=None,
                 design: GaitDesign = PAPER_FINAL_DESIGN):
        """``backend``: a physics backend over ``models`` (``rwd_env.physics.make_backend``),
        or None for MuJoCo C on ``nthread`` threads. ``design``: the gait design the
        robots are tied with (their G and q0, written with each new ``params``)."""
        models = list(models)
        if len(models) != len(params) or not models:
            raise ValueError(f"need one PhysicsParams per model, got {len(params)} for "
                             f"{len(models)} models")
        if not (np.isfinite(control_dt) and control_dt > 0):
            raise ValueError(f"control_dt must be > 0 s, got {control_dt}")
        m = models[0]
        n = control_dt / m.opt.timestep
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ValueError(
                f"control_dt {control_dt} s must be a whole multiple of sim_dt "
                f"{m.opt.timestep} s"
            )
        self.models, self.n = models, len(models)
        self.gait_design = design
        self.control_dt = float(control_dt)
        self.n_substeps = int(round(n))
        obj = mujoco.mjtObj
        self.act_ids = _ids(m, obj.mjOBJ_ACTUATOR, names.WIRES)
        self.tendon_ids = _ids(m, obj.mjOBJ_TENDON, names.WIRES)
        self.torso_id = mujoco.mj_name2id(m, obj.mjOBJ_BODY, names.TORSO)
        self.foot_sites = _ids(m, obj.mjOBJ_SITE, names.FEET)
        sens = _ids(m, obj.mjOBJ_SENSOR, (*names.FOOT_FLOOR_SENSORS, names.TORSO_FLOOR_SENSOR,
                                          names.TORSO_LINVEL_SENSOR, names.TORSO_ANGVEL_SENSOR))
        if (np.any(self.act_ids < 0) or np.any(self.foot_sites < 0) or self.torso_id < 0
                or np.any(sens < 0)):
            raise KeyError("model lacks a named wire actuator, foot site, torso or sensor")
        adr = m.sensor_adr[sens]
        self.foot_contact_adr = adr[:4]
        self.torso_contact_adr = int(adr[4])
        self.linvel_adr = np.arange(adr[5], adr[5] + 3)
        self.angvel_adr = np.arange(adr[6], adr[6] + 3)
        self.leg_qadr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, j)]
                                  for j in names.LEG_JOINTS])
        # (4,) m, each shoulder axis's x in the torso frame, read from the model: the thigh
        # body (a child of the torso) at its pos, the shoulder joint at its own pos in it
        shoulders = _ids(m, obj.mjOBJ_JOINT, names.LEG_JOINTS[0::2])
        bodies = m.jnt_bodyid[shoulders]
        if np.any(m.body_parentid[bodies] != self.torso_id):
            raise KeyError("every shoulder joint's body must be a child of the torso")
        self.shoulder_x = m.body_pos[bodies, 0] + m.jnt_pos[shoulders, 0]
        self.rwd_qadr = np.array([m.jnt_qposadr[mujoco.mj_name2id(m, obj.mjOBJ_JOINT, n)]
                                  for n in joint_names(m)], dtype=int)
        # the tether: its first link (joint 1, fixed at the motor unit's outlet) and the
        # chain's length from there to the torso frame (the most the two can be apart)
        self.rwd_first_id = mujoco.mj_name2id(m, obj.mjOBJ_BODY, names.RWD_LINKS[0])
        self.tether_length = chain_length(m)
        self.backend = backend or make_backend("mujoco", models, nthread)
        self.nu = m.nu
        self.params: list[PhysicsParams] = [None] * self.n  # type: ignore[list-item]
        self._servo_k = np.ones((self.n, 1))
        self._loss = np.zeros((self.n, 1))  # 1 - efficiency
        self.path = DrumPath(self.n, self.n_substeps)
        self.prev_drum_pos = np.zeros((self.n, 4))
        self.failed = np.zeros(self.n, dtype=bool)
        self._memo: dict = {}
        for i, p in enumerate(params):
            self.set_params(i, p, write_model=False)

    @property
    def fields(self) -> dict:
        """The backend's (N, ...) arrays by MjData field name."""
        return self.backend.fields

    @property
    def drum_target(self) -> np.ndarray:
        """(N, 4) m, each drum's position target now (after latency and slew)."""
        return self.path.drum_target

    # ---- configuration ------------------------------------------------------------
    def set_params(self, i: int, params: PhysicsParams, write_model: bool = True) -> None:
        """Robot ``i`` runs on ``params`` from its next reset (written into its model)."""
        if write_model:
            apply_params(self.models[i], params, self.gait_design)
        if abs(params.sim_dt - self.models[0].opt.timestep) > 1e-12:
            raise ValueError(f"every robot of a batch needs sim_dt "
                             f"{self.models[0].opt.timestep} s, got {params.sim_dt}")
        opt = self.models[0].opt
        if (params.solver_iterations, params.solver_tolerance) != (opt.iterations,
                                                                   opt.tolerance):
            raise ValueError(f"every robot of a batch needs solver_iterations "
                             f"{opt.iterations} and solver_tolerance {opt.tolerance}, got "
                             f"{params.solver_iterations} and {params.solver_tolerance}")
        self.params[i] = params
        self._servo_k[i] = params.servo_stiffness
        self._loss[i] = 1.0 - params.efficiency
        self.path.configure(i, int(round(params.command_latency / params.sim_dt)),
                            MOTOR_NO_LOAD_SPEED * params.drum_radius * params.sim_dt)

    # ---- state ---------------------------------------------------------------------
    def reset(self, ids, qpos: np.ndarray, wire_cmd: np.ndarray) -> None:
        """Robots ``ids``: ``qpos`` (n, nq), zero velocities, drums at ``wire_cmd`` (n, 4) m,
        forces settled."""
        ids = np.asarray(ids, dtype=np.int64)
        wire_cmd = np.asarray(wire_cmd, dtype=float).reshape(len(ids), 4)
        ctrl = np.zeros((len(ids), self.nu))
        ctrl[:, self.act_ids] = wire_cmd
        self.backend.refresh_models(ids)
        self.backend.reset(ids, qpos, ctrl)
        self._memo.clear()
        self.path.reset(ids, wire_cmd)
        self.failed[ids] = False
        self._refresh_efficiency(ids)
        self.prev_drum_pos[ids] = self.drum_position()[ids]

    def get_state(self, rows) -> dict:
        """Everything robots ``rows`` need to continue exactly where they are: physics
        state (``MujocoBackend.get_state``), drum command path, last drum positions,
        failure flags and each robot's ``PhysicsParams``; for ``set_state``, e.g. of a
        planner's copies (``rwd_env.mpc``). MuJoCo C backend only."""
        rows = np.asarray(rows, dtype=np.int64)
        if not hasattr(self.backend, "get_state"):
            raise NotImplementedError(f"saving and restoring a state needs the 'mujoco' "
                                      f"backend, not {self.backend.name!r}")
        return {"physics": self.backend.get_state(rows), "path": self.path.get_state(rows),
                "prev_drum_pos": self.prev_drum_pos[rows].copy(),
                "failed": self.failed[rows].copy(),
                "params": [self.params[i] for i in rows]}

    def set_state(self, rows, saved: dict) -> None:
        """Robots ``rows`` continue from ``saved`` (``get_state`` of as many robots, of this
        batch or another over the same scene): bit for bit as the saved robots would, from
        their next step. A robot whose ``PhysicsParams`` differ from the saved robot's takes
        the saved ones (written into its model)."""
        rows = np.asarray(rows, dtype=np.int64)
        if len(saved["params"]) != len(rows):
            raise ValueError(f"need a saved state per robot, got {len(saved['params'])} for "
                             f"{len(rows)}")
        self.backend.set_state(rows, saved["physics"])  # first: it refuses another scene
        changed = [i for i, p in zip(rows, saved["params"], strict=True)
                   if self.params[i] is not p and self.params[i] != p]
        for i, p in zip(rows, saved["params"], strict=True):
            if i in changed:
                self.set_params(int(i), p)
        if changed:
            self.backend.refresh_models(np.asarray(changed, dtype=np.int64))
        self.path.set_state(rows, saved["path"])
        self.prev_drum_pos[rows] = saved["prev_drum_pos"]
        self.failed[rows] = saved["failed"]
        self._memo.clear()

    def step(self, wire_cmd: np.ndarray, ids=None) -> np.ndarray:
        """Advance one control period with drum commands ``wire_cmd`` (n, 4) m for robots
        ``ids`` (all if None); the others hold still. Returns (N,) bool, the robots whose
        physics failed (their state is unusable until reset).

        A command reaches its drum ``command_latency`` later (rounded to substeps); each
        drum then slews toward it at no more than the motor's no-load speed.
        """
        rows = np.arange(self.n) if ids is None else np.asarray(ids, dtype=np.int64)
        cmd = np.asarray(wire_cmd, dtype=float)
        if cmd.shape != (len(rows), 4) or not np.all(np.isfinite(cmd)):
            raise ValueError(f"wire commands must be ({len(rows)}, 4) finite lengths in m, "
                             f"got shape {cmd.shape}")
        self.prev_drum_pos[rows] = self.drum_position()[rows]
        self._refresh_efficiency(rows)
        self._memo.clear()
        drum = self.path.advance(cmd, rows, every=ids is None)  # (n, nsub, 4) targets
        ctrl = np.zeros((len(rows), self.n_substeps, self.nu))
        ctrl[:, :, self.act_ids] = drum
        failed = self.backend.run(ctrl, None if ids is None else rows)
        self.failed[rows] |= failed[rows]
        return self.failed.copy()

    def _refresh_efficiency(self, rows: np.ndarray) -> None:
        loss = self._loss[rows] * self.wire_tension()[rows]
        self.backend.set_tendon_frictionloss(rows, self.tendon_ids, loss)

    # ---- motor-unit measurements (N, ...) ----------------------------------------
    def _cached(self, key: str, fn):
        v = self._memo.get(key)
        if v is None:
            v = self._memo[key] = fn()
        return v

    def wire_tension(self) -> np.ndarray:
        """(N, 4) N, drive-wire tension at the leg (>= 0), what motor current measures."""
        return self._cached("tension", lambda: -self.fields["actuator_force"][:, self.act_ids])

    def drum_position(self) -> np.ndarray:
        """(N, 4) m of wire: drum angle x radius; the servo yields T / k_servo under load."""
        return self._cached("drum_pos",
                            lambda: self.drum_target + self.wire_tension() / self._servo_k)

    def drum_velocity(self) -> np.ndarray:
        """(N, 4) m/s of wire over the last control period."""
        return self._cached("drum_vel", lambda: (self.drum_position() - self.prev_drum_pos)
                            / self.control_dt)

    # ---- simulation-only state ----------------------------------------------------
    def leg_angles(self) -> np.ndarray:
        """(N, 8) rad in ``names.LEG_JOINTS`` order."""
        return self.fields["qpos"][:, self.leg_qadr]

    def tether_slack(self) -> np.ndarray:
        """(N,) m the torso can still get farther from the tether's first joint before the
        chain is straight (the chain's length minus their distance); needs a tether."""
        if self.rwd_first_id < 0:
            raise RuntimeError("this model has no tether")
        x = self.fields["xpos"]
        d = x[:, self.torso_id] - x[:, self.rwd_first_id]
        return self.tether_length - np.sqrt((d * d).sum(axis=1))  # np.linalg.norm's sum

    def rwd_angles(self) -> np.ndarray:
        """(N, n) rad of the n tether joints ((N, 0) without a tether)."""
        return self.fields["qpos"][:, self.rwd_qadr]

    def torso_pos(self) -> np.ndarray:
        """(N, 3) m, world frame."""
        return self.fields["xpos"][:, self.torso_id].copy()

    def torso_rpy(self) -> np.ndarray:
        """(N, 3) rad roll, pitch, yaw of the torso (ZYX)."""
        return self._cached("rpy", lambda: rpy_from_xmat(self.fields["xmat"][:, self.torso_id]))

    def torso_velocity(self) -> np.ndarray:
        """(N, 6) linear (m/s, at the centre of mass) then angular (rad/s), world frame."""
        s = self.fields["sensordata"]
        return np.concatenate([s[:, self.linvel_adr], s[:, self.angvel_adr]], axis=1)

    def feet_in_body(self) -> np.ndarray:
        """(N, 4, 2) foot (x, z) relative to each leg's shoulder axis, torso frame, m."""
        return self._cached("feet", self._feet)

    def _feet(self) -> np.ndarray:
        f = self.fields
        R = f["xmat"][:, self.torso_id].reshape(-1, 3, 3)
        rel = f["site_xpos"][:, self.foot_sites] - f["xpos"][:, self.torso_id, None]
        # world -> torso frame, rel @ R written out element-wise: the same bits for every
        # batch size (a batched matmul or einsum may sum in another order)
        p = (rel[:, :, 0, None] * R[:, None, 0, :] + rel[:, :, 1, None] * R[:, None, 1, :]
             + rel[:, :, 2, None] * R[:, None, 2, :])
        out = np.empty(p.shape[:-1] + (2,))
        np.subtract(p[..., 0], self.shoulder_x, out=out[..., 0])
        out[..., 1] = p[..., 2]
        return out

    def foot_contacts(self) -> np.ndarray:
        """(N, 4) bool: foot touching the floor."""
        return self._cached("contacts",
                            lambda: self.fields["sensordata"][:, self.foot_contact_adr] > 0)

    def torso_on_floor(self) -> np.ndarray:
        """(N,) bool: the torso box touches the floor."""
        return self.fields["sensordata"][:, self.torso_contact_adr] > 0

    def data(self, i: int, out: mujoco.MjData | None = None) -> mujoco.MjData:
        """Robot ``i``'s whole ``MjData`` (a copy): to render it or call any mj_ function."""
        return self.backend.data(i, out)


class WireDriveSim:
    """One robot: ``BatchedWireDriveSim`` with N = 1 and (4,)-shaped results."""

    def __init__(self, model: mujoco.MjModel, params: PhysicsParams, control_dt: float,
                 design: GaitDesign = PAPER_FINAL_DESIGN):
        self._bind(BatchedWireDriveSim([model], [params], control_dt, nthread=1,
                                       design=design))

    @classmethod
    def view(cls, batch: BatchedWireDriveSim) -> WireDriveSim:
        """The single-robot API over robot 0 of an existing one-robot batch."""
        if batch.n != 1:
            raise ValueError(f"a single-robot view needs a batch of 1, got {batch.n}")
        sim = cls.__new__(cls)
        sim._bind(batch)
        return sim

    def _bind(self, batch: BatchedWireDriveSim) -> None:
        self.batch = batch
        self.model, self.params = batch.models[0], batch.params[0]
        self.control_dt = batch.control_dt
        self.n_substeps, self.act_ids, self.tendon_ids = (batch.n_substeps, batch.act_ids,
                                                          batch.tendon_ids)
        self.torso_id, self.leg_qadr, self.rwd_qadr = batch.torso_id, batch.leg_qadr, batch.rwd_qadr

    @property
    def data(self) -> mujoco.MjData:
        """A copy of the robot's whole ``MjData`` at the current state."""
        return self.batch.data(0)

    @property
    def drum_target(self) -> np.ndarray:
        """(4,) m, the drums' current position targets."""
        return self.batch.drum_target[0]

    def reset(self, qpos: np.ndarray, wire_cmd: np.ndarray) -> None:
        """Set qpos, zero velocities, put the drums at ``wire_cmd`` (m) and settle forces."""
        self.params = self.batch.params[0]
        self.batch.reset([0], np.asarray(qpos)[None], np.asarray(wire_cmd, dtype=float)[None])

    def step(self, wire_cmd: np.ndarray) -> None:
        """Advance one control period with drum command ``wire_cmd`` (4,) m."""
        cmd = np.asarray(wire_cmd, dtype=float)
        if cmd.shape != (4,) or not np.all(np.isfinite(cmd)):
            raise ValueError(f"wire command must be 4 finite lengths in m, got {cmd!r}")
        if self.batch.step(cmd[None])[0]:
            t = float(self.batch.fields["time"][0])
            raise SimulationError(f"simulation became unstable at t = {t:.3f} s (non-finite "
                                  f"state or bad qpos/qvel/qacc warning); reset before "
                                  f"stepping again")

    def wire_tension(self) -> np.ndarray:
        """(4,) N, drive-wire tension at the leg."""
        return self.batch.wire_tension()[0].copy()

    def drum_position(self) -> np.ndarray:
        """(4,) m of wire at the drum."""
        return self.batch.drum_position()[0].copy()

    def drum_velocity(self) -> np.ndarray:
        """(4,) m/s of wire over the last control period."""
        return self.batch.drum_velocity()[0].copy()

    def leg_angles(self) -> np.ndarray:
        """(8,) rad in ``names.LEG_JOINTS`` order."""
        return self.batch.leg_angles()[0]

    def rwd_angles(self) -> np.ndarray:
        """(7,) rad of the tether joints (empty without a tether)."""
        return self.batch.rwd_angles()[0]

    def torso_pos(self) -> np.ndarray:
        """(3,) m, world frame."""
        return self.batch.torso_pos()[0]

    def torso_rpy(self) -> np.ndarray:
        """(3,) rad roll, pitch, yaw (ZYX)."""
        return self.batch.torso_rpy()[0].copy()

    def torso_velocity(self) -> np.ndarray:
        """(6,) linear then angular velocity of the torso, world frame."""
        return self.batch.torso_velocity()[0]

    def feet_in_body(self) -> np.ndarray:
        """(4, 2) m foot (x, z) relative to each shoulder, torso frame."""
        return self.batch.feet_in_body()[0].copy()

    def foot_contacts(self) -> np.ndarray:
        """(4,) bool."""
        return self.batch.foot_contacts()[0].copy()

    def torso_on_floor(self) -> bool:
        """True if the torso box touches the floor."""
        return bool(self.batch.torso_on_floor()[0])
