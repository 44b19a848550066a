"""Policies across physics settings: trained at one timestep, evaluated at another.

    python benchmarks/bench_transfer.py --policy policies/floor --policy policies/midair \
        --policy policies/floor_2p5ms [--episodes 100]

Each policy (and the open loop beside it) runs on the same randomised robots (validation
seeds) under each setting of ``SETTINGS`` (the 2 ms timestep it was committed with and the
2.5 ms default chosen by ``bench_fidelity.py``). Per policy and metric: the mean at each
setting, the paired difference (2 ms − default, robot by robot) with its 95 % interval,
and the policy/open-loop ratio at each setting with its 95 % bootstrap interval. A policy
transfers where every paired difference's interval holds 0, or else its ratio at one
setting lies inside the other's interval. Writes results/benchmarks/transfer.{md,json}.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from _report import write_report
from bench_fidelity import CANDIDATES, bootstrap_ratio

from rwd_env.evaluation import (
    FLOOR_METRICS,
    MIDAIR_METRICS,
    VALIDATION_SEED,
    Controller,
    mean_ci,
    run_episodes,
)
from rwd_env.params import PhysicsParams

REPO = Path(__file__).resolve().parents[1]
SETTINGS = {"2ms": CANDIDATES["2ms"], "default": {}}  # 2 ms and MuJoCo's solver; PhysicsParams()
KEYS = {"floor": ("progress_m", "free_speed_cm_s", "abs_lateral_m", "heading_error_rad",
                  "roll_rms_rad", "pitch_rms_rad", "drag_fraction", "fell"),
        "midair": ("foot_rms_mm",)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", type=Path, action="append", required=True,
                    help="policies/<run> (repeatable)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--out", type=Path, default=REPO / "results/benchmarks")
    a = ap.parse_args()
    seeds = VALIDATION_SEED + np.arange(a.episodes)
    t0 = time.time()
    res: dict = {}
    for pdir in a.policy:
        ctrl = Controller(pdir)
        meta = json.loads((pdir / "metadata.json").read_text())
        env_id = meta["env_id"]
        task = "midair" if "Midair" in env_id else "floor"
        trained = ctrl.cfg.physics  # what the policy was trained on
        r = {"env_id": env_id, "task": task, "trained_sim_dt": trained.sim_dt, "settings": {}}
        for sname, change in SETTINGS.items():
            physics = replace(PhysicsParams(), **change)
            r["settings"][sname] = {
                "physics": {k: getattr(physics, k) for k in ("sim_dt", "solver_iterations",
                                                             "solver_tolerance")},
                "policy": run_episodes(env_id, ctrl, seeds, True, physics=physics)["episodes"],
                "open_loop": run_episodes(env_id, Controller(None), seeds, True,
                                          physics=physics)["episodes"]}
            print(f"{pdir.name} at {sname}: done", flush=True)
        res[pdir.name] = r
    lines = ["Regenerate: `python benchmarks/bench_transfer.py "
             + " ".join(f"--policy {p}" for p in a.policy)
             + f" --episodes {a.episodes}` on {platform.platform()}, {os.cpu_count()} cores; "
             f"validation seeds {seeds[0]}..{seeds[-1]}, randomised physics around each "
             f"setting, the same robots at both; {(time.time() - t0) / 60:.0f} min. "
             f"Settings: 2 ms = sim_dt 2 ms with MuJoCo's default solver; default = "
             f"`PhysicsParams()` ({PhysicsParams().sim_dt * 1e3:g} ms, "
             f"{PhysicsParams().solver_iterations} iterations, tolerance "
             f"{PhysicsParams().solver_tolerance:g}).", ""]
    labels = {k: lab for k, lab, *_ in FLOOR_METRICS + MIDAIR_METRICS}
    for name, r in res.items():
        s2, sd = r["settings"]["2ms"], r["settings"]["default"]
        lines += [f"### `{name}` ({r['env_id']}, trained at {r['trained_sim_dt'] * 1e3:g} ms)",
                  "", "| metric | policy at 2 ms | policy at default | paired 2 ms − default "
                  "| 0 inside | ratio to open loop at 2 ms [95 %] | at default [95 %] |",
                  "|---|---:|---:|---:|---|---:|---:|"]
        r["checks"] = {}
        for key in KEYS[r["task"]]:
            a2 = np.array([e[key] for e in s2["policy"]])
            ad = np.array([e[key] for e in sd["policy"]])
            d, ci = mean_ci(a2 - ad)
            zero = bool(abs(d) <= ci) if np.isfinite(ci) else bool(d == 0)
            q2 = bootstrap_ratio(s2["policy"], s2["open_loop"], key)
            qd = bootstrap_ratio(sd["policy"], sd["open_loop"], key)
            ratio_ok = (qd[1] <= q2[0] <= qd[2]) or (q2[1] <= qd[0] <= q2[2])
            r["checks"][key] = {"diff": d, "diff_ci95": ci, "zero_inside": zero,
                                "ratio_2ms": q2, "ratio_default": qd,
                                "ratio_inside": bool(ratio_ok)}
            lines.append(f"| {labels.get(key, key)} | {a2.mean():.4g} | {ad.mean():.4g} | "
                         f"{d:+.3g} ± {ci:.2g} | {'yes' if zero else 'no'} | "
                         f"{q2[0]:.3f} [{q2[1]:.3f}, {q2[2]:.3f}] | "
                         f"{qd[0]:.3f} [{qd[1]:.3f}, {qd[2]:.3f}] |")
        lines.append("")
    info = {"command": lines[0], "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "episodes": a.episodes, "first_seed": int(VALIDATION_SEED), "policies": res,
            "wall_time_s": time.time() - t0}
    write_report(a.out, "transfer", "\n".join(lines), info)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
