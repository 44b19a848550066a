"""Episodes of many robots side by side, and their metrics from the env's info alone.

``rollout`` runs N robots of one ``EnvConfig`` from reset in one ``WireDriveCore`` (the
vector env's core, so robot i with seed s + i is ``gymnasium.make``'s episode with that
seed, bit for bit), each robot on its own seed or its own ``PhysicsParams``, with actions
from a ``Controller`` (``OpenLoop``: the zero residual, which is the paper's open loop
exactly). ``EpisodeMetrics`` turns the info arrays of every step into per-episode
metrics, the same for the evaluation (``training/evaluate.py``), the calibration and the
reproductions (``rwd_env.experiments``) and the probes. Nothing here reads the core's
simulation: only ``info``.

Seeds come from two disjoint ranges: ``validation`` (``VALIDATION_SEED`` + i) for every
choice (checkpoint, config, reward weight, which run to commit) and ``test``
(``TEST_SEED`` + i) only for the reported table. Training never sees either (train.py
seeds its envs from the config's seed, its evaluations from seed + 10000).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rwd_env import names
from rwd_env.envs.config import TAUT_SLACK, EnvConfig, action_dim, policy_options
from rwd_env.params import PhysicsParams

VALIDATION_SEED = 500_000  # first seed of the validation range
TEST_SEED = 900_000  # first seed of the test range
SPLITS = {"validation": VALIDATION_SEED, "test": TEST_SEED}
MAX_BATCH = 128  # episodes stepped side by side
TETHER_END_SLACK = TAUT_SLACK  # m: the chain counts as straight below this slack
MIDAIR_SKIP = 0.2  # fraction of a midair episode left out of the foot RMS (start transient)

FLOOR_METRICS = [  # key, label, unit, better
    # the walk ends where the chain is straight (EnvConfig.tether_taut_slack; the room,
    # rwd_env.tether.walking_room) or at 30 s: the speed along the start heading until
    # then, how often the walk reached the chain's end, and the rest over the walk
    ("free_speed_cm_s", "speed along start heading over the walk", "cm/s", "higher"),
    ("progress_m", "progress along start heading", "m", "context: capped by the room"),
    ("reached_chain", "walks that reached the chain's end", "fraction",
     "context: the room"),
    ("lateral_m", "signed lateral offset", "m", "closer to 0"),
    ("abs_lateral_m", "abs lateral offset", "m", "lower"),
    ("heading_error_rad", "abs final heading error", "rad", "lower"),
    ("roll_rms_rad", "roll RMS", "rad", "lower"),
    ("pitch_rms_rad", "pitch RMS", "rad", "lower"),
    ("drag_fraction", "swing-drag fraction", "-", "lower"),
    ("fell", "falls", "fraction", "lower"),
    ("peak_tension_N", "peak wire tension", "N", "lower"),
]
MIDAIR_METRICS = [
    ("foot_rms_mm", "foot RMS (all legs)", "mm", "lower"),
    *[(f"foot_rms_{leg}_mm", f"foot RMS {leg}", "mm", "lower") for leg in names.LEGS],
    ("peak_tension_N", "peak wire tension", "N", "lower"),
]


def env_id_task(env_id: str) -> str:
    """The task ("floor" or "midair") of a registered env id."""
    import gymnasium as gym

    import rwd_env  # noqa: F401  (registers the ids)

    if env_id not in gym.registry:
        raise ValueError(f"env id {env_id!r} does not exist")
    return gym.spec(env_id).kwargs["task"]


def episode_steps(env_id: str) -> int:
    """Control periods of one whole episode of a registered env id (its time limit)."""
    import gymnasium as gym

    env_id_task(env_id)  # registers the ids, names an unknown one
    return int(gym.spec(env_id).max_episode_steps)


class Controller:
    """What acts on the robots during a rollout: the open loop (``run_dir`` None), a
    trained policy (``policies/<run>``) or a checkpoint zip in its ``checkpoints/``."""

    def __init__(self, run_dir: Path | None = None):
        self.name = "open_loop" if run_dir is None else Path(run_dir).name
        self.run_dir = run_dir
        self.cfg: EnvConfig | None = None
        if run_dir is not None and Path(run_dir).suffix == ".zip":
            self._load_checkpoint(Path(run_dir))
        elif run_dir is not None:
            from rwd_env.export import load_policy

            self.model, self.vn, self.cfg = load_policy(Path(run_dir))

    def _load_checkpoint(self, ck: Path) -> None:
        """A checkpoint zip from policies/<run>/checkpoints/, its statistics beside it and
        the run's env_config.json (to choose a checkpoint on the validation seeds)."""
        import pickle

        from stable_baselines3 import PPO

        from rwd_env.export import CHECKPOINT_RE, PolicyFileError, checkpoint_statistics

        vn = checkpoint_statistics(ck)
        cfg = ck.parent.parent / "env_config.json"
        if not (ck.is_file() and vn is not None and vn.is_file() and cfg.is_file()):
            raise PolicyFileError(f"{ck}: expected a checkpoint <prefix>_<steps>_steps.zip "
                                  f"with its vecnormalize pickle beside it and the run's "
                                  f"env_config.json two levels up")
        self.name = f"{ck.parent.parent.name}@{CHECKPOINT_RE.match(ck.name)['steps']}"
        self.model = PPO.load(str(ck), device="cpu")
        with open(vn, "rb") as f:
            self.vn = pickle.load(f)
        self.cfg = EnvConfig.from_dict(json.loads(cfg.read_text()))

    def env_kwargs(self) -> dict:
        """The env options this controller brings (``policy_options``: what the policy
        sees and how its action acts); physics, randomisation, rewards and terminations
        are the evaluation's, the same for every controller, so that the pairing holds."""
        return {} if self.cfg is None else policy_options(self.cfg)

    def bind(self, core) -> None:
        """Called with the batched core before its episodes start; a controller that needs
        the robots' parameters (an oracle) keeps it."""

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        """Actions (N, act_dim) for observations (N, dim) of every robot of the batch."""
        if self.run_dir is None:
            return np.zeros((len(obs), act_dim), np.float32)
        from rwd_env.export import sb3_action

        return sb3_action(self.model, self.vn, obs)


