"""Where the command policies' balance gap lies: each walks fixed commands, paired with
policies/floor on the same robots (issue 28's balance target; a probe, it chooses nothing).

    python results/goal_walk/balance_bins/balance_bins.py --robots 100 --seed 500000 \
        --out results/goal_walk/balance_bins

Robot i (randomised physics, env seed --seed + i) walks each command below for 30 s (or to
the chain's end or a fall), as the deployable stack walks (--clock-floor 0.5, --stop-hold,
--wire-speed-limit 0.05; command_tracking's FixedCommand), once per command policy; the
same robots walk policies/floor, which takes no command, once. Per command: the mean roll
RMS, pitch RMS and swing-drag fraction, each paired against policies/floor (mean
difference and its 95 % interval), and the progress along the start heading.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.envs.config import EnvConfig
from rwd_env.evaluation import Controller, WireSpeedLimited, mean_ci, rollout
from rwd_env.experiments.command_tracking import STEPS, FixedCommand
from rwd_env.experiments.report import machine, write_report

REPO = Path(__file__).resolve().parents[3]
POLICIES = ("policies/floor_command_goal", "policies/floor_command")
FLOOR = "policies/floor"
CLOCK_FLOOR, WIRE_LIMIT = 0.5, 0.05  # the deployable stack's (results/goal_walk/targets/)
# (name, forward as a fraction of the policy's top speed, yaw rate as one of its top rate)
COMMANDS = (("top speed, straight", 1.0, 0.0), ("2/3 speed, straight", 2 / 3, 0.0),
            ("1/3 speed, straight", 1 / 3, 0.0), ("1/6 speed, straight", 1 / 6, 0.0),
            ("top speed, left", 1.0, 2 / 3), ("top speed, right", 1.0, -2 / 3),
            ("1/3 speed, left", 1 / 3, 2 / 3), ("1/3 speed, right", 1 / 3, -2 / 3))
METRICS = (("roll_rms_rad", "roll RMS [rad]"), ("pitch_rms_rad", "pitch RMS [rad]"),
           ("drag_fraction", "swing-drag"))


def walk_commands(policy: str, seeds: list[int]) -> dict[str, list[dict]]:
    """Each command of COMMANDS walked by ``policy`` on ``seeds``: per command name, the
    episodes' metrics (``rollout``'s), all commands in one batch."""
    pol = WireSpeedLimited(Controller(REPO / policy), WIRE_LIMIT)
    fm, ym = pol.cfg.command_forward_max, pol.cfg.command_yaw_rate_max
    cmds = np.array([(f * fm, y * ym) for _, f, y in COMMANDS for _ in seeds])
    ctrl = FixedCommand(pol, cmds, CLOCK_FLOOR)
    cfg = EnvConfig(task="floor", domain_randomization=True,
                    **{**ctrl.env_kwargs(), "stop_hold": True})
    eps = rollout(cfg, STEPS, seeds=seeds * len(COMMANDS), controller=ctrl)["episodes"]
    n = len(seeds)
    return {name: eps[j * n:(j + 1) * n] for j, (name, *_) in enumerate(COMMANDS)}


def probe_args(doc: str, argv) -> argparse.Namespace:
    """The probes' command line (this one's and ``turn_input.py``'s): --robots, --seed,
    --out; fewer than 2 robots is refused (no paired interval)."""
    ap = argparse.ArgumentParser(description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=500000, help="the first env seed")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/balance_bins"))
    a = ap.parse_args(argv)
    if a.robots < 2:
        ap.error(f"need --robots >= 2 (a paired interval), got {a.robots}")
    return a


def main(argv=None) -> int:
    a = probe_args(__doc__, argv)
    t0 = time.time()
    seeds = [a.seed + i for i in range(a.robots)]
    floor = rollout(EnvConfig(task="floor", domain_randomization=True,
                              **Controller(REPO / FLOOR).env_kwargs()),
                    STEPS, seeds=seeds, controller=Controller(REPO / FLOOR))["episodes"]
    walks = {p: walk_commands(p, seeds) for p in POLICIES}
    cmd = (f"python results/goal_walk/balance_bins/balance_bins.py --robots {a.robots} "
           f"--seed {a.seed} --out {a.out}")
    fl = {k: np.array([e[k] for e in floor]) for k, _ in METRICS + (("progress_m", ""),)}
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; {time.time() - t0:.0f} s. {a.robots} randomised robots "
             f"(env seeds {a.seed}..{a.seed + a.robots - 1}), 30 s walks. Each command policy "
             f"walks each fixed command as the stack walks it (`--clock-floor {CLOCK_FLOOR:g} "
             f"--stop-hold --wire-speed-limit {WIRE_LIMIT:g}`); `{FLOOR}` walks its own walk "
             f"on the same robots. Each cell: the mean, then the paired difference from "
             f"`{FLOOR}` ± its 95 % interval.", "",
             f"`{FLOOR}`: roll {fl['roll_rms_rad'].mean():.3f} rad, pitch "
             f"{fl['pitch_rms_rad'].mean():.3f} rad, swing-drag "
             f"{fl['drag_fraction'].mean():.3f}, progress {fl['progress_m'].mean():.3f} m.", ""]
    rows = {}
    for p in POLICIES:
        lines += [f"`{p}`:", "", "| command | " + " | ".join(h for _, h in METRICS)
                  + " | progress [m] |", "|---|" + "---:|" * (len(METRICS) + 1)]
        rows[p] = {}
        for name, eps in walks[p].items():
            r = {}
            cells = []
            for k, _ in METRICS:
                x = np.array([e[k] for e in eps])
                d, ci = mean_ci(x - fl[k])
                r[k] = {"mean": float(x.mean()), "diff": float(d), "ci95": float(ci)}
                cells.append(f"{x.mean():.3f} ({d:+.3f} ± {ci:.3f})")
            prog = np.array([e["progress_m"] for e in eps])
            r["progress_m"] = float(prog.mean())
            r["falls"] = int(sum(e["fell"] for e in eps))
            rows[p][name] = r
            lines.append(f"| {name} | " + " | ".join(cells) + f" | {prog.mean():.3f} |")
        lines.append("")
    write_report(a.out, "balance_bins", "\n".join(lines).rstrip(),
                 {"command": cmd, "machine": platform.platform(), "seeds": seeds,
                  "clock_floor": CLOCK_FLOOR, "wire_speed_limit": WIRE_LIMIT, "stop_hold": True,
                  "commands": [{"name": n, "forward_fraction": f, "yaw_rate_fraction": y}
                               for n, f, y in COMMANDS],
                  "floor": {k: float(v.mean()) for k, v in fl.items()}, "policies": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
