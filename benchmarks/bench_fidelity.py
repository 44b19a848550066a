"""Cheaper physics per simulated second, judged by measured fidelity: one run, all figures.

    python benchmarks/bench_fidelity.py [--episodes 100] [--resets 1000] [--train-steps 65536]

For each candidate physics setting (``CANDIDATES``: the timestep with the substep count
that keeps the 20 ms control period, and the solver's iteration cap and tolerance), on
the same randomised robots (validation seeds ``VALIDATION_SEED`` + i, physics drawn from
the randomisation ranges around the candidate's base):

* fidelity: the open loop's 30 s floor walk (progress, |lateral|, |heading change|, roll
  and pitch RMS, swing-drag, peak tension, falls) and its 20 s midair foot RMS per leg;
  the committed policies (``policies/floor``, ``policies/midair``) paired with the open
  loop at that setting (their ratios); each candidate paired robot by robot with the 2 ms
  reference (difference with its 95 % interval);
* stability: simulation errors, MuJoCo warnings and wire tensions at the 200 N limit over
  those episodes and over ``--resets`` short (1 s) randomised episodes with random actions;
* cost: env steps/s of the single env (N = 1) and of the vector env at N = 32 (best of 3),
  and ``train.py`` steps/s on ``training/configs/floor.yaml`` (``--train-steps``), in two
  passes over all settings after the fidelity runs, the faster of the two kept.

The tolerances (``TOLERANCES``) were fixed before any candidate was run, from what the
evaluation resolves; the fastest candidate that meets all of them is the one to make the
default. Writes results/benchmarks/fidelity.{md,json}.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import yaml
from _report import write_report

import rwd_env  # noqa: F401
from rwd_env.evaluation import VALIDATION_SEED, Controller, mean_ci, run_episodes
from rwd_env.params import CONTROL_DT, PhysicsParams

REPO = Path(__file__).resolve().parents[1]
FLOOR, MIDAIR = "RemoteWireDrive-v0", "RemoteWireDriveMidair-v0"
# name: the setting's time step and solver, the rest of PhysicsParams at its default. 3 ms
# is not among them: 20 ms is no whole number of 3 ms substeps (the control period is fixed
# by the hardware runner). MuJoCo's own solver defaults are 100 iterations, tolerance 1e-8.
MJ = {"solver_iterations": 100, "solver_tolerance": 1e-8}
LOOSE = {"solver_iterations": 20, "solver_tolerance": 1e-6}
CANDIDATES = {
    "2ms": {"sim_dt": 0.002, **MJ},
    "2ms_it20_tol1e-6": {"sim_dt": 0.002, **LOOSE},
    "2.5ms": {"sim_dt": 0.0025, **MJ},
    "2.5ms_it20_tol1e-6": {"sim_dt": 0.0025, **LOOSE},
    "4ms": {"sim_dt": 0.004, **MJ},
    "4ms_it20": {"sim_dt": 0.004, **MJ, "solver_iterations": 20},
    "4ms_tol1e-6": {"sim_dt": 0.004, **MJ, "solver_tolerance": 1e-6},
    "5ms": {"sim_dt": 0.005, **MJ},
    "5ms_it20_tol1e-6": {"sim_dt": 0.005, **LOOSE},
}
REFERENCE = "2ms"
# Fidelity tolerances, each on the mean paired difference candidate - reference over the
# same robots (its 95 % interval is reported beside it):
# * absolute (m, rad): the mean difference within +- the band. 1 cm of progress is a
#   twentieth of the open loop's 30 s walk and under the policy effects this project
#   reports (tens of cm); 1 cm of |lateral| and 0.02 rad of heading likewise.
# * relative: the mean difference within +- 5 % of the reference's mean: the attitude,
#   drag, tension and foot RMS effects the issues ask of policies are 20-60 %.
# * falls: no more falls than the reference.
# * the committed policies' paired ratios (policy / open loop at the same setting) inside
#   the 95 % (bootstrap) interval of that ratio at the reference.
TOLERANCES = {
    ("floor", "progress_m"): ("abs", 0.01),
    ("floor", "abs_lateral_m"): ("abs", 0.01),
    ("floor", "heading_error_rad"): ("abs", 0.02),
    ("floor", "roll_rms_rad"): ("rel", 0.05),
    ("floor", "pitch_rms_rad"): ("rel", 0.05),
    ("floor", "drag_fraction"): ("rel", 0.05),
    ("floor", "peak_tension_N"): ("rel", 0.05),
    ("floor", "fell"): ("no_more", 0.0),
    **{("midair", f"foot_rms_{leg}_mm"): ("rel", 0.05)
       for leg in ("front_left", "back_left", "front_right", "back_right")},
    ("midair", "foot_rms_mm"): ("rel", 0.05),
    ("midair", "peak_tension_N"): ("rel", 0.05),
}
POLICY_RATIOS = {"floor": ("progress_m", "free_speed_cm_s", "abs_lateral_m", "roll_rms_rad",
                           "pitch_rms_rad", "drag_fraction"),
                 "midair": ("foot_rms_mm",)}
POLICIES = {"floor": REPO / "policies/floor", "midair": REPO / "policies/midair"}
TENSION_LIMIT = 200.0  # N, the Vectran wire's limit [paper, Table I]


class _Warnings(logging.Handler):
    """Counts MuJoCo's warnings (rwd_env routes them to the rwd_env.mujoco logger)."""

    def __init__(self):
        super().__init__()
        self.count = 0

    def emit(self, record) -> None:
        self.count += 1


