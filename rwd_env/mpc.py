"""A bound for the floor: what wire commands could do, planned on the true simulator.

The floor's counterpart of ``rwd_env.oracle``: controllers that read the true robot and
its true state, so they are bounds to set targets against, not deployable controllers.

* ``FloorCost``: the floor figures as named cost terms with weights (speed along the start
  heading up to a cap tied to the open loop's, |lateral|, heading error, roll and pitch,
  swing-drag, falls, tension above the safe limit), one function for a whole walk (the
  report, ``walk_cost``) and for a planning horizon (the planner). Every term is a mean or
  a rate over the steps it covers, so a walk that ends early (at the chain's end, or at a
  fall, which pays its own penalty) scores no lower for ending: the cost of a walk is that
  of its steps, not their sum.
* ``PredictiveSampling``: MuJoCo MPC's Predictive Sampling over the env's own core. Every
  ``replan_every`` control steps each robot's true state (physics, drum command path and
  latency buffer, gait clock: ``WireDriveCore.get_state``) is copied into ``samples``
  rows of a planner core with the robot's true physics; each row runs one candidate
  residual sequence (a linear spline over ``knots`` knots spanning ``horizon`` steps:
  the current plan shifted on, the zero residual (the open loop), and Gaussian
  perturbations of the plan) and the candidate of lowest ``FloorCost`` becomes the plan.
  All robots of an evaluation plan in one batched call per horizon step.
* ``PeriodicResidual`` and ``periodic_search``: the best fixed residual pattern in gait
  phase per robot (a Fourier series, the cross-entropy method over whole walks on that
  robot's true physics): what feedforward alone can do.

Both are ``rwd_env.evaluation.Controller`` s: ``rollout`` runs them on the same seeds, and
measures them with the same ``EpisodeMetrics``, as the open loop and every policy.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from gymnasium.utils import seeding

from rwd_env.envs.config import FLOOR_RESIDUAL_SCALE, EnvConfig, action_dim
from rwd_env.evaluation import Controller, rollout, still_walking
from rwd_env.params import WIRE_MAX_TENSION

# The open loop's floor figures over the walk on 100 randomised validation seeds
# (500000-500099; the paper's plan, layout s_curve_wide, measured with rollout): each
# cost term is over its open-loop value, so every term is 1 at the open loop on average.
# Regenerate: python -m rwd_env.experiments.floor_bound refs (18 s)
OPEN_LOOP_REFS = {
    "speed_cm_s": 0.856,  # free_speed_cm_s (sd 0.066 over the 100)
    "roll_rms_rad": 0.244,  # (sd 0.034)
    "pitch_rms_rad": 0.215,  # (sd 0.009)
    "drag_fraction": 0.323,  # (sd 0.011)
    "abs_lateral_m": 0.025,  # (sd 0.021)
    "heading_error_rad": 0.098,  # (sd 0.076)
}
# N: the safe limit, the env's tension term's threshold (120 N)
SAFE_TENSION_N = EnvConfig().safe_tension_fraction * WIRE_MAX_TENSION


def _check_weights(cost) -> None:
    """Every field of the cost dataclass ``cost`` is a finite number >= 0 (by name)."""
    for f in dataclasses.fields(cost):
        v = getattr(cost, f.name)
        if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) \
                or v < 0:
            raise ValueError(f"{type(cost).__name__}.{f.name} must be a finite number >= 0, "
                             f"got {v!r}")


def _balance_terms(fig: dict, refs: dict) -> dict:
    """The roll, pitch (RMS^2 over ref^2) and swing-drag (over ref) terms of ``fig``."""
    return {"roll": (np.asarray(fig["roll_rms_rad"]) / refs["roll_rms_rad"]) ** 2,
            "pitch": (np.asarray(fig["pitch_rms_rad"]) / refs["pitch_rms_rad"]) ** 2,
            "drag": np.asarray(fig["drag_fraction"]) / refs["drag_fraction"]}


def _limit_terms(fig: dict, safe_tension_N: float) -> dict:
    """The hard limits' terms of ``fig``: 1 + the peak tension's excess over the safe one
    (over it) where it passes it, else 0; 1 on a fall."""
    peak = np.asarray(fig["peak_tension_N"], dtype=float)
    return {"tension": np.where(peak > safe_tension_N,
                                1.0 + (peak - safe_tension_N) / safe_tension_N, 0.0),
            "fall": np.asarray(fig["fell"], dtype=float)}


@dataclass(frozen=True)
class FloorCost:
    """Weights of the floor's cost terms; ``terms`` gives them unweighted, each over its
    open-loop value (``OPEN_LOOP_REFS``): 1 is the open loop's figure."""

    speed: float = 0.5  # x -min(speed, speed_cap x ref) / ref, speed along the start heading
    speed_cap: float = 4.0  # x the open loop's speed: the speed term pays no more above it
    roll: float = 1.0  # x roll RMS^2 / ref^2
    pitch: float = 1.0  # x pitch RMS^2 / ref^2
    drag: float = 1.0  # x swing-drag fraction / ref
    lateral: float = 0.5  # x |lateral| where the steps end / ref
    heading: float = 0.5  # x |heading error| where the steps end / ref
    # hard limits: any step above the safe tension, or a fall, costs more than any
    # walk within them can (a constraint, not a trade)
    tension: float = 100.0  # x (1 + (peak - safe) / safe) where peak > safe
    fall: float = 1000.0  # x 1 on a fall (flipped, torso down, wire limit, sim error)
    safe_tension_N: float = SAFE_TENSION_N

    def __post_init__(self) -> None:
        _check_weights(self)

    def terms(self, fig: dict, refs: dict | None = None) -> dict:
        """Unweighted terms (each (n,) or a float) of figures ``fig`` with the keys of an
        ``EpisodeMetrics`` floor episode: ``free_speed_cm_s`` (or ``speed_cm_s``),
        ``roll_rms_rad``, ``pitch_rms_rad``, ``drag_fraction``, ``abs_lateral_m``,
        ``heading_error_rad``, ``fell``, ``peak_tension_N``."""
        r = OPEN_LOOP_REFS if refs is None else refs
        speed = np.asarray(fig.get("speed_cm_s", fig.get("free_speed_cm_s")), dtype=float)
        return {
            "speed": -np.minimum(speed / r["speed_cm_s"], self.speed_cap),
            **_balance_terms(fig, r),
            "lateral": np.asarray(fig["abs_lateral_m"]) / r["abs_lateral_m"],
            "heading": np.asarray(fig["heading_error_rad"]) / r["heading_error_rad"],
            **_limit_terms(fig, self.safe_tension_N),
        }

    def total(self, fig: dict, refs: dict | None = None):
        """The weighted sum of ``terms``."""
        return sum(getattr(self, k) * v for k, v in self.terms(fig, refs).items())


