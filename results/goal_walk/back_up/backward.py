"""How the open loop walks backed up (issue 28; validation robots only).

    python results/goal_walk/back_up/backward.py --robots 16 --seconds 20 \
        --out results/goal_walk/back_up

``EnvConfig.back_up`` runs the gait clock backward at a turn on the spot. This walks the
open loop (the zero action, so the residual is zero) on ``--robots`` randomised validation
robots (env seeds 500000+) for ``--seconds`` s from the home pose: forward (a command of
2 cm/s, which the zero action walks at the plain walking scale) and backed up (forward 0,
a yaw rate of +-0.05 rad/s) at each backing turn input of ``TURNS``. It measures where
the torso ends in its start-heading frame (ahead, to the left), its yaw change, and the
course over the floor against the heading (the direction of the displacement less the
mean of the start and end yaw, for a robot backed up taken against its back). The env is
the goal policy's contract (``gait_modulation``, ``modulation_scale`` 0.99, commands) with
``back_up`` set. Writes ``<out>/backward.{md,json}``.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.experiments.report import machine, write_report
from rwd_env.operator import wrap
from rwd_env.params import CONTROL_DT

VALIDATION_SEED = 500000
TURNS = (0.0, 0.5)
YAW_RATE = 0.05  # rad/s: the command's yaw rate (its sign is what backing reads)
FORWARD = 0.02  # m/s: the forward reference's command


def walk(seed: int, command: tuple[float, float], turn: float, seconds: float) -> dict:
    """One robot's open loop under ``command`` with ``back_up`` ``turn``."""
    import gymnasium as gym

    from rwd_env import FLOOR_ENV_ID

    env = gym.make(FLOOR_ENV_ID, commands=True, gait_modulation=True, modulation_scale=0.99,
                   back_up=turn, domain_randomization=True).unwrapped
    env.reset(seed=seed)
    core = env.core
    p0, y0 = core.start_pos[0, :2].copy(), float(core.heading[0])
    core.set_command([0], np.array([command], dtype=float))
    zero = np.zeros(env.action_space.shape, np.float32)
    k, ended = 0, None
    while k < int(round(seconds / CONTROL_DT)):
        _, _, term, trunc, info = env.step(zero)
        k += 1
        if term or trunc:
            ended = str(np.ravel(info["termination"])[0])
            break
    d = core.sim.torso_pos()[0, :2] - p0
    y1 = float(core.sim.torso_rpy()[0, 2])
    env.close()
    c, s = np.cos(y0), np.sin(y0)
    ahead, left = float(c * d[0] + s * d[1]), float(-s * d[0] + c * d[1])
    back = command[0] == 0.0
    face = y0 + 0.5 * float(wrap(y1 - y0)) + (np.pi if back else 0.0)
    return {"seed": seed, "ahead_m": ahead, "left_m": left, "yaw_change_rad": float(wrap(y1 - y0)),
            "course_off_rad": float(wrap(np.arctan2(d[1], d[0]) - face)),
            "seconds": k * CONTROL_DT, "ended": ended}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/back_up"))
    a = ap.parse_args(argv)
    t0 = time.time()
    seeds = [VALIDATION_SEED + i for i in range(a.robots)]
    cases = [("forward", (FORWARD, 0.0), 0.0)] + [
        (f"backed up, turn {t:g}, yaw rate {sign * YAW_RATE:+g} rad/s", (0.0, sign * YAW_RATE), t)
        for t in TURNS for sign in (1, -1)]
    rows = []
    for name, command, turn in cases:
        per = [walk(s, command, turn, a.seconds) for s in seeds]
        row = {"case": name, "command": list(command), "back_up": turn, "robots": per}
        for key in ("ahead_m", "left_m", "yaw_change_rad", "course_off_rad"):
            v = np.array([p[key] for p in per])
            row[key], row[key + "_sd"] = float(v.mean()), float(v.std())
        row["speed_cm_s"] = float(np.mean([100 * np.hypot(p["ahead_m"], p["left_m"])
                                           / p["seconds"] for p in per]))
        row["ended"] = int(sum(p["ended"] is not None for p in per))
        rows.append(row)
        print(f"{name}: ahead {100 * row['ahead_m']:+.1f} cm, left {100 * row['left_m']:+.1f} "
              f"cm, course off {row['course_off_rad']:+.2f} rad", flush=True)
    cmd = (f"python results/goal_walk/back_up/backward.py --robots {a.robots} --seconds "
           f"{a.seconds:g} --out {a.out}")
    lines = [
        f"Regenerate: `{cmd}`",
        f"Machine: {machine()}; {time.time() - t0:.0f} s. The open loop (the zero action) "
        f"of {a.robots} randomised validation robots (env seeds {seeds[0]}..{seeds[-1]}) for "
        f"{a.seconds:g} s from home, in the goal policy's contract with `back_up` set; "
        f"mean ± sd over the robots, in each robot's start-heading frame. Course off: the "
        f"displacement's direction less the robot's mean facing (its back, backed up).", "",
        "| case | ahead [cm] | to the left [cm] | over the floor [cm/s] | yaw change [rad] "
        "| course off [rad] | ended early |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['case']} | {100 * r['ahead_m']:+.1f} ± {100 * r['ahead_m_sd']:.1f} | "
            f"{100 * r['left_m']:+.1f} ± {100 * r['left_m_sd']:.1f} | {r['speed_cm_s']:.2f} | "
            f"{r['yaw_change_rad']:+.3f} ± {r['yaw_change_rad_sd']:.3f} | "
            f"{r['course_off_rad']:+.2f} ± {r['course_off_rad_sd']:.2f} | {r['ended']} |")
    write_report(a.out, "backward", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "robots": a.robots,
                  "seconds": a.seconds, "seeds": seeds, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
