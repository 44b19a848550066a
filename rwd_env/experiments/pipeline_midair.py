"""The real-robot workflow midair, in simulation: log, identify, correct, re-tie.

    python -m rwd_env.experiments.pipeline_midair --robots 100 --seed 7300 --workers 2 \
        --policies policies/midair_robot policies/midair_corrected \
        --chosen midair_corrected --out results/pipeline

For each of ``--robots`` robots drawn from ``RandomizationRanges`` with this script's own
seed (never a training or validation seed), as a user of the real robot would:

1. hang it and log 12 s of the open loop over the emulated bus (``deploy sim --open-loop
   --task midair --log``), identify it (``rwd_env.sysid``);
2. run the corrected plan for the identified robot (``EnvConfig.robot``: the drum
   correction of its tying errors and its stretch), with and without each policy on top;
3. re-tie each wire end by the advice (``retie_mm``, rounded to 0.5 mm as a hand would),
   log and identify again, and run the corrected plan for the new identification (with
   each policy on top); and, as the sysid printout advises, the same only where the first
   log determined every tying error (the corrected plan of step 2 otherwise).

Beside them: the same corrections from the true parameters (a perfect identification),
``--policy`` (default ``policies/midair``, trained on the paper's plan) on the paper's
plan, and the trajectory oracle (``rwd_env.oracle``: the best periodic four-drum command
with the true physics and the true foot error) on the robot as it is and as re-tied: the
bound every row is set against. Foot RMS as ``training/evaluate.py`` measures it (after
the first fifth) over 30 s runs (the midair env's episode is 20 s), paired per robot
against the uncorrected open loop.

The identifications (the slow part, ~40 s a robot) run in ``--workers`` processes and are
kept in ``<out>/identified.json`` as each robot finishes, so an interrupted run resumes
where it stopped. Writes ``<out>/pipeline_midair.{md,json}``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import logging
import multiprocessing
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rwd_env.evaluation import mean_ci
from rwd_env.experiments.report import machine, write_report
from rwd_env.experiments.sysid_validation import DURATION, identify_truth
from rwd_env.params import PhysicsParams
from rwd_env.sysid import CALIBRATION_WALKING_SCALE

# 30 s midair runs: longer than the midair env's 20 s episode (evaluate.py's), the same
# measure (foot RMS after the first fifth)
STEPS = 1500
RETIE_ROUND_MM = 0.5


def draw_robots(robots: int, seed: int) -> list[PhysicsParams]:
    """The robots' true physics, drawn from ``RandomizationRanges`` with ``seed``."""
    from rwd_env.model import sample_params

    rng = np.random.default_rng(seed)
    return [sample_params(rng)[0] for _ in range(robots)]


def identify_robot(job: tuple[int, dict]) -> dict:
    """One robot through the workflow's two identifications: (k, truth dict) -> its
    fits, the re-tied truths (by the identified and by the true advice) and what the
    first log left undetermined."""
    from rwd_env.corrections import apply_retie, retie_advice

    k, td = job
    truth = PhysicsParams.from_dict(td)
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        work = Path(tmp)  # (deploy sim prints its summary: not wanted here)
        (work / "a").mkdir()
        fit, report = identify_truth(truth, work / "a")
        advice = retie_advice(fit.tying_error)
        retied = replace(truth, tying_error=tuple(float(x) for x in apply_retie(
            truth.tying_error, advice, RETIE_ROUND_MM)))
        (work / "b").mkdir()
        fit2, _ = identify_truth(retied, work / "b")
    retied_true = replace(truth, tying_error=tuple(float(x) for x in apply_retie(
        truth.tying_error, retie_advice(truth.tying_error), RETIE_ROUND_MM)))
    return {"robot": k, "truth": td, "log_walking_scale": report["log_walking_scale"],
            "fit": fit.to_dict(), "retie_mm": advice,
            "undetermined_tying_errors": report["retie_undetermined_joints"],
            "retied": retied.to_dict(), "fit_retied": fit2.to_dict(),
            "retied_true": retied_true.to_dict(), "wall_s": time.time() - t0}


