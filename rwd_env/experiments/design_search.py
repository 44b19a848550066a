"""Search robot designs on Optuna: each trial a design, its re-planned open loop scored.

    python -m rwd_env.experiments.design_search --trials 240 --robots 8 --workers 2 \\
        --out results/design
    python -m rwd_env.experiments.design_search --report --out results/design

Each trial proposes a ``rwd_env.design.RobotDesign`` inside ``SEARCH_SPACE`` (below, each
range with its reason), checks and builds it (``rwd_env.design.build``: a design that
cannot be built is a failed trial with the reason in its ``infeasible`` attribute),
re-plans its gait (and re-optimises G, q0 by Eq. 3 where the trial says so) and walks
its open loop on ``--robots`` randomised robots of the validation seeds (a design is a
choice: the test seeds are kept for the report of the chosen one). Three objectives:
speed along the start heading (maximised), swing-drag and roll RMS (minimised); the peak
wire tension over the robots is a constraint (at most the safe 120 N), and so is a fall.
The sampler is Optuna's TPE (multi-objective, with constraints) or NSGA-II
(``--sampler``); the paper's design is the study's first trial, so it sits in the study.

Storage: a SQLite file in ``--out`` by default; ``--storage`` takes any Optuna database
URL (PostgreSQL, MySQL), and every process on any machine that runs this with the same
``--storage`` and ``--study`` joins the same study (Optuna's own distributed mode).
``--workers K`` runs K processes here. ``--trials N`` is the study's total of finished
trials: a restarted command runs only what is missing, so killing it loses no finished
trial (a trial killed while running is marked failed by its missed heartbeat and run
again).

The report (``--report``, also written at the end of a search): ``design_search.md`` and
``.json`` (``"trials"``: number, params, values, state and figures of every finished
trial; ``"pareto"``: the numbers of the front's trials), ``pareto.png``, and the five best
designs by the walk cost (``rwd_env.mpc.FloorCost``, the floor bound's cost), their
paths and one video.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import platform
import sys
import time
from multiprocessing.connection import wait as wait_any
from pathlib import Path

import numpy as np

from rwd_env.design import BOUNDS, RobotDesign, build, save_design

# The searched ranges, each inside rwd_env.design.BOUNDS. Reasons: legs and ground plane
# within +-30 % of the paper's 125 mm links and 200 mm plane (printable links on the
# same pulleys); body 0.2-0.36 m long (below 0.2 m front and back legs collide) and
# 0.12-0.26 m wide; feet 8-20 mm; printed body 0.4-0.9 kg (rwd_env.params
# CALIBRATION_RANGES); drums 20-45 mm (the pair's stall pull 300-133 N); tether links
# 120-240 mm (the chain's length, so the room, scales with them) and joint range
# 1.15-1.5 rad (the floor layout's 1.1 rad start plus its 0.05 rad margin, to
# CALIBRATION_RANGES' top less the margin); feet's friction
# 0.5-1.1 (rubber to printed: the randomisation's range); with or without Eq. 3's G, q0.
SEARCH_SPACE: dict[str, tuple[float, float]] = {
    "thigh_length": (0.09, 0.16),
    "shank_length": (0.09, 0.16),
    "ground_depth": (0.15, 0.25),
    "body_length": (0.20, 0.36),
    "body_width": (0.12, 0.26),
    "foot_radius": (0.008, 0.020),
    "foot_friction": (0.5, 1.1),
    "body_mass": (0.4, 0.9),
    "drum_radius": (0.020, 0.045),
    "tether_link_length": (0.12, 0.24),
    "tether_joint_range": (1.15, 1.5),
}
CATEGORICAL = {"reoptimise_gait": (False, True)}
for _k, (_lo, _hi) in SEARCH_SPACE.items():
    assert BOUNDS[_k][0] <= _lo < _hi <= BOUNDS[_k][1], _k

OBJECTIVES = (("speed_cm_s", "maximize"), ("drag_fraction", "minimize"),
              ("roll_rms_rad", "minimize"))
TENSION_LIMIT_N = 120.0  # the safe tension, 0.6 x 200 N (EnvConfig.safe_tension_fraction)
ENV_ID = "RemoteWireDrive-v0"
STUDY = "design"
PATH_ROBOTS = 4  # robots of a trial whose torso paths it keeps for the report's figure
PATH_EVERY = 5  # of their control steps: one point in five (0.1 s) kept
PATHS_ATTR = "paths_m"  # the trial's attribute that holds them
HEARTBEAT_S = 20  # a running trial's heartbeat; missed for GRACE_S it counts as failed
GRACE_S = 60


def paper_params() -> dict:
    """The paper's design as search parameters."""
    d = RobotDesign()
    return {**{k: getattr(d, k) for k in SEARCH_SPACE}, "reoptimise_gait": False}


