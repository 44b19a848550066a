"""Search the floor recipe's reward weights on Optuna, scored by the bound's own cost.

    python training/reward_search.py --trials 7 --timesteps 500000 --residual-scale-mm 10 \
        --out results/reward_search

Each trial takes the base recipe (``--config``, default ``training/configs/floor.yaml``),
sets the weights Optuna proposes (the search space is written in ``suggest``), trains it
for ``--timesteps`` env steps with ``training/train.py`` (seed ``--seed``; the run in
``--runs-dir``), and walks the trained policy on ``--episodes`` randomised validation
robots (seeds 500000 + i: never a test seed) with the floor bound's measurement
(``rwd_env.experiments.floor_bound.walks``). Its value is the mean ``rwd_env.mpc.walk_cost``
over those walks: the cost the MPC bound minimises (speed along the start heading up to
4x the open loop's, roll, pitch, swing-drag, |lateral|, heading, and the safe tension and
falls as hard limits), so the search asks which recipe comes closest to the bound on the
bound's own terms. Lower is better; the open loop scores about 3.5 on it.

The study lives in ``--storage`` (default a SQLite file in ``--out``): a killed search
restarts where it stopped (finished trials are kept; one that was running or failed is
proposed again once, and a run that had finished training is reused: runs are named by
the hash of what they train), and another process naming the same storage and study joins
it. The first trial of a new study is the base recipe itself. Writes
``<out>/reward_search.{md,json}`` after every trial.
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "training"))
import train as train_script  # noqa: E402  (training/train.py, beside this file)

from rwd_env.experiments.report import machine  # noqa: E402  (after train's path)


def suggest(trial, base: dict, residual_scale: float | None = None) -> dict:
    """The trial's recipe: the base config with the proposed reward weights and cap (and
    ``residual_scale`` m, where given, for every trial)."""
    cfg = json.loads(json.dumps(base))
    env = cfg.setdefault("env", {})
    if residual_scale is not None:
        env["residual_scale"] = residual_scale
    rw = env.setdefault("rewards", {})
    rw["attitude"] = trial.suggest_float("attitude", 5.0, 200.0, log=True)
    rw["drag"] = trial.suggest_float("drag", 0.5, 40.0, log=True)
    # the tension term pays from safe_tension_fraction x 200 N up; a threshold below the
    # evaluation's 120 N leaves the policy a margin to it (the first trials, with 120 N,
    # passed it on most robots)
    rw["tension"] = trial.suggest_float("tension", 1.0, 500.0, log=True)
    env["safe_tension_fraction"] = trial.suggest_float("safe_tension_fraction", 0.4, 0.6)
    rw["lateral"] = trial.suggest_float("lateral", 10.0, 160.0, log=True)
    env["forward_speed_cap"] = trial.suggest_float("forward_speed_cap", 0.02, 0.04)
    return cfg


def base_params(base: dict) -> dict:
    """The base recipe's values of the searched parameters (the first trial)."""
    from rwd_env.envs.config import RewardWeights

    rw = {**vars(RewardWeights()), **base.get("env", {}).get("rewards", {})}
    env = base.get("env", {})
    return {"attitude": rw["attitude"], "drag": rw["drag"], "tension": rw["tension"],
            "lateral": rw["lateral"], "forward_speed_cap": env.get("forward_speed_cap", 0.03),
            "safe_tension_fraction": env.get("safe_tension_fraction", 0.6)}


FIGS = ("speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction", "abs_lateral_m",
        "heading_error_rad", "fell", "peak_tension_N")


@functools.lru_cache(maxsize=4)
def _open_loop(seeds: tuple) -> list[dict]:
    """The open loop's walks on ``seeds``: the same for every trial, walked once a process."""
    from rwd_env.evaluation import Controller
    from rwd_env.experiments.floor_bound import walks

    return walks(Controller(None), list(seeds))["episodes"]


def evaluate(policy_dir: Path, seeds) -> dict:
    """Mean walk cost and figures of a policy on ``seeds``, and its ratios to the open
    loop's on the same seeds."""
    from rwd_env.evaluation import Controller
    from rwd_env.experiments.floor_bound import walks
    from rwd_env.mpc import SAFE_TENSION_N

    pol = walks(Controller(policy_dir), seeds)["episodes"]
    ol = _open_loop(tuple(seeds))
    out = {"cost": float(np.mean([e["cost"] for e in pol])),
           "open_loop_cost": float(np.mean([e["cost"] for e in ol])),
           "over_safe_tension": int(sum(e["peak_tension_N"] > SAFE_TENSION_N for e in pol))}
    for k in FIGS:
        out[k] = float(np.mean([e[k] for e in pol]))
        b = float(np.mean([e[k] for e in ol]))
        out[f"{k}_ratio"] = out[k] / b if b else float("nan")
    return out


