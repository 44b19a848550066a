"""How well a command-conditioned floor policy walks to a fixed command, per command bin.

    python -m rwd_env.experiments.command_tracking --policy policies/floor_command \
        --robots 100 --seed 900000 --out results/goal_walk

Robot i (randomised physics, env seed ``--seed`` + i) walks to one fixed command for the
whole walk (30 s, or to the chain's end or a fall), the commands spread evenly over a
grid of ``--bins`` x ``--bins`` bins of the policy's ranges (forward [0, max] m/s, yaw
rate [-max, max] rad/s; the robots of a bin take its centre). From the torso's path, the
speed along its heading and the yaw rate over each gait period (as the env's tracking
terms measure them), after the first period; per bin, the RMS over the walk of their
errors against the command, as a fraction of each range (issue 28's target: <= 0.3).
Writes ``<out>/command_tracking.{md,json}``.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import TEST_SEED, Controller, WireSpeedLimited, rollout
from rwd_env.experiments.goal_walk import (
    CommandedController,
    clock_floor_flag,
    clock_floor_note,
    wire_limit,
    wire_speed_flag,
    wire_speed_note,
)
from rwd_env.experiments.report import machine, write_report
from rwd_env.params import CONTROL_DT

STEPS = int(round(30.0 / CONTROL_DT))


class FixedCommand(CommandedController):
    """``policy`` walking to one fixed command per robot (``commands`` (n, 2)), set on the
    core before the reset so that no command is drawn; ``clock_floor``:
    ``CommandedController``'s."""

    def __init__(self, policy: Controller, commands: np.ndarray,
                 clock_floor: float | None = None):
        super().__init__(policy, clock_floor)
        self.commands = commands

    def bind(self, core) -> None:
        super().bind(core)
        core.set_command(np.arange(core.n), self.commands)

    def act(self, obs, act_dim):
        return self.walk_to(obs, self.commands, act_dim)


def windowed(path: np.ndarray, steps: int, period_steps: int):
    """(forward m/s, yaw rate rad/s) arrays over each full gait period of a path (T, 3:
    x, y, yaw unwrapped) ending at steps period_steps .. steps - 1."""
    p = path[:steps]
    if len(p) <= period_steps:
        return np.zeros(0), np.zeros(0)
    from rwd_env.envs.core import pose_velocity

    return pose_velocity(p[:-period_steps], p[period_steps:], period_steps * CONTROL_DT)


def run(policy: Controller, robots: int, seed: int, bins: int, steps: int = STEPS,
        clock_floor: float | None = None) -> dict:
    from rwd_env.envs.config import EnvConfig
    from rwd_env.gait import PAPER_FINAL_DESIGN, plan_gait

    c = policy.cfg
    fcen = (np.arange(bins) + 0.5) / bins * c.command_forward_max
    ycen = -c.command_yaw_rate_max + (np.arange(bins) + 0.5) / bins * 2 * c.command_yaw_rate_max
    grid = np.array([(f, y) for f in fcen for y in ycen])
    cmds = grid[np.arange(robots) % len(grid)]
    ctrl = FixedCommand(policy, cmds, clock_floor)
    cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
    rec = []
    r = rollout(cfg, steps, seeds=[seed + i for i in range(robots)], controller=ctrl,
                on_step=lambda t, info, done: rec.append(
                    np.stack([info["x_position"], info["y_position"], info["yaw"]], axis=1)))
    path = np.array(rec).transpose(1, 0, 2)  # (robots, T, 3)
    path[:, :, 2] = np.unwrap(path[:, :, 2], axis=1)
    period = int(round(plan_gait(PAPER_FINAL_DESIGN).period / CONTROL_DT))
    rows = []
    for i, e in enumerate(r["episodes"]):
        f, y = windowed(path[i], e["steps"], period)
        rows.append({"seed": seed + i, "command": cmds[i].tolist(), "fell": bool(e["fell"]),
                     "steps": int(e["steps"]), "forward_mean": float(f.mean()) if len(f) else None,
                     "yaw_rate_mean": float(y.mean()) if len(y) else None,
                     "forward_rms_error": float(np.sqrt(np.mean((f - cmds[i, 0]) ** 2)))
                     if len(f) else None,
                     "yaw_rms_error": float(np.sqrt(np.mean((y - cmds[i, 1]) ** 2)))
                     if len(y) else None})
    return {"rows": rows, "forward_bins": fcen.tolist(), "yaw_bins": ycen.tolist()}


def bin_errors(res: dict, forward_range: float, yaw_range: float) -> list[dict]:
    """Per command bin of ``run``'s result (or its JSON) that has walks with a full period:
    the bin's command (``forward`` m/s, ``yaw_rate`` rad/s), its ``rows`` and the RMS over
    them of their RMS errors as a fraction of each range (``forward_error`` over
    ``forward_range`` m/s, ``yaw_error`` over ``yaw_range`` rad/s: issue 28's <= 0.3)."""
    out = []
    for f in res["forward_bins"]:
        for y in res["yaw_bins"]:
            rs = [r for r in res["rows"] if np.allclose(r["command"], [f, y])
                  and r["forward_rms_error"] is not None]
            if rs:
                out.append({"forward": f, "yaw_rate": y, "rows": rs,
                            "forward_error": float(np.sqrt(np.mean(
                                [r["forward_rms_error"] ** 2 for r in rs])) / forward_range),
                            "yaw_error": float(np.sqrt(np.mean(
                                [r["yaw_rms_error"] ** 2 for r in rs])) / yaw_range)})
    return out