def physics_of(name: str) -> PhysicsParams:
    return replace(PhysicsParams(), **CANDIDATES[name])


def bootstrap_ratio(pol: list[dict], base: list[dict], key: str, n: int = 2000,
                    seed: int = 0) -> tuple[float, float, float]:
    """(ratio of means, 2.5 %, 97.5 % bootstrap quantiles), episodes resampled in pairs."""
    p = np.array([e[key] for e in pol])
    b = np.array([e[key] for e in base])
    idx = np.random.default_rng(seed).integers(0, len(p), (n, len(p)))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = p[idx].mean(axis=1) / b[idx].mean(axis=1)
    return float(p.mean() / b.mean()), float(np.nanquantile(r, 0.025)), \
        float(np.nanquantile(r, 0.975))


def episodes(physics: PhysicsParams, n: int, warn: _Warnings) -> dict:
    """Open loop and committed policy on the floor and midair, n randomised robots."""
    seeds = VALIDATION_SEED + np.arange(n)
    out = {}
    before = warn.count
    for task, env_id in (("floor", FLOOR), ("midair", MIDAIR)):
        for who, ctrl in (("open_loop", Controller(None)), ("policy", Controller(POLICIES[task]))):
            out[f"{task}/{who}"] = run_episodes(env_id, ctrl, seeds, True,
                                                physics=physics)["episodes"]
    out["warnings"] = warn.count - before
    return out


def short_resets(physics: PhysicsParams, n: int, warn: _Warnings) -> dict:
    """n randomised 1 s floor episodes with uniformly random residuals (stability)."""
    before = warn.count
    venv = gym.make_vec(FLOOR, num_envs=min(n, 100), vectorization_mode="vector_entry_point",
                        domain_randomization=True, physics=physics)
    errors, peak, done = 0, 0.0, 0
    rng = np.random.default_rng(7)
    steps = int(round(1.0 / CONTROL_DT))
    while done < n:
        venv.reset(seed=int(VALIDATION_SEED + 100_000 + done))
        for _ in range(steps):
            _, _, term, _, info = venv.step(rng.uniform(-1, 1, venv.action_space.shape)
                                            .astype(np.float32))
            errors += int(np.sum(info.get("sim_error", np.zeros(1)) & info["_sim_error"]))
            peak = max(peak, float(np.nanmax(info["wire_tension"])))
        done += venv.num_envs
    venv.close()
    return {"episodes": done, "sim_errors": errors, "warnings": warn.count - before,
            "peak_tension_N": peak}


