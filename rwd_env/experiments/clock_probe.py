"""Does a command policy keep its gait clock running while it is asked to walk?

    python -m rwd_env.experiments.clock_probe --policy policies/floor_command_goal \
        --robots 100 --seed 900000 --out results/goal_walk/clock_floor

Each robot (randomised physics, env seed ``--seed`` + i) walks one fixed command,
``--forward`` m/s straight ahead, for ``--seconds`` or to the chain's end or a fall,
twice: under the policy's own clock and with the gait clock governed at ``--floor``
(``rwd_env.envs.action.clock_floor``, a walking scale). Per walk, from the gait time after
every step: the seconds the clock ran slower than ``STOPPED_SCALE`` (a stopped clock:
the gait's 4.4 s period stretched past 88 s) in all and in the longest unbroken stretch,
and whether it was stopped over the walk's last ``END_S`` (the walk ended with the gait
stopped, though asked to walk); the distance walked along the start heading; and
whether the walk reached the chain's end. Writes
``<out>/clock_probe.{md,json}``.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import TEST_SEED, Controller, mean_ci, rollout
from rwd_env.experiments.report import machine, write_report
from rwd_env.params import CONTROL_DT

STOPPED_SCALE = 0.05  # a clock this slow has stopped: the gait's period x 20
END_S = 2.0  # s: a clock stopped over the walk's last END_S stayed stopped


def clock_figures(tau: np.ndarray, steps: int, dt: float = CONTROL_DT) -> dict:
    """Of one walk's gait times after each step (T,), the first ``steps``: the seconds its
    clock ran slower than STOPPED_SCALE in all and in its longest unbroken stretch, and
    whether it was stopped over the walk's last END_S (every step of them)."""
    t = np.asarray(tau, dtype=float)[:steps]
    stopped = np.diff(t, prepend=0.0) / dt < STOPPED_SCALE
    longest = run = 0
    for s in stopped:
        run = run + 1 if s else 0
        longest = max(longest, run)
    last = max(1, int(round(END_S / dt)))
    return {"clock_stopped_s": float(stopped.sum() * dt), "longest_stop_s": longest * dt,
            "stopped_at_end": bool(len(stopped) >= last and stopped[-last:].all())}


def walk(policy: Controller, robots: int, seed: int, forward: float, seconds: float,
         floor: float | None) -> list[dict]:
    """Per robot: ``clock_figures``, ``ahead_m`` (along the start heading), ``steps``,
    ``chain_end`` and ``fell`` of the fixed-command walk."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.experiments.command_tracking import FixedCommand

    cmds = np.tile([forward, 0.0], (robots, 1))
    ctrl = FixedCommand(policy, cmds, floor)
    cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
    taus = []
    r = rollout(cfg, int(round(seconds / CONTROL_DT)), seeds=[seed + i for i in range(robots)],
                controller=ctrl,
                on_step=lambda t, info, done: taus.append(ctrl.core.tau.copy()))
    taus = np.array(taus).T
    rows = []
    for i, e in enumerate(r["episodes"]):
        rows.append({"seed": seed + i, "steps": int(e["steps"]), "fell": bool(e["fell"]),
                     "chain_end": bool(e["reached_chain"]),
                     "ahead_m": float(e["progress_m"]),
                     **clock_figures(taus[i], int(e["steps"]))})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.clock_probe",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", type=Path, required=True, help="a command policy")
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=TEST_SEED)
    ap.add_argument("--forward", type=float, default=0.0333, help="m/s, the command")
    ap.add_argument("--seconds", type=float, default=30.0, help="s, the longest walk")
    ap.add_argument("--floor", type=float, default=0.5, help="the governed walk's floor")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/clock_floor"))
    a = ap.parse_args(argv)
    if a.robots < 2 or not (np.isfinite(a.seconds) and a.seconds >= 1.0):
        ap.error(f"need --robots >= 2 and --seconds >= 1, got {a.robots}, {a.seconds}")
    t0 = time.time()
    try:
        pol = Controller(a.policy)
        if not 0 < a.forward <= pol.cfg.command_forward_max:
            ap.error(f"need --forward in (0, {pol.cfg.command_forward_max:g}] m/s (the "
                     f"policy's range), got {a.forward}")
        res = {"own": walk(pol, a.robots, a.seed, a.forward, a.seconds, None),
               "governed": walk(pol, a.robots, a.seed, a.forward, a.seconds, a.floor)}
    except ValueError as e:
        ap.error(str(e))
    cmd = (f"python -m rwd_env.experiments.clock_probe --policy {a.policy} --robots "
           f"{a.robots} --seed {a.seed} --forward {a.forward:g} --seconds {a.seconds:g} "
           f"--floor {a.floor:g} --out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; "
             f"{time.time() - t0:.0f} s. {a.robots} randomised robots (env seeds "
             f"{a.seed}..{a.seed + a.robots - 1}), each walking {a.forward * 100:g} cm/s "
             f"straight ahead for {a.seconds:g} s or to the chain's end or a fall, under the "
             f"policy's own gait clock and with the clock at walking scale {a.floor:g} or "
             f"faster (`clock_floor`). A clock slower than {STOPPED_SCALE:g} has stopped; "
             f"stopped at the end: over every step of the walk's last {END_S:g} s. Means "
             f"with 95 % intervals over the robots.", "",
             "| clock | stopped at the end | clock stopped [s] | longest stop [s] | "
             "walked ahead [cm] | reached the chain's end | falls |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for key, name in (("own", "the policy's own"), ("governed", f"floor {a.floor:g}")):
        rows = res[key]

        def cell(k, scale=1.0, rows=rows):
            m, ci = mean_ci(scale * np.array([r[k] for r in rows], dtype=float))
            return f"{m:.1f} ± {ci:.1f}"

        lines.append(f"| {name} | {np.mean([r['stopped_at_end'] for r in rows]):.0%} | "
                     f"{cell('clock_stopped_s')} | {cell('longest_stop_s')} | "
                     f"{cell('ahead_m', 100.0)} | "
                     f"{np.mean([r['chain_end'] for r in rows]):.0%} | "
                     f"{np.mean([r['fell'] for r in rows]):.2f} |")
    write_report(a.out, "clock_probe", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "floor": a.floor,
                  "forward_m_s": a.forward, "seconds": a.seconds, **res})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