def design_from_params(params: dict) -> RobotDesign:
    """The design a trial's parameters describe (the rest: the paper's)."""
    return RobotDesign(**params)


def score(design: RobotDesign, seeds, num_threads: int | None = 1,
          steps: int | None = None) -> dict:
    """Open-loop figures of ``design`` on the randomised robots ``seeds``: the means of
    every floor metric, the peak tension's maximum, the falls' fraction and the walk
    cost; and the per-robot episodes."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.evaluation import episode_steps, rollout
    from rwd_env.mpc import walk_cost

    cfg = EnvConfig(task="floor", domain_randomization=True, design=design)
    r = rollout(cfg, steps or episode_steps(ENV_ID), seeds=list(seeds),
                num_threads=num_threads, paths=True)
    eps = r["episodes"]
    for e in eps:
        e["walk_cost"] = walk_cost(e)
    keys = ("free_speed_cm_s", "progress_m", "abs_lateral_m", "heading_error_rad",
            "roll_rms_rad", "pitch_rms_rad", "drag_fraction", "fell", "walk_cost")
    out = {k: float(np.mean([e[k] for e in eps])) for k in keys}
    out["speed_cm_s"] = out.pop("free_speed_cm_s")
    out["peak_tension_N"] = float(max(e["peak_tension_N"] for e in eps))
    out["robots_over_limit"] = int(sum(e["peak_tension_N"] > TENSION_LIMIT_N for e in eps))
    return {"figures": out, "episodes": eps, "paths": r["paths"]}


def thinned(paths) -> list:
    """Torso paths (m, start-heading frame) as lists, one point in ``PATH_EVERY`` (the
    last point kept), rounded to 0.1 mm: what a trial keeps of its walks."""
    out = []
    for walk in paths:
        xy = np.asarray(walk, dtype=float)
        idx = sorted(set(range(0, len(xy), PATH_EVERY)) | {len(xy) - 1})
        out.append(np.round(xy[idx], 4).tolist())
    return out


def _objective(robots: int, seed0: int):
    import optuna

    def objective(trial: optuna.Trial):
        params = {k: trial.suggest_float(k, lo, hi) for k, (lo, hi) in SEARCH_SPACE.items()}
        params.update({k: trial.suggest_categorical(k, list(v))
                       for k, v in CATEGORICAL.items()})
        t0 = time.perf_counter()
        try:
            design = design_from_params(params)
            built = build(design)
        except ValueError as e:
            trial.set_user_attr("infeasible", str(e))
            raise
        t1 = time.perf_counter()
        scored = score(design, range(seed0, seed0 + robots))
        fig = scored["figures"]
        fig.update(period_s=built.plan.period, walking_room_m=built.walking_room,
                   build_s=t1 - t0, score_s=time.perf_counter() - t1)
        for k, v in fig.items():
            trial.set_user_attr(k, v)
        # the first robots' torso paths, thinned, for the report's figure (not a figure)
        trial.set_user_attr(PATHS_ATTR, thinned(scored["paths"][:PATH_ROBOTS]))
        # feasible when every value is <= 0 (Optuna's convention)
        trial.set_constraint("peak_tension_over_limit_N", fig["peak_tension_N"] - TENSION_LIMIT_N)
        trial.set_constraint("falls", fig["fell"])
        return tuple(fig[k] for k, _ in OBJECTIVES)

    return objective


def make_sampler(name: str, seed: int | None):
    import optuna

    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed, multivariate=True, n_startup_trials=24)
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed, population_size=24)
    raise ValueError(f"unknown sampler {name!r}; expected 'tpe' or 'nsga2'")


def storage_of(url: str | None, out: Path):
    """Optuna storage: ``url`` (any database URL), default a SQLite file in ``out``; with
    heartbeats, so a killed worker's running trial is failed and retried."""
    import optuna

    if url is None:
        out.mkdir(parents=True, exist_ok=True)
        url = f"sqlite:///{(out / 'study.db').resolve()}"
    return optuna.storages.RDBStorage(
        url, heartbeat_interval=HEARTBEAT_S, grace_period=GRACE_S,
        heartbeat_stale_trial_callback=optuna.storages.RetryHeartbeatStaleTrialCallback(
            max_retry=1))


def open_study(storage, name: str, sampler: str, seed: int | None):
    """The study ``name`` in ``storage`` (created if new, with the paper's design queued
    first)."""
    import optuna

    study = optuna.create_study(study_name=name, storage=storage, load_if_exists=True,
                                directions=[d for _, d in OBJECTIVES],
                                sampler=make_sampler(sampler, seed))
    if not study.trials:
        study.enqueue_trial(paper_params(), user_attrs={"paper": True})
    return study