def identify_all(truths: list[PhysicsParams], cache: Path, workers: int) -> list[dict]:
    """Every robot's ``identify_robot``, from ``cache`` where it holds that robot (the
    same truth), else computed in ``workers`` processes and added to ``cache`` as each
    finishes."""
    done = {}
    if cache.is_file():  # the same truth, logged as the identification logs now
        for e in json.loads(cache.read_text()):
            k = e["robot"]
            if (k < len(truths) and PhysicsParams.from_dict(e["truth"]) == truths[k]
                    and e.get("log_walking_scale") == CALIBRATION_WALKING_SCALE):
                done[k] = e
    jobs = [(k, t.to_dict()) for k, t in enumerate(truths) if k not in done]
    print(f"{len(done)} of {len(truths)} robots identified already; {len(jobs)} to go",
          flush=True)

    def keep(e: dict) -> None:
        done[e["robot"]] = e
        tmp = cache.with_suffix(".tmp")
        tmp.write_text(json.dumps([done[k] for k in sorted(done)]))
        tmp.replace(cache)
        print(f"robot {e['robot']}: identified in {e['wall_s']:.0f} s ({len(done)} of "
              f"{len(truths)})", flush=True)

    cache.parent.mkdir(parents=True, exist_ok=True)
    if workers > 1 and len(jobs) > 1:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            for e in pool.imap_unordered(identify_robot, jobs):
                keep(e)
    else:
        for j in jobs:
            keep(identify_robot(j))
    return [done[k] for k in range(len(truths))]


def _foot(physics, robots=None, ctrl=None, corrections=None) -> np.ndarray:
    """(n,) foot RMS mm of the robots ``physics`` (truths) on the plan corrected for
    ``robots`` (each's belief; None: the paper's plan) or by ``corrections``, under
    ``ctrl`` (a ``Controller``; None: the open loop), in one batch."""
    from rwd_env.envs.config import EnvConfig, policy_options
    from rwd_env.evaluation import rollout

    opts = policy_options(ctrl.cfg) if ctrl is not None else {}
    cfg = EnvConfig(**{**opts, "robot": None}, task="midair")
    r = rollout(cfg, STEPS, params=physics, controller=ctrl, robots=robots,
                corrections=corrections)
    return np.array([e["foot_rms_mm"] for e in r["episodes"]])


def evaluate(entries: list[dict], policy: Path | None, policies: list[Path]) -> dict:
    """Every stage's foot RMS per robot (mm), by stage key; and the oracle's history."""
    from rwd_env.evaluation import Controller
    from rwd_env.oracle import trajectory_oracle

    P = PhysicsParams.from_dict
    truth = [P(e["truth"]) for e in entries]
    fit = [P(e["fit"]) for e in entries]
    retied = [P(e["retied"]) for e in entries]
    fit2 = [P(e["fit_retied"]) for e in entries]
    retied_true = [P(e["retied_true"]) for e in entries]
    out = {"open_loop": _foot(truth),
           "corrected_identified": _foot(truth, fit),
           "corrected_true": _foot(truth, truth),
           "retied_corrected_identified": _foot(retied, fit2),
           "retied_corrected_true": _foot(retied_true, retied_true)}
    vague = np.array([bool(e["undetermined_tying_errors"]) for e in entries])
    out["retied_if_determined"] = np.where(vague, out["corrected_identified"],
                                           out["retied_corrected_identified"])
    t0 = time.time()
    orc = trajectory_oracle(truth)
    out["oracle"] = _foot(truth, corrections=orc["corrections"])
    orc2 = trajectory_oracle(retied)
    out["oracle_retied"] = _foot(retied, corrections=orc2["corrections"])
    oracle_s = time.time() - t0
    if policy is not None:
        ctrl = Controller(policy)
        out["policy"] = _foot(truth, None, ctrl)
        out["policy_corrected_identified"] = _foot(truth, fit, ctrl)
        out["policy_retied_identified"] = _foot(retied, fit2, ctrl)
    for d in policies:
        ctrl = Controller(d)
        out[f"{d.name}_corrected_identified"] = _foot(truth, fit, ctrl)
        out[f"{d.name}_retied_identified"] = _foot(retied, fit2, ctrl)
    return {"foot_rms_mm": out, "oracle_history_mm": orc["history"].tolist(),
            "oracle_retied_history_mm": orc2["history"].tolist(), "oracle_s": oracle_s}