def throughput(physics: PhysicsParams, steps: int = 300) -> dict:
    """Env steps/s: single env (N = 1) and vector env (N = 32), best of 3 interleaved."""
    single, vec = [], []
    for _ in range(3):
        env = gym.make(FLOOR, domain_randomization=True, physics=physics)
        env.reset(seed=0)
        a = np.zeros(env.action_space.shape, np.float32)
        t0 = time.perf_counter()
        for _ in range(steps * 2):
            env.step(a)
        single.append((time.perf_counter() - t0) / (steps * 2))
        venv = gym.make_vec(FLOOR, num_envs=32, vectorization_mode="vector_entry_point",
                            domain_randomization=True, physics=physics)
        venv.reset(seed=0)
        a = np.zeros((32, 4), np.float32)
        for _ in range(10):
            venv.step(a)
        t0 = time.perf_counter()
        for _ in range(steps):
            venv.step(a)
        vec.append((time.perf_counter() - t0) / steps)
        venv.close()
    return {"single_env_steps_per_s": 1 / min(single), "vector32_steps_per_s": 32 / min(vec)}


def train_throughput(physics: PhysicsParams, steps: int) -> float:
    """train.py env steps/s on floor.yaml with this physics, ``steps`` env steps."""
    cfg = yaml.safe_load((REPO / "training/configs/floor.yaml").read_text())
    cfg["env"]["physics"] = physics.to_dict()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(yaml.safe_dump(cfg))
        subprocess.run([sys.executable, str(REPO / "training/train.py"), "--config", str(path),
                        "--run-name", "bench", "--total-timesteps", str(steps),
                        "--results-dir", tmp, "--policies-dir", tmp, "--no-progress"],
                       check=True, capture_output=True, text=True)
        return json.loads((Path(tmp) / "bench/metadata.json").read_text())["env_steps_per_s"]


def judge(res: dict, ref: dict) -> dict:
    """Each tolerance against the reference: paired difference, its interval, met?"""
    out = {}
    for (task, key), (kind, band) in TOLERANCES.items():
        c = [e[key] for e in res[f"{task}/open_loop"]]
        r = [e[key] for e in ref[f"{task}/open_loop"]]
        d, ci = mean_ci(np.subtract(c, r))
        ref_mean = float(np.mean(r))
        if kind == "abs":
            met = abs(d) <= band
        elif kind == "rel":
            met = abs(d) <= band * abs(ref_mean)
        else:
            met = float(np.sum(c)) <= float(np.sum(r))
        out[f"{task}/{key}"] = {"kind": kind, "band": band, "reference_mean": ref_mean,
                                "candidate_mean": float(np.mean(c)), "diff": d, "diff_ci95": ci,
                                "met": bool(met)}
    for task, keys in POLICY_RATIOS.items():
        for key in keys:
            r, lo, hi = bootstrap_ratio(ref[f"{task}/policy"], ref[f"{task}/open_loop"], key)
            c, _, _ = bootstrap_ratio(res[f"{task}/policy"], res[f"{task}/open_loop"], key)
            out[f"{task}/policy_ratio/{key}"] = {"kind": "ratio_in_reference_ci",
                                                  "reference_ratio": r, "reference_ci": [lo, hi],
                                                  "candidate_ratio": c,
                                                  "met": bool(lo <= c <= hi)}
    return out