def walk_cost(episode: dict, cost: FloorCost | None = None) -> float:
    """The ``FloorCost`` of one walk's ``EpisodeMetrics`` figures (the bound's own cost,
    on which it must beat every controller on every robot)."""
    return float((cost or FloorCost()).total(episode))


def _knot_times(horizon: int, knots: int) -> np.ndarray:
    return np.linspace(0.0, horizon - 1, knots)


def spline_actions(values: np.ndarray, horizon: int) -> np.ndarray:
    """(..., horizon, d) actions of linear splines through knot ``values`` (..., knots, d)
    spread evenly over the horizon's steps 0 .. horizon - 1."""
    kt = _knot_times(horizon, values.shape[-2])
    t = np.arange(horizon, dtype=float)
    j = np.minimum(np.searchsorted(kt, t, side="right") - 1, len(kt) - 2)
    w = ((t - kt[j]) / (kt[j + 1] - kt[j]))[:, None]
    return values[..., j, :] * (1 - w) + values[..., j + 1, :] * w


def shift_knots(values: np.ndarray, horizon: int, steps: int) -> np.ndarray:
    """Knot values of the spline ``values`` (..., knots, d) moved on by ``steps`` (the
    part past its end holds the last value)."""
    kt = _knot_times(horizon, values.shape[-2])
    a = spline_actions(values, horizon)
    at = np.minimum(np.round(kt + steps).astype(int), horizon - 1)
    return a[..., at, :]


