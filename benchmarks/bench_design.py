"""The design search's costs (issue 29's targets), as ratios measured in one run.

    python benchmarks/bench_design.py [--trials 12] [--parallel-trials 24]

1. A trial against one open-loop evaluation of the paper's design on 8 robots: the
   evaluation is ``rwd_env.evaluation.run_episodes`` of the open loop on 8 randomised
   validation robots (today's env, no design); a trial is the search's own objective
   (``design_search._objective``: sample, check, build, re-plan, re-optimise G and q0
   where it says so, walk 8 robots) on ``--trials`` designs drawn at random from the
   search space (Optuna's RandomSampler, seed 0). Target: a trial <= 2x the evaluation.
2. Two workers sharing one SQLite study against one worker: ``design_search.search`` to
   ``--parallel-trials`` finished trials on a fresh study each. Target: <= 0.6x the time.

Run it with nothing else on the machine. Writes results/benchmarks/design.{md,json}.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
from _report import write_report

from rwd_env.evaluation import VALIDATION_SEED, Controller, run_episodes
from rwd_env.experiments import design_search as ds

ROBOTS = 8


def open_loop_eval_s(repeats: int = 3) -> float:
    """Median wall seconds of one open-loop evaluation of the paper's design on 8 robots."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run_episodes(ds.ENV_ID, Controller(None), range(VALIDATION_SEED,
                                                        VALIDATION_SEED + ROBOTS), True)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def trial_times(n: int) -> list[dict]:
    """Wall seconds of ``n`` search trials on random designs (in memory)."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(directions=[d for _, d in ds.OBJECTIVES],
                                sampler=optuna.samplers.RandomSampler(seed=0))
    objective = ds._objective(ROBOTS, VALIDATION_SEED)
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        study.optimize(objective, n_trials=1, catch=(ValueError,))
        t = study.trials[-1]
        out.append({"number": t.number, "state": t.state.name, "seconds":
                    time.perf_counter() - t0, "reoptimise_gait": t.params["reoptimise_gait"]})
    return out


def workers_s(trials: int, workers: int) -> float:
    with tempfile.TemporaryDirectory() as d:
        return ds.search(trials, ROBOTS, Path(d), None, "bench", workers, "tpe", 0,
                         VALIDATION_SEED, progress=False)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=12)
    ap.add_argument("--parallel-trials", type=int, default=24)
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    a = ap.parse_args()
    ev = open_loop_eval_s()
    tt = trial_times(a.trials)
    done = [t["seconds"] for t in tt if t["state"] == "COMPLETE"]
    reopt = [t["seconds"] for t in tt if t["state"] == "COMPLETE" and t["reoptimise_gait"]]
    allt = [t["seconds"] for t in tt]
    one = workers_s(a.parallel_trials, 1)
    two = workers_s(a.parallel_trials, 2)
    cmd = (f"python benchmarks/bench_design.py --trials {a.trials} --parallel-trials "
           f"{a.parallel_trials}")
    info = {"command": cmd, "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "robots": ROBOTS, "seeds": f"validation {VALIDATION_SEED}..",
            "open_loop_eval_s": ev, "trials": tt,
            "trial_s_mean_complete": float(np.mean(done)) if done else None,
            "trial_s_mean_reoptimised": float(np.mean(reopt)) if reopt else None,
            "trial_s_max_complete": float(np.max(done)) if done else None,
            "trial_s_mean_all": float(np.mean(allt)),
            "one_worker_s": one, "two_workers_s": two, "parallel_trials": a.parallel_trials}
    r1 = info["trial_s_mean_complete"] / ev if done else float("nan")
    r1max = info["trial_s_max_complete"] / ev if done else float("nan")
    r2 = two / one
    ok1, ok2 = ("met" if r1 <= 2 else "**not met**"), ("met" if r2 <= 0.6 else "**not met**")
    table = "\n".join([
        f"Regenerate: `{cmd}` on {info['machine']}, {info['cpu_count']} cores, nothing "
        f"else running. {ROBOTS} randomised validation robots per evaluation and trial.", "",
        "| measurement | seconds | ratio |", "|---|---:|---:|",
        f"| open-loop evaluation of the paper's design, 8 robots (median of 3) | {ev:.2f} | "
        f"1 |",
        f"| design-search trial, mean of {len(done)} completed (of {len(tt)} random designs) "
        f"| {info['trial_s_mean_complete']:.2f} | {r1:.2f}x |",
        f"| of them re-optimising G, q0 by Eq. 3 ({len(reopt)}) | "
        f"{info['trial_s_mean_reoptimised'] or float('nan'):.2f} | "
        f"{(info['trial_s_mean_reoptimised'] or float('nan')) / ev:.2f}x |",
        f"| the slowest completed trial | {info['trial_s_max_complete']:.2f} | {r1max:.2f}x |",
        f"| {a.parallel_trials} trials, one worker | {one:.1f} | 1 |",
        f"| {a.parallel_trials} trials, two workers, one SQLite study | {two:.1f} | "
        f"{r2:.2f}x |", "",
        f"Targets (issue 29): a trial <= 2x the evaluation: {ok1} ({r1:.2f}x on the mean); "
        f"two workers <= 0.6x one worker's time: {ok2} ({r2:.2f}x).", "",
        "Refused designs end their trial before any simulation (a fraction of a second) and "
        "are left out of the trial mean; the two runs of the worker comparison sample "
        "different designs (each worker its own sampler seed), so their trials differ."])
    write_report(a.out, "design", table, info)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