class ClockGoverned(Controller):
    """A command policy (``Controller``) with its gait clock governed by
    ``rwd_env.envs.action.clock_floor`` at ``floor`` (a walking scale) under the commands
    the env draws (the core's ``command`` in force), as ``goal_walk --clock-floor`` and
    the runner's ``--clock-floor`` govern it; named ``<policy>_clock<floor>``."""

    def __init__(self, inner: Controller, floor: float):
        from rwd_env.envs.action import clock_floor, clock_floor_action

        self.inner, self.floor, self._govern = inner, floor, clock_floor
        self.name, self.run_dir, self.cfg = f"{inner.name}_clock{floor:g}", inner.run_dir, \
            inner.cfg
        if self.cfg is None:
            raise ValueError("--clock-floor governs a command policy, not the open loop")
        clock_floor_action(self.cfg, floor)  # refused if bad

    def env_kwargs(self) -> dict:
        return self.inner.env_kwargs()

    def bind(self, core) -> None:
        self.core = core
        self.inner.bind(core)

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        return self._govern(self.cfg, self.inner.act(obs, act_dim), self.core.command,
                            self.floor)


class StopHeld(Controller):
    """A command policy (``Controller``, with gait modulation) walked with
    ``EnvConfig.stop_hold``: at a zero drawn command, after it has been asked to move, the
    wires are held where they were (``rwd_env.envs.action.stop_hold``), as ``goal_walk
    --stop-hold`` and the runner's ``--stop-hold`` hold them; named ``<policy>_hold``."""

    def __init__(self, inner: Controller):
        cfg = inner.cfg
        if cfg is None or not cfg.commands:
            raise ValueError("--stop-hold holds a command policy's stop, not the open loop or a "
                             "policy without commands")
        if not cfg.gait_modulation:
            raise ValueError(f"{inner.name} has no gait modulation: --stop-hold holds the "
                             f"wires with the gait clock at its slowest")
        self.inner, self.cfg, self.run_dir = inner, cfg, inner.run_dir
        self.name = f"{inner.name}_hold"

    def env_kwargs(self) -> dict:
        return {**self.inner.env_kwargs(), "stop_hold": True}

    def bind(self, core) -> None:
        self.inner.bind(core)

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        return self.inner.act(obs, act_dim)


