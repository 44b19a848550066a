"""The identified pipeline on the floor: identified midair, walked on the floor.

    python -m rwd_env.experiments.pipeline_floor \
        --identified results/pipeline/identified_seed7300.json --policy policies/floor \
        --out results/pipeline

The robots of ``pipeline_midair`` (their true physics, and what the 12 s midair log over
the emulated bus identified: ``<out>/identified_seed<seed>.json``), put on the floor. The
floor policy runs on the paper's plan (the plain policy) and on the plan corrected for the
identified robot (``EnvConfig.robot``: drum correction of the tying errors, and the stretch
under the floor plan's tensions), beside the open loop on both plans, paired per robot:

1. in the env, batched, every figure of the floor evaluation (``training/evaluate.py``:
   speed along the start heading over the walk, |lateral|, heading error, roll and pitch
   RMS, swing-drag, falls, peak tension), each episode from the home pose with the chain
   at its start lay (no start randomisation: the physics is the robot's) until the chain
   is straight or 30 s;
2. over the emulated Dynamixel bus (``deploy sim --physics truth --robot fit``), the first
   ``--bus-robots`` robots for ``--duration`` s: distance along the start heading and
   |lateral| where the run ends (the runner does not stop at the chain's end: the run is
   shorter than the walk).

"No worse" for a figure: the paired interval of pipeline − plain policy does not lie
wholly on the worse side of 0. Writes ``<out>/pipeline_floor.{md,json}``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import FLOOR_METRICS, mean_ci
from rwd_env.experiments.report import machine, write_report
from rwd_env.params import PhysicsParams


def env_walks(truths, fits, policy: Path) -> dict:
    """Per stage, the floor metrics of every robot (``EpisodeMetrics`` dicts)."""
    from rwd_env.envs.config import EnvConfig, policy_options
    from rwd_env.evaluation import Controller, episode_steps, rollout

    ctrl = Controller(policy)
    pol = EnvConfig(**policy_options(ctrl.cfg), task="floor")
    ol = EnvConfig(task="floor")
    steps = episode_steps("RemoteWireDrive-v0")
    return {"open_loop": rollout(ol, steps, params=truths)["episodes"],
            "open_loop_corrected": rollout(ol, steps, params=truths, robots=fits)["episodes"],
            "policy": rollout(pol, steps, params=truths, controller=ctrl)["episodes"],
            "pipeline": rollout(pol, steps, params=truths, controller=ctrl,
                                robots=fits)["episodes"]}


def bus_walks(truths, fits, policy: Path, duration: float) -> list[dict]:
    """Over the emulated bus: the plain policy and the pipeline on each robot."""
    from rwd_env.deploy.config import MotorConfig
    from rwd_env.deploy.simrun import run_over_emulated_bus

    cfg = MotorConfig()
    rows = []
    for k, (t, f) in enumerate(zip(truths, fits, strict=True)):
        row = {"robot": k}
        for name, robot in (("policy", None), ("pipeline", f)):
            s = run_over_emulated_bus(policy, duration, cfg, seed=k, physics=t.to_dict(),
                                      robot=robot)
            row[name] = {"distance_m": s["distance_m"], "lateral_m": s["lateral_m"],
                         "torque_enabled_after": s["torque_enabled_after"]}
        rows.append(row)
        print(f"bus robot {k}: policy {row['policy']['distance_m']:.3f} m, pipeline "
              f"{row['pipeline']['distance_m']:.3f} m", flush=True)
    return rows


def _worse(better: str, lo: float, hi: float) -> bool:
    """Whether the paired interval [lo, hi] of pipeline − policy lies wholly worse."""
    if better == "higher":
        return hi < 0
    if better == "lower":
        return lo > 0
    return False  # context figures, and the signed lateral (judged on its absolute)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.pipeline_floor",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--identified", type=Path, required=True,
                    help="identified_seed<seed>.json of pipeline_midair")
    ap.add_argument("--policy", type=Path, default=Path("policies/floor"))
    ap.add_argument("--bus-robots", type=int, default=20)
    ap.add_argument("--duration", type=float, default=15.0, help="s per bus run")
    ap.add_argument("--out", type=Path, default=Path("results/pipeline"))
    a = ap.parse_args(argv)
    if not a.identified.is_file():
        ap.error(f"--identified {a.identified} does not exist (run pipeline_midair first)")
    if not (a.policy / "model.zip").is_file():
        ap.error(f"policy directory {a.policy} has no model.zip")
    entries = json.loads(a.identified.read_text())
    if not 0 <= a.bus_robots <= len(entries) or not a.duration > 0:
        ap.error(f"need 0 <= --bus-robots <= {len(entries)} and --duration > 0")
    truths = [PhysicsParams.from_dict(e["truth"]) for e in entries]
    fits = [PhysicsParams.from_dict(e["fit"]) for e in entries]
    t0 = time.time()
    walks = env_walks(truths, fits, a.policy)
    t_env = time.time() - t0
    bus = bus_walks(truths[:a.bus_robots], fits[:a.bus_robots], a.policy, a.duration)
    cmd = (f"python -m rwd_env.experiments.pipeline_floor --identified {a.identified} "
           f"--policy {a.policy} --bus-robots {a.bus_robots} --duration {a.duration:g} "
           f"--out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; env {t_env:.0f} s, "
             f"bus {time.time() - t0 - t_env:.0f} s. {len(entries)} robots of "
             f"`{a.identified}` (true physics and their 12 s midair identification), on "
             f"the floor from the home pose, the chain at its start lay; `{a.policy}` on "
             f"the paper's plan (policy) and on the plan corrected for the identified robot "
             f"(pipeline); mean ± 95 % interval, paired per robot.", "",
             "| figure | open loop | open loop, corrected plan | policy | pipeline | "
             "pipeline − policy (paired) | no worse |", "|---|---:|---:|---:|---:|---:|---|"]
    summary, all_ok = {}, True
    for key, label, unit, better in FLOOR_METRICS:
        x = {s: np.array([e[key] for e in walks[s]], dtype=float) for s in walks}
        d, ci = mean_ci(x["pipeline"] - x["policy"])
        worse = _worse(better, d - ci, d + ci)
        judged = better in ("higher", "lower")
        all_ok &= not worse
        summary[key] = {**{s: float(v.mean()) for s, v in x.items()}, "diff": d, "ci95": ci,
                        "worse": worse}
        lines.append(f"| {label} [{unit}] | {x['open_loop'].mean():.3f} | "
                     f"{x['open_loop_corrected'].mean():.3f} | {x['policy'].mean():.3f} | "
                     f"{x['pipeline'].mean():.3f} | {d:+.3f} ± {ci:.3f} | "
                     f"{('**worse**' if worse else 'yes') if judged else '(context)'} |")
    if bus:
        dist = {w: np.array([r[w]["distance_m"] for r in bus]) for w in ("policy", "pipeline")}
        lat = {w: np.abs([r[w]["lateral_m"] for r in bus]) for w in ("policy", "pipeline")}
        dd, dl = mean_ci(dist["pipeline"] - dist["policy"]), mean_ci(lat["pipeline"] -
                                                                       lat["policy"])
        torque = sum(len(r[w]["torque_enabled_after"]) for r in bus
                     for w in ("policy", "pipeline"))
        lines += ["", f"Over the emulated bus, the first {len(bus)} robots, {a.duration:g} s "
                  "each:", "", "| figure | policy | pipeline | pipeline − policy (paired) |",
                  "|---|---:|---:|---:|",
                  f"| distance along the start heading [m] | {dist['policy'].mean():.3f} | "
                  f"{dist['pipeline'].mean():.3f} | {dd[0]:+.3f} ± {dd[1]:.3f} |",
                  f"| abs lateral offset [m] | {lat['policy'].mean():.3f} | "
                  f"{lat['pipeline'].mean():.3f} | {dl[0]:+.3f} ± {dl[1]:.3f} |", "",
                  f"Motors left with torque on after a run: {torque}."]
        summary["bus"] = {"distance_diff": dd, "abs_lateral_diff": dl}
    lines += ["", "Target (issue 19): the identified pipeline on the floor no worse than the "
              f"plain floor policy on any figure: {'met' if all_ok else '**not met**'}."]
    write_report(a.out, "pipeline_floor", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "summary": summary,
                  "env": walks, "bus": bus})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
