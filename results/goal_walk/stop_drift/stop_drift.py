"""How predictable is where a held stop leaves the robot, from what a deployable operator
sees? (issue 28, the 3 cm target; validation only)

    python results/goal_walk/stop_drift/stop_drift.py collect --robots 100 --seed 500000 \
        --out runs/stop_drift/500000.npz
    python results/goal_walk/stop_drift/stop_drift.py analyse --fit runs/stop_drift/500000.npz \
        --judge runs/stop_drift/500100.npz --out results/goal_walk/stop_drift

The stop oracle (``rwd_env.experiments.stop_oracle``) ends 92 % of the test goals within
3 cm by stopping each robot at the first moment whose stop ends within 3 cm, read off an
exact copy of the robot run 1 s on. The operator on the tracker ends 79 %. ``collect``
walks the deployable stack's goal walk (``policies/floor_command_goal``, ``--clock-floor
0.5 --stop-hold --wire-speed-limit 0.05``, the default tracker and operator, goal seed
2828) and, as the oracle does, stops a copy of each robot every two control steps while
it is within 5 cm of its goal and runs the copy 1 s on; but it never stops the robot, so
the walk is the plain goal walk. At every look it keeps what the operator could know then:
the tracker's last four reports' poses (the newest and those 5, 10 and 15 control steps
before), the gait clock, the command and the policy's observation, beside the copy's end
(the truth).

``analyse`` fits, on the ``--fit`` walk's looks, a linear (ridge) predictor of where the
stop ends, relative to the newest report in its frame, from those observables: the
reports' velocity and yaw rate, the gait phase (two harmonics) and their products, and the
command; and a second one that also reads the policy's observation at the look (the
deployable pieces the runner reads: drum positions and speeds, wire tensions, the gait
phase, the open-loop target, the last actions, their history, the command). On the
``--judge`` walk (other robots) it gives how much of the stop's drift each predictor
explains, and it replays stop rules on the recorded looks: stop at the first look whose
predicted end lies within r of the goal; a robot never so stopped ends as its plain walk
ends. Each replayed stop's end is its copy's, exact, as the oracle's. The rules: the copy
itself (the oracle: the truth), no prediction (the newest report as the end), a
constant-velocity lead, and the two fitted predictors, each at the r chosen on the
``--fit`` walk. The looks are gated on the true distance (within 5 cm), as the oracle's
are; every rule chooses among the same looks. Writes ``<out>/stop_drift.{md,json}``.

``live`` walks the operator the replay cannot: it stops on a prediction and still walks a
robot in again that drifts out, as the plain operator does. Its operator commands zero
(the held stop) at each control step where the tracker's newest report lies within 5 cm of
the goal and the end predicted from the reports (``--predictor report``: the first fitted
predictor; ``motor``: the one with the motor side, both fitted on ``--fit``'s looks as
``analyse`` fits them) lies within r of it, and the plain operator's command otherwise;
the plain walk is walked beside it on the same robots, and each radius is paired against
it:

    python results/goal_walk/stop_drift/stop_drift.py live --fit runs/stop_drift/500000.npz \
        --predictor motor --radius 1 --radius 1.5 --radius 2 --radius 2.5 --seed 500000 \
        --out results/goal_walk/stop_drift/live/500000

writes ``<out>/stop_live.{md,json,png}`` (the png: each walk's ends about its goals). The
walk's end rule is the goal walk's (standing
``SETTLE_S`` within 2 cm, true pose; else the whole walk).
"""

from __future__ import annotations

import argparse
import functools
import platform
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import Controller, WireSpeedLimited, mean_ci, still_walking
from rwd_env.experiments import goal_walk as gw
from rwd_env.experiments.report import write_report
from rwd_env.experiments.stop_oracle import WITHIN_M, StopOracle
from rwd_env.operator import ARRIVED_M, Tracker, planar_pose, wrap
from rwd_env.params import CONTROL_DT

