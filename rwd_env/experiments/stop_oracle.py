"""What a perfectly timed stop could do on the goal walk: the stop oracle.

    python -m rwd_env.experiments.stop_oracle --policy policies/floor_command_goal \
        --robots 100 --seed 900000 --clock-floor 0.5 --out results/goal_walk/stop_oracle

The goal walk's misses are mostly stops: robots come near the goal and do not stay
(``docs/steering.md``, "Where the goal walks fail", "How still can it stop?"). The
oracle asks how much of that a better-timed stop could recover, with this walker and its
held stop. It is the goal walk of ``goal_walk.run`` with ``--stop-hold`` (the operator on
the tracker; ``--clock-floor`` as there), with one addition. While a robot is within
``--within`` of its goal (true pose), every ``--every`` control steps a copy of it is
stopped as ``--stop-hold`` stops it: a zero command, the last applied action held, the
gait clock at its slowest. The copy has the robot's true physics and state
(``WireDriveCore.get_state``, as the steering bound's planner copies have). It runs
``--horizon`` s on. If the copy's torso then lies within ``--tol`` of the goal, the robot
itself is stopped at once and for good: its command stays zero to the walk's end,
whatever the operator says, and its walk's end is where its copy stood (``--horizon``
after the stop, by default the second the goal walk's robots stand inside the stop
radius before their end is measured). With ``--heading-tol`` the copy must also end that
near the heading the goal walk measures (the bearing from the start to the goal): what a
stop timed to the trot's yaw sway could give the heading target. The copy is exact:
where the walk still runs ``--horizon`` s after the stop, the robot's torso stands where
its copy did (``checked_m``, 0 to the last bit).

It reads the true state and physics and looks ahead, so it is a bound to set the goal
target against, not a controller to deploy: what the timing of this walker's held stop
could give. Each walk is paired with the same walk without the oracle: the same robots,
goals and tracker noise. The two are the same bits until the oracle's first stop. A walk
the oracle did not stop ends as the goal walk's ends: a second inside the operator's stop
radius, or after ``--seconds``. Writes ``<out>/stop_oracle.{md,json}`` and
``stop_oracle.png`` (both walks' ends against their goals from above).
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import TEST_SEED, Controller, WireSpeedLimited, mean_ci, still_walking
from rwd_env.experiments import goal_walk as gw
from rwd_env.experiments.report import write_report
from rwd_env.operator import GoalOperator, Tracker, planar_pose, wrap
from rwd_env.params import CONTROL_DT

WITHIN_M = 0.05  # m: the oracle looks for a stop this near the goal: where the operator slows
TOL_M = 0.03  # m: a stop whose copy ends this near the goal is taken (the target's 3 cm)
EVERY = 2  # control steps between looks
HEADING_TARGET_RAD = 0.05  # issue 28: the heading error at the goal


class StopOracle(gw.SteeredController):
    """``SteeredController`` with the held stop (``stop_hold``), whose robots are stopped
    for good at the first look (every ``every`` steps while within ``within`` m of the goal,
    true pose) at which a copy of the robot, stopped there and run ``horizon`` control
    steps on, ends within ``tol`` m of it (and, with ``heading_tol`` rad, that near the
    heading the goal walk measures: the bearing from the start to the goal). Per robot
    after the walk: ``stopped`` (bool), ``stop_step`` (the control step of the stop; -1
    none), ``predicted`` (the copy's torso (x, y) world m and yaw rad at its end; NaN
    none) and ``checked`` (the robot's own torso (x, y) ``horizon`` steps after its stop,
    where its walk still ran then; NaN otherwise)."""

    def __init__(self, policy: Controller, goals: np.ndarray, tracker: Tracker, seed,
                 stop_radius: float = gw.STOP_RADIUS, operator: dict | None = None,
                 clock_floor: float | None = None, stop_hold: bool = True, *,
                 within: float = WITHIN_M, tol: float = TOL_M,
                 horizon: int = int(round(gw.SETTLE_S / CONTROL_DT)), every: int = EVERY,
                 heading_tol: float | None = None, back_up: float | None = None):
        if not stop_hold:
            raise ValueError("the stop oracle times the held stop: stop_hold must be True")
        for name, v in (("within", within), ("tol", tol)):
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a distance > 0 m, got {v!r}")
        if heading_tol is not None and not (isinstance(heading_tol, int | float)
                                            and math.isfinite(heading_tol) and heading_tol > 0):
            raise ValueError(f"heading_tol must be None or an angle > 0 rad, got "
                             f"{heading_tol!r}")
        for name, v in (("horizon", horizon), ("every", every)):
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"{name} must be a whole number of control steps >= 1, "
                                 f"got {v!r}")
        super().__init__(policy, goals, tracker, seed, stop_radius, operator, clock_floor,
                         True, back_up)
        self.within, self.tol, self.horizon, self.every = float(within), float(tol), \
            horizon, every
        self.heading_tol = None if heading_tol is None else float(heading_tol)

    def bind(self, core) -> None:
        super().bind(core)
        n = core.n
        self.planner = None
        self.stopped = np.zeros(n, dtype=bool)
        self.stop_step = np.full(n, -1)
        self.predicted = np.full((n, 3), np.nan)
        self.checked = np.full((n, 2), np.nan)
        self.copy_steps = 0
        self._last_steps = None

    def _setup(self) -> None:
        """One planner row per robot, with the robot's physics (``rwd_env.mpc``'s copies)."""
        from rwd_env.mpc import planner_copies

        self.planner, self._rngs = planner_copies(self.core, 1, 1)

    def _look(self, rows: np.ndarray, act_dim: int) -> np.ndarray:
        """(len(rows), 3) world (x, y) m and yaw rad: where each robot's stopped copy
        stands after ``horizon`` steps (NaN where the copy's episode ended first)."""
        from rwd_env.mpc import repeat_state

        P = self.planner
        P.set_state(rows, repeat_state(self.core.get_state(rows), np.arange(len(rows))))
        P.set_command(rows, np.zeros((len(rows), 2)))
        zero = np.zeros((len(rows), act_dim), np.float32)  # held: the action is not read
        live = np.ones(len(rows), dtype=bool)
        for _ in range(self.horizon):
            idx = np.flatnonzero(live)
            if not len(idx):
                break
            _, _, term, info = P.step(zero[idx], rows[idx], [self._rngs[r] for r in rows[idx]])
            self.copy_steps += len(idx)
            live[idx] &= ~(term | info["sim_error"])
        end = planar_pose(P.sim)[rows]
        end[~live] = np.nan
        return end

    def walk_to(self, obs: np.ndarray, commands: np.ndarray, act_dim: int) -> np.ndarray:
        core = self.core
        if self.planner is None:
            self._setup()
        going, self._last_steps = still_walking(core, self._last_steps)
        step = self.t - 1  # this control step: act has counted it before walking to it
        pose = planar_pose(core.sim)[:, :2]
        due = np.flatnonzero(self.stopped & (step - self.stop_step == self.horizon) & going)
        self.checked[due] = pose[due]
        d = np.hypot(*(self.world_goals - pose).T)
        look = np.flatnonzero(going & ~self.stopped & core.walked & (d <= self.within))
        if len(look) and step % self.every == 0:
            end = self._look(look, act_dim)
            near = np.hypot(*(self.world_goals[look] - end[:, :2]).T) <= self.tol  # NaN: no
            if self.heading_tol is not None:
                aim = np.array([self.ops[i].heading for i in look])
                near &= np.abs(wrap(end[:, 2] - aim)) <= self.heading_tol
            hit = look[near]
            self.stopped[hit], self.stop_step[hit] = True, step
            self.predicted[hit] = end[near]
        commands = np.array(commands, dtype=float)
        commands[self.stopped] = 0.0
        self.commands = commands
        return super().walk_to(obs, commands, act_dim)


def run(policy: Controller, robots: int, seed: int, goal_seed: int, tracker: Tracker,
        steps: int = gw.STEPS, clock_floor: float | None = None, within: float = WITHIN_M,
        tol: float = TOL_M, horizon: int | None = None, every: int = EVERY,
        linger: float = 0.0, heading_tol: float | None = None,
        back_up: float | None = None, stop_behind: float = GoalOperator.stop_behind,
        switch_band: float = GoalOperator.switch_band) -> dict:
    """The goal walk of ``policy`` with the held stop (``goal_walk.run``'s robots, goals
    and tracker for these arguments; ``linger`` s past settling as there) twice: plainly,
    and with the stop oracle, whose copies run ``horizon`` steps (None: the goal walk's
    ``SETTLE_S`` + ``linger``, when a settled walk's end is measured; ``heading_tol``:
    ``StopOracle``'s; ``back_up``: both walks back up at a turn on the spot,
    ``goal_walk.run``'s; ``stop_behind`` and ``switch_band``: both operators',
    ``GoalOperator``'s). Returns
    ``{"plain": goal_walk.run's result, "oracle": its result, "robots": per robot the
    oracle's stop (``stopped``, ``stop_s``, ``predicted_m`` its copy's distance to the goal,
    ``checked_m`` the robot's torso from its copy's at the horizon; ``end`` (m, start
    frame) and ``error_m`` the walk's end: the copy's where the oracle stopped it, the
    walk's own otherwise)}``."""
    if horizon is None:  # judged when the goal walk's robots are: SETTLE_S + linger
        horizon = int(round((gw.SETTLE_S + linger) / CONTROL_DT))
    kw = {"steps": steps, "clock_floor": clock_floor, "stop_hold": True, "open_loop": False,
          "linger": linger, "back_up": back_up,
          "operator": {k: v for k, v in (("stop_behind", stop_behind),
                                         ("switch_band", switch_band))
                       if v != getattr(GoalOperator, k)} or None}
    plain = gw.run(policy, robots, seed, goal_seed, tracker, **kw)
    oracle = functools.partial(StopOracle, within=within, tol=tol, horizon=horizon,
                               every=every, heading_tol=heading_tol)
    res = gw.run(policy, robots, seed, goal_seed, tracker, steered=oracle, **kw)
    o = res["steered"]
    rows = []
    for i in range(robots):
        s = bool(o.stopped[i])
        pred = float(np.hypot(*(o.predicted[i, :2] - o.world_goals[i]))) if s else None
        head = float(abs(wrap(o.predicted[i, 2] - o.ops[i].heading))) if s else None
        chk = o.checked[i] - o.predicted[i, :2]
        end = gw.to_world(o.predicted[i, :2] - o.start[i, :2], -o.start[i, 2]) if s else \
            np.asarray(res["robots"][i]["end"], dtype=float)
        rows.append({"seed": seed + i, "stopped": s, "end": end.round(4).tolist(),
                     "stop_s": float(o.stop_step[i] * CONTROL_DT) if s else None,
                     "predicted_m": pred, "predicted_heading_rad": head,
                     "checked_m": float(np.hypot(*chk)) if np.all(np.isfinite(chk)) else None,
                     "error_m": pred if s else res["robots"][i]["error_m"],
                     "heading_error_rad": head if s else res["robots"][i]["heading_error_rad"]})
    return {"plain": plain, "oracle": res, "robots": rows, "copy_steps": o.copy_steps}


def within_shares(res: dict) -> dict[str, float]:
    """The share of each walk within 3 cm of its goal, from its robots' ``error_m`` (as the
    table counts them), not from their drawn ends: an oracle's stop ends at the 3 cm edge,
    where the ends' rounding to 0.1 mm would move some across it."""
    return {name: float(np.mean([r["error_m"] <= gw.ARRIVED_M for r in rows]))
            for name, rows in (("plain walk", res["plain"]["robots"]),
                               ("with the stop oracle", res["robots"]))}


def figure(res: dict, path: Path, lim_cm: float = 6.0) -> None:
    """Each walk's ends against their goals from above (start frame: heading up, + left
    drawn left), with the 1, 2 and 3 cm circles; ends beyond ``lim_cm`` drawn on the
    border."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    goals = np.array([r["goal"] for r in res["plain"]["robots"]])
    shares = within_shares(res)
    walks = {"plain walk": np.array([r["end"] for r in res["plain"]["robots"]]),
             "with the stop oracle": np.array([r["end"] for r in res["robots"]])}
    fig, axes = plt.subplots(1, 2, figsize=(9, 5.0), sharex=True, sharey=True)
    for ax, (name, ends) in zip(axes, walks.items(), strict=True):
        d = 100 * (ends - goals)
        far = np.abs(d).max(axis=1) > lim_cm
        d = np.clip(d, -lim_cm, lim_cm)
        for r in (1, 2, 3):
            ax.add_patch(plt.Circle((0, 0), r, fill=False, color="k", lw=0.8,
                                    ls="-" if r == 3 else ":"))
        ax.scatter(d[~far, 1], d[~far, 0], s=12, alpha=0.7)
        ax.scatter(d[far, 1], d[far, 0], s=18, marker="x", color="tab:red",
                   label=f"beyond {lim_cm:g} cm ({far.sum()})")
        ax.set_title(f"{name}: {100 * shares[name]:.0f}% within 3 cm")
        ax.set_xlabel("lateral, + left [cm]")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    axes[0].set_ylabel("ahead [cm]")
    axes[0].set_xlim(lim_cm * 1.05, -lim_cm * 1.05)  # + left drawn on the left
    axes[0].set_ylim(-lim_cm * 1.05, lim_cm * 1.05)
    fig.suptitle("where each walk ends against its goal (the centre), heading up")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summarise(res: dict) -> dict:
    """Shares within 3, 2 and 1 cm of both walks with the paired difference (its 95 %
    interval), the distance at the end, the heading error there (every robot's) and the
    share that meets both of the goal walk's targets (3 cm and 0.05 rad), the share
    stopped by the oracle and the largest check of its copies (m; None where no walk ran a
    horizon past its stop)."""
    p = np.array([r["error_m"] for r in res["plain"]["robots"]])
    o = np.array([r["error_m"] for r in res["robots"]])
    fig = {}
    for cm in (3, 2, 1):
        a, b = (o <= cm / 100).astype(float), (p <= cm / 100).astype(float)
        d, h = mean_ci(a - b)
        fig[f"within_{cm}cm"] = {"oracle": float(a.mean()), "plain": float(b.mean()),
                                 "difference": d, "ci": None if math.isnan(h) else h}
    d, h = mean_ci(o - p)
    fig["distance_m"] = {"oracle": float(o.mean()), "plain": float(p.mean()),
                         "difference": d, "ci": None if math.isnan(h) else h}
    ph = np.array([r["heading_error_rad"] for r in res["plain"]["robots"]])
    oh = np.array([r["heading_error_rad"] for r in res["robots"]])
    d, h = mean_ci(oh - ph)
    fig["heading_error_rad"] = {"oracle": float(oh.mean()), "plain": float(ph.mean()),
                                "difference": d, "ci": None if math.isnan(h) else h}
    a = ((o <= gw.ARRIVED_M) & (oh <= HEADING_TARGET_RAD)).astype(float)
    b = ((p <= gw.ARRIVED_M) & (ph <= HEADING_TARGET_RAD)).astype(float)
    d, h = mean_ci(a - b)
    fig["both_targets"] = {"oracle": float(a.mean()), "plain": float(b.mean()),
                           "difference": d, "ci": None if math.isnan(h) else h}
    rows = res["robots"]
    fig["stopped"] = float(np.mean([r["stopped"] for r in rows]))
    st = [r["stop_s"] for r in rows if r["stopped"]]
    fig["stop_s_median"] = float(np.median(st)) if st else None
    chk = [r["checked_m"] for r in rows if r["checked_m"] is not None]
    fig["checked_max_m"] = max(chk) if chk else None
    fig["checked_robots"] = len(chk)
    fig["fell"] = {"oracle": float(np.mean([r["fell"] for r in res["oracle"]["robots"]])),
                   "plain": float(np.mean([r["fell"] for r in res["plain"]["robots"]]))}
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--policy", type=Path, default=Path("policies/floor_command_goal"))
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=TEST_SEED, help="first env seed")
    ap.add_argument("--goal-seed", type=int, default=2828, help="the goals' draw")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="the policy's gait clock at this walking scale or faster while the "
                         "operator asks it forward (goal_walk --clock-floor)")
    ap.add_argument("--within", type=float, default=WITHIN_M,
                    help="m: look for a stop while the robot is this near its goal")
    ap.add_argument("--tol", type=float, default=TOL_M,
                    help="m: take a stop whose copy ends this near the goal")
    ap.add_argument("--heading-tol", type=float, default=None, metavar="RAD",
                    help="take a stop only if its copy also ends this near the heading the "
                         "goal walk measures (the bearing from the start to the goal)")
    ap.add_argument("--horizon", type=float, default=None,
                    help="s a stopped copy runs on before it is judged (default: 1 s + "
                         "--linger, when the goal walk measures a settled walk's end)")
    ap.add_argument("--linger", type=float, default=0.0, metavar="S",
                    help="both walks: a settled walk goes on S s before its end is measured "
                         "(goal_walk --linger)")
    ap.add_argument("--every", type=int, default=EVERY, help="control steps between looks")
    ap.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                    help="both walks and the oracle's copies: each wire command moves at most "
                         "this far a second from the last (goal_walk --wire-speed-limit), "
                         "replacing the policy's own")
    ap.add_argument("--back-up", type=float, default=None, metavar="TURN",
                    help="both walks: a turn on the spot walks the gait backward with this "
                         "turn input (goal_walk --back-up)")
    ap.add_argument("--stop-behind", type=float, default=GoalOperator.stop_behind,
                    metavar="M", help="both walks' operators also stop the robot this near "
                    "a goal behind it (goal_walk --stop-behind)")
    ap.add_argument("--switch-band", type=float, default=GoalOperator.switch_band,
                    metavar="RAD", help="both walks' operators switch between walking forward "
                    "and a turn on the spot with this hysteresis (goal_walk --switch-band)")
    ap.add_argument("--seconds", type=float, default=gw.STEPS * CONTROL_DT,
                    help="the longest walk, s")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/stop_oracle"))
    a = ap.parse_args(argv)
    if a.robots < 2:
        ap.error(f"--robots must be >= 2 (a paired interval is reported), got {a.robots}")
    if not (math.isfinite(a.linger) and a.linger >= 0):
        ap.error(f"--linger must be a finite number of seconds >= 0, got {a.linger}")
    if a.horizon is None:
        a.horizon = gw.SETTLE_S + a.linger
    if not (math.isfinite(a.horizon) and a.horizon >= CONTROL_DT):
        ap.error(f"--horizon must be at least one control step ({CONTROL_DT:g} s), got "
                 f"{a.horizon}")
    if not (math.isfinite(a.seconds) and a.seconds >= CONTROL_DT):
        ap.error(f"--seconds must be at least one control step, got {a.seconds}")
    bad = gw.operator_settings_error(stop_behind=a.stop_behind, switch_band=a.switch_band)
    if bad:
        ap.error(f"--stop-behind/--switch-band: {bad}")
    horizon = int(round(a.horizon / CONTROL_DT))
    t0 = time.time()
    try:
        policy = Controller(a.policy)
        if a.wire_speed_limit is not None:
            policy = WireSpeedLimited(policy, a.wire_speed_limit)
        res = run(policy, a.robots, a.seed, a.goal_seed, Tracker(),
                  int(round(a.seconds / CONTROL_DT)), a.clock_floor, a.within, a.tol, horizon,
                  a.every, a.linger, a.heading_tol, a.back_up, a.stop_behind, a.switch_band)
    except ValueError as e:
        ap.error(str(e))
    secs = time.time() - t0
    fig = summarise(res)
    # only the operator settings stop_oracle takes: the rest are GoalOperator's defaults
    op_flags = gw.operator_flags(GoalOperator.yaw_gain, GoalOperator.slow_radius,
                                 gw.STOP_RADIUS, False, a.stop_behind, a.switch_band)
    cmd = (f"python -m rwd_env.experiments.stop_oracle --policy {a.policy.as_posix()} "
           f"--robots {a.robots} --seed {a.seed} --goal-seed {a.goal_seed}"
           f"{gw.clock_floor_flag(a.clock_floor)}{gw.back_up_flag(a.back_up)}"
           f"{op_flags}"
           f"{gw.wire_speed_flag(a.wire_speed_limit)} --within {a.within:g} --tol {a.tol:g}"
           f"{'' if a.heading_tol is None else f' --heading-tol {a.heading_tol:g}'} "
           f"--horizon {a.horizon:g} --every {a.every} --seconds {a.seconds:g}"
           f"{f' --linger {a.linger:g}' if a.linger else ''} "
           f"--out {a.out.as_posix()}")
    pct = lambda v: f"{100 * v:.0f}%"  # noqa: E731
    pts = lambda d: (f"{100 * d['difference']:+.0f} ± {100 * d['ci']:.0f}"  # noqa: E731
                     if d["ci"] is not None else f"{100 * d['difference']:+.0f}")
    lines = [
        f"Regenerate: `{cmd}`",
        f"Policy: `{a.policy.as_posix()}`. Machine: {platform.platform()}, "
        f"{os.cpu_count()} cores; {secs:.0f} s. {a.robots} randomised robots (env seeds "
        f"{a.seed}..{a.seed + a.robots - 1}), one goal each (numpy seed {a.goal_seed}, as "
        f"`goal_walk` draws them), the goal walk's tracker and operator, walks up to "
        f"{a.seconds:g} s, the wires held at a zero command (`--stop-hold`)"
        f"{gw.stop_hold_note(False, a.linger)}"
        f"{gw.clock_floor_note(a.clock_floor)}{gw.back_up_note(a.back_up)}"
        f"{gw.wire_speed_note(gw.wire_limit(policy))}"
        + ("" if a.stop_behind == GoalOperator.stop_behind else
           f"; both operators also stop a robot within {100 * a.stop_behind:g} cm of a goal "
           f"more than 90 degrees off its heading (`--stop-behind`)")
        + gw.switch_band_note(a.switch_band).replace("; its switch", "; both operators' switch") +
        f". The oracle: while a robot is within "
        f"{100 * a.within:g} cm of its goal, every {a.every} control steps a copy of it "
        f"(true physics and state) is stopped and run {a.horizon:g} s on; the first stop "
        f"whose copy ends within {100 * a.tol:g} cm of the goal"
        f"{'' if a.heading_tol is None else f' and {a.heading_tol:g} rad of the heading'}"
        f" is taken, for good, and "
        f"the walk's end is where the copy stood. It "
        f"reads the true state and looks ahead: a bound, not a controller. "
        f"{res['copy_steps']} copy steps.", "",
        "| figure | plain walk | with the stop oracle | oracle - plain, paired |",
        "|---|---:|---:|---:|"]
    for cm in (3, 2, 1):
        f = fig[f"within_{cm}cm"]
        lines.append(f"| ended within {cm} cm | {pct(f['plain'])} | {pct(f['oracle'])} | "
                     f"{pts(f)} points |")
    dm = fig["distance_m"]
    ci = "" if dm["ci"] is None else f" ± {100 * dm['ci']:.1f}"
    lines.append(f"| distance to the goal at the end [cm] | {100 * dm['plain']:.1f} | "
                 f"{100 * dm['oracle']:.1f} | {100 * dm['difference']:+.1f}{ci} |")
    hd = fig["heading_error_rad"]
    ci = "" if hd["ci"] is None else f" ± {hd['ci']:.3f}"
    lines.append(f"| heading error at the end, every robot [rad] | {hd['plain']:.3f} | "
                 f"{hd['oracle']:.3f} | {hd['difference']:+.3f}{ci} |")
    bt = fig["both_targets"]
    lines.append(f"| within 3 cm and {HEADING_TARGET_RAD:g} rad | {pct(bt['plain'])} | "
                 f"{pct(bt['oracle'])} | {pts(bt)} points |")
    lines.append(f"| falls | {pct(fig['fell']['plain'])} | {pct(fig['fell']['oracle'])} | |")
    chk = ("no walk ran a horizon past its stop" if fig["checked_max_m"] is None else
           f"on the {fig['checked_robots']} robots whose walk ran {a.horizon:g} s past the "
           f"stop, the torso stood within {1000 * fig['checked_max_m']:.3g} mm of its copy's")
    stop_s = "" if fig["stop_s_median"] is None else \
        f" (median {fig['stop_s_median']:.1f} s into the walk)"
    lines += ["", f"The oracle stopped {pct(fig['stopped'])} of the robots{stop_s}; {chk}.",
              "", f"Against issue 28's first target (>= 90 % within 3 cm): with this walker "
              f"and its held stop, a perfectly timed stop ends "
              f"{pct(fig['within_3cm']['oracle'])} of the robots within 3 cm "
              f"({'below' if fig['within_3cm']['oracle'] < 0.9 else 'at or above'} the "
              f"target)."]
    lines += ["", "The ends from above: `stop_oracle.png`."]
    a.out.mkdir(parents=True, exist_ok=True)
    figure(res, a.out / "stop_oracle.png")
    write_report(a.out, "stop_oracle", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "seconds": secs,
                  "policy": a.policy.as_posix(), "clock_floor": a.clock_floor,
                  "stop_hold": True, "within_m": a.within, "tol_m": a.tol,
                  "heading_tol_rad": a.heading_tol,
                  "horizon_s": a.horizon, "every": a.every, "walk_s": a.seconds,
                  "linger_s": a.linger,
                  "goal_seed": a.goal_seed, "copy_steps": res["copy_steps"], "figures": fig,
                  # present only for walks that back up, so earlier reports stay current
                  **({} if a.back_up is None else {"back_up": a.back_up}),
                  # present only where the operator stops at a passed goal
                  **({} if a.stop_behind == GoalOperator.stop_behind else
                     {"stop_behind": a.stop_behind}),
                  **({} if a.switch_band == GoalOperator.switch_band else
                     {"switch_band": a.switch_band}),
                  # present only for walks under a limit, so earlier reports stay current
                  **({} if gw.wire_limit(policy) is None else
                     {"wire_speed_limit": gw.wire_limit(policy)}),
                  "robots": [{**o, "goal": r["goal"], "plain_error_m": p["error_m"],
                              "walk_error_m": r["error_m"], "plain_end": p["end"],
                              "walk_end": r["end"], "fell": r["fell"]}
                             for o, r, p in zip(res["robots"], res["oracle"]["robots"],
                                                res["plain"]["robots"], strict=True)]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
