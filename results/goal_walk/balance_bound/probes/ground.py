"""How much ground a command policy covers under the env's random commands: per robot the
torso's distance from where it stood at 5 s to where its walk ends, against the distance
the forward commands ask over the same time (their sum x control_dt; a turn asked along
the way makes the straight distance shorter than the path, for every controller alike).
A policy that stands still after a few seconds (``heavyw_s11``: README) shows here, where
the balance figures reward it.

    python results/goal_walk/balance_bound/probes/ground.py --robots 20 --seed 500000 \\
        --policy policies/floor_command_goal --policy runs/ps2/policies/heavyw_s11 ... \\
        --out results/goal_walk/balance_bound/probes/val/ground

Writes ``ground.{md,json}`` under ``--out``. Each policy walks as trained (no wrappers).
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.envs.config import EnvConfig
from rwd_env.evaluation import Controller, episode_steps, rollout
from rwd_env.experiments.report import machine

SCRIPT = "results/goal_walk/balance_bound/probes/ground.py"
SETTLE_S = 5.0  # s: the walk's first seconds (the start, the first command) left out
STOOD_M = 0.03  # m: a robot that moved less than this after SETTLE_S stood


def walk(policy: Path, seeds: list[int]) -> dict:
    """One walk of 30 s per seed; per robot the distance moved after SETTLE_S and the
    distance its forward commands asked over the same steps (m)."""
    c = Controller(policy)
    if c.cfg is None or not c.cfg.commands:
        raise ValueError(f"{policy}: expected a command policy (EnvConfig.commands)")
    cfg = EnvConfig(task="floor", domain_randomization=True, **c.env_kwargs())
    xy, fwd, live = [], [], []

    def on_step(t, info, ended):
        xy.append(np.stack([info["x_position"], info["y_position"]], axis=1).copy())
        fwd.append(np.asarray(info["command"])[:, 0].copy())
        live.append(~ended)

    rollout(cfg, episode_steps("RemoteWireDrive-v0"), seeds=seeds, controller=c,
            on_step=on_step)
    xy, fwd, live = np.array(xy), np.array(fwd), np.array(live)
    k0 = int(round(SETTLE_S / cfg.control_dt))
    moved, asked = [], []
    for i in range(len(seeds)):
        last = int(np.flatnonzero(live[:, i]).max()) if live[:, i].any() else 0
        if last <= k0:  # ended within the first seconds: nothing to measure
            moved.append(float("nan"))
            asked.append(float("nan"))
            continue
        moved.append(float(np.hypot(*(xy[last, i] - xy[k0, i]))))
        asked.append(float(fwd[k0:last + 1, i].sum() * cfg.control_dt))
    return {"name": c.name, "moved_m": moved, "asked_m": asked}


def row(r: dict) -> str:
    m, a = np.array(r["moved_m"]), np.array(r["asked_m"])
    ok = ~np.isnan(m)
    return (f"| `{r['name']}` | {100 * np.median(m[ok]):.1f} | {100 * np.min(m[ok]):.1f} | "
            f"{int(np.sum(m[ok] < STOOD_M))} of {int(ok.sum())} | "
            f"{100 * np.median(a[ok]):.1f} | {m[ok].sum() / a[ok].sum():.2f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", type=Path, action="append", required=True)
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--seed", type=int, default=500000)
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.robots < 1:
        ap.error(f"--robots must be >= 1, got {a.robots}")
    if len(set(a.policy)) != len(a.policy):
        ap.error("a --policy is given twice")
    seeds = list(range(a.seed, a.seed + a.robots))
    t0 = time.time()
    walks = [walk(p, seeds) for p in a.policy]
    cmd = "python " + " ".join([SCRIPT] + [x.as_posix() if isinstance(x, Path) else x
                                            for x in (argv if argv is not None else
                                                      sys.argv[1:])])
    host = machine()
    lines = [f"Regenerate: `{cmd}`", "",
             f"Machine: {host}; {(time.time() - t0) / 60:.1f} min. {a.robots} randomised "
             f"validation robots (env seeds {seeds[0]}..{seeds[-1]}), the same for every "
             f"policy, each one walk of 30 s (or to the chain's end or a fall) to the env's "
             f"own random commands, walked as trained. Moved: the torso's straight distance "
             f"from where it stood at {SETTLE_S:g} s to where the walk ends; asked: the "
             f"forward commands' distance over the same time (a turn among them makes the "
             f"straight distance shorter than the path, for every policy alike).", "",
             "| policy | moved, median [cm] | moved, least [cm] | robots that moved under "
             f"{100 * STOOD_M:.0f} cm | asked, median [cm] | moved / asked (sums) |",
             "|---|---:|---:|---:|---:|---:|"]
    lines += [row(r) for r in walks]
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "ground.md").write_text("\n".join(lines) + "\n")
    (a.out / "ground.json").write_text(json.dumps(
        {"command": cmd, "machine": host, "seeds": seeds, "settle_s": SETTLE_S,
         "walks": walks}, indent=1))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