POLICY = Path("policies/floor_command_goal")
BACK = (0, 5, 10, 15)  # control steps: the reports kept at each look (10 Hz: one each)
RADII_CM = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5)  # the stop rules' radii, chosen on --fit
LEADS_S = (0.1, 0.2, 0.3, 0.5)  # the constant-velocity lead, chosen on --fit
RIDGE = 1e-3
GOAL_SEED = 2828  # the stack's goal walks' goals (and tracker noise)
WIRE_LIMIT = 0.05  # m/s: the stack's wire speed limit


class StopLooks(StopOracle):
    """``StopOracle``'s looks, kept and never taken: the walk is the plain goal walk."""

    def bind(self, core) -> None:
        super().bind(core)
        self.looks: list[tuple] = []
        self.seen: list[np.ndarray] = []

    def walk_to(self, obs: np.ndarray, commands: np.ndarray, act_dim: int) -> np.ndarray:
        core = self.core
        if self.planner is None:
            self._setup()
        going, self._last_steps = still_walking(core, self._last_steps)
        step = self.t - 1
        latest = self.trackers[0].latest
        self.seen.append(np.full((core.n, 3), np.nan) if latest is None else latest.copy())
        pose = planar_pose(core.sim)
        d = np.hypot(*(self.world_goals - pose[:, :2]).T)
        look = np.flatnonzero(going & core.walked & (d <= self.within))
        if len(look) and step % self.every == 0 and step >= max(BACK):
            end = self._look(look, act_dim)
            period = core.plan.period
            for j, i in enumerate(look):
                reports = np.stack([self.seen[step - b][i] for b in BACK])
                self.looks.append((i, step, *pose[i], *end[j], *reports.ravel(),
                                   (core.tau[i] % period) / period, *commands[i], *obs[i]))
        self.commands = np.array(commands, dtype=float)
        return super(StopOracle, self).walk_to(obs, commands, act_dim)


def collect(robots: int, seed: int, goal_seed: int, limit: float | None) -> dict:
    policy = Controller(POLICY)
    if limit is not None:
        policy = WireSpeedLimited(policy, limit)
    t0 = time.time()
    res = gw.run(policy, robots, seed, goal_seed, Tracker(), clock_floor=0.5, stop_hold=True,
                 open_loop=False, steered=StopLooks)
    o = res["steered"]
    return {"looks": np.array(o.looks, dtype=float), "goals": o.world_goals,
            "error_m": np.array([r["error_m"] for r in res["robots"]]),
            "seed": seed, "goal_seed": goal_seed, "limit": np.nan if limit is None else limit,
            "seconds": time.time() - t0, "machine": platform.platform()}


def _columns(looks: np.ndarray) -> dict:
    """The looks' columns by name (``StopLooks.looks``' order)."""
    k = 0
    out = {}
    for name, width in (("robot", 1), ("step", 1), ("pose", 3), ("end", 3),
                        ("reports", 3 * len(BACK)), ("phase", 1), ("command", 2)):
        out[name] = looks[:, k:k + width] if width > 1 else looks[:, k]
        k += width
    out["obs"] = looks[:, k:]  # the policy's observation: the motor side and the command
    out["reports"] = out["reports"].reshape(-1, len(BACK), 3)
    out["robot"] = out["robot"].astype(int)
    return out


