"""A floor policy over the emulated Dynamixel bus on robots drawn from the randomisation ranges.

    python -m rwd_env.experiments.deploy_check --policy policies/floor --out results/deploy

What ``python -m rwd_env.deploy sim --physics robot.json`` does for one robot, for
``--robots`` robots drawn by ``rwd_env.model.sample_params`` with this script's own seed
(never a training or evaluation seed): the hardware runner (ONNX policy, calibration,
Protocol 2.0 packets, retries) against emulated motors coupled to the simulator, the
open loop and the policy on the same robot, each for ``--duration`` s from the home pose.
Distance along the start heading (+x: every layout starts the torso facing +x) and lateral
offset at the end, paired per robot, and the peak simulated wire tension of each run
against the safe limit (``rwd_env.mpc.SAFE_TENSION_N``), over the whole run and until the
chain is first straight (where the env's walk ends; the runner does not stop there, and
a policy at 5 cm/s reaches it within the 15 s; the room is 0.44 m).
Writes ``<out>/deploy_check.{md,json}``.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import mean_ci
from rwd_env.experiments.report import machine, write_report


def run(policy: Path, robots: int, duration: float, seed: int) -> dict:
    """Open loop and ``policy`` on each drawn robot; per-robot distance and lateral."""
    from rwd_env.deploy.config import MotorConfig
    from rwd_env.deploy.simrun import run_over_emulated_bus
    from rwd_env.model import sample_params

    rng = np.random.default_rng(seed)
    cfg = MotorConfig()
    rows = []
    for k in range(robots):
        p = sample_params(rng)[0].to_dict()
        row = {"robot": k}
        for name, pol in (("open_loop", None), ("policy", policy)):
            s = run_over_emulated_bus(pol, duration, cfg, seed=k, physics=p)
            row[name] = {"distance_m": s["distance_m"], "lateral_m": s["lateral_m"],
                         "peak_tension_N": s["peak_tension_N"],
                         "peak_tension_walk_N": s["peak_tension_walk_N"],
                         "chain_straight_at_s": s["chain_straight_at_s"],
                         "bus_retries": s.get("bus_retries"),
                         "torque_enabled_after": s["torque_enabled_after"]}
        rows.append(row)
        print(f"robot {k}: open loop {row['open_loop']['distance_m']:.3f} m, policy "
              f"{row['policy']['distance_m']:.3f} m", flush=True)
    return {"rows": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.deploy_check",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", type=Path, required=True, help="policies/<run> (ONNX)")
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--duration", type=float, default=15.0, help="s per run")
    ap.add_argument("--seed", type=int, default=1818, help="the robots' draw")
    ap.add_argument("--out", type=Path, default=Path("results/deploy"))
    a = ap.parse_args(argv)
    if a.robots < 2 or not a.duration > 0:
        ap.error(f"need --robots >= 2 and --duration > 0, got {a.robots}, {a.duration}")
    t0 = time.time()
    res = run(a.policy, a.robots, a.duration, a.seed)
    rows = res["rows"]

    def col(who, k, f=float):
        return np.array([f(r[who][k]) for r in rows])

    d_ol, d_p = col("open_loop", "distance_m"), col("policy", "distance_m")
    l_ol, l_p = np.abs(col("open_loop", "lateral_m")), np.abs(col("policy", "lateral_m"))
    from rwd_env.mpc import SAFE_TENSION_N

    t_ol, t_p = col("open_loop", "peak_tension_N"), col("policy", "peak_tension_N")
    over = int((t_p >= SAFE_TENSION_N).sum())
    w_ol, w_p = col("open_loop", "peak_tension_walk_N"), col("policy", "peak_tension_walk_N")
    over_w = int((w_p >= SAFE_TENSION_N).sum())
    straight = sum(r["policy"]["chain_straight_at_s"] is not None for r in rows)
    dw = mean_ci(w_p - w_ol)
    dd, dl, dt = mean_ci(d_p - d_ol), mean_ci(l_p - l_ol), mean_ci(t_p - t_ol)
    ratio = float(d_p.mean() / d_ol.mean())
    cmd = (f"python -m rwd_env.experiments.deploy_check --policy {a.policy} --robots "
           f"{a.robots} --duration {a.duration:g} --seed {a.seed} --out {a.out}")
    torque = sum(len(r[w]["torque_enabled_after"]) for r in rows for w in ("open_loop", "policy"))
    lines = [
        f"Regenerate: `{cmd}`",
        f"Machine: {machine()}; {time.time() - t0:.0f} s. "
        f"{a.robots} robots drawn from `RandomizationRanges` (numpy seed {a.seed}), each "
        f"run {a.duration:g} s from the home pose by the hardware runner over the emulated "
        f"bus, open loop and `{a.policy}` on the same robot.", "",
        "| | open loop | policy | policy − open loop (paired, 95 % CI) | ratio |",
        "|---|---:|---:|---:|---:|",
        f"| distance along the start heading [m] | {d_ol.mean():.3f} | {d_p.mean():.3f} | "
        f"{dd[0]:+.3f} ± {dd[1]:.3f} | {ratio:.2f} |",
        f"| abs lateral offset [m] | {l_ol.mean():.3f} | {l_p.mean():.3f} | "
        f"{dl[0]:+.3f} ± {dl[1]:.3f} | {l_p.mean() / l_ol.mean():.2f} |",
        f"| peak wire tension [N] | {t_ol.mean():.1f} | {t_p.mean():.1f} | "
        f"{dt[0]:+.1f} ± {dt[1]:.1f} | {t_p.mean() / t_ol.mean():.2f} |",
        f"| peak wire tension until the chain is first straight [N] | {w_ol.mean():.1f} | "
        f"{w_p.mean():.1f} | {dw[0]:+.1f} ± {dw[1]:.1f} | {w_p.mean() / w_ol.mean():.2f} |",
        "",
        f"The env's walk ends where the chain is first straight; the runner goes on. The "
        f"policy's chain was straight within the run on {straight} of {a.robots} robots.",
        "",
        f"Targets (issue 18): distance >= 2x the open loop's: "
        f"{'met' if ratio >= 2 else '**not met**'} ({ratio:.2f}x); |lateral| <= open loop's "
        f"+ 0.03 m: {'met' if l_p.mean() <= l_ol.mean() + 0.03 else '**not met**'} "
        f"({l_p.mean():.3f} vs {l_ol.mean():.3f} m). Target (issue 27): the policy's peak "
        f"tension under the {SAFE_TENSION_N:.0f} N safe limit on every robot: "
        f"{'met' if over == 0 else '**not met**'} ({over} of {a.robots} at or above; max "
        f"{t_p.max():.1f} N); until the chain is first straight (the env's walk): "
        f"{over_w} of {a.robots} (max {w_p.max():.1f} N). Motors left with torque on after "
        f"a run: {torque}.",
    ]
    write_report(a.out, "deploy_check", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "seed": a.seed,
                  "duration_s": a.duration, "policy": str(a.policy), **res})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