def repeat_state(saved: dict, idx: Sequence[int]) -> dict:
    """A ``WireDriveCore.get_state`` result of robots ``idx`` of it (repeats allowed)."""
    idx = np.asarray(idx, dtype=np.int64)

    def take(v):
        if isinstance(v, dict):
            return {k: take(x) for k, x in v.items()}
        if isinstance(v, np.ndarray):
            return v[idx]
        return [v[i] for i in idx]

    return {k: (v if k == "layout" else take(v)) for k, v in saved.items()}


def _planner_config(config: EnvConfig) -> EnvConfig:
    """The evaluated robots' config for the planner's copies: the same physics path and
    action contract, nothing drawn (each copy gets its robot's physics and state)."""
    return dataclasses.replace(config, domain_randomization=False, privileged=False,
                               history_steps=0, obs_latency_steps=0, mirror_half_cycle=False,
                               obs_noise_drum_pos=0.0, obs_noise_drum_vel=0.0,
                               obs_noise_tension=0.0, robot_features=False,
                               identified_robot=False)


def planner_copies(core, copies: int, num_threads: int | None = None):
    """A planner core of ``copies`` rows per robot of ``core`` (robot i's in the block
    i x copies ...), each with its robot's physics and the evaluated robots' contract
    (``_planner_config``), reset with one generator a row; returns (planner, generators).
    A copy gets its robot's state by ``set_state`` (``repeat_state``)."""
    from rwd_env.envs.core import WireDriveCore

    planner = WireDriveCore(_planner_config(core.config), core.n * copies, num_threads)
    planner.corrected = core.corrected
    rows = np.arange(core.n * copies)
    rngs = [seeding.np_random(0)[0] for _ in rows]
    planner.reset(rows, rngs, params=[p for p in core.params for _ in range(copies)])
    return planner, rngs


class _Horizon:
    """The figures of one horizon per planner row, from the info of each step."""

    def __init__(self, n: int, progress0: np.ndarray, pose0: np.ndarray | None = None):
        self.n = n
        # torso poses (x, y, yaw) where the horizon starts and where it has got to: the
        # commanded walk's figures (CommandCost)
        self.pose0 = np.zeros((n, 3)) if pose0 is None else np.asarray(pose0, dtype=float)
        self.pose = self.pose0.copy()
        self.steps = np.zeros(n)
        self.rp = np.zeros((n, 2))
        self.drag = np.zeros(n)
        self.swing = np.zeros(n)
        self.peak = np.zeros(n)
        self.fell = np.zeros(n, dtype=bool)
        self.progress0 = progress0
        self.progress = progress0.copy()
        self.lateral = np.zeros(n)
        self.heading = np.zeros(n)

    def add(self, rows: np.ndarray, info: dict, terminated: np.ndarray) -> None:
        ok = ~info["sim_error"]
        r = rows[ok]
        self.steps[rows] += 1
        self.rp[r] += np.stack([info["roll"], info["pitch"]], axis=1)[ok] ** 2
        self.drag[r] += info["swing_feet_on_floor"][ok]
        self.swing[r] += info["swing_feet_planned"][ok]
        self.peak[r] = np.maximum(self.peak[r], info["wire_tension"][ok].max(axis=1))
        self.progress[r] = info["progress"][ok]
        self.lateral[r] = info["lateral"][ok]
        self.heading[r] = info["heading_error"][ok]
        self.pose[r] = np.stack([info["x_position"], info["y_position"], info["yaw"]],
                                axis=1)[ok]
        self.fell[rows] |= terminated

    def figures(self, dt: float) -> dict:
        from rwd_env.operator import wrap

        s = np.maximum(self.steps, 1)
        last = self.pose.copy()  # the yaw unwrapped against the start's (< pi in a horizon)
        last[:, 2] = self.pose0[:, 2] + wrap(self.pose[:, 2] - self.pose0[:, 2])
        return {"speed_cm_s": 100 * (self.progress - self.progress0) / (s * dt),
                "end_pose": last,
                "roll_rms_rad": np.sqrt(self.rp[:, 0] / s),
                "pitch_rms_rad": np.sqrt(self.rp[:, 1] / s),
                "drag_fraction": self.drag / np.maximum(self.swing, 1),
                "abs_lateral_m": np.abs(self.lateral),
                "heading_error_rad": np.abs(self.heading),
                "fell": self.fell.astype(float), "peak_tension_N": self.peak}