class WireSpeedLimited(Controller):
    """A policy (``Controller``) walked with ``EnvConfig.wire_speed_limit`` at ``limit``
    (m/s): each wire command moves at most that far a second from the last, as the
    runner's ``--wire-speed-limit`` moves it; named ``<policy>_wire<limit>``."""

    def __init__(self, inner: Controller, limit: float):
        if inner.cfg is None:
            raise ValueError("--wire-speed-limit limits a policy's wire commands, not the "
                             "open loop's (the baseline every policy is paired with)")
        from dataclasses import replace

        self.inner, self.run_dir = inner, inner.run_dir
        self.cfg = replace(inner.cfg, wire_speed_limit=limit)  # refused here if bad
        self.name = f"{inner.name}_wire{limit:g}"

    def env_kwargs(self) -> dict:
        return {**self.inner.env_kwargs(), "wire_speed_limit": self.cfg.wire_speed_limit}

    def bind(self, core) -> None:
        self.inner.bind(core)

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        return self.inner.act(obs, act_dim)


def still_walking(core, last_steps: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """For a controller's ``act`` inside ``rollout``: (n,) bool, the robots of ``core``
    still walking (alive and stepped since the last call, whose step counts were
    ``last_steps``; None at the first call: every live robot), and the step counts to keep
    for the next call. ``rollout`` steps no robot whose episode ended, but passes every
    robot's observation."""
    going = core.alive.copy()
    if last_steps is not None:
        going &= core.n_steps != last_steps
    return going, core.n_steps.copy()


@dataclass
class EpisodeMetrics:
    """Per-episode metrics of ``n`` robots from the info arrays of each step, each robot
    until its episode ends (terminated, truncated or a simulation error).

    ``start(info)`` with the reset's info, ``update(t, info, terminated, truncated)`` after
    step t (0-based) with the info of all n robots; ``episodes()`` then gives one dict per
    robot: floor (start-heading frame) progress, the speed until the tether was first
    straight (slack below ``taut_slack``; ``free_speed_cm_s``), whether it got there
    (``reached_chain``) and whether it ended so (``tether_end``; the env's
    ``tether_taut_slack`` ends the episode there, so the episode is the walk and every
    figure is over the walk), signed and absolute lateral offset, signed and
    absolute heading error, roll and pitch RMS, swing-drag fraction, falls (terminated:
    flipped, torso down, a wire at its limit, or a simulation error, also counted apart),
    peak tension, how far each tether joint moved from its start (most, and at the end);
    midair the foot RMS per leg and over all legs from step ``skip_steps`` on, and peak
    tension.
    """

    n: int
    task: str
    control_dt: float
    taut_slack: float = TETHER_END_SLACK  # floor: the chain counts as straight below this
    skip_steps: int = 0  # midair: steps left out of the foot RMS
    paths: bool = False  # floor: keep each torso path (progress, lateral) in the frame
    steps: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        n = self.n
        self.done = np.zeros(n, dtype=bool)
        self.fell = np.zeros(n, dtype=bool)
        self.failed = np.zeros(n, dtype=bool)  # the physics failed (a simulation error)
        self.steps = np.zeros(n, dtype=np.int64)
        self.rp_sq = np.zeros((n, 2))
        self.swing_n = np.zeros(n)
        self.drag_n = np.zeros(n)
        self.peak_t = np.zeros(n)
        self.foot_sq = np.zeros((n, 4))
        self.foot_cnt = np.zeros(n)
        self.last = {k: np.zeros(n) for k in ("progress", "lateral", "heading_error")}
        self.last_slack = np.full(n, np.inf)
        self.bound_at = np.zeros(n, dtype=np.int64)  # first step with the tether straight
        self.bound_progress = np.zeros(n)  # progress then
        self.tether0: np.ndarray | None = None
        self.tether_change = np.zeros((n, 0))
        self.tether_last: np.ndarray | None = None
        self.path: list[list[tuple[float, float]]] = [[(0.0, 0.0)] for _ in range(n)]

    def start(self, info: dict) -> None:
        """The info of the reset (the tether's start angles, floor)."""
        if "tether_angles" in info:
            self.tether0 = np.array(info["tether_angles"], copy=True)
            self.tether_change = np.zeros_like(self.tether0)
            self.tether_last = self.tether0.copy()

    def update(self, t: int, info: dict, terminated: np.ndarray, truncated: np.ndarray,
               sim_error: np.ndarray | None = None) -> None:
        """Step ``t``'s info of all n robots; ``terminated``/``truncated`` (n,) bool."""
        live = ~self.done
        self.steps[live] += 1
        ok = live if sim_error is None else live & ~sim_error
        if sim_error is not None:
            self.failed |= live & sim_error
        for k in self.last:
            self.last[k][ok] = info[k][ok]
        if self.task == "floor":
            slack = info["tether_slack"]
            self.last_slack[ok] = slack[ok]
            new = ok & (self.bound_at == 0) & (slack < self.taut_slack)
            self.bound_at[new] = t + 1
            self.bound_progress[new] = info["progress"][new]
            ang = info["tether_angles"]
            self.tether_change[ok] = np.maximum(self.tether_change[ok],
                                                np.abs(ang[ok] - self.tether0[ok]))
            self.tether_last[ok] = ang[ok]
            if self.paths:
                for i in np.flatnonzero(ok):
                    self.path[i].append((float(info["progress"][i]),
                                         float(info["lateral"][i])))
        self.rp_sq[ok] += np.stack([info["roll"], info["pitch"]], axis=1)[ok] ** 2
        self.swing_n[ok] += info["swing_feet_planned"][ok]
        self.drag_n[ok] += info["swing_feet_on_floor"][ok]
        self.peak_t[ok] = np.maximum(self.peak_t[ok], info["wire_tension"][ok].max(axis=1))
        if self.task == "midair" and t >= self.skip_steps:
            self.foot_sq[ok] += info["leg_foot_error"][ok] ** 2
            self.foot_cnt[ok] += 1
        self.fell |= live & terminated
        self.done |= terminated | truncated

    def episodes(self, seeds: Sequence[int] | None = None) -> list[dict]:
        """One dict of metrics per robot (with its seed, where given)."""
        out = []
        dt = self.control_dt
        for i in range(self.n):
            e = {"seed": int(seeds[i]) if seeds is not None else i,
                 "steps": int(self.steps[i]), "fell": float(self.fell[i]),
                 "sim_error": float(self.failed[i]), "peak_tension_N": float(self.peak_t[i])}
            if self.task == "floor":
                # the walk until the chain was first straight (or the whole episode)
                k_free = self.bound_at[i] if self.bound_at[i] else self.steps[i]
                p_free = self.bound_progress[i] if self.bound_at[i] else \
                    self.last["progress"][i]
                steps = max(self.steps[i], 1)
                e.update(progress_m=float(self.last["progress"][i]),
                         free_speed_cm_s=float(100 * p_free / max(k_free * dt, dt)),
                         tether_end=float(self.last_slack[i] < self.taut_slack),
                         reached_chain=float(self.bound_at[i] > 0),
                         lateral_m=float(self.last["lateral"][i]),
                         abs_lateral_m=abs(float(self.last["lateral"][i])),
                         heading_error_rad=abs(float(self.last["heading_error"][i])),
                         heading_change_rad=float(self.last["heading_error"][i]),
                         roll_rms_rad=float(np.sqrt(self.rp_sq[i, 0] / steps)),
                         pitch_rms_rad=float(np.sqrt(self.rp_sq[i, 1] / steps)),
                         drag_fraction=float(self.drag_n[i] / max(self.swing_n[i], 1)),
                         tether_max_change_rad=self.tether_change[i].tolist(),
                         tether_end_change_rad=np.abs(self.tether_last[i]
                                                      - self.tether0[i]).tolist())
            else:
                c = max(self.foot_cnt[i], 1)
                e["foot_rms_mm"] = float(np.sqrt(self.foot_sq[i].sum() / (4 * c)) * 1e3)
                for j, leg in enumerate(names.LEGS):
                    e[f"foot_rms_{leg}_mm"] = float(np.sqrt(self.foot_sq[i, j] / c) * 1e3)
            out.append(e)
        return out


def rollout(config: EnvConfig, steps: int, *, seeds: Sequence[int] | None = None,
            params: Sequence[PhysicsParams] | None = None, controller: Controller | None = None,
            on_step=None, paths: bool = False, num_threads: int | None = None,
            corrections: Sequence | None = None,
            robots: Sequence[PhysicsParams] | None = None) -> dict:
    """``steps`` control periods (or until every episode ended) of robots of ``config``
    from reset, side by side in one ``WireDriveCore``: one robot per seed of ``seeds``
    (its generator seeded as the vector env's sub-env, so robot i is ``gymnasium.make``'s
    episode with ``seeds[i]``), or one per ``params`` (each robot on its own physics, no
    randomisation), acting by ``controller`` (default: the open loop) on the open loop
    corrected by ``corrections`` (one ``rwd_env.corrections.PlanCorrection`` per robot, in
    place of ``config.robot``'s), where given; ``robots``: what each robot's controller
    believes (``EnvConfig.robot`` per robot: its corrected plan and, for a robot-aware
    policy, its parameters). A robot whose episode ended (terminated or a simulation
    error) steps no more.

    ``on_step(t, info, ended)`` is called after every step with the info of all robots.
    Returns {"episodes": per-robot metrics (``EpisodeMetrics``), "paths": torso paths
    (floor, with ``paths``), "reset_info": the info at reset}."""
    from gymnasium.utils import seeding

    from rwd_env.envs.core import WireDriveCore, truncating

    if (seeds is None) == (params is None):
        raise ValueError("give either seeds (one robot each) or params (one robot each)")
    n = len(seeds) if seeds is not None else len(params)
    if n < 1:
        raise ValueError("need at least one robot")
    if not (isinstance(steps, int | np.integer) and steps >= 1):
        raise ValueError(f"steps must be an int >= 1, got {steps!r}")
    ctrl = controller or Controller(None)
    core = WireDriveCore(config, n, num_threads)
    if robots is not None:
        core.set_believed(np.arange(n), robots)
    if corrections is not None:
        core.set_corrections(np.arange(n), corrections)
    ctrl.bind(core)
    rngs = [seeding.np_random(int(s))[0] for s in (seeds if seeds is not None else range(n))]
    rows = np.arange(n)
    obs, info = core.reset(rows, rngs, params=params)
    skip = int(steps * MIDAIR_SKIP) if config.task == "midair" else 0
    m = EpisodeMetrics(n, config.task, config.control_dt,
                       taut_slack=config.tether_taut_slack or TETHER_END_SLACK,
                       skip_steps=skip, paths=paths)
    m.start(info)
    act_dim = action_dim(config)
    full = {}
    for t in range(steps):
        live = np.flatnonzero(~m.done)
        # every robot's latest observation goes to the controller (a batched network gives
        # the same bits for the same batch), the live robots' actions are applied
        a = np.asarray(ctrl.act(obs, act_dim))
        o, _, term, inf = core.step(a[live], live, [rngs[i] for i in live])
        obs = obs.copy()
        obs[live] = o
        for k, v in inf.items():
            if k not in full:
                full[k] = np.zeros((n, *np.shape(v)[1:]), dtype=np.asarray(v).dtype)
            full[k][live] = v
        terminated = np.zeros(n, dtype=bool)
        terminated[live] = term
        truncated = np.zeros(n, dtype=bool)
        if t == steps - 1:
            truncated[live] = True
        truncated[live] |= truncating(inf) & ~term  # where the envs truncate too
        m.update(t, full, terminated, truncated, full["sim_error"])
        if on_step is not None:
            on_step(t, full, m.done)
        if m.done.all():
            break
    return {"episodes": m.episodes(seeds), "paths": m.path if paths else None,
            "reset_info": info}


def mean_ci(x) -> tuple[float, float]:
    """Mean and 95 % confidence half-width (Student t)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return float(x.mean()), float("nan")
    return float(x.mean()), float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1)
                                  / np.sqrt(len(x)))


def paired(policy: list[dict], base: list[dict], metric: str) -> dict:
    """Policy − base on the same seeds: mean difference with its 95 % interval, and the
    ratio of the means."""
    if [p["seed"] for p in policy] != [b["seed"] for b in base]:
        raise ValueError("paired episodes must have the same seeds in the same order")
    d = [p[metric] - b[metric] for p, b in zip(policy, base, strict=True)]
    mean_b = float(np.mean([b[metric] for b in base]))
    mean_d, ci = mean_ci(d)
    return {"diff_mean": mean_d, "diff_ci95": ci,
            "ratio_of_means": (float(np.mean([p[metric] for p in policy])) / mean_b
                               if mean_b else float("nan"))}


def run_episodes(env_id: str, ctrl: Controller, seeds: Sequence[int], randomized: bool,
                 **env_options) -> dict:
    """One whole episode of ``env_id`` per seed (its time limit), side by side, acted on
    by ``ctrl`` with the env options it brings; randomised physics or nominal. Returns
    {"episodes": per-episode metrics, "paths": floor torso paths}."""

    task = env_id_task(env_id)
    config = EnvConfig(task=task, domain_randomization=randomized,
                       **{**ctrl.env_kwargs(), **env_options})
    r = rollout(config, episode_steps(env_id), seeds=list(seeds),
                controller=ctrl, paths=task == "floor")
    return {"episodes": r["episodes"], "paths": r["paths"]}