def _shown(path: Path) -> str:
    """A path as a reader of the repository names it."""
    p = Path(path).resolve()
    return str(p.relative_to(REPO)) if p.is_relative_to(REPO) else str(path)


def report(study, out: Path, args) -> None:
    """``reward_search.{md,json}``: every finished trial with its params and figures."""
    import optuna

    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    first = base_params(train_script.load_config(args.config))
    base_no = next((t.number for t in done if all(
        abs(t.params.get(k, v) - v) < 1e-12 for k, v in first.items())), "none")
    rows, seen = [], {}
    for t in sorted(done, key=lambda t: t.number):  # a recipe tried again: named once
        seen.setdefault(json.dumps(t.params, sort_keys=True), t.number)
    for t in sorted(done, key=lambda t: t.value):
        first_no = seen[json.dumps(t.params, sort_keys=True)]
        if first_no != t.number:
            continue
        a = t.user_attrs
        rows.append(f"| {t.number} | {t.value:.3f} | " + " | ".join(
            f"{t.params.get(k, 0.6):.3g}" for k in ("attitude", "drag", "tension", "lateral",
                                                    "forward_speed_cap",
                                                    "safe_tension_fraction"))
            + f" | {a['speed_cm_s_ratio']:.2f}x | {a['roll_rms_rad_ratio']:.2f}x | "
            f"{a['pitch_rms_rad_ratio']:.2f}x | {a['drag_fraction_ratio']:.2f}x | "
            f"{a['abs_lateral_m']:.3f} | {a['over_safe_tension']} | {a['minutes']:.1f} |")
    cmd = (f"python training/reward_search.py --config {_shown(args.config)} --trials "
           f"{args.trials} --timesteps "
           f"{args.timesteps} --episodes {args.episodes} --seed {args.seed}"
           + ("" if args.residual_scale_mm is None else
              f" --residual-scale-mm {args.residual_scale_mm:g}") + f" --out {_shown(args.out)}")
    md = "\n".join([
        "# Reward weights of the floor recipe, searched on Optuna", "",
        f"Regenerate (resumes the study in `{args.storage}`): `{cmd}`", "",
        f"Machine: {machine()}. Base recipe "
        f"`{_shown(args.config)}`" + ("" if args.residual_scale_mm is None else
                                      f" at residual scale {args.residual_scale_mm:g} mm")
        + f"; each trial trained {args.timesteps} env steps at seed "
        f"{args.seed}, then walked on {args.episodes} randomised validation robots (seeds "
        f"500000..{500000 + args.episodes - 1}); value: the mean walk cost "
        f"(`rwd_env.mpc.walk_cost`, lower is better; the open loop's on the same robots "
        f"{done[0].user_attrs['open_loop_cost']:.2f} where a trial finished). Ratios are "
        f"to the open loop on the same robots; `> 120 N`: robots whose peak tension passed "
        f"the safe limit. The base recipe is trial {base_no}; trials that crashed or were "
        f"killed are not shown (each was proposed again once, and a finished run reused: "
        f"its minutes count the evaluation only; a recipe proposed twice is shown once, "
        f"under its first trial: {len(done) - len(rows)} such repeats). TPE sampler, seed "
        f"{args.sampler_seed} plus the trials before each process.",
        "", "| trial | cost | attitude | drag | tension | lateral | speed cap [m/s] | tension from "
        "[x 200 N] | speed | "
        "roll | pitch | drag | abs lateral [m] | > 120 N | min |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|", *rows])
    info = {"trials": [{"number": t.number, "params": t.params, "value": t.value,
                        "figures": t.user_attrs} for t in done],
            "best": ({"number": study.best_trial.number, "params": study.best_trial.params,
                      "value": study.best_value} if done else None),
            "command": cmd, "storage": args.storage, "study": args.study}
    out.mkdir(parents=True, exist_ok=True)
    (out / "reward_search.md").write_text(md + "\n")
    (out / "reward_search.json").write_text(json.dumps(info, indent=2))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", type=Path, default=REPO / "training/configs/floor.yaml",
                    help="the base recipe")
    ap.add_argument("--trials", type=int, default=8, help="trials to finish in the study")
    ap.add_argument("--timesteps", type=int, default=500_000, help="env steps per trial")
    ap.add_argument("--episodes", type=int, default=32, help="validation robots per trial")
    ap.add_argument("--seed", type=int, default=11, help="training seed of every trial")
    ap.add_argument("--residual-scale-mm", type=float, default=None,
                    help="every trial's residual scale, mm (default: the base recipe's)")
    ap.add_argument("--sampler-seed", type=int, default=0, help="TPE's seed")
    ap.add_argument("--out", type=Path, default=REPO / "results/reward_search")
    ap.add_argument("--runs-dir", type=Path, default=REPO / "runs/reward_search",
                    help="where the trials' runs go (not committed)")
    ap.add_argument("--storage", default=None,
                    help="Optuna storage URL (default: sqlite:///<out>/study.db)")
    ap.add_argument("--study", default="floor_balance")
    args = ap.parse_args(argv)
    for k in ("trials", "timesteps", "episodes"):
        if getattr(args, k) < 1:
            ap.error(f"--{k} must be >= 1, got {getattr(args, k)}")
    import optuna

    from rwd_env.evaluation import VALIDATION_SEED

    args.out.mkdir(parents=True, exist_ok=True)
    args.storage = args.storage or f"sqlite:///{args.out / 'study.db'}"
    base = train_script.load_config(args.config)
    study = optuna.create_study(study_name=args.study, storage=args.storage,
                                direction="minimize", load_if_exists=True,
                                sampler=optuna.samplers.TPESampler(seed=args.sampler_seed))
    if not study.trials:
        study.enqueue_trial(base_params(base))
    states = optuna.trial.TrialState
    for t in study.trials:  # a trial killed mid-run is marked failed
        if t.state == states.RUNNING:
            study.tell(t.number, state=states.FAIL)
    # the sampler's seed moves on with the study: a resumed process seeded as the first
    # one would propose the first one's random start-up recipes again
    study = optuna.load_study(study_name=args.study, storage=args.storage,
                              sampler=optuna.samplers.TPESampler(
                                  seed=args.sampler_seed + len(study.trials)))
    tried = [t.params for t in study.trials if t.state in (states.COMPLETE, states.WAITING)]
    for t in study.trials:  # ... and proposed again, once (its finished run is reused)
        if t.state == states.FAIL and t.params and t.params not in tried:
            study.enqueue_trial(t.params)
            tried.append(t.params)
    seeds = list(range(VALIDATION_SEED, VALIDATION_SEED + args.episodes))

    def objective(trial) -> float:
        t0 = time.time()
        cfg = suggest(trial, base, None if args.residual_scale_mm is None
                      else args.residual_scale_mm / 1000)
        # a run is named by what it trains, so a trial proposed again after a crash (or
        # the same recipe in another study) reuses its finished run
        text = yaml.safe_dump(cfg, sort_keys=False)
        name = "trial_" + train_script.config_hash(
            {"cfg": cfg, "steps": args.timesteps, "seed": args.seed})[:12]
        path = args.runs_dir / f"{name}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = args.runs_dir / "policies" / name / "metadata.json"
        done = (meta.is_file() and path.is_file() and path.read_text() == text
                and not json.loads(meta.read_text())["interrupted"])
        trial.set_user_attr("run", name)
        if not done:
            path.write_text(text)
            rc = train_script.main(["--config", str(path), "--total-timesteps",
                                    str(args.timesteps), "--seed", str(args.seed),
                                    "--run-name", name, "--results-dir",
                                    str(args.runs_dir / "results"), "--policies-dir",
                                    str(args.runs_dir / "policies"), "--overwrite",
                                    "--no-progress"])
            if rc != 0:
                raise RuntimeError(f"training trial {trial.number} exited {rc}")
        figs = evaluate(args.runs_dir / "policies" / name, seeds)
        figs["minutes"] = (time.time() - t0) / 60
        for k, v in figs.items():
            trial.set_user_attr(k, v)
        return figs["cost"]

    def after(study, trial) -> None:
        report(study, args.out, args)
        print(f"trial {trial.number}: {trial.value}  best so far {study.best_value:.3f} "
              f"(trial {study.best_trial.number})", flush=True)

    left = args.trials - len([t for t in study.trials
                              if t.state == optuna.trial.TrialState.COMPLETE])
    if left > 0:
        study.optimize(objective, n_trials=left, callbacks=[after])
    report(study, args.out, args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