class PredictiveSampling(Controller):
    """Sampling-based MPC on the true simulator (see the module docstring): the bound.

    ``residual_scale`` (m per unit action) and ``gait_modulation`` are its action
    contract (it brings them to the evaluation as a policy brings its own); ``samples``
    candidates a re-plan (the current plan and the open loop among them), ``horizon``
    control steps, ``knots`` spline knots, ``noise`` the perturbations' standard deviation
    in action units, re-planned every ``replan_every`` steps; ``seed`` seeds its sampling
    (a stream per robot of the batch).
    """

    def __init__(self, residual_scale: float = FLOOR_RESIDUAL_SCALE,
                 gait_modulation: bool = True, samples: int = 16, horizon: int = 50,
                 knots: int = 4, noise: float = 0.3,
                 replan_every: int = 5, cost: FloorCost | None = None, seed: int = 0,
                 num_threads: int | None = None, name: str = "mpc"):
        for k, v, lo in (("samples", samples, 3), ("horizon", horizon, 2), ("knots", knots, 2),
                         ("replan_every", replan_every, 1)):
            if not (isinstance(v, int | np.integer) and v >= lo):
                raise ValueError(f"{k} must be an int >= {lo}, got {v!r}")
        if replan_every > horizon:
            raise ValueError(f"replan_every ({replan_every}) must not exceed the horizon "
                             f"({horizon})")
        if not (np.isfinite(noise) and noise > 0):
            raise ValueError(f"noise must be > 0 (action units), got {noise!r}")
        super().__init__(None)
        self.name = name
        self.residual_scale, self.gait_modulation = float(residual_scale), bool(gait_modulation)
        self.samples, self.horizon, self.knots = int(samples), int(horizon), int(knots)
        self.noise, self.replan_every = float(noise), int(replan_every)
        self.cost = cost or FloorCost()
        self.seed = int(seed)
        self.num_threads = num_threads
        self.core = None
        self.planner_steps = 0  # robot-steps simulated by the planner (its cost)

    def env_kwargs(self) -> dict:
        return {"residual_scale": self.residual_scale, "gait_modulation": self.gait_modulation}

    def bind(self, core) -> None:
        if core.config.task != "floor":
            raise ValueError("PredictiveSampling plans floor walks (task 'floor')")
        self.core = core
        self.planner = None
        self.t = 0
        self.dim = action_dim(core.config)
        self.plan = np.zeros((core.n, self.knots, self.dim))
        # one sampling stream per robot of the batch: robot i's walk does not depend on
        # which other robots plan beside it
        self.rngs = [np.random.default_rng((self.seed, i)) for i in range(core.n)]
        self._last_steps = None

    def _setup(self) -> None:
        """The planner core: ``samples`` rows per robot, each with the robot's physics."""
        self.planner, self._rngs = planner_copies(self.core, self.samples, self.num_threads)

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        core = self.core
        if core is None:
            raise RuntimeError("PredictiveSampling needs bind(core) before act")
        if self.planner is None:
            self._setup()
        # the robots still walking: alive and stepped since the last call (rollout steps
        # no robot whose episode ended)
        going, self._last_steps = still_walking(core, self._last_steps)
        if self.t % self.replan_every == 0 and going.any():
            self._replan(np.flatnonzero(going))
        k = self.t % self.replan_every
        a = spline_actions(self.plan, self.horizon)[:, k]
        self.t += 1
        return a.astype(np.float32)

    def horizon_cost(self, fig: dict, robots: np.ndarray) -> np.ndarray:
        """(n x samples,) costs of the candidates' horizon figures ``fig`` of ``robots``
        (each robot's ``samples`` rows in a block)."""
        return np.asarray(self.cost.total(fig), dtype=float)

    def _replan(self, robots: np.ndarray) -> None:
        """New plans for ``robots`` from their current true states."""
        core, P, K, H = self.core, self.planner, self.samples, self.horizon
        if self.t:  # the plan moves on by the steps run since the last re-plan
            self.plan[robots] = shift_knots(self.plan[robots], H, self.replan_every)
        n = len(robots)
        cand = np.repeat(self.plan[robots][:, None], K, axis=1)  # (n, K, knots, d)
        cand[:, 1] = 0.0  # the open loop
        cand[:, 2:] += self.noise * np.stack([
            self.rngs[i].standard_normal((K - 2, self.knots, self.dim)) for i in robots])
        cand = np.clip(cand, -1.0, 1.0)
        acts = spline_actions(cand.reshape(n * K, self.knots, self.dim), H)  # (nK, H, d)
        rows = (robots[:, None] * K + np.arange(K)).ravel()
        saved = core.get_state(robots)
        P.set_state(rows, repeat_state(saved, np.repeat(np.arange(n), K)))
        prog0 = np.repeat(core._step_values(robots)["progress"], K)
        from rwd_env.operator import planar_pose

        hz = _Horizon(n * K, prog0, np.repeat(planar_pose(core.sim)[robots], K, axis=0))
        live = np.ones(n * K, dtype=bool)
        for t in range(H):
            idx = np.flatnonzero(live)
            if not len(idx):
                break
            _, _, term, info = P.step(acts[idx, t], rows[idx], [self._rngs[r] for r in rows[idx]])
            self.planner_steps += len(idx)
            hz.add(idx, info, term | info["sim_error"])
            live[idx] &= ~(term | info["sim_error"] | info["tether_taut"])
        c = self.horizon_cost(hz.figures(core.config.control_dt), robots).reshape(n, K)
        best = np.argmin(c, axis=1)
        self.plan[robots] = cand[np.arange(n), best]


