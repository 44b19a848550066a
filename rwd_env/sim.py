"""Stepping the wire-driven robot: drum command path, efficiency, NaN guard.

``WireDriveSim`` owns an ``MjModel``/``MjData`` pair and turns a wire-displacement command
(4,) m into physics: command latency -> drum speed limit (no-load speed of the XM430) ->
the drum actuators' targets; each control step it refreshes the efficiency friction on the
drive tendons. It also gives the motor-unit measurements (drum positions, velocities and
wire tensions) that a deployable policy may observe.
"""

from __future__ import annotations

import collections
import math

import mujoco
import numpy as np

from rwd_env import names
from rwd_env.params import MOTOR_NO_LOAD_SPEED, PhysicsParams


class SimulationError(RuntimeError):
    """The physics produced a non-finite state or a MuJoCo instability warning."""


class WireDriveSim:
    """One simulated robot; every index resolved once here."""

    def __init__(self, model: mujoco.MjModel, params: PhysicsParams, control_dt: float):
        if not (np.isfinite(control_dt) and control_dt > 0):
            raise ValueError(f"control_dt must be > 0 s, got {control_dt}")
        n = control_dt / model.opt.timestep
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ValueError(
                f"control_dt {control_dt} s must be a whole multiple of sim_dt "
                f"{model.opt.timestep} s"
            )
        self.model, self.params = model, params
        self.data = mujoco.MjData(model)
        self.control_dt = control_dt
        self.n_substeps = int(round(n))
        obj = mujoco.mjtObj
        self.act_ids = np.array([mujoco.mj_name2id(model, obj.mjOBJ_ACTUATOR, w)
                                 for w in names.WIRES])
        self.tendon_ids = np.array([mujoco.mj_name2id(model, obj.mjOBJ_TENDON, w)
                                    for w in names.WIRES])
        self.torso_id = mujoco.mj_name2id(model, obj.mjOBJ_BODY, names.TORSO)
        self.floor_geom = mujoco.mj_name2id(model, obj.mjOBJ_GEOM, names.FLOOR)
        self.torso_geom = mujoco.mj_name2id(model, obj.mjOBJ_GEOM, names.TORSO_GEOM)
        self.foot_geoms = np.array([mujoco.mj_name2id(model, obj.mjOBJ_GEOM, f)
                                    for f in names.FEET])
        self.foot_sites = np.array([mujoco.mj_name2id(model, obj.mjOBJ_SITE, f)
                                    for f in names.FEET])
        self.leg_qadr = np.array([model.jnt_qposadr[mujoco.mj_name2id(model, obj.mjOBJ_JOINT, j)]
                                  for j in names.LEG_JOINTS])
        self.rwd_qadr = np.array([model.jnt_qposadr[j] for j in
                                  (mujoco.mj_name2id(model, obj.mjOBJ_JOINT, n)
                                   for n in names.RWD_JOINTS) if j >= 0], dtype=int)
        if np.any(self.act_ids < 0) or np.any(self.foot_geoms < 0) or self.torso_id < 0:
            raise KeyError("model lacks a named wire actuator, foot geom or torso")
        self.max_drum_rate = MOTOR_NO_LOAD_SPEED * params.drum_radius  # m/s of wire
        self.latency_steps = int(round(params.command_latency / model.opt.timestep))
        self._queue: collections.deque = collections.deque()
        self._memo: dict = {}  # measurements of the current state, cleared on every step
        self.drum_target = np.zeros(4)
        self.prev_drum_pos = np.zeros(4)

    # ---- state ---------------------------------------------------------------------
    def reset(self, qpos: np.ndarray, wire_cmd: np.ndarray) -> None:
        """Set qpos, zero velocities, put the drums at ``wire_cmd`` (m) and settle forces."""
        self._memo.clear()
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        self.drum_target = np.asarray(wire_cmd, dtype=float).copy()
        self.data.ctrl[self.act_ids] = self.drum_target
        self._queue.clear()
        mujoco.mj_forward(self.model, self.data)
        self._refresh_efficiency()
        self.prev_drum_pos = self.drum_position()

    def step(self, wire_cmd: np.ndarray) -> None:
        """Advance one control period with drum command ``wire_cmd`` (4,) m.

        The command reaches the drums ``command_latency`` later (rounded to sim steps);
        each drum then slews toward it at no more than the motor's no-load speed.
        Stretches of substeps with a constant drum target run in one ``mj_step`` call.
        """
        cmd = np.asarray(wire_cmd, dtype=float)
        if cmd.shape != (4,) or not np.all(np.isfinite(cmd)):
            raise ValueError(f"wire command must be 4 finite lengths in m, got {cmd!r}")
        self.prev_drum_pos = self.drum_position()
        self._refresh_efficiency()
        self._memo.clear()
        n, lat = self.n_substeps, self.latency_steps
        # the command in force at each substep of this period: the latest one issued at
        # least `lat` substeps ago (whole periods via the queue, the rest as a split)
        self._queue.append(cmd)
        whole, part = divmod(lat, n)
        while len(self._queue) > whole + 2:
            self._queue.popleft()
        hist = list(self._queue)
        def issued(periods_ago: int) -> np.ndarray | None:
            i = len(hist) - 1 - periods_ago
            return hist[i] if i >= 0 else None
        segments = [(part, issued(whole + 1)), (n - part, issued(whole))]
        for count, target in segments:
            if count:
                self._run(count, target)
        self.check_finite()

    def _run(self, count: int, target: np.ndarray | None) -> None:
        m, d = self.model, self.data
        if target is None:  # nothing issued long enough ago: hold
            mujoco.mj_step(m, d, nstep=count)
            return
        rate = self.max_drum_rate * m.opt.timestep
        gap = float(np.abs(target - self.drum_target).max())
        ramp = min(count, int(np.ceil(gap / rate - 1e-12))) if gap > 0 else 0
        for _ in range(ramp):
            self.drum_target += np.clip(target - self.drum_target, -rate, rate)
            d.ctrl[self.act_ids] = self.drum_target
            mujoco.mj_step(m, d)
        if count - ramp:
            d.ctrl[self.act_ids] = self.drum_target
            mujoco.mj_step(m, d, nstep=count - ramp)

    def check_finite(self) -> None:
        """Raise SimulationError on a non-finite state or an instability warning."""
        d = self.data
        # MuJoCo resets the state itself on a bad qpos/qvel/qacc and counts a warning, so
        # the counters catch what a finite-looking state would hide; a NaN or inf anywhere
        # makes the sum non-finite (one reduction per array)
        w = mujoco.mjtWarning
        warned = sum(d.warning[k].number for k in (w.mjWARN_BADQACC, w.mjWARN_BADQVEL,
                                                   w.mjWARN_BADQPOS))
        if warned or not math.isfinite(float(d.qpos.sum()) + float(d.qvel.sum())):
            raise SimulationError(
                f"simulation became unstable at t = {d.time:.3f} s ({warned} bad "
                f"qpos/qvel/qacc warnings); reset before stepping again"
            )

    def _refresh_efficiency(self) -> None:
        tension = self.wire_tension()
        self.model.tendon_frictionloss[self.tendon_ids] = (1.0 - self.params.efficiency) * tension

    # ---- motor-unit measurements ------------------------------------------------
    def _cached(self, key: str, fn):
        v = self._memo.get(key)
        if v is None:
            v = self._memo[key] = fn()
        return v.copy()

    def wire_tension(self) -> np.ndarray:
        """(4,) N, drive-wire tension at the leg (>= 0), what motor current measures."""
        return self._cached("tension", lambda: -self.data.actuator_force[self.act_ids])

    def drum_position(self) -> np.ndarray:
        """(4,) m of wire: drum angle x radius; the servo yields T / k_servo under load."""
        return self.drum_target + self.wire_tension() / self.params.servo_stiffness

    def drum_velocity(self) -> np.ndarray:
        """(4,) m/s of wire over the last control period."""
        return (self.drum_position() - self.prev_drum_pos) / self.control_dt

    # ---- simulation-only state ----------------------------------------------------
    def leg_angles(self) -> np.ndarray:
        """(8,) rad in ``names.LEG_JOINTS`` order."""
        return self.data.qpos[self.leg_qadr].copy()

    def rwd_angles(self) -> np.ndarray:
        """(7,) rad of the tether joints (empty without a tether)."""
        return self.data.qpos[self.rwd_qadr].copy()

    def torso_pos(self) -> np.ndarray:
        """(3,) m, world frame."""
        return self.data.xpos[self.torso_id].copy()

    def torso_rpy(self) -> np.ndarray:
        """(3,) rad roll, pitch, yaw of the torso (ZYX)."""
        return self._cached("rpy", self._rpy)

    def _rpy(self) -> np.ndarray:
        R = self.data.xmat[self.torso_id].reshape(3, 3)
        roll = np.arctan2(R[2, 1], R[2, 2])
        pitch = np.arcsin(np.clip(-R[2, 0], -1, 1))
        yaw = np.arctan2(R[1, 0], R[0, 0])
        return np.array([roll, pitch, yaw])

    def torso_velocity(self) -> np.ndarray:
        """(6,) linear (m/s) then angular (rad/s) velocity of the torso, world frame."""
        v = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY,
                                 self.torso_id, v, 0)
        return np.concatenate([v[3:], v[:3]])

    def feet_in_body(self) -> np.ndarray:
        """(4, 2) foot (x, z) relative to each leg's shoulder axis, torso frame, m."""
        return self._cached("feet", self._feet)

    def _feet(self) -> np.ndarray:
        d = self.data
        R = d.xmat[self.torso_id].reshape(3, 3)
        p = (d.site_xpos[self.foot_sites] - d.xpos[self.torso_id]) @ R
        shoulder_x = np.array([0.12, -0.12, 0.12, -0.12])
        return np.stack([p[:, 0] - shoulder_x, p[:, 2]], axis=1)

    def foot_contacts(self) -> np.ndarray:
        """(4,) bool: foot touching the floor."""
        return self._cached("contacts", self._contacts)

    def _contacts(self) -> np.ndarray:
        c = np.zeros(4, dtype=bool)
        d = self.data
        for i in range(d.ncon):
            g1, g2 = d.contact.geom1[i], d.contact.geom2[i]
            if self.floor_geom in (g1, g2):
                other = g2 if g1 == self.floor_geom else g1
                c |= self.foot_geoms == other
        return c

    def torso_on_floor(self) -> bool:
        """True if the torso box touches the floor."""
        d = self.data
        for i in range(d.ncon):
            pair = (d.contact.geom1[i], d.contact.geom2[i])
            if self.floor_geom in pair and self.torso_geom in pair:
                return True
        return False