def ranges_of_bins(forward_bins, yaw_bins) -> tuple[float, float]:
    """(forward range m/s, yaw-rate range rad/s) of the grid whose bin centres ``run``
    returned: forward centres (k + 1/2) / bins x max, yaw centres -max + (k + 1/2) / bins x
    2 max. Needs two yaw bins or more (one bin's centre is 0 whatever the range)."""
    nf, ny = len(forward_bins), len(yaw_bins)
    if nf < 1 or ny < 2:
        raise ValueError(f"need >= 1 forward and >= 2 yaw-rate bins to recover the ranges, "
                         f"got {nf} and {ny}")
    return (float(max(forward_bins)) / (1 - 0.5 / nf),
            2 * float(max(yaw_bins)) / (1 - 1 / ny))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.command_tracking",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    who = ap.add_mutually_exclusive_group(required=True)
    who.add_argument("--policy", type=Path, help="a floor policy trained with commands")
    who.add_argument("--mpc", action="store_true",
                     help="the steering bound (rwd_env.mpc.CommandSampling: predictive "
                          "sampling on the true simulator walking to the command)")
    ap.add_argument("--samples", type=int, default=16, help="--mpc: candidates a re-plan")
    ap.add_argument("--horizon", type=int, default=50, help="--mpc: control steps planned")
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=TEST_SEED)
    ap.add_argument("--bins", type=int, default=3, help="bins per command axis")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="the policy's gait clock runs at this walking scale or faster while "
                         "the command asks it forward (rwd_env.envs.action.clock_floor)")
    ap.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                    help="each wire command moves at most this far a second from the last "
                         "(EnvConfig.wire_speed_limit, the runner's flag of that name): "
                         "replacing a policy's own; --mpc: the bound and its planner's copies "
                         "under it")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk"))
    a = ap.parse_args(argv)
    if a.robots < a.bins ** 2 or a.bins < 1:
        ap.error(f"need --bins >= 1 and --robots >= bins^2, got {a.bins}, {a.robots}")
    t0 = time.time()
    try:
        if a.mpc:
            from rwd_env.mpc import CommandSampling

            pol = CommandSampling(samples=a.samples, horizon=a.horizon,
                                  wire_speed_limit=a.wire_speed_limit)
        else:
            pol = Controller(a.policy)
            if a.wire_speed_limit is not None:
                pol = WireSpeedLimited(pol, a.wire_speed_limit)
        res = run(pol, a.robots, a.seed, a.bins, clock_floor=a.clock_floor)
    except ValueError as e:
        ap.error(str(e))
    c = pol.cfg
    fr, yr = c.command_forward_max, 2 * c.command_yaw_rate_max
    who = f"--mpc --samples {a.samples} --horizon {a.horizon}" if a.mpc else \
        f"--policy {a.policy}"
    cmd = (f"python -m rwd_env.experiments.command_tracking {who} --robots "
           f"{a.robots} --seed {a.seed} --bins {a.bins}{clock_floor_flag(a.clock_floor)}"
           f"{wire_speed_flag(a.wire_speed_limit)} --out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; {time.time() - t0:.0f} s. "
             f"{a.robots} randomised robots (env seeds {a.seed}..{a.seed + a.robots - 1}), one "
             f"fixed command each at a bin's centre; speeds over each gait period after the "
             f"first; RMS errors as a fraction of each range (forward {fr * 100:g} cm/s, yaw "
             f"rate {yr:g} rad/s){clock_floor_note(a.clock_floor)}"
             f"{wire_speed_note(wire_limit(pol))}.", "",
             "| forward [cm/s] | yaw rate [rad/s] | robots | forward walked [cm/s] | "
             "yaw rate walked [rad/s] | forward RMS error / range | yaw RMS error / range | "
             "falls |", "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    worst = 0.0
    for b in bin_errors(res, fr, yr):
        rs = b["rows"]
        worst = max(worst, b["forward_error"], b["yaw_error"])
        lines.append(f"| {b['forward'] * 100:.2f} | {b['yaw_rate']:+.4f} | {len(rs)} | "
                     f"{100 * np.mean([r['forward_mean'] for r in rs]):.2f} | "
                     f"{np.mean([r['yaw_rate_mean'] for r in rs]):+.4f} | "
                     f"{b['forward_error']:.2f} | {b['yaw_error']:.2f} | "
                     f"{np.mean([r['fell'] for r in rs]):.2f} |")
    lines += ["", f"Target (issue 28): every bin's errors <= 0.30 of the range: "
                  f"{'met' if worst <= 0.3 else '**not met**'} (worst {worst:.2f})."]
    write_report(a.out, "command_tracking", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "clock_floor": a.clock_floor,
                  # present only for walks under a limit (the flag's or the policy's own),
                  # so earlier reports stay current
                  **({} if wire_limit(pol) is None else
                     {"wire_speed_limit": wire_limit(pol)}), **res})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
