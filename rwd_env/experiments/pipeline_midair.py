"""The real-robot workflow midair, in simulation: log, identify, correct, re-tie.

    python -m rwd_env.experiments.pipeline_midair --robots 20 --seed 1919 --out results/pipeline

For each of ``--robots`` robots drawn from ``RandomizationRanges`` with this script's own
seed (never a training or validation seed), as a user of the real robot would:

1. hang it and log 12 s of the open loop over the emulated bus (``deploy sim --open-loop
   --task midair --log``), identify it (``rwd_env.sysid``);
2. run the corrected plan for the identified robot (``EnvConfig.robot``: the drum
   correction of its tying errors and its stretch);
3. re-tie each wire end by the advice (``retie_mm``, rounded to 0.5 mm as a hand would),
   log and identify again, and run the corrected plan for the new identification; and,
   as the sysid printout advises, the same only where the first log determined every
   tying error (the corrected plan of step 2 otherwise).

With ``--policy`` (default ``policies/midair``) the policy runs on the paper's plan and on
the plan corrected for the identified robot too. Beside them, the same corrections from
the true parameters (what a perfect identification
would give; not the trajectory oracle of issue 19, which is not built). Foot RMS as
``training/evaluate.py`` measures it (30 s episode, after the first fifth), paired per
robot against the uncorrected open loop. Writes ``<out>/pipeline_midair.{md,json}``.
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rwd_env.evaluation import mean_ci
from rwd_env.experiments.report import write_report
from rwd_env.experiments.sysid_validation import DURATION, identify_truth

STEPS = 1500  # the midair env's 30 s episode
RETIE_ROUND_MM = 0.5


def _foot_rms(truth, robot, policy=None) -> float:
    """Foot RMS of the open loop (or ``policy``, a ``Controller``) on the plan corrected
    for ``robot`` (None: the paper's plan), the simulated robot being ``truth``."""
    from rwd_env.envs.config import EnvConfig, policy_options
    from rwd_env.evaluation import rollout

    opts = policy_options(policy.cfg) if policy is not None else {}
    cfg = EnvConfig(**{**opts, "robot": robot}, task="midair", physics=truth)
    return rollout(cfg, STEPS, params=[truth], controller=policy)["episodes"][0]["foot_rms_mm"]


def _identify(truth, work: Path, name: str):
    """(fitted params, the tying errors the log left undetermined): the 12 s midair log
    over the emulated bus and its identification, as the validation does them."""
    d = work / name
    d.mkdir()
    fitted, report = identify_truth(truth, d)
    return fitted, report["retie_undetermined_joints"]


def run(robots: int, seed: int, policy: Path | None = None) -> list[dict]:
    """Every robot's foot RMS under each stage of the workflow (and with ``policy``, a
    midair policy directory, on the paper's and on the corrected plan)."""
    from rwd_env.corrections import apply_retie, retie_advice
    from rwd_env.evaluation import Controller
    from rwd_env.model import sample_params

    ctrl = Controller(policy) if policy is not None else None

    rng = np.random.default_rng(seed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for k in range(robots):
            truth = sample_params(rng)[0]
            fit, vague = _identify(truth, work, f"r{k}")
            advice = retie_advice(fit.tying_error)
            retied = replace(truth, tying_error=tuple(float(x) for x in apply_retie(
                truth.tying_error, advice, RETIE_ROUND_MM)))
            fit2, _ = _identify(retied, work, f"r{k}_retied")
            true_advice = retie_advice(truth.tying_error)
            retied_true = replace(truth, tying_error=tuple(float(x) for x in apply_retie(
                truth.tying_error, true_advice, RETIE_ROUND_MM)))
            row = {
                "robot": k,
                "open_loop": _foot_rms(truth, None),
                "corrected_identified": _foot_rms(truth, fit),
                "corrected_true": _foot_rms(truth, truth),
                "retied_corrected_identified": _foot_rms(retied, fit2),
                "undetermined_tying_errors": vague,
                "retied_corrected_true": _foot_rms(retied_true, retied_true),
                "tying_error_norm_rad": float(np.linalg.norm(truth.tying_error)),
                "fit_tying_error_error_rad": float(np.linalg.norm(
                    np.subtract(fit.tying_error, truth.tying_error))),
                "retie_mm": advice,
            }
            if ctrl is not None:
                row["policy"] = _foot_rms(truth, None, ctrl)
                row["policy_corrected_identified"] = _foot_rms(truth, fit, ctrl)
            # as the sysid printout advises: re-tie only when every tying error is
            # determined, else stay on the corrected plan
            row["retied_if_determined"] = (row["corrected_identified"] if vague
                                           else row["retied_corrected_identified"])
            rows.append(row)
            print(f"robot {k}: open loop {row['open_loop']:.2f} mm, corrected "
                  f"{row['corrected_identified']:.2f} (true params "
                  f"{row['corrected_true']:.2f}), re-tied {row['retied_corrected_identified']:.2f}",
                  flush=True)
    return rows


STAGES = [("corrected_identified", "corrected plan, identified robot"),
          ("corrected_true", "corrected plan, true parameters"),
          ("retied_corrected_identified", "re-tied by the advice, identified again, corrected"),
          ("retied_if_determined", "the same, re-tied only where the log determined every "
                                   "tying error (else the corrected plan)"),
          ("retied_corrected_true", "re-tied by the true advice, corrected, true parameters")]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.pipeline_midair",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1919, help="the robots' draw")
    ap.add_argument("--out", type=Path, default=Path("results/pipeline"))
    ap.add_argument("--policy", type=Path, default=Path("policies/midair"),
                    help="midair policy run on top of the plans ('' for none)")
    a = ap.parse_args(argv)
    policy = a.policy if str(a.policy) else None
    if a.robots < 2:
        ap.error(f"--robots must be >= 2, got {a.robots}")
    logging.basicConfig(level=logging.WARNING)
    t0 = time.time()
    rows = run(a.robots, a.seed, policy)
    base = np.array([r["open_loop"] for r in rows])
    cmd = (f"python -m rwd_env.experiments.pipeline_midair --robots {a.robots} --seed "
           f"{a.seed} --out {a.out}" + (f" --policy {policy}" if policy else " --policy ''"))
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores; {time.time() - t0:.0f} "
             f"s. {a.robots} robots drawn from `RandomizationRanges` (numpy seed {a.seed}); "
             f"identification from a {DURATION:g} s midair open-loop log over the emulated bus; "
             f"foot RMS over the 30 s midair episode after its first fifth; re-tying "
             f"rounded to {RETIE_ROUND_MM} mm.", "",
             "| stage | foot RMS [mm] | − open loop (paired) [mm] | ratio |",
             "|---|---:|---:|---:|",
             f"| open loop, paper's plan | {base.mean():.2f} ± {mean_ci(base)[1]:.2f} | | 1.00 |"]
    summary = {}
    stages = STAGES + ([("policy", f"`{policy}` on the paper's plan"),
                        ("policy_corrected_identified",
                         f"`{policy}` on the corrected plan, identified robot")]
                       if policy else [])
    for key, label in stages:
        x = np.array([r[key] for r in rows])
        m, ci = mean_ci(x)
        d, dci = mean_ci(x - base)
        summary[key] = {"mean_mm": m, "ci95_mm": ci, "diff_mm": d, "diff_ci95_mm": dci,
                        "ratio": float(x.mean() / base.mean())}
        lines.append(f"| {label} | {m:.2f} ± {ci:.2f} | {d:+.2f} ± {dci:.2f} | "
                     f"{x.mean() / base.mean():.2f} |")
    n_vague = sum(bool(r["undetermined_tying_errors"]) for r in rows)
    lines += ["", f"The first identification left some tying error undetermined on {n_vague} "
              f"of {len(rows)} robots (the sysid printout warns not to re-tie then)."]
    best = min(("corrected_identified", "policy_corrected_identified") if policy
               else ("corrected_identified",), key=lambda k: summary[k]["ratio"])
    lines += ["", "Targets (issue 19): identified pipeline (corrected plan, the better of "
              f"open loop and policy on it) <= 0.7x the open loop: "
              f"{summary[best]['ratio']:.2f}x ({best}); after re-tying <= 0.4x: "
              f"{summary['retied_corrected_identified']['ratio']:.2f}x (re-tied only where "
              f"determined: {summary['retied_if_determined']['ratio']:.2f}x). The policy "
              f"was trained on the paper's plan; none was trained on the corrected one."]
    write_report(a.out, "pipeline_midair", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "seed": a.seed,
                  "summary": summary, "robots": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