def stable(res: dict, ref: dict) -> bool:
    """No failure, warning or tension at the limit that the reference does not have."""
    def bad(r):
        eps = [e for k, v in r["episodes"].items() if k != "warnings" for e in v]
        return (sum(e["sim_error"] for e in eps), r["episodes"]["warnings"],
                sum(e["peak_tension_N"] >= TENSION_LIMIT for e in eps),
                r["resets"]["sim_errors"], r["resets"]["warnings"],
                int(r["resets"]["peak_tension_N"] >= TENSION_LIMIT))
    return all(c <= b for c, b in zip(bad(res), bad(ref), strict=True))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=100, help="randomised robots per task")
    ap.add_argument("--resets", type=int, default=1000, help="short randomised episodes")
    ap.add_argument("--train-steps", type=int, default=65536, help="train.py steps (0: skip)")
    ap.add_argument("--candidates", nargs="+", default=list(CANDIDATES),
                    choices=list(CANDIDATES), help="settings to measure (the reference first)")
    ap.add_argument("--out", type=Path, default=REPO / "results/benchmarks")
    a = ap.parse_args()
    names = [REFERENCE] + [c for c in a.candidates if c != REFERENCE]
    warn = _Warnings()
    logging.getLogger("rwd_env.mujoco").addHandler(warn)
    t_start = time.time()
    runs = {}
    for name in names:  # fidelity and stability first, then every cost figure together
        p = physics_of(name)
        t0 = time.time()
        runs[name] = {"params": CANDIDATES[name], "substeps": int(round(CONTROL_DT / p.sim_dt)),
                      "episodes": episodes(p, a.episodes, warn),
                      "resets": short_resets(p, a.resets, warn)}
        runs[name]["fidelity_wall_s"] = time.time() - t0
        print(f"{name}: fidelity and stability in {time.time() - t0:.0f} s", flush=True)
    print("cost figures: keep the machine quiet now", flush=True)
    for rep in range(2):  # two interleaved passes, the faster of each figure kept
        for name in names:
            p = physics_of(name)
            r = runs[name]
            for k, v in throughput(p).items():
                r[k] = max(r.get(k, 0.0), v)
            if a.train_steps:
                r["train_steps_per_s"] = max(r.get("train_steps_per_s") or 0.0,
                                             train_throughput(p, a.train_steps))
            else:
                r["train_steps_per_s"] = None
            print(f"pass {rep + 1} {name}: N=32 {r['vector32_steps_per_s']:.0f}/s, N=1 "
                  f"{r['single_env_steps_per_s']:.0f}/s, train {r['train_steps_per_s']}",
                  flush=True)
    ref = runs[REFERENCE]
    table = {}
    for name, r in runs.items():
        checks = judge(r["episodes"], ref["episodes"])
        table[name] = {"checks": checks, "stable": stable(r, ref),
                       "fidelity_met": all(c["met"] for c in checks.values()),
                       "speedup_vector32": r["vector32_steps_per_s"]
                       / ref["vector32_steps_per_s"],
                       "speedup_single": r["single_env_steps_per_s"]
                       / ref["single_env_steps_per_s"],
                       "speedup_train": (r["train_steps_per_s"] / ref["train_steps_per_s"]
                                         if r["train_steps_per_s"] else None)}
    ok = [n for n in names if table[n]["fidelity_met"] and table[n]["stable"]]
    best = max(ok, key=lambda n: table[n]["speedup_vector32"])
    cmd = (f"python benchmarks/bench_fidelity.py --episodes {a.episodes} --resets {a.resets} "
           f"--train-steps {a.train_steps}"
           + ("" if a.candidates == list(CANDIDATES) else " --candidates "
              + " ".join(a.candidates)))
    info = {"command": cmd, "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "mujoco": mujoco.__version__, "first_seed": int(VALIDATION_SEED),
            "episodes": a.episodes, "resets": a.resets, "reference": REFERENCE,
            "tolerances": {f"{t}/{k}": v for (t, k), v in TOLERANCES.items()},
            "fastest_meeting_every_tolerance": best, "wall_time_s": time.time() - t_start,
            "candidates": {n: {**runs[n], **table[n]} for n in names}}
    lines = [f"Regenerate: `{cmd}` on {info['machine']}, {info['cpu_count']} cores, MuJoCo "
             f"{mujoco.__version__}; validation seeds {VALIDATION_SEED}.."
             f"{VALIDATION_SEED + a.episodes - 1} (randomised physics around each setting), "
             f"the same robots for every setting; {info['wall_time_s'] / 60:.0f} min.", "",
             "Tolerances, fixed before any candidate ran (paired difference candidate − 2 ms "
             "on the same robots): progress and |lateral| within 1 cm, |heading| within "
             "0.02 rad, roll/pitch RMS, swing-drag, peak tension and midair foot RMS within "
             "5 % of the 2 ms mean, no more falls, the committed policies' ratios to the open "
             "loop inside their 2 ms 95 % bootstrap interval; and no simulation error, MuJoCo "
             "warning or tension at 200 N that 2 ms does not have.", "",
             f"**Fastest setting meeting every tolerance: `{best}`.**", "",
             "| setting | substeps | single env steps/s | vector env N=32 steps/s | train.py "
             "steps/s | speed-up N=32 | speed-up train | fidelity | stable | failed checks |",
             "|---|---:|---:|---:|---:|---:|---:|---|---|---|"]
    for n in names:
        r, t = runs[n], table[n]
        failed = [k for k, c in t["checks"].items() if not c["met"]]
        tr = f"{r['train_steps_per_s']:.0f}" if r["train_steps_per_s"] else "-"
        st = f"{t['speedup_train']:.2f}" if t["speedup_train"] else "-"
        lines.append(f"| `{n}` | {r['substeps']} | {r['single_env_steps_per_s']:.0f} | "
                     f"{r['vector32_steps_per_s']:.0f} | {tr} | {t['speedup_vector32']:.2f} | "
                     f"{st} | {'met' if t['fidelity_met'] else 'not met'} | "
                     f"{'yes' if t['stable'] else 'no'} | {', '.join(failed) or '-'} |")
    keys = list(table[REFERENCE]["checks"])
    lines += ["", "Each check: candidate mean (paired difference to 2 ms ± 95 %); policy ratios: "
              "candidate ratio [2 ms interval].", "",
              "| check | " + " | ".join(f"`{n}`" for n in names) + " |",
              "|---|" + "---:|" * len(names)]
    for k in keys:
        cells = []
        for n in names:
            c = table[n]["checks"][k]
            if c["kind"] == "ratio_in_reference_ci":
                lo, hi = c["reference_ci"]
                cells.append(f"{c['candidate_ratio']:.3f} [{lo:.3f}, {hi:.3f}]"
                             + ("" if c["met"] else " ✗"))
            else:
                cells.append(f"{c['candidate_mean']:.4g} ({c['diff']:+.2g} ± "
                             f"{c['diff_ci95']:.2g})" + ("" if c["met"] else " ✗"))
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    lines += ["", "| stability | " + " | ".join(f"`{n}`" for n in names) + " |",
              "|---|" + "---:|" * len(names)]
    for label, fn in (
            ("simulation errors (episodes)", lambda r: sum(
                e["sim_error"] for k, v in r["episodes"].items() if k != "warnings"
                for e in v)),
            ("MuJoCo warnings (episodes)", lambda r: r["episodes"]["warnings"]),
            ("peak tension [N] (episodes)", lambda r: max(
                e["peak_tension_N"] for k, v in r["episodes"].items() if k != "warnings"
                for e in v)),
            ("simulation errors (short resets)", lambda r: r["resets"]["sim_errors"]),
            ("MuJoCo warnings (short resets)", lambda r: r["resets"]["warnings"]),
            ("peak tension [N] (short resets)", lambda r: r["resets"]["peak_tension_N"])):
        lines.append(f"| {label} | " + " | ".join(f"{fn(runs[n]):.4g}" for n in names) + " |")
    write_report(a.out, "fidelity", "\n".join(lines), info)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