def _rot(xy: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(n, 2) vectors turned by -yaw: world into the frame of heading yaw."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * xy[:, 0] + s * xy[:, 1], -s * xy[:, 0] + c * xy[:, 1]], axis=1)


def observables(c: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(features (n, f), the newest report (n, 3), velocity (n, 2) m/s in its frame)."""
    r0, r2 = c["reports"][:, 0], c["reports"][:, 2]
    dt = (BACK[2] - BACK[0]) * CONTROL_DT
    vel = _rot(r0[:, :2] - r2[:, :2], r0[:, 2]) / dt
    yaw_rate = wrap(r0[:, 2] - r2[:, 2]) / dt
    ph = 2 * np.pi * c["phase"]
    harm = np.stack([np.sin(ph), np.cos(ph), np.sin(2 * ph), np.cos(2 * ph)], axis=1)
    feats = np.concatenate([np.ones((len(ph), 1)), vel, yaw_rate[:, None], c["command"], harm,
                            (harm[:, :, None] * vel[:, None, :]).reshape(len(ph), -1)], axis=1)
    return feats, r0, vel


def drift(c: dict, r0: np.ndarray) -> np.ndarray:
    """(n, 2) m: where the copy ended, from the newest report, in that report's frame."""
    return _rot(c["end"][:, :2] - r0[:, :2], r0[:, 2])


def with_motor_side(feats: np.ndarray, obs: np.ndarray, scale: tuple) -> np.ndarray:
    """``feats`` and the policy's observation (the motor side the runner reads, and the
    command), each column standardised by ``scale`` (mean, SD: the fit walk's)."""
    return np.concatenate([feats, (obs - scale[0]) / scale[1]], axis=1)


def obs_scale(obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(mean, SD) of each observation column over the fit walk's looks, an SD of a
    constant column taken as 1: ``with_motor_side``'s ``scale``."""
    sd = obs.std(0)
    return obs.mean(0), np.where(sd > 1e-9, sd, 1.0)


def fit(feats: np.ndarray, target: np.ndarray) -> np.ndarray:
    f = feats.shape[1]
    return np.linalg.solve(feats.T @ feats + RIDGE * len(feats) * np.eye(f), feats.T @ target)


def to_world(r0: np.ndarray, rel: np.ndarray) -> np.ndarray:
    return r0[:, :2] + _rot(rel, -r0[:, 2])


def replay(c: dict, goals: np.ndarray, plain_err: np.ndarray, predicted: np.ndarray | None,
           radius: float) -> np.ndarray:
    """(robots,) m: each robot's end error under the rule 'stop at the first look whose
    predicted end (world (n, 2); None: the copy's own end, the oracle) lies within
    ``radius`` of the goal', else its plain walk's."""
    pred = c["end"][:, :2] if predicted is None else predicted
    hit = np.hypot(*(pred - goals[c["robot"]]).T) <= radius
    err = plain_err.copy()
    taken = np.zeros(len(plain_err), dtype=bool)
    order = np.lexsort((c["step"], c["robot"]))
    true_err = np.hypot(*(c["end"][:, :2] - goals[c["robot"]]).T)
    for k in order:
        i = c["robot"][k]
        if hit[k] and not taken[i]:
            taken[i] = True
            err[i] = true_err[k]
    return err


def predicted_hold(goals: np.ndarray, newest: np.ndarray, end: np.ndarray,
                   radius: float) -> np.ndarray:
    """(n,) bool: hold these robots stopped, the newest report (n, >= 2) within
    ``WITHIN_M`` of the goal (n, 2) and the predicted end (n, 2) within ``radius`` m."""
    return (np.hypot(*(goals - newest[:, :2]).T) <= WITHIN_M) & \
        (np.hypot(*(goals - end).T) <= radius)


class PredictedStop(gw.SteeredController):
    """The plain operator, but held stopped at each step where the tracker's newest report
    is within ``WITHIN_M`` of the goal and ``predict`` (reports (n, len(BACK), 3), gait
    phase (n,), the command in force (n, 2), the policy's observation (n, d) -> the
    stop's end, world (n, 2)) puts the end within ``radius`` of it."""

    def __init__(self, *args, predict=None, radius: float = ARRIVED_M, **kwargs):
        super().__init__(*args, **kwargs)
        self.predict, self.radius = predict, float(radius)

    def bind(self, core) -> None:
        super().bind(core)
        self.seen: list[np.ndarray] = []
        self.held_on_prediction = np.zeros(core.n, dtype=int)  # steps per robot

    def steer(self, seen: np.ndarray, new: bool, obs: np.ndarray) -> np.ndarray:
        core, step = self.core, self.t
        # one report a control step, NaN for the steps before the first came
        self.seen.extend([np.full((core.n, 3), np.nan)] * (step - len(self.seen)))
        self.seen.append(seen.copy())
        cmds = super().steer(seen, new, obs)
        if step >= max(BACK):
            reports = np.stack([self.seen[step - b] for b in BACK], axis=1)
            ok = np.all(np.isfinite(reports), axis=(1, 2))
            near = ok & (np.hypot(*(self.world_goals - seen[:, :2]).T) <= WITHIN_M)
            if near.any():
                i = np.flatnonzero(near)
                period = core.plan.period
                # the command in force (the last step's, a hold included), as the looks
                # kept it: the one the robot walks with when it is stopped
                end = self.predict(reports[i], (core.tau[i] % period) / period,
                                   self.commands[i], obs[i])
                hold = i[predicted_hold(self.world_goals[i], seen[i], end, self.radius)]
                cmds[hold] = 0.0
                self.held_on_prediction[hold] += 1
        return cmds


def predictor(walk: dict, kind: str):
    """``PredictedStop``'s ``predict``, fitted on a ``collect`` walk's looks (``walk``, as
    ``_load`` reads it) as ``analyse`` fits it (``kind``: ``report``, the reports, phase and
    command; ``motor``, with the policy's observation too)."""
    c = _columns(walk["looks"])
    feats, r0, _ = observables(c)
    target = drift(c, r0)
    o = c["obs"]
    scale = obs_scale(o)
    coef = fit(feats if kind == "report" else with_motor_side(feats, o, scale), target)

    def predict(reports, phase, command, obs):
        f, rep, _ = observables({"reports": reports, "phase": phase, "command": command})
        if kind == "motor":
            f = with_motor_side(f, obs, scale)
        return to_world(rep, f @ coef)

    return predict


def live(fit_path: Path, kind: str, radii: list[float], robots: int, seed: int,
         goal_seed: int, limit: float | None, out: Path) -> str:
    policy = Controller(POLICY)
    if limit is not None:
        policy = WireSpeedLimited(policy, limit)
    fit_walk = _load(fit_path)
    predict = predictor(fit_walk, kind)
    t0 = time.time()

    def walk(radius: float | None) -> dict:
        steered = gw.SteeredController if radius is None else \
            functools.partial(PredictedStop, predict=predict, radius=radius)
        res = gw.run(policy, robots, seed, goal_seed, Tracker(), clock_floor=0.5,
                     stop_hold=True, open_loop=False, steered=steered)
        err = np.array([r["error_m"] for r in res["robots"]])
        held = getattr(res["steered"], "held_on_prediction", np.zeros(robots, dtype=int))
        return {"radius_cm": None if radius is None else 100 * radius,
                "error_m": err.round(5).tolist(),
                "end_from_goal_m": [np.round(np.subtract(r["end"], r["goal"]), 5).tolist()
                                    for r in res["robots"]],
                "fell": [r["fell"] for r in res["robots"]],
                "robots_held_on_prediction": int(np.count_nonzero(held)),
                "seconds": res["seconds"]}

    plain = walk(None)
    base = np.array(plain["error_m"]) <= ARRIVED_M
    walks = [plain] + [walk(r / 100) for r in radii]
    for w in walks:
        hit = np.array(w["error_m"]) <= ARRIVED_M
        w["within_3cm"] = float(hit.mean())
        w["paired_points"] = mean_ci(100.0 * (hit.astype(float) - base))
    cmd = (f"python results/goal_walk/stop_drift/stop_drift.py live --fit {fit_path} "
           f"--predictor {kind}" + "".join(f" --radius {r:g}" for r in radii)
           + f" --robots {robots} --seed {seed}"
           + (f" --goal-seed {goal_seed}" if goal_seed != GOAL_SEED else "")
           + ("" if limit == WIRE_LIMIT else gw.wire_speed_flag(limit)) + f" --out {out}")
    lines = [
        f"Regenerate: `{cmd}` (after the `collect` run that wrote `{fit_path}`)",
        f"Machine: {platform.platform()}; {time.time() - t0:.0f} s. Validation robots: env "
        f"seeds {seed}..{seed + robots - 1} (goal seed {goal_seed}); `policies/"
        f"floor_command_goal` with `--clock-floor 0.5 --stop-hold"
        f"{gw.wire_speed_flag(limit)}`, the default tracker (10 Hz, 100 ms, 5 mm, 0.02 rad) "
        f"and operator; the "
        f"stop's end predicted by the {'motor-side ' if kind == 'motor' else ''}ridge "
        f"predictor fitted on `{fit_path}` (env seeds {int(fit_walk['seed'])}+). "
        f"Paired: this walk − the plain walk, mean ± 95 % interval over the robots.",
        "",
        "| operator | within 3 cm | − plain [points] | robots ever held on the prediction "
        "| falls |",
        "|---|---:|---:|---:|---:|"]
    for w in walks:
        name = "plain (stops inside 2 cm as seen)" if w["radius_cm"] is None else \
            f"held where the predicted end is within {w['radius_cm']:g} cm"
        m, h = w["paired_points"]
        lines.append(f"| {name} | {w['within_3cm']:.0%} | "
                     f"{'' if w['radius_cm'] is None else f'{m:+.0f} ± {h:.0f}'} | "
                     f"{w['robots_held_on_prediction']} | {sum(w['fell'])} |")
    table = "\n".join(lines)
    write_report(out, "stop_live", table, {
        "command": cmd, "machine": platform.platform(), "seed": seed, "robots": robots,
        "goal_seed": goal_seed, "predictor": kind, "fit": str(fit_path), "walks": walks})
    live_figure(walks, out / "stop_live.png")
    return table


def on_the_edge(d: np.ndarray, lim: float) -> tuple[np.ndarray, np.ndarray]:
    """(points (n, 2) with those farther than ``lim`` from the origin moved onto that
    circle along their bearing, which they were: (n,) bool)."""
    d = np.array(d, dtype=float)
    r = np.hypot(d[:, 0], d[:, 1])
    far = r > lim
    d[far] *= (lim / r[far])[:, None]
    return d, far


def live_figure(walks: list[dict], path: Path, lim_cm: float = 6.0) -> None:
    """Each ``live`` walk's ends about their goals (start frame: ahead up, left left), the
    1, 2 and 3 cm circles drawn; ends beyond ``lim_cm`` on the edge as red crosses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(walks), figsize=(3.2 * len(walks), 3.6), sharex=True,
                             sharey=True, squeeze=False)
    for ax, w in zip(axes[0], walks, strict=True):
        d, far = on_the_edge(100 * np.asarray(w["end_from_goal_m"]), lim_cm)
        for c in (1, 2, 3):
            ax.add_patch(plt.Circle((0, 0), c, fill=False, lw=0.8,
                                    color="k" if c == 3 else "0.6"))
        ax.scatter(-d[~far, 1], d[~far, 0], s=10, alpha=0.7)
        ax.scatter(-d[far, 1], d[far, 0], s=16, marker="x", color="tab:red",
                   label=f"beyond {lim_cm:g} cm ({far.sum()})")
        name = "plain" if w["radius_cm"] is None else f"held on r = {w['radius_cm']:g} cm"
        ax.set_title(f"{name}: {w['within_3cm']:.0%} within 3 cm", fontsize=8)
        ax.set_xlabel("to the right of the goal [cm]", fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlim(-lim_cm - 0.5, lim_cm + 0.5)
        ax.set_ylim(-lim_cm - 0.5, lim_cm + 0.5)
        ax.legend(fontsize=6, loc="lower right")
    axes[0][0].set_ylabel("ahead of the goal [cm]", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _load(path: Path) -> dict:
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def analyse(fit_path: Path, judge_path: Path, out: Path) -> str:
    walks = {"fit": _load(fit_path), "judge": _load(judge_path)}
    cols = {k: _columns(w["looks"]) for k, w in walks.items()}
    obs = {k: observables(c) for k, c in cols.items()}
    tgt = {k: drift(cols[k], obs[k][1]) for k in cols}
    coef = fit(obs["fit"][0], tgt["fit"])
    scale = obs_scale(cols["fit"]["obs"])
    motor = {k: with_motor_side(obs[k][0], cols[k]["obs"], scale) for k in cols}
    coef_m = fit(motor["fit"], tgt["fit"])

    def predictors(k: str, lead: float) -> dict:
        feats, r0, vel = obs[k]
        return {"the copy (the oracle)": None,
                "none (the newest report)": r0[:, :2],
                "constant-velocity lead": to_world(r0, vel * lead),
                "fitted (ridge)": to_world(r0, feats @ coef),
                "fitted with the motor side (ridge)": to_world(r0, motor[k] @ coef_m)}

    def share(k, pred, r):
        w = walks[k]
        return float(np.mean(replay(cols[k], w["goals"], w["error_m"], pred, r) <= ARRIVED_M))

    lead = max(LEADS_S, key=lambda s: share("fit", predictors("fit", s)[
        "constant-velocity lead"], ARRIVED_M))
    rows = []
    for name in predictors("fit", lead):
        radii = (ARRIVED_M * 100,) if name == "the copy (the oracle)" else RADII_CM
        r = max(radii, key=lambda cm: share("fit", predictors("fit", lead)[name], cm / 100))
        resid = {}
        for k in cols:
            p = predictors(k, lead)[name]
            rel = np.zeros_like(tgt[k]) if p is None else _rot(p - obs[k][1][:, :2],
                                                               obs[k][1][:, 2])
            if p is None:
                rel = tgt[k]
            resid[k] = float(np.sqrt(np.mean(np.sum((tgt[k] - rel) ** 2, axis=1))))
        rows.append({"predictor": name, "radius_cm": r, "lead_s": lead
                     if name == "constant-velocity lead" else None,
                     "fit_share": share("fit", predictors("fit", lead)[name], r / 100),
                     "judge_share": share("judge", predictors("judge", lead)[name], r / 100),
                     "fit_residual_cm": 100 * resid["fit"],
                     "judge_residual_cm": 100 * resid["judge"]})
    plain = {k: float(np.mean(w["error_m"] <= ARRIVED_M)) for k, w in walks.items()}
    spread = {k: 100 * float(np.sqrt(np.mean(np.sum((tgt[k] - tgt[k].mean(0)) ** 2, 1))))
              for k in cols}
    cmd = (f"python results/goal_walk/stop_drift/stop_drift.py analyse --fit {fit_path} "
           f"--judge {judge_path} --out {out}")
    seeds = {k: f"{int(w['seed'])}..{int(w['seed']) + len(w['error_m']) - 1}"
             for k, w in walks.items()}
    lines = [
        f"Regenerate: `{cmd}` (after the two `collect` runs of the script's docstring)",
        f"Machine: {platform.platform()} (analysis); the walks: {walks['fit']['machine']}, "
        f"{float(walks['fit']['seconds']):.0f} s and {float(walks['judge']['seconds']):.0f} s. "
        f"Validation robots: fit on env seeds {seeds['fit']}, judged on {seeds['judge']} "
        f"(goal seed {int(walks['fit']['goal_seed'])}); `policies/floor_command_goal` with "
        f"`--clock-floor 0.5 --stop-hold --wire-speed-limit "
        f"{float(walks['fit']['limit']):g}`, the default tracker (10 Hz, 100 ms, 5 mm, "
        f"0.02 rad) and operator. Looks: {len(cols['fit']['step'])} and "
        f"{len(cols['judge']['step'])}, every 2 control steps while within 5 cm (true "
        f"distance); the stop's drift (the copy's end 1 s after a held stop, from the newest "
        f"report) spreads {spread['fit']:.1f} and {spread['judge']:.1f} cm RMS about its mean.",
        "",
        "| stop rule: the end predicted by | radius [cm] | residual of the end, fit / judged "
        "[cm RMS] | within 3 cm, fit | within 3 cm, judged |",
        "|---|---:|---:|---:|---:|",
        f"| (the plain walk: the operator stops inside 2 cm as seen) | | | {plain['fit']:.0%} | "
        f"{plain['judge']:.0%} |"]
    for r in rows:
        name = r["predictor"] + (f" ({r['lead_s']:g} s)" if r["lead_s"] else "")
        lines.append(f"| {name} | {r['radius_cm']:g} | {r['fit_residual_cm']:.2f} / "
                     f"{r['judge_residual_cm']:.2f} | {r['fit_share']:.0%} | "
                     f"{r['judge_share']:.0%} |")
    table = "\n".join(lines)
    write_report(out, "stop_drift", table, {
        "command": cmd, "machine": platform.platform(), "plain_share": plain,
        "drift_spread_cm": spread, "rows": rows, "ridge": RIDGE,
        "coefficients": coef.round(6).tolist()})
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--robots", type=int, default=100)
    c.add_argument("--seed", type=int, default=500000)
    c.add_argument("--goal-seed", type=int, default=GOAL_SEED)
    c.add_argument("--wire-speed-limit", type=float, default=WIRE_LIMIT)
    c.add_argument("--out", type=Path, required=True)
    a_ = sub.add_parser("analyse")
    a_.add_argument("--fit", type=Path, required=True)
    a_.add_argument("--judge", type=Path, required=True)
    a_.add_argument("--out", type=Path, required=True)
    lv = sub.add_parser("live")
    lv.add_argument("--fit", type=Path, required=True)
    lv.add_argument("--predictor", choices=("report", "motor"), default="motor")
    lv.add_argument("--radius", type=float, action="append", required=True,
                    help="cm; repeat for more")
    lv.add_argument("--robots", type=int, default=100)
    lv.add_argument("--seed", type=int, default=500000)
    lv.add_argument("--goal-seed", type=int, default=GOAL_SEED)
    lv.add_argument("--wire-speed-limit", type=float, default=WIRE_LIMIT)
    lv.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.what in ("collect", "live") and a.seed >= 900000:
        ap.error(f"--seed {a.seed} is a test seed: this probe chooses, so it walks "
                 f"validation robots only")
    if a.what == "live":
        bad = [r for r in a.radius if not (np.isfinite(r) and 0 < r <= 100 * WITHIN_M)]
        if bad:
            ap.error(f"--radius must be in (0, {100 * WITHIN_M:g}] cm, got {bad}")
        if not a.fit.is_file():
            ap.error(f"--fit {a.fit}: no such file (write it with collect)")
        live(a.fit, a.predictor, a.radius, a.robots, a.seed, a.goal_seed,
             a.wire_speed_limit, a.out)  # prints its table
    elif a.what == "collect":
        got = collect(a.robots, a.seed, a.goal_seed, a.wire_speed_limit)
        a.out.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(a.out, **got)
        print(f"{len(got['looks'])} looks, {got['seconds']:.0f} s, plain walk "
              f"{np.mean(got['error_m'] <= ARRIVED_M):.0%} within 3 cm", flush=True)
    else:
        analyse(a.fit, a.judge, a.out)  # prints its table
    return 0


if __name__ == "__main__":
    sys.exit(main())
