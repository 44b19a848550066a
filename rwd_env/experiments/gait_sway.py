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
back and forth as well. Writes ``<out>/gait_sway.{md,json}``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import VALIDATION_SEED, Controller, rollout
from rwd_env.experiments.report import write_report
from rwd_env.params import CONTROL_DT

STEPS = int(round(30.0 / CONTROL_DT))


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


def run(controllers: list[Controller], robots: int, seed: int, steps: int = STEPS) -> dict:
    from rwd_env.envs.config import EnvConfig

    period = period_steps()
    seeds = [seed + i for i in range(robots)]
    out = {}
    for ctrl in controllers:
        rec: list[np.ndarray] = []

        def record(t, info, done, rec=rec):
            rec.append(np.stack([info["x_position"], info["y_position"], info["yaw"]], axis=1))

        cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
        r = rollout(cfg, steps, seeds=seeds, controller=ctrl, on_step=record)
        path = np.array(rec).transpose(1, 0, 2)
        path[:, :, 2] = np.unwrap(path[:, :, 2], axis=1)
        pos, yaw, peaks = [], [], []
        for i, e in enumerate(r["episodes"]):
            dp, dy = sway(path[i], e["steps"], period)
            if len(dp):
                pos.append(dp)
                yaw.append(dy)
                peaks.append((dp.max(), dy.max()))
        if not pos:
            raise ValueError(f"{ctrl.name}: no walk lasted a gait period ({period} steps)")
        pos, yaw, peaks = np.concatenate(pos), np.concatenate(yaw), np.array(peaks)
        out[ctrl.name] = {"position_rms_m": float(np.sqrt(np.mean(pos ** 2))),
                          "yaw_rms_rad": float(np.sqrt(np.mean(yaw ** 2))),
                          "position_peak_m": float(peaks[:, 0].mean()),
                          "yaw_peak_rad": float(peaks[:, 1].mean()),
                          "robots_with_a_period": len(peaks)}
    return {"controllers": out, "period_steps": period}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.gait_sway",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", type=Path, action="append", default=[],
                    help="a floor policy directory (repeatable); the open loop always")
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--seed", type=int, default=VALIDATION_SEED, help="first env seed")
    ap.add_argument("--out", type=Path, default=Path("results/commands"))
    a = ap.parse_args(argv)
    if a.robots < 1:
        ap.error(f"need --robots >= 1, got {a.robots}")
    t0 = time.time()
    try:
        res = run([Controller(None)] + [Controller(p) for p in a.policy], a.robots, a.seed)
    except ValueError as e:
        ap.error(str(e))
    pol = "".join(f" --policy {p}" for p in a.policy)
    cmd = (f"python -m rwd_env.experiments.gait_sway{pol} --robots {a.robots} --seed {a.seed} "
           f"--out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores; {time.time() - t0:.0f} s. "
             f"{a.robots} randomised robots (env seeds {a.seed}..{a.seed + a.robots - 1}), "
             f"each walk 30 s or to the chain's end; sway: each step's torso position and "
             f"yaw against their mean over the gait period ({res['period_steps']} steps) "
             f"centred on it.", "",
             "| controller | position sway RMS [cm] | largest per robot [cm] | yaw sway RMS "
             "[rad] | largest per robot [rad] | robots |",
             "|---|---:|---:|---:|---:|---:|"]
    for name, r in res["controllers"].items():
        lines.append(f"| {name} | {100 * r['position_rms_m']:.1f} | "
                     f"{100 * r['position_peak_m']:.1f} | {r['yaw_rms_rad']:.3f} | "
                     f"{r['yaw_peak_rad']:.3f} | {r['robots_with_a_period']} |")
    write_report(a.out, "gait_sway", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), **res})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
