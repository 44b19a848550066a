"""How far the trot itself sways the torso within a gait period: what a goal's radius and
a heading target are up against.

    python -m rwd_env.experiments.gait_sway --robots 16 --seed 500000 --out results/commands

Each robot (randomised physics, env seed ``--seed`` + i) walks 30 s (or to the chain's
end, or a fall) under the open loop and under each ``--policy``. The torso's position
(x, y) and yaw are taken every control step; their sway is each one's deviation from its
own mean over the gait period centred on that step (4.4 s), over the steps that have a
whole period on both sides. Reported per controller: the RMS of the sway over all those
steps of all robots, and the mean over the robots of each robot's largest sway. The
torso's origin sits above the feet, so its rocking (roll, pitch) moves it sideways and
back and forth as well.

The crab: between each two consecutive whole gait periods of a walk (from the first
step), the direction from the torso's mean position over the first to its mean position
over the second, against its mean yaw over the two (rad, + the robot walks to the left of
where it faces), where the two means lie at least ``CRAB_MIN_MOVE`` apart (a robot standing
still has no direction of travel). The means, not the periods' end points: the trot sways
the torso by as much as a period's progress. A robot's crab is the mean over its pairs of
periods. Reported per controller: the mean over the robots with its 95 % interval, the
robots' spread (SD) and their mean |crab|, and the mean over the robots of each pair's
crab. A robot sent straight to a goal arrives facing its crab off the bearing.

A policy trained with commands (``commands`` in its env config) walks one fixed command,
``--forward`` m/s ahead and no turn, with ``--clock-floor`` as ``goal_walk``'s; the others
ignore both. Writes ``<out>/gait_sway.{md,json}``.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import VALIDATION_SEED, Controller, mean_ci, rollout
from rwd_env.experiments.report import machine, write_report
from rwd_env.operator import wrap
from rwd_env.params import CONTROL_DT

STEPS = int(round(30.0 / CONTROL_DT))
# m: the least distance between two gait periods' mean positions that gives them a
# direction of travel (the tracker's noise is 5 mm; the open loop walks about 4 cm a period)
CRAB_MIN_MOVE = 0.005


def period_steps() -> int:
    """Control steps in one period of the paper's gait."""
    from rwd_env.gait import PAPER_FINAL_DESIGN, plan_gait

    return int(round(plan_gait(PAPER_FINAL_DESIGN).period / CONTROL_DT))