STAGES = [("corrected_identified", "corrected plan, identified robot"),
          ("corrected_true", "corrected plan, true parameters"),
          ("oracle", "trajectory oracle (true physics, true foot error)"),
          ("retied_corrected_identified", "re-tied by the advice, identified again, corrected"),
          ("retied_if_determined", "the same, re-tied only where the log determined every "
                                   "tying error (else the corrected plan)"),
          ("retied_corrected_true", "re-tied by the true advice, corrected, true parameters"),
          ("oracle_retied", "trajectory oracle on the robot re-tied by the advice")]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.pipeline_midair",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1919, help="the robots' draw")
    ap.add_argument("--out", type=Path, default=Path("results/pipeline"))
    ap.add_argument("--policy", type=Path, default=Path("policies/midair"),
                    help="midair policy run on the paper's and the corrected plans ('' for "
                         "none)")
    ap.add_argument("--policies", type=Path, nargs="*", default=[],
                    help="more midair policy directories, run on the corrected plans (a "
                         "robot-aware one reads the identified robot)")
    ap.add_argument("--workers", type=int, default=1, help="identification processes")
    ap.add_argument("--chosen", default="",
                    help="the --policies directory name chosen on validation seeds to run on "
                         "top of the corrected plan in the targets (default: none)")
    ap.add_argument("--identify-only", action="store_true",
                    help="identify every robot (into <out>/identified.json) and stop")
    a = ap.parse_args(argv)
    policy = a.policy if str(a.policy) else None
    if a.robots < 2:
        ap.error(f"--robots must be >= 2, got {a.robots}")
    if a.workers < 1:
        ap.error(f"--workers must be >= 1, got {a.workers}")
    for d in ([policy] if policy else []) + list(a.policies):
        if not (d / "model.zip").is_file():
            ap.error(f"policy directory {d} has no model.zip")
    if a.chosen and a.chosen not in [d.name for d in a.policies]:
        ap.error(f"--chosen {a.chosen!r} is not among --policies")
    logging.basicConfig(level=logging.WARNING)
    t0 = time.time()
    truths = draw_robots(a.robots, a.seed)
    entries = identify_all(truths, a.out / f"identified_seed{a.seed}.json", a.workers)
    if a.identify_only:
        return 0
    ev = evaluate(entries, policy, list(a.policies))
    res = ev["foot_rms_mm"]
    base, orc = res["open_loop"], res["oracle"]
    cmd = (f"python -m rwd_env.experiments.pipeline_midair --robots {a.robots} --seed "
           f"{a.seed} --out {a.out}" + (f" --policy {policy}" if policy else " --policy ''")
           + (" --policies " + " ".join(map(str, a.policies)) if a.policies else "")
           + (f" --chosen {a.chosen}" if a.chosen else ""))
    wall = sum(e["wall_s"] for e in entries)
    lines = [f"Regenerate: `{cmd}` (add `--workers 2` for two identification processes)",
             f"Machine: {machine()}; identifications "
             f"{wall:.0f} s of process time in all, the rest {time.time() - t0:.0f} s of "
             f"this run (the oracles {ev['oracle_s']:.0f} s). {a.robots} robots drawn from "
             f"`RandomizationRanges` (numpy seed {a.seed}); identification from a "
             f"{DURATION:g} s midair open-loop log over the emulated bus at walking scale "
             f"{CALIBRATION_WALKING_SCALE:g}; foot RMS over 30 s midair runs after their "
             f"first fifth; re-tying rounded to "
             f"{RETIE_ROUND_MM} mm. Oracle: `rwd_env.oracle.trajectory_oracle` (defaults).",
             "", "| stage | foot RMS [mm] | − open loop (paired) [mm] | ratio to open loop "
             "| ratio to its oracle |", "|---|---:|---:|---:|---:|",
             f"| open loop, paper's plan | {base.mean():.2f} ± {mean_ci(base)[1]:.2f} | | 1.00 "
             f"| {base.mean() / orc.mean():.2f} |"]
    summary = {}
    stages = list(STAGES)
    if policy:
        stages += [("policy", f"`{policy}` on the paper's plan"),
                   ("policy_corrected_identified",
                    f"`{policy}` on the corrected plan, identified robot"),
                   ("policy_retied_identified",
                    f"`{policy}` on the re-tied robot's corrected plan")]
    for d in a.policies:
        stages += [(f"{d.name}_corrected_identified",
                    f"`{d}` on the corrected plan, identified robot"),
                   (f"{d.name}_retied_identified",
                    f"`{d}` on the re-tied robot's corrected plan")]
    for key, label in stages:
        x = res[key]
        bound = res["oracle_retied"] if "retied" in key else orc
        m, ci = mean_ci(x)
        d, dci = mean_ci(x - base)
        summary[key] = {"mean_mm": m, "ci95_mm": ci, "diff_mm": d, "diff_ci95_mm": dci,
                        "ratio": float(x.mean() / base.mean()),
                        "ratio_to_oracle": float(x.mean() / bound.mean())}
        lines.append(f"| {label} | {m:.2f} ± {ci:.2f} | {d:+.2f} ± {dci:.2f} | "
                     f"{x.mean() / base.mean():.2f} | {x.mean() / bound.mean():.2f} |")
    n_vague = sum(bool(e["undetermined_tying_errors"]) for e in entries)
    lines += ["", "± is the 95 % interval; the re-tied rows' oracle is the oracle on the "
              "re-tied robot. The first identification left some tying error undetermined "
              f"on {n_vague} of {len(entries)} robots (the sysid printout warns not to re-tie "
              "then)."]
    names = (["policy"] if policy else []) + [d.name for d in a.policies]
    if a.chosen:  # chosen on validation seeds, never here
        best, best_r = f"{a.chosen}_corrected_identified", f"{a.chosen}_retied_identified"
        how = (f"`{a.chosen}` on top, chosen on the validation seeds (`results/midair_robot/"
               f"seeds.md`)")
    else:
        best, best_r = "corrected_identified", "retied_corrected_identified"
        how = "no policy on top"
    on_test = min(["corrected_identified"] + [f"{n}_corrected_identified" for n in names],
                  key=lambda k: summary[k]["ratio"])
    lines += ["", f"Targets (issue 19), the identified pipeline being the corrected plan with "
              f"{how}: <= 0.7x the open loop and within 1.25x of the oracle: "
              f"{summary[best]['ratio']:.2f}x and {summary[best]['ratio_to_oracle']:.2f}x (the "
              f"oracle itself {orc.mean() / base.mean():.2f}x); after re-tying <= 0.4x: "
              f"{summary[best_r]['ratio']:.2f}x. (The lowest row on these test robots, not a "
              f"choice: {on_test}, {summary[on_test]['ratio']:.2f}x.)"]
    rows = [{**{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in e.items()},
             "foot_rms_mm": {k: float(v[i]) for k, v in res.items()}}
            for i, e in enumerate(entries)]
    write_report(a.out, "pipeline_midair", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "seed": a.seed,
                  "summary": summary, "oracle_history_mm": ev["oracle_history_mm"],
                  "oracle_retied_history_mm": ev["oracle_retied_history_mm"],
                  "robots": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