def finished(study) -> int:
    import optuna

    states = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL)
    return sum(t.state in states for t in study.get_trials(deepcopy=False))


def _worker(url, out, name, sampler, seed, trials, robots, seed0, quiet=True):
    import optuna

    if quiet:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    study = open_study(storage_of(url, Path(out)), name, sampler, seed)
    stop = optuna.study.MaxTrialsCallback(
        trials, states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.FAIL))
    if finished(study) < trials:
        study.optimize(_objective(robots, seed0), callbacks=[stop], catch=(ValueError,))


def search(trials: int, robots: int, out: Path, storage: str | None, study_name: str,
           workers: int, sampler: str, seed: int | None, seed0: int,
           progress: bool = True, command: str | None = None) -> float:
    """Run the study until it has ``trials`` finished trials; wall seconds taken."""
    from tqdm import tqdm

    if not (isinstance(trials, int) and trials >= 1):
        raise ValueError(f"--trials must be an int >= 1, got {trials!r}")
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"--workers must be an int >= 1, got {workers!r}")
    if not (isinstance(robots, int) and robots >= 1):
        raise ValueError(f"--robots must be an int >= 1, got {robots!r}")
    study = open_study(storage_of(storage, out), study_name, sampler, seed)
    have = study.user_attrs.get("robots")
    if have is not None and have != robots:
        raise ValueError(f"study {study_name!r} scores its trials on {have} robots, not "
                         f"--robots {robots}: its trials would not compare")
    study.set_user_attr("robots", robots)
    if command is not None:
        study.set_user_attr("command", command)
    t0 = time.perf_counter()
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_worker, args=(storage, str(out), study_name, sampler,
                                               None if seed is None else seed + k, trials,
                                               robots, seed0))
             for k in range(workers)]
    for p in procs:
        p.start()
    bar = tqdm(total=trials, initial=min(finished(study), trials), disable=not progress,
               desc="design trials", unit="trial")
    while any(p.is_alive() for p in procs):
        wait_any([p.sentinel for p in procs], timeout=2.0)  # or at once when one exits
        done = min(finished(study), trials)
        bar.update(done - bar.n)
        try:
            front = len(study.best_trials)
        except (ValueError, RuntimeError):
            front = 0
        bar.set_postfix(pareto=front)
    for p in procs:
        p.join()
    bar.update(min(finished(study), trials) - bar.n)
    bar.close()
    bad = [p.exitcode for p in procs if p.exitcode]
    if bad:
        raise RuntimeError(f"design-search worker(s) exited with {bad}")
    return time.perf_counter() - t0


# ---------------------------------------------------------------------------------
# The report
# ---------------------------------------------------------------------------------
def _feasible(t) -> bool:
    """Completed within the constraints (tension, falls)."""
    c = t.constraints
    return bool(c) and all(v <= 0 for v in c.values())


def report(study, out: Path, seed0: int, video: bool = True) -> dict:
    """Write ``design_search.{md,json}`` and ``pareto.png`` for ``study`` into ``out``."""
    import optuna

    cmd = study.user_attrs.get("command", "python -m rwd_env.experiments.design_search")
    robots = study.user_attrs.get("robots")
    done = [t for t in study.get_trials(deepcopy=False)
            if t.state == optuna.trial.TrialState.COMPLETE]
    failed = [t for t in study.get_trials(deepcopy=False)
              if t.state == optuna.trial.TrialState.FAIL]
    front = [t for t in study.best_trials]
    paper = next((t for t in done if t.user_attrs.get("paper")), None)
    feasible = [t for t in done if _feasible(t)]
    ranked = sorted(feasible, key=lambda t: t.user_attrs["walk_cost"])
    best = [t for t in ranked if not t.user_attrs.get("paper")][:5]
    paper_rank = next((i + 1 for i, t in enumerate(ranked) if t.user_attrs.get("paper")), None)
    trials_json = [{"number": t.number, "params": t.params,
                    "values": list(t.values) if t.values else None, "state": t.state.name,
                    "figures": {k: v for k, v in t.user_attrs.items() if k != PATHS_ATTR},
                    "feasible": t.state.name == "COMPLETE" and _feasible(t)}
                   for t in study.get_trials(deepcopy=False)
                   if t.state in (optuna.trial.TrialState.COMPLETE,
                                  optuna.trial.TrialState.FAIL)]
    imp = importances(study, done)
    machine = f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()}"
    summary = {
        "command": cmd, "machine": machine, "robots": robots,
        "seeds": f"validation {seed0}..{seed0 + robots - 1} (randomised physics)",
        "objectives": [list(o) for o in OBJECTIVES],
        "constraints": {"peak_tension_N_max": TENSION_LIMIT_N, "falls": 0},
        "search_space": {**{k: list(v) for k, v in SEARCH_SPACE.items()},
                         **{k: list(v) for k, v in CATEGORICAL.items()}},
        "sampler": type(study.sampler).__name__,
        "n_complete": len(done), "n_failed": len(failed), "n_feasible": len(feasible),
        "paper_trial": paper.number if paper else None,
        "paper_on_front": bool(paper and paper.number in {t.number for t in front}),
        "pareto": [t.number for t in front],
        "best_by_walk_cost": [t.number for t in best],
        "paper_rank_by_walk_cost": paper_rank,
        "importances": imp,
        "trials": trials_json,
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "design_search.json").write_text(json.dumps(summary, indent=1) + "\n")
    _plot_front(done, front, paper, out / "pareto.png")
    if best:
        _best_paths(best, paper, out / "best_paths.png", seed0, path_robots(robots))
        if video:
            _video(design_from_params(best[0].params), out / "best_design.gif", seed0)
    (out / "design_search.md").write_text(_markdown(summary, done, front, paper, best,
                                                    failed))
    return summary