def sway(path: np.ndarray, steps: int, period: int) -> tuple[np.ndarray, np.ndarray]:
    """(position sway (k,) m, yaw sway (k,) rad) of one path (T, 3: x, y, yaw unwrapped)
    over its first ``steps`` steps: each step's deviation from the mean over the
    ``period`` steps centred on it (one more where ``period`` is even, so that the step is
    the window's centre), for the steps with half a period on both sides."""
    w = period | 1
    p = np.asarray(path, dtype=float)[:steps]
    if len(p) < w:
        return np.zeros(0), np.zeros(0)
    c = np.cumsum(np.vstack([np.zeros((1, 3)), p]), axis=0)
    mean = (c[w:] - c[:-w]) / w  # mean over p[i : i + w], centred on p[i + w // 2]
    centre = p[w // 2: w // 2 + len(mean)]
    d = centre - mean
    return np.hypot(d[:, 0], d[:, 1]), np.abs(d[:, 2])


def crab(path: np.ndarray, steps: int, period: int,
         min_move: float = CRAB_MIN_MOVE) -> np.ndarray:
    """(k - 1,) rad, + left, for a path (T, 3: x, y, yaw unwrapped) of k whole periods
    within its first ``steps`` steps (from its first step): between each two consecutive
    periods, the direction from the torso's mean position over the first to its mean
    position over the second (the trot's sway, as large as a period's progress, averages
    out of both) against its mean yaw over the two; NaN where the two means are less than
    ``min_move`` m apart."""
    p = np.asarray(path, dtype=float)[:steps]
    k = len(p) // period
    if k < 2:
        return np.zeros(0)
    means = p[:k * period].reshape(k, period, 3).mean(axis=1)
    d = means[1:, :2] - means[:-1, :2]
    yaw = 0.5 * (means[1:, 2] + means[:-1, 2])
    moved = np.hypot(d[:, 0], d[:, 1]) >= min_move
    return np.where(moved, wrap(np.arctan2(d[:, 1], d[:, 0]) - yaw), np.nan)


def commanded(ctrl: Controller, robots: int, forward: float,
              clock_floor: float | None) -> Controller:
    """``ctrl`` walking ``forward`` m/s and no turn if it was trained with commands."""
    if ctrl.cfg is None or not ctrl.cfg.commands:
        return ctrl
    from rwd_env.experiments.command_tracking import FixedCommand

    if not (np.isfinite(forward) and 0 <= forward <= ctrl.cfg.command_forward_max):
        raise ValueError(f"{ctrl.name}: --forward must be in [0, "
                         f"{ctrl.cfg.command_forward_max}] m/s (its range), got {forward}")
    return FixedCommand(ctrl, np.tile([forward, 0.0], (robots, 1)), clock_floor)


def run(controllers: list[Controller], robots: int, seed: int, steps: int = STEPS,
        forward: float = 0.02, clock_floor: float | None = None) -> dict:
    from rwd_env.envs.config import EnvConfig

    period = period_steps()
    seeds = [seed + i for i in range(robots)]
    out = {}
    for ctrl in controllers:
        ctrl = commanded(ctrl, robots, forward, clock_floor)
        rec: list[np.ndarray] = []

        def record(t, info, done, rec=rec):
            rec.append(np.stack([info["x_position"], info["y_position"], info["yaw"]], axis=1))

        cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
        r = rollout(cfg, steps, seeds=seeds, controller=ctrl, on_step=record)
        path = np.array(rec).transpose(1, 0, 2)
        path[:, :, 2] = np.unwrap(path[:, :, 2], axis=1)
        pos, yaw, peaks, crabs, by_period = [], [], [], [], []
        for i, e in enumerate(r["episodes"]):
            dp, dy = sway(path[i], e["steps"], period)
            if len(dp):
                pos.append(dp)
                yaw.append(dy)
                peaks.append((dp.max(), dy.max()))
            c = crab(path[i], e["steps"], period)
            by_period.append(c)
            if np.isfinite(c).any():
                crabs.append(float(np.nanmean(c)))
        if not pos:
            raise ValueError(f"{ctrl.name}: no walk lasted a gait period ({period} steps)")
        pos, yaw, peaks = np.concatenate(pos), np.concatenate(yaw), np.array(peaks)
        cm, cci = mean_ci(crabs) if crabs else (float("nan"), float("nan"))
        k = max(len(c) for c in by_period)
        table = np.full((len(by_period), k), np.nan)
        for i, c in enumerate(by_period):
            table[i, :len(c)] = c
        per_period = [float(np.nanmean(col)) if np.isfinite(col).any() else None
                      for col in table.T]
        per_period_n = [int(np.isfinite(col).sum()) for col in table.T]
        out[ctrl.name] = {"position_rms_m": float(np.sqrt(np.mean(pos ** 2))),
                          "yaw_rms_rad": float(np.sqrt(np.mean(yaw ** 2))),
                          "position_peak_m": float(peaks[:, 0].mean()),
                          "yaw_peak_rad": float(peaks[:, 1].mean()),
                          "robots_with_a_period": len(peaks),
                          "crab_rad": cm, "crab_ci_rad": cci,
                          "crab_sd_rad": float(np.std(crabs)) if crabs else float("nan"),
                          "crab_abs_rad": float(np.mean(np.abs(crabs))) if crabs
                          else float("nan"),
                          "robots_with_a_crab": len(crabs),
                          "crab_by_period_rad": per_period,
                          "crab_by_period_robots": per_period_n,
                          "command": ctrl.commands[0].tolist() if hasattr(ctrl, "commands")
                          else None}
    return {"controllers": out, "period_steps": period}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.gait_sway",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", type=Path, action="append", default=[],
                    help="a floor policy directory (repeatable); the open loop always")
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--seed", type=int, default=VALIDATION_SEED, help="first env seed")
    ap.add_argument("--forward", type=float, default=0.02,
                    help="m/s: the fixed forward command of a policy trained with commands")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="a command policy's gait clock floor while walking (goal_walk's)")
    ap.add_argument("--out", type=Path, default=Path("results/commands"))
    a = ap.parse_args(argv)
    if a.robots < 1:
        ap.error(f"need --robots >= 1, got {a.robots}")
    t0 = time.time()
    try:
        res = run([Controller(None)] + [Controller(p) for p in a.policy], a.robots, a.seed,
                  forward=a.forward, clock_floor=a.clock_floor)
    except ValueError as e:
        ap.error(str(e))
    pol = "".join(f" --policy {p}" for p in a.policy)
    commands = [n for n, r in res["controllers"].items() if r["command"] is not None]
    extra = (f" --forward {a.forward:g}" if commands else "") + (
        f" --clock-floor {a.clock_floor:g}" if commands and a.clock_floor is not None else "")
    cmd = (f"python -m rwd_env.experiments.gait_sway{pol} --robots {a.robots} --seed {a.seed}"
           f"{extra} --out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; {time.time() - t0:.0f} s. "
             f"{a.robots} randomised robots (env seeds {a.seed}..{a.seed + a.robots - 1}), "
             f"each walk 30 s or to the chain's end; sway: each step's torso position and "
             f"yaw against their mean over the gait period ({res['period_steps']} steps) "
             f"centred on it. Crab: from the torso's mean position over one whole gait "
             f"period to its mean over the next, the direction against its mean yaw over "
             f"the two (+ left of where it faces; means {100 * CRAB_MIN_MOVE:.1f} cm or more "
             f"apart); each robot's mean over its pairs of periods; over the robots, the "
             f"mean with its 95 % interval, their SD and their mean |crab|."
             + (f" {', '.join(commands)} walked a fixed command of {100 * a.forward:.1f} cm/s "
                f"ahead and no turn" + (f", the gait clock at walking scale "
                                        f"{a.clock_floor:g} or faster"
                                        if a.clock_floor is not None else "") + "."
                if commands else ""), "",
             "| controller | position sway RMS [cm] | largest per robot [cm] | yaw sway RMS "
             "[rad] | largest per robot [rad] | robots | crab [rad] | robots' SD [rad] | "
             "mean abs crab [rad] | robots with a crab |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, r in res["controllers"].items():
        lines.append(f"| {name} | {100 * r['position_rms_m']:.1f} | "
                     f"{100 * r['position_peak_m']:.1f} | {r['yaw_rms_rad']:.3f} | "
                     f"{r['yaw_peak_rad']:.3f} | {r['robots_with_a_period']} | "
                     f"{r['crab_rad']:+.3f} ± {r['crab_ci_rad']:.3f} | {r['crab_sd_rad']:.3f} | "
                     f"{r['crab_abs_rad']:.3f} | {r['robots_with_a_crab']} |")
    k = max(len(r["crab_by_period_rad"]) for r in res["controllers"].values())
    lines += ["", "The crab from each gait period to the next, the mean over the robots "
              "that walked both with a direction [rad] (period 1 from the start; in brackets "
              "how many robots: fewer walk on where the chain's end or a fall ends walks):", "",
              "| controller | " + " | ".join(f"{j + 1}-{j + 2}" for j in range(k)) + " |",
              "|---|" + "---:|" * k]
    for name, r in res["controllers"].items():
        cells = [("" if v is None else f"{v:+.3f} ({m})")
                 for v, m in zip(r["crab_by_period_rad"], r["crab_by_period_robots"],
                                 strict=True)]
        lines.append(f"| {name} | " + " | ".join(cells + [""] * (k - len(cells))) + " |")
    write_report(a.out, "gait_sway", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), **res})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