@dataclass(frozen=True)
class CommandCost:
    """Weights of a planning horizon's cost when the robot walks to a command (the
    steering bound, ``CommandSampling``): where the torso ends the horizon against where
    a walker that follows the command exactly would be (a reference pose: x, y, yaw),
    each error over its scale; the balance terms as ``FloorCost``'s (over the open loop's
    figures) and the same hard limits on tension and falls. A pose, not a speed: the
    trot's period is 4.4 s and the open loop's torso sways about 5 cm (RMS) about its
    mean over a period (``rwd_env.experiments.gait_sway``), so a speed over a one-second
    horizon measures the sway, while a pose error against a reference that runs on at the
    command does not grow with it."""

    position: float = 1.0  # x (|torso xy - reference xy| / position_scale)^2
    position_scale: float = 0.01  # m
    heading: float = 1.0  # x (wrap(yaw - reference yaw) / heading_scale)^2
    heading_scale: float = 0.05  # rad
    roll: float = 0.25  # x roll RMS^2 / ref^2
    pitch: float = 0.25  # x pitch RMS^2 / ref^2
    drag: float = 0.25  # x swing-drag fraction / ref
    tension: float = 100.0  # x (1 + (peak - safe) / safe) where peak > safe
    fall: float = 1000.0  # x 1 on a fall
    safe_tension_N: float = SAFE_TENSION_N

    def __post_init__(self) -> None:
        _check_weights(self)
        for name in ("position_scale", "heading_scale"):
            if getattr(self, name) <= 0:
                raise ValueError(f"CommandCost.{name} must be > 0, got {getattr(self, name)!r}")

    def terms(self, fig: dict, target: np.ndarray) -> dict:
        """Unweighted terms (n,) of horizon figures ``fig`` (``_Horizon.figures``: its
        ``end_pose`` (n, 3)) against reference poses ``target`` (n, 3: x, y m, yaw rad)."""
        from rwd_env.operator import wrap

        end, target = np.asarray(fig["end_pose"], dtype=float), np.asarray(target, dtype=float)
        return {
            "position": (np.hypot(end[:, 0] - target[:, 0], end[:, 1] - target[:, 1])
                         / self.position_scale) ** 2,
            "heading": (wrap(end[:, 2] - target[:, 2]) / self.heading_scale) ** 2,
            **_balance_terms(fig, OPEN_LOOP_REFS),
            **_limit_terms(fig, self.safe_tension_N),
        }

    def total(self, fig: dict, target: np.ndarray):
        """The weighted sum of ``terms``."""
        return sum(getattr(self, k) * v for k, v in self.terms(fig, target).items())