# issue 29's target for the open loop of a design against the paper's, on the test seeds
TARGET_DRAG = 0.6  # x the paper design's swing-drag, at most
TARGET_ROLL = 0.8  # x its roll RMS, at most
TARGET_SPEED = 1.0  # x its speed, at least


def choose(study) -> int | None:
    """The front's trial to test: among those at >= the paper's speed (validation robots),
    the one whose worse target ratio (drag / 0.6, roll / 0.8, each against the paper
    design's) is lowest; ties and a target met by several broken by the walk cost."""
    front = [t for t in study.best_trials if not t.user_attrs.get("paper")]
    paper = next((t for t in study.get_trials(deepcopy=False) if t.user_attrs.get("paper")
                  and t.state.name == "COMPLETE"), None)
    if paper is None or not front:
        return None
    p = paper.user_attrs

    def key(t):
        a = t.user_attrs
        worst = max(a["drag_fraction"] / p["drag_fraction"] / TARGET_DRAG,
                    a["roll_rms_rad"] / p["roll_rms_rad"] / TARGET_ROLL)
        return (max(worst, 1.0), a["walk_cost"])

    fast = [t for t in front if t.user_attrs["speed_cm_s"] >= TARGET_SPEED * p["speed_cm_s"]]
    return min(fast or front, key=key).number


def best_by_cost(study) -> int | None:
    """The completed trial within the constraints with the lowest walk cost (validation
    robots), the paper's design left out."""
    ok = [t for t in study.get_trials(deepcopy=False) if t.state.name == "COMPLETE"
          and _feasible(t) and not t.user_attrs.get("paper")]
    return min(ok, key=lambda t: t.user_attrs["walk_cost"]).number if ok else None


def test_design(study, number: int, robots: int, out: Path, seed0: int,
                how: str = "given") -> dict:
    """The open loop of trial ``number``'s design and of the paper's on ``robots`` test
    robots, paired on the seeds; writes ``test.{md,json}`` in ``out``."""
    from rwd_env.evaluation import paired

    t = study.trials[number]
    design = design_from_params(t.params)
    seeds = range(seed0, seed0 + robots)
    t0 = time.perf_counter()
    a, b = score(design, seeds, num_threads=None), score(RobotDesign(), seeds, num_threads=None)
    keys = ("free_speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction",
            "abs_lateral_m", "fell", "peak_tension_N", "walk_cost")
    rows = {k: paired(a["episodes"], b["episodes"], k) for k in keys}
    mean = {k: (float(np.mean([e[k] for e in a["episodes"]])),
                float(np.mean([e[k] for e in b["episodes"]]))) for k in keys}
    over = (sum(e["peak_tension_N"] > TENSION_LIMIT_N for e in a["episodes"]),
            sum(e["peak_tension_N"] > TENSION_LIMIT_N for e in b["episodes"]))
    r = {k: rows[k]["ratio_of_means"] for k in keys}
    met = (r["drag_fraction"] <= TARGET_DRAG and r["roll_rms_rad"] <= TARGET_ROLL
           and r["free_speed_cm_s"] >= TARGET_SPEED)
    cmd = (f"python -m rwd_env.experiments.design_search --test {number} --test-robots "
           f"{robots} --out {out}")
    if how != "given":
        cmd = cmd.replace(f"--test {number}", f"--test {how.split(':')[0]}")
    res = {"command": cmd, "trial": number, "design": design.to_dict(),
           "changes": design.changes(), "seeds": f"test {seed0}..{seed0 + robots - 1}",
           "machine": f"{platform.machine()}, {os.cpu_count()} cores",
           "paired": rows, "means": mean, "robots_over_120N": over, "target_met": met,
           "wall_s": time.perf_counter() - t0}
    out.mkdir(parents=True, exist_ok=True)
    (out / f"test_{number}.json").write_text(json.dumps(res, indent=1) + "\n")
    save_design(design, out / f"design_{number}.json")  # a design file, for training
    lines = [f"# The chosen design's open loop against the paper's, {robots} test robots", "",
             f"Regenerate: `{cmd}` ({res['machine']}; seeds {res['seeds']}, randomised "
             f"physics, the same seeds for both designs; the floor task's episode).", "",
             f"Trial {number} ({how}); its changes from the paper's robot:", "",
             f"`{json.dumps(_rounded(design.changes()))}`",
             "", "| figure | chosen design | paper design | paired difference (95 % CI) | "
             "ratio |", "|---|---:|---:|---:|---:|"]
    for k in keys:
        d = rows[k]
        lines.append(f"| {k} | {mean[k][0]:.4g} | {mean[k][1]:.4g} | {d['diff_mean']:+.4g} "
                     f"± {d['diff_ci95']:.2g} | {d['ratio_of_means']:.2f}x |")
    lines += ["", f"Robots over {TENSION_LIMIT_N:.0f} N: {over[0]} (chosen), {over[1]} (paper).",
              "", f"Target (issue 29): swing-drag <= {TARGET_DRAG}x and roll <= "
              f"{TARGET_ROLL}x the paper design's open loop at >= its speed: "
              f"{'**met**' if met else '**not met**'} (drag {r['drag_fraction']:.2f}x, roll "
              f"{r['roll_rms_rad']:.2f}x, speed {r['free_speed_cm_s']:.2f}x).", ""]
    (out / f"test_{number}.md").write_text("\n".join(lines))
    return res


