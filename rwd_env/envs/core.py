"""The env logic over N robots at once: one gait clock, reward, observation and info path.

``WireDriveCore`` is what both Gymnasium envs run: ``RemoteWireDriveEnv`` is the core with
N = 1, ``RemoteWireDriveVectorEnv`` the core with N robots. Every function here works on
(N, ...) arrays; per-robot Python remains only where each robot has its own random
generator (randomised physics at reset, one draw of observation noise per step) and where
each robot has its own ``MjModel`` (the efficiency friction, in ``rwd_env.sim``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rwd_env import kinematics as kin
from rwd_env.gait import PAPER_FINAL_DESIGN, open_loop_commands, plan_gait
from rwd_env.model import home_qpos, load_model, sample_params
from rwd_env.params import GROUND_DEPTH
from rwd_env.physics import make_backend
from rwd_env.sim import BatchedWireDriveSim

N_MOTOR_OBS = 12  # drum position (4), drum velocity (4), wire tension (4)
NOISE_BLOCK = 50  # control steps of observation noise drawn per call of a generator
# the randomised physics as the critic sees it: each value over its nominal scale
PHYSICS_FEATURES = (("wire_stiffness", 2.0e4), ("servo_stiffness", 3.0e4),
                    ("efficiency", 1.0), ("floor_friction", 1.0), ("body_mass", 0.6),
                    ("command_latency", 0.02), ("rwd_link_mass", 0.0175),
                    ("rwd_joint_damping", 0.12))
N_PHYSICS_OBS = len(PHYSICS_FEATURES) + 8  # and the 8 tying errors over 0.08 rad


def physics_features(p) -> np.ndarray:
    """(N_PHYSICS_OBS,) the randomised parameters of ``p``, each over its nominal scale."""
    return np.array([getattr(p, k) / s for k, s in PHYSICS_FEATURES]
                    + [t / 0.08 for t in p.tying_error])


class WireDriveCore:
    """N robots of one ``EnvConfig``; robot ``i`` draws its randomness from ``rngs[i]``."""

    def __init__(self, config, num_envs: int, num_threads: int | None = None):
        from rwd_env.envs.wire_drive_env import (
            FLOOR_TERMS,
            MIDAIR_TERMS,
            observation_bounds,
            observation_layout,
        )

        if not (isinstance(num_envs, int | np.integer) and num_envs >= 1):
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        c = self.config = config
        self.n = int(num_envs)
        self.variant = "floor" if c.task == "floor" else "midair"
        self.models = [load_model(self.variant, c.physics) for _ in range(self.n)]
        self.plan = plan_gait(PAPER_FINAL_DESIGN, walking_scale=1.0, turn=0.0)
        self.wire_low, self.wire_high = self.plan.wire_envelope(c.wire_margin)
        self.act_dim = 6 if c.gait_modulation else 4
        self.layout = observation_layout(c)
        self.obs_dim = self.layout[-1]["stop"]
        self.obs_low, self.obs_high = observation_bounds(self.layout)
        self.terms = FLOOR_TERMS if c.task == "floor" else MIDAIR_TERMS
        backend = make_backend(c.backend, self.models, num_threads, c.backend_device)
        self.sim = BatchedWireDriveSim(self.models, [c.physics] * self.n, c.control_dt,
                                       backend=backend)
        self.home = home_qpos(self.models[0])
        n, L = self.n, c.obs_latency_steps
        self.tau = np.zeros(n)
        self.n_steps = np.zeros(n, dtype=np.int64)
        self.turn_now = np.full(n, c.turn)
        self.prev_action = np.zeros((n, self.act_dim))
        self.start_pos = np.zeros((n, 3))
        self.heading = np.zeros(n)
        self.alive = np.zeros(n, dtype=bool)  # False before reset and after a sim error
        self._feet_cache: dict = {}
        self._obs_hist = np.zeros((n, L + 1, N_MOTOR_OBS))
        self._obs_count = np.zeros(n, dtype=np.int64)
        h = c.history_steps  # the actor's memory: past observed measurements and actions
        self._motor_hist = np.zeros((n, h, N_MOTOR_OBS))
        self._action_hist = np.zeros((n, h, self.act_dim))
        self._physics = np.zeros((n, N_PHYSICS_OBS))  # randomised physics, for the critic
        self.mirrored = np.zeros(n, dtype=bool)  # the last observation was mirrored
        self._noise_std = np.repeat([c.obs_noise_drum_pos, c.obs_noise_drum_vel,
                                     c.obs_noise_tension], 4)
        self._has_noise = bool(np.any(self._noise_std))
        # observation noise is drawn from each robot's generator NOISE_BLOCK steps at a time
        # (the same numbers as one draw a step, far fewer calls); a reset starts a new block
        self._noise_buf = np.zeros((n, NOISE_BLOCK, N_MOTOR_OBS))
        self._noise_pos = np.full(n, NOISE_BLOCK, dtype=np.int64)
        self._weights = np.array([getattr(c.rewards, k) for k in self.terms])
        p = c.physics
        self._tmax = np.full(n, p.wire_max_tension)
        self._radius = np.full(n, p.drum_radius)
        self._force_limit = np.full(n, p.drum_force_limit)

    # ---- gait clock -----------------------------------------------------------------
    def open_loop(self, rows: np.ndarray) -> np.ndarray:
        """Open-loop commands (n, 4) m of robots ``rows`` at their gait times and turns."""
        return open_loop_commands(self.plan, self.tau[rows], self.turn_now[rows],
                                  self.plan_wire(rows))

    def plan_wire(self, rows: np.ndarray) -> np.ndarray:
        """The turn-free plan's wires (n, 4) m at the gait times of ``rows``; once a step."""
        key = ("wire", rows.tobytes())
        v = self._feet_cache.get(key)
        if v is None:
            v = self._feet_cache[key] = self.plan.wire_length_at(self.tau[rows])
        return v

    def _modulation(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, n = self.config, len(a)
        if not c.gait_modulation:
            return np.full(n, c.walking_scale), np.full(n, c.turn)
        s = c.walking_scale * (1.0 + c.modulation_scale * a[:, 4])
        turn = np.minimum(np.maximum(c.turn + c.modulation_scale * a[:, 5], -1.0), 1.0)
        return s, turn

    def planned_feet(self, rows: np.ndarray) -> np.ndarray:
        """(n, 4, 2) m planned feet of robots ``rows`` at their gait times (no turn);
        computed once per step."""
        key = ("feet", rows.tobytes())
        v = self._feet_cache.get(key)
        if v is None:
            w = self.plan_wire(rows)
            v = self._feet_cache[key] = kin.fk(self.plan.joint_angles_from_wire(w))
        return v

    # ---- reset ----------------------------------------------------------------------
    def reset(self, rows: Sequence[int], rngs: Sequence[np.random.Generator]):
        """Start episodes for robots ``rows`` at ``home`` (randomised physics if configured),
        ``rngs[k]`` the generator of ``rows[k]``. Returns (obs (n, dim), info of arrays)."""
        c = self.config
        rows = np.asarray(rows, dtype=np.int64)
        qpos = np.tile(self.home, (len(rows), 1))
        for k, i in enumerate(rows):
            if c.domain_randomization:
                params, rwd_offset = sample_params(rngs[k], c.physics, c.ranges)
                self.sim.set_params(i, params)
                if self.variant == "floor":
                    qpos[k, self.sim.rwd_qadr] += rwd_offset
            elif self.sim.params[i] is not c.physics:
                self.sim.set_params(i, c.physics)
            p = self.sim.params[i]
            self._tmax[i], self._radius[i] = p.wire_max_tension, p.drum_radius
            self._force_limit[i] = p.drum_force_limit
        self._feet_cache.clear()
        self.tau[rows] = 0.0
        self.n_steps[rows] = 0
        self.turn_now[rows] = c.turn
        ol = self.open_loop(rows)
        self.sim.reset(rows, qpos, ol)
        self.prev_action[rows] = 0.0
        self.start_pos[rows] = self.sim.torso_pos()[rows]
        self.heading[rows] = self.sim.torso_rpy()[rows, 2]  # commanded heading: where it faces
        self.alive[rows] = True
        self._obs_count[rows] = 0
        self._noise_pos[rows] = NOISE_BLOCK
        self._action_hist[rows] = 0.0
        self._physics[rows] = [physics_features(self.sim.params[i]) for i in rows]
        obs, bad = self._observe(rows, rngs, ol)
        if bad.any():
            raise RuntimeError(f"robots {rows[bad].tolist()} start in a non-finite state")
        return obs, self._info(rows)

    # ---- step -----------------------------------------------------------------------
    def step(self, actions: np.ndarray, rows: Sequence[int],
             rngs: Sequence[np.random.Generator]):
        """One control period for robots ``rows`` with residual ``actions`` (n, act_dim)
        in [-1, 1] (clipped; ``info["action_clipped"]`` says where).

        Returns obs (n, dim) float32, reward (n,), terminated (n,) bool and info, a dict of
        (n, ...) arrays. A robot whose physics fails terminates with the fall penalty, a
        zero observation and NaN positions, and must be reset before it steps again.
        """
        c = self.config
        rows = np.asarray(rows, dtype=np.int64)
        if not self.alive[rows].all():
            raise RuntimeError(f"robots {rows[~self.alive[rows]].tolist()} need reset() "
                               f"before step()")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (len(rows), self.act_dim):
            want = (self.act_dim,) if self.n == 1 else (len(rows), self.act_dim)
            got = a.shape[1:] if self.n == 1 and a.ndim == 2 else a.shape
            raise ValueError(f"action must have shape {want}, got {got}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a.tolist()}")
        action_clipped = np.any(np.abs(a) > 1.0, axis=1)
        a = np.minimum(np.maximum(a, -1.0), 1.0)
        if c.mirror_half_cycle:  # an action for a mirrored observation acts mirrored
            m = self.mirrored[rows]
            a[m] = mirror_action(a[m])
        s, turn = self._modulation(a)
        self._feet_cache.clear()
        self.n_steps[rows] += 1
        if c.gait_modulation:  # the clock rate changes from step to step
            self.tau[rows] += c.control_dt * s
        else:  # exact: no accumulated rounding, so a zero action is the open loop exactly
            self.tau[rows] = self.n_steps[rows] * c.control_dt * s
        self.turn_now[rows] = turn
        ol = self.open_loop(rows)
        raw = ol + c.residual_scale * a[:, :4]
        cmd = np.minimum(np.maximum(raw, self.wire_low), self.wire_high)
        clamped = raw != cmd
        pos0 = self.sim.torso_pos()[rows]
        step_rows = None if len(rows) == self.n and np.array_equal(rows, np.arange(self.n)) \
            else rows
        failed = self.sim.step(cmd, step_rows)[rows]
        prev = self.prev_action[rows].copy()
        self._push_action_history(rows, prev)
        self.prev_action[rows] = a  # the observation after this step shows this action
        with np.errstate(invalid="ignore", over="ignore"):
            obs, bad_obs = self._observe(rows, rngs, ol)
            failed |= bad_obs
            terminated, why = self._failure(rows)
            terms = self._reward_terms(rows, a, prev, pos0, terminated | failed)
            info = self._info(rows)
        if failed.any():  # never hand out a NaN state: zero obs, fall penalty, reset needed
            self.alive[rows[failed]] = False
            obs[failed] = 0.0
            for k in terms:
                terms[k][failed] = 0.0
            if "fall" in terms:
                terms["fall"][failed] = -1.0
            for k in ("x_position", "y_position", "foot_error", "progress", "lateral"):
                info[k][failed] = np.nan
            why[failed] = "simulation_error"
            terminated = terminated | failed
        weighted = {k: w * terms[k] for k, w in zip(self.terms, self._weights, strict=True)}
        reward = np.zeros(len(rows))
        for v in weighted.values():  # in term order, so reward == sum(info terms) exactly
            reward = reward + v
        info.update({f"reward_{k}": v for k, v in weighted.items()})
        info.update(clamped=clamped, action_clipped=action_clipped, wire_command=cmd,
                    open_loop_command=ol, walking_scale=s, turn=turn, termination=why,
                    sim_error=failed)
        return obs, reward, terminated, info

    # ---- pieces ---------------------------------------------------------------------
    def _reward_terms(self, rows, a, prev, pos0, failed) -> dict:
        """Unweighted terms, (n,) each; see ``RewardWeights`` for each formula."""
        c, sim = self.config, self.sim
        tmax = self._tmax[rows]
        safe = c.safe_tension_fraction * tmax
        vlim = c.drum_speed_penalty_limit
        vdrum = sim.drum_velocity()[rows] / self._radius[rows, None]
        dim = a.shape[1]
        terms = {
            "tension": -np.maximum(0.0, sim.wire_tension()[rows] - safe[:, None]).sum(axis=1)
            / tmax,
            "residual": -(a * a).sum(axis=1) / dim,
            "action_rate": -((a - prev) ** 2).sum(axis=1) / dim,
            "drum_speed": -np.maximum(0.0, np.abs(vdrum) - vlim).sum(axis=1) / vlim,
        }
        if c.task == "midair":
            terms["tracking"] = -self._foot_error(rows)
            return {k: terms[k] for k in self.terms}
        pos = sim.torso_pos()[rows]
        h = self.heading[rows]
        hx, hy = np.cos(h), np.sin(h)
        rpy = sim.torso_rpy()[rows]
        swing = self.planned_feet(rows)[:, :, 1] > -GROUND_DEPTH + 0.005
        terms.update(
            forward=((pos[:, 0] - pos0[:, 0]) * hx + (pos[:, 1] - pos0[:, 1]) * hy)
            / c.control_dt,
            lateral=-np.abs(self._frame(rows)[1]),
            yaw=-np.abs(self._heading_error(rows)),
            attitude=-(rpy[:, 0] ** 2 + rpy[:, 1] ** 2),
            drag=-(swing & sim.foot_contacts()[rows]).sum(axis=1) / 4.0,
            alive=np.where(failed, 0.0, 1.0),
            fall=np.where(failed, -1.0, 0.0),
        )
        return {k: terms[k] for k in self.terms}

    def _frame(self, rows) -> tuple[np.ndarray, np.ndarray]:
        """(progress, lateral) m of robots ``rows`` in their start-heading frame."""
        pos = self.sim.torso_pos()[rows]
        h = self.heading[rows]
        hx, hy = np.cos(h), np.sin(h)
        dx = pos[:, 0] - self.start_pos[rows, 0]
        dy = pos[:, 1] - self.start_pos[rows, 1]
        return dx * hx + dy * hy, -dx * hy + dy * hx

    def _heading_error(self, rows) -> np.ndarray:
        yaw = self.sim.torso_rpy()[rows, 2]
        return (yaw - self.heading[rows] + np.pi) % (2 * np.pi) - np.pi

    def _foot_error(self, rows) -> np.ndarray:
        err = self.sim.feet_in_body()[rows] - self.planned_feet(rows)
        return np.sqrt((err**2).sum(axis=2).mean(axis=1))

    def _failure(self, rows) -> tuple[np.ndarray, np.ndarray]:
        """(terminated (n,), reason (n,) object: None, wire_limit, flipped, torso_on_floor)."""
        sim, n = self.sim, len(rows)
        why = np.full(n, None, dtype=object)
        wire = np.any(sim.wire_tension()[rows] >= self._force_limit[rows, None] - 1e-6, axis=1)
        if self.config.task == "floor":
            rpy = sim.torso_rpy()[rows]
            mt = self.config.max_tilt
            why[sim.torso_on_floor()[rows]] = "torso_on_floor"
            why[(np.abs(rpy[:, 0]) > mt) | (np.abs(rpy[:, 1]) > mt)] = "flipped"
        why[wire] = "wire_limit"
        return why != None, why  # noqa: E711  (element-wise on an object array)

    def _observe(self, rows, rngs, ol) -> tuple[np.ndarray, np.ndarray]:
        """(obs (n, dim) float32 clipped to the Box, non-finite (n,) bool) for ``rows``;
        appends this step's measurement to each robot's latency buffer."""
        sim, c = self.sim, self.config
        motor = np.concatenate([sim.drum_position()[rows], sim.drum_velocity()[rows],
                                sim.wire_tension()[rows]], axis=1)
        if self._has_noise:
            motor = motor + self._noise(rows, rngs) * self._noise_std
        hist = self._obs_hist[rows]
        hist[:, :-1] = hist[:, 1:]
        hist[:, -1] = motor
        self._obs_hist[rows] = hist
        count = self._obs_count[rows] = self._obs_count[rows] + 1
        L = c.obs_latency_steps
        # the measurement obs_latency_steps ago, or the first one since reset
        motor = hist[np.arange(len(rows)), L + 1 - np.minimum(count, L + 1)]
        h = c.history_steps
        if h:  # the h observed measurements before this one (the first one, repeated,
            # right after reset), oldest first
            mh = self._motor_hist[rows]
            first = count == 1
            mh[first] = motor[first, None]
            past = mh.copy()
            mh[:, :-1] = mh[:, 1:]
            mh[:, -1] = motor
            self._motor_hist[rows] = mh
        pieces = {"drum_position": motor[:, :4], "drum_velocity": motor[:, 4:8],
                  "wire_tension": motor[:, 8:],
                  "gait_phase": gait_phase(self.plan.period, self.tau[rows]),
                  "open_loop_target": ol,
                  "previous_action": self.prev_action[rows]}
        if h:
            pieces.update(motor_history=past.reshape(len(rows), -1),
                          action_history=self._action_hist[rows].reshape(len(rows), -1))
        if c.privileged:
            vel = sim.torso_velocity()[rows]
            pieces.update(torso_height=sim.torso_pos()[rows, 2:3], torso_rpy=sim.torso_rpy()[rows],
                          torso_linear_velocity=vel[:, :3], torso_angular_velocity=vel[:, 3:],
                          foot_contact=sim.foot_contacts()[rows].astype(float),
                          leg_joint_angles=sim.leg_angles()[rows],
                          start_frame=np.stack([self._frame(rows)[1],
                                                self._heading_error(rows)], axis=1),
                          physics_params=self._physics[rows])
        obs = np.empty((len(rows), self.obs_dim), np.float32)
        for p in self.layout:
            obs[:, p["start"]:p["stop"]] = pieces[p["name"]]
        if c.mirror_half_cycle:
            m = self.mirrored[rows] = in_mirrored_half(self.plan.period, self.tau[rows])
            obs[m] = mirror_observation(self.layout, obs[m])
        bad = ~np.isfinite(obs).all(axis=1)
        return np.minimum(np.maximum(obs, self.obs_low), self.obs_high), bad

    def _push_action_history(self, rows, prev: np.ndarray) -> None:
        """The actions before the previous one, oldest first (zeros after reset)."""
        if self.config.history_steps:
            ah = self._action_hist[rows]
            ah[:, :-1] = ah[:, 1:]
            ah[:, -1] = prev
            self._action_hist[rows] = ah

    def _noise(self, rows, rngs) -> np.ndarray:
        """(n, 12) standard normal draws, this step's, from each robot's own generator."""
        pos = self._noise_pos[rows]
        for k in np.flatnonzero(pos >= NOISE_BLOCK):
            i = rows[k]
            self._noise_buf[i] = rngs[k].standard_normal((NOISE_BLOCK, N_MOTOR_OBS))
            pos[k] = 0
        z = self._noise_buf[rows, pos]
        self._noise_pos[rows] = pos + 1
        return z

    def _info(self, rows) -> dict:
        """Per-step info of ``rows``, (n, ...) arrays; positions in m, angles in rad."""
        sim = self.sim
        pos = sim.torso_pos()[rows]
        rpy = sim.torso_rpy()[rows]
        progress, lateral = self._frame(rows)
        swing = self.planned_feet(rows)[:, :, 1] > -GROUND_DEPTH + 0.005
        info = {"x_position": pos[:, 0], "y_position": pos[:, 1],
                "foot_error": self._foot_error(rows), "wire_tension": sim.wire_tension()[rows],
                "gait_time": self.tau[rows].copy(), "progress": progress, "lateral": lateral,
                "roll": rpy[:, 0], "pitch": rpy[:, 1], "yaw": rpy[:, 2],
                "swing_feet_on_floor": (swing & sim.foot_contacts()[rows]).sum(axis=1),
                "swing_feet_planned": swing.sum(axis=1)}
        if self.variant == "floor":
            info["tether_angles"] = sim.rwd_angles()[rows]
            info["tether_slack"] = sim.tether_slack()[rows]
        return info


def gait_phase(period: float, tau) -> np.ndarray:
    """(..., 2) cos and sin of the left side's gait phase at gait time(s) ``tau``."""
    ph = 2 * np.pi * np.asarray(tau, dtype=float) / period
    return np.stack([np.cos(ph), np.sin(ph)], axis=-1)


WIRE_MIRROR = [2, 3, 0, 1]  # left_1, left_2, right_1, right_2 -> right_1, right_2, left_1, ..


def in_mirrored_half(period: float, tau) -> np.ndarray:
    """Whether gait time(s) ``tau`` lie in the second half of the gait cycle, where a
    ``mirror_half_cycle`` policy sees the mirrored observation."""
    return np.asarray(tau, dtype=float) % period >= period / 2


def mirror_action(a: np.ndarray) -> np.ndarray:
    """The left/right mirror of actions (..., 4 or 6): wire residuals swapped side for
    side, the walking scale kept and the turn negated. An involution."""
    a = np.array(a, copy=True)
    a[..., :4] = a[..., WIRE_MIRROR]
    if a.shape[-1] == 6:
        a[..., 5] = -a[..., 5]
    return a


def mirror_observation(layout: list[dict], obs: np.ndarray) -> np.ndarray:
    """The left/right mirror of observations (..., dim) half a gait period on: every
    per-wire quantity swapped side for side, the gait phase moved by pi, actions mirrored
    (``mirror_action``). An involution. The simulation-only (privileged) slice is left
    physical, so that a critic that reads it knows which half it is in."""
    out = np.array(obs, copy=True)
    for p in layout:
        sl = slice(p["start"], p["stop"])
        x = obs[..., sl]
        name = p["name"]
        if name in ("drum_position", "drum_velocity", "wire_tension", "open_loop_target"):
            out[..., sl] = x[..., WIRE_MIRROR]
        elif name == "gait_phase":
            out[..., sl] = -x
        elif name == "previous_action":
            out[..., sl] = mirror_action(x)
        elif name == "motor_history":  # steps of drum pos (4), vel (4), tension (4)
            y = x.reshape(*x.shape[:-1], x.shape[-1] // 12, 3, 4)
            out[..., sl] = y[..., WIRE_MIRROR].reshape(x.shape)
        elif name == "action_history":
            k = _action_dim(layout)
            y = x.reshape(*x.shape[:-1], x.shape[-1] // k, k)
            out[..., sl] = mirror_action(y).reshape(x.shape)
        elif p["deployable"]:
            raise ValueError(f"observation piece {name!r} has no left/right mirror")
        # the simulation-only slice stays as it is: the critic sees the physical state
    return out


def _action_dim(layout: list[dict]) -> int:
    p = next(p for p in layout if p["name"] == "previous_action")
    return p["stop"] - p["start"]