def advance_pose(pose: np.ndarray, command: np.ndarray, seconds: float) -> np.ndarray:
    """Poses (n, 3: x, y, yaw) after ``seconds`` of walking exactly at ``command`` (n, 2:
    forward m/s along the heading, yaw rate rad/s): a unicycle, exact (arcs)."""
    pose, command = np.asarray(pose, dtype=float), np.asarray(command, dtype=float)
    v, w = command[:, 0], command[:, 1]
    yaw0 = pose[:, 2]
    yaw1 = yaw0 + w * seconds
    small = np.abs(w * seconds) < 1e-9
    ws = np.where(small, 1.0, w)
    dx = np.where(small, v * seconds * np.cos(yaw0), v * (np.sin(yaw1) - np.sin(yaw0)) / ws)
    dy = np.where(small, v * seconds * np.sin(yaw0), -v * (np.cos(yaw1) - np.cos(yaw0)) / ws)
    return np.stack([pose[:, 0] + dx, pose[:, 1] + dy, yaw1], axis=1)


# the steering bound's gait modulation: walking scales 0.01-1.99 and turns up to 0.99 either
# way (goal_walk's OpenLoopSteering takes the same), so that it can slow the trot to a near
# standstill at a goal: at the env's default 0.5 the trot never runs below half its pace
STEER_MODULATION = 0.99


