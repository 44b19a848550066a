"""System identification on known truth: draw physics, log a run of it, fit, compare.

    python -m rwd_env.experiments.sysid_truth --out results/sysid [--task midair] [--seed 3]

Draws the identified parameters away from nominal (a stiffer wire, a softer servo, a
command latency, a lower efficiency, tying errors from the randomisation range), writes
them to ``<out>/<task>/truth.json``, makes a log of the open-loop gait with
``python -m rwd_env.deploy sim --physics truth.json --log log.jsonl`` over the emulated
motor bus (counts, current units and all), fits it with ``python -m rwd_env.sysid`` and
writes the recovery table ``recovery.{md,json}`` against the issue's tolerances.
"""

from __future__ import annotations

import argparse
import json
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np

from rwd_env.experiments.report import machine
from rwd_env.params import PhysicsParams, RandomizationRanges, load_physics

TOLERANCE = {"command_latency_s": 0.010, "series_stiffness_rel": 0.25, "efficiency": 0.05,
             "tying_error_norm_ratio": 0.5}


def draw_truth(seed: int) -> PhysicsParams:
    """Parameters away from nominal, reproducibly from ``seed``."""
    rng = np.random.default_rng(seed)
    iv = RandomizationRanges().tying_error
    return replace(PhysicsParams(), wire_stiffness=3.0e4, servo_stiffness=2.4e4,
                   command_latency=0.024, efficiency=0.77,
                   tying_error=tuple(float(x) for x in rng.uniform(iv.low, iv.high, 8)))


def run(out: Path, task: str, seed: int, duration: float) -> dict:
    from rwd_env import sysid
    from rwd_env.deploy import cli

    out.mkdir(parents=True, exist_ok=True)
    truth = draw_truth(seed)
    (out / "truth.json").write_text(json.dumps(truth.to_dict(), indent=2))
    log = out / "log.jsonl"
    rc = cli.main(["sim", "--open-loop", "--duration", str(duration), "--task", task,
                   "--physics", str(out / "truth.json"), "--log", str(log)])
    if rc:
        raise RuntimeError(f"deploy sim exited {rc}")
    rc = sysid.main([str(log), "--out", str(out / "params.json")])
    if rc:
        raise RuntimeError(f"sysid exited {rc}")
    fit = load_physics(out / "params.json")
    report = json.loads((out / "params.json").read_text())["sysid"]
    te_t, te_f = np.array(truth.tying_error), np.array(fit.tying_error)
    rows = {
        "command_latency_s": (truth.command_latency, fit.command_latency,
                              abs(fit.command_latency - truth.command_latency)),
        "servo_stiffness_N_per_m": (truth.servo_stiffness, fit.servo_stiffness,
                                    abs(fit.servo_stiffness / truth.servo_stiffness - 1)),
        "wire_stiffness_N_per_m": (truth.wire_stiffness, fit.wire_stiffness,
                                   abs(fit.wire_stiffness / truth.wire_stiffness - 1)),
        "series_stiffness_rel": (truth.series_stiffness, fit.series_stiffness,
                                 abs(fit.series_stiffness / truth.series_stiffness - 1)),
        "efficiency": (truth.efficiency, fit.efficiency, abs(fit.efficiency - truth.efficiency)),
        "tying_error_norm_ratio": (float(np.linalg.norm(te_t)), float(np.linalg.norm(te_f)),
                                   float(np.linalg.norm(te_f - te_t) / np.linalg.norm(te_t))),
    }
    passed = {k: rows[k][2] <= tol for k, tol in TOLERANCE.items()}
    lines = [f"Regenerate: `python -m rwd_env.experiments.sysid_truth --out {out.parent} "
             f"--task {task} "
             f"--seed {seed}` on {machine()}; "
             f"{duration:.0f} s open-loop {task} log over the emulated bus.", "",
             "| quantity | truth | fitted | error | tolerance | met |",
             "|---|---:|---:|---:|---:|---|"]
    for k, (t, f, e) in rows.items():
        tol = TOLERANCE.get(k)
        lines.append(f"| {k} | {t:.5g} | {f:.5g} | {e:.3g} | "
                     f"{'' if tol is None else f'{tol:g}'} | "
                     f"{'' if tol is None else ('yes' if passed[k] else 'NO')} |")
    lines += ["", "Errors: latency absolute (s), stiffnesses relative, efficiency absolute, "
              "tying errors |fit - truth| / |truth| (zero would score 1).", "",
              "| tying error (rad) | " + " | ".join(f"j{i}" for i in range(8)) + " |",
              "|---|" + "---:|" * 8,
              "| truth | " + " | ".join(f"{v:+.4f}" for v in te_t) + " |",
              "| fitted | " + " | ".join(f"{v:+.4f}" for v in te_f) + " |",
              "| fitted std | " + " | ".join(f"{report['fitted'][f'tying_error_{i}']['std']:.4f}"
                                          for i in range(8)) + " |"]
    table = "\n".join(lines)
    (out / "recovery.md").write_text(table + "\n")
    (out / "recovery.json").write_text(json.dumps(
        {"task": task, "seed": seed, "duration_s": duration, "machine": platform.platform(),
         "rows": {k: dict(zip(("truth", "fitted", "error"), v, strict=True))
                  for k, v in rows.items()},
         "tolerance": TOLERANCE, "met": passed}, indent=2))
    print(table)
    return {"rows": rows, "met": passed}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m rwd_env.experiments.sysid_truth", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("results/sysid"))
    ap.add_argument("--task", choices=("floor", "midair"), default="midair")
    ap.add_argument("--seed", type=int, default=3, help="tying-error draw")
    ap.add_argument("--duration", type=float, default=12.0, help="s of logged gait")
    a = ap.parse_args(argv)
    r = run(a.out / a.task, a.task, a.seed, a.duration)
    return 0 if all(r["met"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