COMPARED = ("free_speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction",
            "abs_lateral_m", "heading_error_rad", "fell", "peak_tension_N", "walk_cost")


def compare_policies(design_eval: Path, paper_eval: Path, out: Path) -> dict:
    """A design's policy against the paper design's, from two ``training/evaluate.py``
    outputs (``eval.json``) on the same randomised seeds: each controller's mean and the
    paired differences, open loops and policies; writes ``out/policy.{md,json}``."""
    from rwd_env.evaluation import paired

    a, b = (json.loads((Path(p) / "eval.json").read_text()) for p in (design_eval, paper_eval))
    if (a["split"], a["first_seed"], a["episodes"]) != (b["split"], b["first_seed"],
                                                        b["episodes"]):
        raise ValueError("the two evaluations must run the same seeds")

    def pick(d, ol):
        keys = [k for k in d["per_episode"] if k.endswith("/randomized")
                and k.startswith("open_loop") == ol]
        if len(keys) != 1:
            raise ValueError(f"expected one {'open loop' if ol else 'policy'} on randomised "
                             f"physics, got {keys}")
        return keys[0].split("/")[0], d["per_episode"][keys[0]]

    (pa, ea), (pb, eb) = pick(a, False), pick(b, False)
    _, oa = pick(a, True)
    _, ob = pick(b, True)
    rows = {m: {"design_policy": paired(ea, eb, m), "design_open_loop": paired(oa, ob, m)}
            for m in COMPARED}
    mean = {m: {name: float(np.mean([e[m] for e in eps])) for name, eps in
                ((pa, ea), (pb, eb), ("design open loop", oa), ("paper open loop", ob))}
            for m in COMPARED}
    over = {name: int(sum(e["peak_tension_N"] > TENSION_LIMIT_N for e in eps))
            for name, eps in ((pa, ea), (pb, eb), ("design open loop", oa),
                              ("paper open loop", ob))}
    cmd = (f"python -m rwd_env.experiments.design_search --compare {design_eval} "
           f"{paper_eval} --out {out}")
    res = {"command": cmd, "seeds": f"{a['split']} {a['first_seed']}.."
           f"{a['first_seed'] + a['episodes'] - 1}", "design_eval": a["command"],
           "paper_eval": b["command"], "means": mean, "paired": rows,
           "robots_over_120N": over}
    out.mkdir(parents=True, exist_ok=True)
    (out / "policy.json").write_text(json.dumps(res, indent=1) + "\n")
    lines = [f"# {pa} on its design against {pb} on the paper's, {a['episodes']} robots", "",
             f"Regenerate: `{cmd}` from `{a['command']}` and `{b['command']}` (seeds "
             f"{res['seeds']}, randomised physics, the same seeds for all four).", "",
             f"| figure | {pa} | {pb} | design open loop | paper open loop | {pa} − {pb} "
             f"(paired, 95 % CI) | ratio | open loops: design − paper | ratio |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for m in COMPARED:
        p, o = rows[m]["design_policy"], rows[m]["design_open_loop"]
        v = mean[m]
        lines.append(f"| {m} | {v[pa]:.4g} | {v[pb]:.4g} | {v['design open loop']:.4g} | "
                     f"{v['paper open loop']:.4g} | {p['diff_mean']:+.3g} ± "
                     f"{p['diff_ci95']:.2g} | {p['ratio_of_means']:.2f}x | "
                     f"{o['diff_mean']:+.3g} ± {o['diff_ci95']:.2g} | "
                     f"{o['ratio_of_means']:.2f}x |")
    lines += ["", "Robots over 120 N: " + ", ".join(f"{k} {v}" for k, v in over.items()) + ".",
              ""]
    (out / "policy.md").write_text("\n".join(lines))
    return res


def importances(study, done) -> dict:
    """Optuna's parameter importances of each objective, by PED-ANOVA (Optuna's own, no
    further dependency; fANOVA needs scikit-learn), over the completed trials."""
    import optuna

    out = {}
    if len(done) < 8:
        return out
    for i, (name, direction) in enumerate(OBJECTIVES):
        ev = optuna.importance.PedAnovaImportanceEvaluator(
            target_quantile=0.1, evaluate_on_local=True)
        sign = -1.0 if direction == "maximize" else 1.0  # PED-ANOVA's top: the lowest
        try:
            imp = optuna.importance.get_param_importances(
                study, evaluator=ev, target=lambda t, i=i, sign=sign: sign * t.values[i])
        except (ValueError, RuntimeError) as e:
            print(f"importances of {name} skipped: {e}")
            continue
        out[name] = {"evaluator": "PedAnovaImportanceEvaluator (top 10 %)",
                     "importances": {k: float(v) for k, v in imp.items()}}
    return out


def _plot_front(done, front, paper, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fnum = {t.number for t in front}
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    for ax, (yk, ylabel) in zip(axes, (("drag_fraction", "swing-drag fraction"),
                                       ("roll_rms_rad", "roll RMS (rad)")), strict=True):
        for t in done:
            a = t.user_attrs
            ok = _feasible(t)
            ax.scatter(a["speed_cm_s"], a[yk], s=40 if t.number in fnum else 12,
                       c="tab:red" if t.number in fnum else ("tab:blue" if ok else "0.7"),
                       marker="o" if ok else "x", zorder=3 if t.number in fnum else 2)
        if paper is not None:
            ax.scatter(paper.user_attrs["speed_cm_s"], paper.user_attrs[yk], s=160,
                       marker="*", c="gold", edgecolors="k", zorder=4, label="paper design")
        ax.set_xlabel("open-loop speed along start heading (cm/s)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    axes[0].scatter([], [], c="tab:red", label="Pareto front (3 objectives)")
    axes[0].scatter([], [], c="tab:blue", s=12, label="other feasible")
    axes[0].scatter([], [], c="0.7", marker="x", label="over 120 N or a fall")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"design search: {len(done)} completed trials, open loop on randomised "
                 f"robots")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def path_robots(robots: int | None) -> int:
    """How many robots the report's path figure shows for a study of ``robots`` a trial
    (None: a study that did not record it)."""
    return min(PATH_ROBOTS, robots or PATH_ROBOTS)


def walked_paths(trial, seed0: int, robots: int) -> list:
    """Torso paths (m, start-heading frame, thinned as ``thinned`` does) of ``robots``
    validation robots from ``seed0`` under ``trial``'s design: those the trial kept, when
    it walked as many; else walked again."""
    kept = trial.user_attrs.get(PATHS_ATTR)
    if kept is not None and len(kept) >= robots:
        return kept[:robots]
    return thinned(score(design_from_params(trial.params), range(seed0, seed0 + robots))
                   ["paths"])


def _best_paths(best, paper, path: Path, seed0: int, robots: int) -> None:
    """Torso paths (start-heading frame) of the best designs and the paper's on the first
    ``robots`` validation robots: the walks the trials kept."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 5))
    rows = ([("paper", paper, "k")] if paper is not None else []) + [
        (f"trial {t.number}", t, c)
        for t, c in zip(best, plt.cm.viridis(np.linspace(0, 0.9, len(best))), strict=True)]
    for label, t, c in rows:
        for i, walk in enumerate(walked_paths(t, seed0, robots)):
            xy = np.asarray(walk) * 100
            ax.plot(xy[:, 0], xy[:, 1], color=c, lw=1, label=label if i == 0 else None)
    ax.set_xlabel("progress along start heading (cm)")
    ax.set_ylabel("lateral (cm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"open-loop torso paths, validation robots {seed0}..{seed0 + robots - 1}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _video(design: RobotDesign, path: Path, seed: int) -> None:
    """A GIF of the design's open-loop walk (one randomised robot), or a printed reason."""
    try:
        import gymnasium as gym
        import imageio.v2 as imageio
        import mujoco

        import rwd_env  # noqa: F401
        from rwd_env.model import torso_camera

        env = gym.make(ENV_ID, domain_randomization=True, design=design).unwrapped
        env.reset(seed=seed)
        r = mujoco.Renderer(env.model, 240, 320)
        cam = torso_camera(env.model, 0.9, 120, -20)
        frames, k = [], 0
        while True:
            _, _, term, trunc, _ = env.step(np.zeros(env.act_dim, np.float32))
            k += 1
            if k % 10 == 0:
                r.update_scene(env.data, cam)
                frames.append(r.render())
            if term or trunc or k >= 1500:
                break
        r.close()
        imageio.mimsave(path, frames, duration=0.2, loop=0)
    except Exception as e:  # rendering needs EGL/OSMesa
        print(f"video skipped: {e}")


def _rounded(d: dict) -> dict:
    return {k: round(v, 4) if isinstance(v, float) else v for k, v in d.items()}


def _fmt(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _markdown(s: dict, done, front, paper, best, failed) -> str:
    pf = paper.user_attrs if paper else None
    lines = [
        "# Design search (issue 29)", "",
        f"Regenerate: `{s['command']}` (then `python -m rwd_env.experiments.design_search "
        f"--report --out <dir>` rewrites this report from the study).", "",
        f"Machine: {s['machine']}. Seeds: {s['seeds']}; every trial the open loop of its "
        f"design (re-planned; G, q0 re-optimised by Eq. 3 where `reoptimise_gait`), "
        f"{s['robots']} robots, the floor task's episode (30 s or the chain's end). "
        f"Sampler: {s['sampler']}. Objectives: speed (max), swing-drag (min), roll RMS "
        f"(min); constraints: peak tension <= {TENSION_LIMIT_N:.0f} N on every robot, no "
        f"fall.", "",
        f"Trials: {s['n_complete']} completed ({s['n_feasible']} within the constraints), "
        f"{s['n_failed']} refused as unbuildable (the reasons below). Pareto front: "
        f"{len(front)} trials. The paper's design (trial {s['paper_trial']}) is "
        f"{'on' if s['paper_on_front'] else 'not on'} the front.", "",
        "## Searched ranges", "",
        "| parameter | low | high | paper |", "|---|---:|---:|---:|",
    ]
    pp = paper_params()
    for k, (lo, hi) in SEARCH_SPACE.items():
        lines.append(f"| {k} | {lo} | {hi} | {pp[k]} |")
    lines += ["| reoptimise_gait | false | true | false |", ""]
    cols = ("speed_cm_s", "drag_fraction", "roll_rms_rad", "pitch_rms_rad", "fell",
            "peak_tension_N", "walk_cost", "period_s")

    def row(label, t):
        a = t.user_attrs
        rel = ""
        if pf:
            rel = (f" | {a['speed_cm_s'] / pf['speed_cm_s']:.2f}x | "
                   f"{a['drag_fraction'] / pf['drag_fraction']:.2f}x | "
                   f"{a['roll_rms_rad'] / pf['roll_rms_rad']:.2f}x")
        return f"| {label} | " + " | ".join(_fmt(a[c]) for c in cols) + rel + " |"

    head = ("| design | speed cm/s | drag | roll rad | pitch rad | falls | peak N | walk "
            "cost | period s | speed / paper | drag / paper | roll / paper |")
    sep = "|---|" + "---:|" * 11
    lines += ["## The paper's design and the five best by walk cost", "",
              "Walk cost: `rwd_env.mpc.FloorCost` (the floor bound's cost; speed against "
              "roll, pitch, drag, lateral and heading, each over the paper open loop's "
              "figure), the mean over the robots; among the trials within the "
              f"constraints; the paper's design ranks {s['paper_rank_by_walk_cost']} of "
              f"{s['n_feasible']}.", "", head, sep]
    if paper:
        lines.append(row(f"paper (trial {paper.number})", paper))
    for t in best:
        lines.append(row(f"trial {t.number}", t))
    lines += ["", "Their parameters (changes from the paper's):", ""]
    for t in best:
        ch = _rounded({k: v for k, v in design_from_params(t.params).changes().items()
                       if k in t.params})
        lines.append(f"- trial {t.number}: `{json.dumps(ch)}`")
    lines += ["", "## The Pareto front", "", head, sep]
    for t in sorted(front, key=lambda t: -t.user_attrs["speed_cm_s"]):
        lines.append(row(f"trial {t.number}", t))
    lines += ["", "Figures beside this file: `pareto.png` (the front against speed), "
              "`best_paths.png` (the five best designs' and the paper's open-loop paths, "
              f"{path_robots(s['robots'])} validation robots), "
              "`best_design.gif` (the best design's open loop).", "",
              "## Which parameters matter", ""]
    for obj, v in s["importances"].items():
        top = sorted(v["importances"].items(), key=lambda kv: -kv[1])
        lines.append(f"- {obj} ({v['evaluator']}): " + ", ".join(
            f"{k} {x:.2f}" for k, x in top[:6]))
    reasons: dict[str, int] = {}
    for t in failed:
        why = str(t.user_attrs.get("infeasible", "error")).split(":")[0]
        reasons[why] = reasons.get(why, 0) + 1
    lines += ["", "## Refused designs", "", "| reason (field) | trials |", "|---|---:|"]
    lines += [f"| {k} | {v} |" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])]
    lines += ["", "Caveats: the masses, foot, drum radius, tether joint range and the body's "
              "size are estimates of ours ([est] in `rwd_env/design.py`); contact and solver "
              "settings were validated for the paper's robot only; the open loop is scored "
              "on few robots per trial (validation seeds): the figures of a chosen design on "
              "100 test robots are in `test_<trial>.md` (`--test best`: the lowest walk "
              "cost; `--test closest`: the front's closest to issue 29's target).", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    from rwd_env.evaluation import VALIDATION_SEED

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=24, help="the study's total of finished "
                    "trials (default 24)")
    ap.add_argument("--robots", type=int, default=8, help="randomised robots per trial")
    ap.add_argument("--storage", default=None, help="Optuna storage URL (default: SQLite "
                    "file study.db in --out)")
    ap.add_argument("--study", default=STUDY, help="study name")
    ap.add_argument("--out", type=Path, default=Path("results/design"))
    ap.add_argument("--workers", type=int, default=1, help="local worker processes")
    ap.add_argument("--sampler", choices=("tpe", "nsga2"), default="tpe")
    ap.add_argument("--seed", type=int, default=0, help="sampler seed (worker k: seed + k)")
    ap.add_argument("--report", action="store_true", help="only write the report")
    ap.add_argument("--test", default=None, help="walk trial N's design ('closest': the "
                    "front's closest to issue 29's target; 'best': the lowest walk cost) "
                    "and the paper's on the test seeds; writes test_N.{md,json} and the "
                    "design as design_N.json")
    ap.add_argument("--test-robots", type=int, default=100)
    ap.add_argument("--compare", nargs=2, type=Path, default=None,
                    metavar=("DESIGN_EVAL", "PAPER_EVAL"),
                    help="two training/evaluate.py output folders on the same seeds (a "
                    "design's policy with --design, the paper's): writes policy.{md,json}")
    ap.add_argument("--no-video", action="store_true")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    from rwd_env.evaluation import TEST_SEED

    seed0 = VALIDATION_SEED
    cmd = "python -m rwd_env.experiments.design_search " + " ".join(
        argv if argv is not None else sys.argv[1:])
    if a.compare is not None:
        try:
            compare_policies(a.compare[0], a.compare[1], a.out)
        except (ValueError, OSError, KeyError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        print((a.out / "policy.md").read_text())
        return 0
    if a.test is not None:
        study = open_study(storage_of(a.storage, a.out), a.study, a.sampler, a.seed)
        how = {"closest": "closest: the front's trial closest to issue 29's target on the "
                          "validation robots (design_search.choose)",
               "best": "best: the lowest walk cost on the validation robots within the "
                       "constraints (design_search.best_by_cost)"}.get(a.test, "given")
        try:
            number = {"closest": choose, "best": best_by_cost}.get(
                a.test, lambda _: int(a.test))(study)
        except ValueError:
            print(f"error: --test takes a trial number, 'closest' or 'best', got {a.test!r}",
                  file=sys.stderr)
            return 2
        if number is None:
            print("error: no trial to choose from", file=sys.stderr)
            return 2
        test_design(study, number, a.test_robots, a.out, TEST_SEED, how)
        print((a.out / f"test_{number}.md").read_text())
        return 0
    try:
        if not a.report:
            wall = search(a.trials, a.robots, a.out, a.storage, a.study, a.workers,
                          a.sampler, a.seed, seed0, progress=not a.no_progress,
                          command=cmd)
            print(f"search: {wall:.0f} s wall, {a.workers} worker(s)")
        study = open_study(storage_of(a.storage, a.out), a.study, a.sampler, a.seed)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    s = report(study, a.out, seed0, video=not a.no_video)
    print(f"{s['n_complete']} completed, {s['n_failed']} refused; Pareto front "
          f"{s['pareto']}; best by walk cost {s['best_by_walk_cost']}; report in "
          f"{a.out / 'design_search.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