class CommandSampling(PredictiveSampling):
    """``PredictiveSampling`` walking to the command set on the core
    (``WireDriveCore.set_command``: an operator's, or a fixed one) with ``CommandCost``:
    the steering bound, what wire commands can do for commanded walking. It reads the
    true robot and state as ``PredictiveSampling`` does, so it is a bound, not a
    deployable controller.

    Each robot keeps a reference pose that walks exactly at the command in force (from
    the torso's pose at the first step); a re-plan scores each candidate by where it
    leaves the torso against the reference run on over the horizon. The reference is
    held on a leash (``leash_m``, ``leash_rad`` from the torso): a command the robot
    cannot follow leaves it at most that far ahead, not ever further. It is a
    command-conditioned controller (``cfg.commands``): ``goal_walk`` and
    ``command_tracking`` steer it as they steer a policy, over the env's command ranges
    (or those given), with the gait modulated by up to ``modulation_scale``
    (``STEER_MODULATION``). ``wire_speed_limit`` (m/s; ``EnvConfig.wire_speed_limit``)
    walks it, and its planner's copies, under the deployable stack's limit on the wire
    command's speed; the name then ends ``_wire<limit>``."""

    def __init__(self, *, cost: CommandCost | None = None, leash_m: float = 0.03,
                 leash_rad: float = 0.1, modulation_scale: float = STEER_MODULATION,
                 command_forward_max: float | None = None,
                 command_yaw_rate_max: float | None = None,
                 wire_speed_limit: float | None = None, name: str | None = None,
                 **kwargs):
        if "cost" in kwargs:
            raise TypeError("cost is a CommandCost")
        for k, v in (("leash_m", leash_m), ("leash_rad", leash_rad)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{k} must be > 0, got {v!r}")
        if name is None:
            name = "mpc_command" + ("" if wire_speed_limit is None
                                    else f"_wire{wire_speed_limit:g}")
        super().__init__(name=name, **kwargs)
        self.cost = cost or CommandCost()
        self.leash_m, self.leash_rad = float(leash_m), float(leash_rad)
        base = EnvConfig(task="floor")
        self.cfg = EnvConfig(
            task="floor", residual_scale=self.residual_scale,
            gait_modulation=self.gait_modulation, modulation_scale=modulation_scale,
            commands=True,
            command_forward_max=base.command_forward_max if command_forward_max is None
            else command_forward_max,
            command_yaw_rate_max=base.command_yaw_rate_max if command_yaw_rate_max is None
            else command_yaw_rate_max,
            wire_speed_limit=wire_speed_limit)  # refused here if bad

    def env_kwargs(self) -> dict:
        from rwd_env.envs.config import policy_options

        return policy_options(self.cfg)

    def bind(self, core) -> None:
        if not core.config.commands:
            raise ValueError("CommandSampling walks to commands: the env needs commands=True")
        super().bind(core)
        self.ref = None

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        from rwd_env.operator import planar_pose, wrap

        if self.core is None:
            raise RuntimeError("CommandSampling needs bind(core) before act")
        pose = planar_pose(self.core.sim)
        if self.ref is None:
            self.ref = pose.copy()
        else:  # the reference walked the last period at the command then in force
            self.ref = advance_pose(self.ref, self._last_command, self.core.config.control_dt)
        # the leash: at most leash_m and leash_rad from the torso
        d = self.ref[:, :2] - pose[:, :2]
        dist = np.hypot(d[:, 0], d[:, 1])
        k = np.minimum(1.0, self.leash_m / np.maximum(dist, 1e-12))
        self.ref[:, :2] = pose[:, :2] + d * k[:, None]
        e = wrap(self.ref[:, 2] - pose[:, 2])
        self.ref[:, 2] = pose[:, 2] + np.clip(e, -self.leash_rad, self.leash_rad)
        self._last_command = self.core.command.copy()
        return super().act(obs, act_dim)

    def horizon_cost(self, fig: dict, robots: np.ndarray) -> np.ndarray:
        dt = self.core.config.control_dt
        target = advance_pose(self.ref[robots], self.core.command[robots], self.horizon * dt)
        return np.asarray(self.cost.total(fig, np.repeat(target, self.samples, axis=0)),
                          dtype=float)


class PeriodicResidual(Controller):
    """A fixed residual pattern in gait phase per robot: robot i's action entry j at gait
    phase phi (the left side's, in cycles) is ``coeffs[i, j, 0] + sum_h coeffs[i, j, 2h-1]
    cos(2 pi h phi) + coeffs[i, j, 2h] sin(2 pi h phi)``, clipped to [-1, 1]."""

    def __init__(self, coeffs: np.ndarray, residual_scale: float = FLOOR_RESIDUAL_SCALE,
                 gait_modulation: bool = True, name: str = "periodic"):
        coeffs = np.asarray(coeffs, dtype=float)
        d = 6 if gait_modulation else 4
        if coeffs.ndim != 3 or coeffs.shape[1] != d or coeffs.shape[2] % 2 != 1:
            raise ValueError(f"coeffs must be (robots, {d}, 1 + 2 x harmonics), got "
                             f"{coeffs.shape}")
        if not np.all(np.isfinite(coeffs)):
            raise ValueError("coeffs must be finite")
        super().__init__(None)
        self.name = name
        self.coeffs = coeffs
        self.residual_scale, self.gait_modulation = float(residual_scale), bool(gait_modulation)
        self.core = None

    def env_kwargs(self) -> dict:
        return {"residual_scale": self.residual_scale, "gait_modulation": self.gait_modulation}

    def bind(self, core) -> None:
        if core.n != len(self.coeffs):
            raise ValueError(f"PeriodicResidual has patterns for {len(self.coeffs)} robots, "
                             f"the rollout runs {core.n}")
        self.core = core

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        phi = self.core.tau / self.core.plan.period
        return periodic_actions(self.coeffs, phi).astype(np.float32)


def periodic_actions(coeffs: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """(n, d) actions of Fourier patterns ``coeffs`` (n, d, 1 + 2h) at phases ``phi`` (n,)
    in cycles, clipped to [-1, 1]."""
    h = (coeffs.shape[2] - 1) // 2
    k = 2 * np.pi * np.arange(1, h + 1)[None, :] * np.asarray(phi)[:, None]  # (n, h)
    basis = np.concatenate([np.ones((len(k), 1)), np.stack([np.cos(k), np.sin(k)],
                                                           axis=2).reshape(len(k), -1)], axis=1)
    return np.clip((coeffs * basis[:, None, :]).sum(axis=2), -1.0, 1.0)


def periodic_search(config: EnvConfig, seeds: Sequence[int], steps: int, *,
                    residual_scale: float = FLOOR_RESIDUAL_SCALE,
                    gait_modulation: bool = True,
                    harmonics: int = 2, samples: int = 16, rounds: int = 8,
                    elite: int | None = None, init_std: float = 0.4, cost: FloorCost | None = None,
                    seed: int = 0, num_threads: int | None = None,
                    log=None) -> dict:
    """The best ``PeriodicResidual`` for each robot of ``seeds`` (its episode of
    ``config``), by the cross-entropy method on the robot's own walks: each round
    ``samples`` patterns per robot walk side by side (the round's mean and, in the first
    round, the zero pattern, which is the open loop, among them), the ``elite`` (default
    a quarter) of lowest ``walk_cost`` set the next mean and spread. Returns {"coeffs":
    (robots, d, 1 + 2h) the best pattern found per robot, "cost": (robots,) its walk cost,
    "history": the best cost per round, "robot_steps": steps simulated}."""
    cost = cost or FloorCost()
    elite = max(1, samples // 4) if elite is None else elite
    if not (isinstance(samples, int) and samples >= 3 and 1 <= elite < samples):
        raise ValueError(f"need samples >= 3 and 1 <= elite < samples, got {samples}, {elite}")
    R, K = len(seeds), samples
    d = 6 if gait_modulation else 4
    m = 1 + 2 * harmonics
    rng = np.random.default_rng(seed)
    mean = np.zeros((R, d, m))
    std = np.full((R, d, m), init_std)
    best = np.zeros((R, d, m))
    best_cost = np.full(R, np.inf)
    history, robot_steps = [], 0
    cfg = dataclasses.replace(config, residual_scale=residual_scale,
                              gait_modulation=gait_modulation)
    rep = [s for s in seeds for _ in range(K)]
    for r in range(rounds):
        cand = mean[:, None] + std[:, None] * rng.standard_normal((R, K, d, m))
        cand[:, 0] = mean
        if r == 0:
            cand[:, 1] = 0.0
        cand = np.clip(cand, -1.5, 1.5)
        ctrl = PeriodicResidual(cand.reshape(R * K, d, m), residual_scale, gait_modulation)
        res = rollout(cfg, steps, seeds=rep, controller=ctrl, num_threads=num_threads)
        eps = res["episodes"]
        robot_steps += sum(e["steps"] for e in eps)
        c = np.array([walk_cost(e, cost) for e in eps]).reshape(R, K)
        order = np.argsort(c, axis=1)
        top = cand[np.arange(R)[:, None], order[:, :elite]]  # (R, elite, d, m)
        mean = 0.3 * mean + 0.7 * top.mean(axis=1)
        std = np.maximum(0.3 * std + 0.7 * top.std(axis=1), 0.02)
        i_best = order[:, 0]
        better = c[np.arange(R), i_best] < best_cost
        best[better] = cand[np.arange(R), i_best][better]
        best_cost[better] = c[np.arange(R), i_best][better]
        history.append(best_cost.tolist())
        if log is not None:
            log(f"periodic round {r + 1}/{rounds}: mean best cost {best_cost.mean():.3f}")
    return {"coeffs": best, "cost": best_cost, "history": history, "robot_steps": robot_steps}
