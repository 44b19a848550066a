"""What the gait can do: the open loop's speed and yaw rate over its walking scale and turn.

    python -m rwd_env.experiments.command_range --robots 16 --out results/commands

The gait has two inputs (``rwd_env.gait``): the walking scale (the gait clock's rate) and
the turn (the inner side's amplitude shrinks). For each pair on a grid, the open loop
walks ``--robots`` randomised validation robots (seeds 500000 + i) for ``--seconds`` s
(or to the chain's end): its speed along the torso's start heading over the walk, and its
yaw rate (the unwrapped heading change over the walk's time), mean and spread over the
robots. The command ranges of ``EnvConfig.commands`` (``COMMAND_FORWARD_MAX``,
``COMMAND_YAW_RATE_MAX``) are stated against it. Writes ``<out>/range.{md,json}``.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import VALIDATION_SEED, rollout
from rwd_env.experiments.report import machine, write_report
from rwd_env.params import CONTROL_DT

SCALES = (0.5, 0.75, 1.0, 1.25, 1.5)
TURNS = (-1.0, -0.5, 0.0, 0.5, 1.0)


def sweep(robots: int, seconds: float, scales=SCALES, turns=TURNS) -> list[dict]:
    """One row per (walking scale, turn): mean and sd over the robots of the speed along
    the start heading (cm/s) and the yaw rate (rad/s)."""
    from rwd_env.envs.config import EnvConfig

    seeds = [VALIDATION_SEED + i for i in range(robots)]
    steps = int(round(seconds / CONTROL_DT))
    rows = []
    for s in scales:
        for turn in turns:
            yaw = []
            cfg = EnvConfig(task="floor", domain_randomization=True, walking_scale=s,
                            turn=turn)
            r = rollout(cfg, steps, seeds=seeds,
                        on_step=lambda t, info, done, y=yaw: y.append(info["yaw"].copy()))
            y = np.unwrap(np.array(yaw), axis=0)
            n = np.array([e["steps"] for e in r["episodes"]])
            rate = np.array([(y[k - 1, i] - y[0, i]) / ((k - 1) * CONTROL_DT)
                             for i, k in enumerate(n)])
            speed = np.array([e["free_speed_cm_s"] for e in r["episodes"]])
            rows.append({"walking_scale": s, "turn": turn,
                         "speed_cm_s": float(speed.mean()), "speed_sd": float(speed.std()),
                         "yaw_rate_rad_s": float(rate.mean()), "yaw_rate_sd": float(rate.std()),
                         "fell": float(np.mean([e["fell"] for e in r["episodes"]]))})
            print(f"scale {s} turn {turn:+.1f}: {rows[-1]['speed_cm_s']:.2f} cm/s, "
                  f"{rows[-1]['yaw_rate_rad_s']:+.4f} rad/s", flush=True)
    return rows


def main(argv=None) -> int:
    from rwd_env.envs.config import COMMAND_FORWARD_MAX, COMMAND_YAW_RATE_MAX

    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.command_range",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=30.0, help="s per walk at most")
    ap.add_argument("--out", type=Path, default=Path("results/commands"))
    a = ap.parse_args(argv)
    if a.robots < 2 or not a.seconds > 1:
        ap.error(f"need --robots >= 2 and --seconds > 1, got {a.robots}, {a.seconds}")
    t0 = time.time()
    rows = sweep(a.robots, a.seconds)
    cmd = (f"python -m rwd_env.experiments.command_range --robots {a.robots} "
           f"--seconds {a.seconds:g} --out {a.out}")
    fast = max(r["speed_cm_s"] for r in rows)
    yaw = max(abs(r["yaw_rate_rad_s"]) for r in rows)
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; "
             f"{time.time() - t0:.0f} s. The open loop on {a.robots} randomised validation "
             f"robots (seeds {VALIDATION_SEED}..{VALIDATION_SEED + a.robots - 1}), each "
             f"walk {a.seconds:g} s or to the chain's end; mean (sd) over the robots.", "",
             "| walking scale | turn | speed along the start heading [cm/s] | "
             "yaw rate [rad/s] | falls |", "|---:|---:|---:|---:|---:|"]
    lines += [f"| {r['walking_scale']:g} | {r['turn']:+g} | {r['speed_cm_s']:.2f} "
              f"({r['speed_sd']:.2f}) | {r['yaw_rate_rad_s']:+.4f} ({r['yaw_rate_sd']:.4f}) | "
              f"{r['fell']:.2f} |" for r in rows]
    lines += ["", f"The open loop's inputs reach at most {fast:.2f} cm/s and "
                  f"{yaw:.3f} rad/s of yaw (a full turn input; half of it barely turns "
                  f"the robot). The env's command ranges (EnvConfig.commands) are forward "
                  f"0-{COMMAND_FORWARD_MAX * 100:g} cm/s and yaw rate "
                  f"+-{COMMAND_YAW_RATE_MAX:g} rad/s: the residual policies walk 4-11x the "
                  f"open loop's 0.86 cm/s (results/eval_floor), so forward reaches past "
                  f"the open loop's inputs; the yaw range is the open loop's full turn "
                  f"with a margin."]
    write_report(a.out, "range", "\n".join(lines), {"command": cmd,
                                                    "machine": platform.platform(),
                                                    "robots": a.robots, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
