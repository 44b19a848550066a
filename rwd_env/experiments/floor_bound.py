"""The floor bound: what any wire command can do, beside the open loop and the policies.

    MUJOCO_GL=egl python -m rwd_env.experiments.floor_bound --robots 20 --seed 900000 \
        --policy policies/floor --out results/bound
    python -m rwd_env.experiments.floor_bound authority --robots 10 --seed 500000 \
        --scales 5 10 15 --out results/bound
    python -m rwd_env.experiments.floor_bound refs

On ``--robots`` randomised robots (seeds ``--seed`` + i; the test split's by default: the
authority, which chooses the floor task's residual scale, runs on validation seeds), the
whole floor walk (until the chain is straight, a fall, or 30 s) of: the open loop; the
best periodic residual per robot (``rwd_env.mpc.periodic_search``); the MPC bound
(``rwd_env.mpc.PredictiveSampling`` on the true simulator); each ``--policy``. Every
controller runs on the same seeds (the same robots, the same start lay of the chain) and
is measured by the same ``EpisodeMetrics``; every figure is paired with the open loop.
Beside the figures: the bound's own cost (``rwd_env.mpc.walk_cost``) per controller and on
how many robots the bound beats each one on it, how often the wire envelope clamps a
command, and whether the walk is still the trot: each foot's contact per eighth of the
gait cycle against the plan's stance (``trot_match``, 1 = the planned pattern exactly).
``--convergence`` reruns the MPC with twice the samples and twice the horizon.

Writes ``<out>/floor_bound.{md,json}`` (the JSON: ``{"robots": [{"seed", "open_loop",
"periodic", "mpc", "<policy dir name>": {figures}}], ...}``), ``floor_bound_paths.png``,
``floor_bound_contacts.png`` and ``floor_bound.mp4`` (the open loop beside the bound on
the first robot). ``authority`` runs the bound at several residual scales, gait
modulation on and off, into ``authority.{md,json,png}``; ``refs`` measures the open loop's
figures that normalise the cost (``rwd_env.mpc.OPEN_LOOP_REFS``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from rwd_env import FLOOR_ENV_ID
from rwd_env.envs.config import FLOOR_RESIDUAL_SCALE
from rwd_env.envs.core import planned_swing
from rwd_env.evaluation import (
    TEST_SEED,
    VALIDATION_SEED,
    Controller,
    episode_steps,
    mean_ci,
    rollout,
)
from rwd_env.experiments.report import WalkCache, machine, policy_key, write_report
from rwd_env.gait import PAPER_FINAL_DESIGN, plan_gait
from rwd_env.mpc import SAFE_TENSION_N, walk_cost

# the figures each controller's JSON entry carries (the issue's names)
FIGURES = [  # key, label, unit, better
    ("speed_cm_s", "speed along start heading over the walk", "cm/s", "higher"),
    ("abs_lateral_m", "|lateral| where the walk ends", "m", "lower"),
    ("heading_error_rad", "|heading error| where the walk ends", "rad", "lower"),
    ("roll_rms_rad", "roll RMS", "rad", "lower"),
    ("pitch_rms_rad", "pitch RMS", "rad", "lower"),
    ("drag_fraction", "swing feet on the floor (fraction of swing)", "-", "lower"),
    ("fell", "falls", "fraction", "lower"),
    ("peak_tension_N", "peak wire tension", "N", "lower"),
    ("reached_chain", "walks that reached the chain's end", "fraction", "context"),
    ("clamp_fraction", "steps with a command clamped to the envelope", "fraction", "context"),
    ("trot_match", "contact pattern vs the plan's stance (1 = same)", "-", "higher"),
    ("cost", "the bound's cost (walk_cost)", "-", "lower"),
]
PHASE_BINS = 8
STEPS = episode_steps(FLOOR_ENV_ID)  # the floor episode: its registered time limit


class _Recorder(Controller):
    """A controller as it is, remembering the core it was bound to (for the video)."""

    def __init__(self, inner: Controller):
        self.inner, self.name, self.core = inner, inner.name, None

    def env_kwargs(self) -> dict:
        return self.inner.env_kwargs()

    def bind(self, core) -> None:
        self.core = core
        self.inner.bind(core)

    def act(self, obs, act_dim):
        return self.inner.act(obs, act_dim)


def walks(ctrl: Controller, seeds, steps: int = STEPS, on_step=None) -> dict:
    """Each robot's walk under ``ctrl``: its ``EpisodeMetrics`` figures with the clamp
    fraction, the contact pattern per gait phase and the walk cost; and the paths."""
    from rwd_env.envs.config import EnvConfig

    n = len(seeds)
    cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
    period = plan_gait(PAPER_FINAL_DESIGN).period
    clamp = np.zeros(n)
    contact = np.zeros((n, 4, PHASE_BINS))
    stance = np.zeros((n, 4, PHASE_BINS))
    count = np.zeros((n, PHASE_BINS))
    prev_done = np.zeros(n, dtype=bool)

    def record(t, info, done):
        live = ~prev_done
        b = (np.floor(info["gait_time"] / period * PHASE_BINS).astype(int)) % PHASE_BINS
        idx = np.flatnonzero(live)
        clamp[idx] += info["clamped"][idx].any(axis=1)
        stance_now = ~planned_swing(info["planned_feet"])
        np.add.at(contact, (idx, slice(None), b[idx]), info["foot_contacts"][idx])
        np.add.at(stance, (idx, slice(None), b[idx]), stance_now[idx])
        np.add.at(count, (idx, b[idx]), 1)
        prev_done[:] = done
        if on_step is not None:
            on_step(t, info, done)

    t0 = time.time()
    r = rollout(cfg, steps, seeds=list(seeds), controller=ctrl, paths=True, on_step=record)
    c = np.maximum(count, 1)[:, None, :]
    c_frac, s_frac = contact / c, stance / c
    out = []
    for i, e in enumerate(r["episodes"]):
        e = dict(e, speed_cm_s=e["free_speed_cm_s"], clamp_fraction=clamp[i] / max(e["steps"], 1),
                 trot_match=float(1.0 - np.abs(c_frac[i] - s_frac[i]).mean()),
                 contact_by_phase=c_frac[i].round(3).tolist(),
                 planned_stance_by_phase=s_frac[i].round(3).tolist())
        e["cost"] = walk_cost(e)
        out.append(e)
    return {"episodes": out, "paths": r["paths"], "seconds": time.time() - t0}


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def table(results: dict, names: list[str]) -> tuple[str, dict]:
    """The markdown table of every figure per controller (mean, paired with the open loop,
    ratio of means) and the summary dict."""
    base = results["open_loop"]["episodes"]
    summary = {}
    head = "| figure | " + " | ".join(names) + " |\n|---|" + "---:|" * len(names)
    rows = [head]
    for key, label, unit, better in FIGURES:
        cells = []
        for nm in names:
            eps = results[nm]["episodes"]
            x = np.array([e[key] for e in eps], dtype=float)
            b = np.array([e[key] for e in base], dtype=float)
            m, ci = mean_ci(x)
            d, dci = mean_ci(x - b)
            ratio = x.mean() / b.mean() if b.mean() else float("nan")
            summary.setdefault(nm, {})[key] = {"mean": m, "ci95": ci, "diff_vs_open_loop": d,
                                              "diff_ci95": dci, "ratio": ratio}
            cell = f"{_fmt(m)} ± {_fmt(ci)}"
            if nm != "open_loop":
                cell += f" ({d:+.3g} ± {_fmt(dci)}; {ratio:.2f}x)"
            cells.append(cell)
        rows.append(f"| {label} [{unit}] ({better}) | " + " | ".join(cells) + " |")
    return "\n".join(rows), summary


def bound_checks(results: dict, names: list[str], bound: str = "mpc",
                 runs: list[str] = ()) -> list[str]:
    """Lines: on how many robots the bound's cost is below each controller's (and where it
    is not, the cost term that makes the difference), the same for the best of the bound's
    own ``runs`` (its convergence runs) on each robot, and on how many robots it rolls
    less and drags no more than the open loop."""
    from rwd_env.mpc import FloorCost

    cost = FloorCost()
    mp = results[bound]["episodes"]
    n = len(mp)
    best = [min((results[r]["episodes"][i] for r in (bound, *runs)), key=lambda e: e["cost"])
            for i in range(n)]
    lines = []
    for nm in names:
        if nm == bound:
            continue
        other = results[nm]["episodes"]
        beats = sum(a["cost"] < b["cost"] for a, b in zip(mp, other, strict=True))
        worst = max(a["cost"] - b["cost"] for a, b in zip(mp, other, strict=True))
        line = (f"- the bound's cost is below `{nm}`'s on {beats} of {n} robots (largest "
                f"bound − {nm}: {worst:+.3f})")
        for a, b in zip(mp, other, strict=True):
            if a["cost"] >= b["cost"]:
                ta, tb = cost.terms(a), cost.terms(b)
                k = max(ta, key=lambda t: getattr(cost, t) * (ta[t] - tb[t]))
                line += (f"; on seed {a['seed']} through `{k}` ({getattr(cost, k) * ta[k]:.3f} "
                         f"against {getattr(cost, k) * tb[k]:.3f})")
        if runs:
            b2 = sum(a["cost"] < b["cost"] for a, b in zip(best, other, strict=True))
            line += f"; the best of the bound's runs on each robot: {b2} of {n}"
        lines.append(line)
    ol = results["open_loop"]["episodes"]
    less_roll = sum(a["roll_rms_rad"] < b["roll_rms_rad"] for a, b in zip(mp, ol, strict=True))
    no_more_drag = sum(a["drag_fraction"] <= b["drag_fraction"] for a, b in
                       zip(mp, ol, strict=True))
    lines.append(f"- the bound rolls less than the open loop on {less_roll} of {n} robots and "
                 f"drags no more on {no_more_drag} of {n}")
    return lines


def plot_paths(results: dict, names: list[str], out: Path, stem: str) -> None:
    """Top-down torso paths in the start-heading frame, one panel per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), sharex=True,
                             sharey=True, squeeze=False)
    for c, nm in enumerate(names):
        ax = axes[0, c]
        for p in results[nm]["paths"]:
            p = np.asarray(p)
            ax.plot(p[:, 0], p[:, 1], lw=0.6, alpha=0.6, color=f"C{c}")
            ax.plot(p[-1, 0], p[-1, 1], ".", ms=3, color="k")
        ax.axhline(0, color="grey", lw=0.8)
        ax.set_title(nm, fontsize=9)
        ax.set_xlabel("progress along start heading [m]")
        ax.set_ylabel("lateral [m]")
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / f"{stem}_paths.png", dpi=110)
    plt.close(fig)


def plot_contacts(results: dict, names: list[str], out: Path, stem: str) -> None:
    """Each foot's contact fraction per eighth of the gait cycle (mean over robots), per
    controller, with the plan's stance in the last panel."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rwd_env import names as model_names

    panels = [(nm, np.mean([e["contact_by_phase"] for e in results[nm]["episodes"]], axis=0))
              for nm in names]
    panels.append(("plan (stance)", np.mean([e["planned_stance_by_phase"] for e in
                                             results["open_loop"]["episodes"]], axis=0)))
    fig, axes = plt.subplots(1, len(panels), figsize=(2.3 * len(panels) + 1, 2.8),
                             squeeze=False)
    for c, (ax, (nm, m)) in enumerate(zip(axes[0], panels, strict=True)):
        im = ax.imshow(m, vmin=0, vmax=1, cmap="Greys", aspect="auto")
        ax.set_title(nm, fontsize=8)
        ax.set_yticks(range(4), model_names.LEGS if c == 0 else [""] * 4, fontsize=7)
        ax.set_xlabel("gait phase [1/8 cycle]", fontsize=7)
    fig.suptitle("fraction of steps each foot touches the floor, by eighth of the gait cycle "
                 "(black: always), mean over the robots", fontsize=8)
    fig.subplots_adjust(left=0.08, right=0.92, top=0.78, bottom=0.2, wspace=0.12)
    fig.colorbar(im, cax=fig.add_axes([0.94, 0.2, 0.01, 0.58]))
    fig.savefig(out / f"{stem}_contacts.png", dpi=110)
    plt.close(fig)


def video(ctrls: list[Controller], seed: int, out: Path, name: str,
          steps: int = STEPS) -> None:
    """Side-by-side MP4 (320 x 240 a view, every 5th step) of one robot under each
    controller, labelled; skipped with a message where rendering is not available."""
    try:
        import imageio.v2 as imageio
        import mujoco
        from PIL import Image, ImageDraw

        from rwd_env.model import torso_camera

        views = []
        for ctrl in ctrls:
            rec = _Recorder(ctrl)
            frames: list = []
            holder = {}

            def grab(t, info, done, rec=rec, frames=frames, holder=holder):
                if t % 5 and not done[0]:  # every 5th step and the last
                    return
                core = rec.core
                if "r" not in holder:
                    holder["r"] = mujoco.Renderer(core.models[0], 240, 320)
                    holder["cam"] = torso_camera(core.models[0], 1.1, 120, -20)
                holder["d"] = core.sim.data(0, holder.get("d"))
                holder["r"].update_scene(holder["d"], holder["cam"])
                img = Image.fromarray(holder["r"].render())
                d = ImageDraw.Draw(img)
                d.rectangle((0, 0, 320, 26), fill=(0, 0, 0))
                d.text((4, 2), f"{rec.name}  seed {seed}  t {(t + 1) * 0.02:4.1f} s",
                       fill="white")
                d.text((4, 13), f"progress {info['progress'][0] * 100:+.1f} cm  roll "
                       f"{info['roll'][0]:+.2f}  pitch {info['pitch'][0]:+.2f}", fill="white")
                frames.append(np.asarray(img))

            walks(rec, [seed], steps, on_step=grab)
            if "r" in holder:
                holder["r"].close()
            views.append(frames)
        n = max(len(v) for v in views)
        frames = [np.concatenate([v[min(i, len(v) - 1)] for v in views], axis=1)
                  for i in range(n)]
        imageio.mimsave(out / name, frames, fps=10)
    except Exception as e:  # rendering needs EGL/OSMesa, MP4 needs imageio-ffmpeg
        print(f"video skipped: {e}")


def _machine() -> str:
    return machine()


def _mpc(args, samples=None, horizon=None, scale=None, modulation=None):
    from rwd_env.mpc import PredictiveSampling

    return PredictiveSampling(
        residual_scale=(args.residual_scale_mm if scale is None else scale) / 1000,
        gait_modulation=(not args.no_modulation) if modulation is None else modulation,
        samples=samples or args.samples, horizon=horizon or args.horizon,
        replan_every=args.replan_every, noise=args.noise, seed=args.plan_seed)


def run_bound(args) -> int:
    from rwd_env.envs.config import EnvConfig
    from rwd_env.mpc import PeriodicResidual, periodic_search

    seeds = list(range(args.seed, args.seed + args.robots))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    scale = args.residual_scale_mm / 1000
    mod = not args.no_modulation
    cache = WalkCache(out / "floor_bound_cache.json", args.fresh)
    where = f"seeds {seeds[0]}+{len(seeds)} steps {args.steps}"
    mpc_key = (f"{where} scale {scale} mod {mod} K {{}} H {{}} every {args.replan_every} "
               f"noise {args.noise} seed {args.plan_seed}")
    results = {"open_loop": cache.get(f"open_loop {where}",
                                      lambda: walks(Controller(None), seeds, args.steps))}
    print(f"open loop: {results['open_loop']['seconds']:.0f} s")

    def periodic():
        t_search = time.time()
        ps = periodic_search(EnvConfig(task="floor", domain_randomization=True), seeds,
                             args.steps, residual_scale=scale, gait_modulation=mod,
                             samples=args.periodic_samples, rounds=args.periodic_rounds,
                             seed=args.plan_seed, log=print)
        w = walks(PeriodicResidual(ps["coeffs"], scale, mod), seeds, args.steps)
        return {**w, "coeffs": ps["coeffs"].tolist(), "history": ps["history"],
                "robot_steps": ps["robot_steps"],
                "search_seconds": time.time() - t_search - w["seconds"]}

    results["periodic"] = cache.get(f"periodic {where} scale {scale} mod {mod} K "
                                    f"{args.periodic_samples} rounds {args.periodic_rounds} "
                                    f"seed {args.plan_seed}", periodic)
    coeffs = np.asarray(results["periodic"]["coeffs"])
    print(f"periodic: {results['periodic']['robot_steps']} robot-steps searched")

    def mpc_walks(**kw):
        m = _mpc(args, **kw)
        return {**walks(m, seeds, args.steps), "planner_steps": m.planner_steps}

    results["mpc"] = cache.get(mpc_key.format(args.samples, args.horizon), mpc_walks)
    print(f"mpc: {results['mpc']['seconds']:.0f} s, {results['mpc']['planner_steps']} "
          f"planner robot-steps")
    names = ["open_loop", "periodic", "mpc"]
    for p in args.policy:
        results[p.name] = cache.get(f"policy {policy_key(p)} {where}",
                                    lambda p=p: walks(Controller(p), seeds, args.steps))
        names.append(p.name)
    conv = {}
    if args.convergence:
        for label, kw in (("mpc_2x_samples", {"samples": 2 * args.samples}),
                          ("mpc_2x_horizon", {"horizon": 2 * args.horizon})):
            results[label] = cache.get(
                mpc_key.format(kw.get("samples", args.samples), kw.get("horizon", args.horizon)),
                lambda kw=kw: mpc_walks(**kw))
            print(f"{label}: {results[label]['seconds']:.0f} s")
            conv[label] = {}
            for key, *_ in FIGURES[:8]:
                a = np.mean([e[key] for e in results["mpc"]["episodes"]])
                b = np.mean([e[key] for e in results[label]["episodes"]])
                conv[label][key] = {"mpc": a, label: b,
                                    "relative_change": (b - a) / abs(a) if a else float("nan")}
    shown = names + list(conv)
    tab, summary = table(results, shown)
    checks = bound_checks(results, names, runs=list(conv))  # the convergence runs are
    # the bound's own: each is a bound too, so the best of them per robot is one
    conv_lines = []
    for label, d in conv.items():
        worst = max((abs(v["relative_change"]) for v in d.values()
                     if np.isfinite(v["relative_change"])), default=float("nan"))
        conv_lines.append(f"- `{label}`: the largest change of a figure's mean is "
                          f"{100 * worst:.1f} % ("
                          + ", ".join(f"{k} {100 * v['relative_change']:+.1f} %"
                                      for k, v in d.items()) + ")")
    wall = time.time() - t0
    cmd = (f"MUJOCO_GL=egl python -m rwd_env.experiments.floor_bound --robots {args.robots} "
           f"--seed {args.seed} --residual-scale-mm {args.residual_scale_mm:g} --samples "
           f"{args.samples} --horizon {args.horizon} --replan-every {args.replan_every} "
           f"--noise {args.noise:g} --periodic-rounds {args.periodic_rounds} "
           f"--periodic-samples {args.periodic_samples}"
           + (f" --steps {args.steps}" if args.steps != STEPS else "")
           + (" --no-modulation" if args.no_modulation else "")
           + "".join(f" --policy {p}" for p in args.policy)
           + (" --convergence" if args.convergence else "") + f" --out {out}")
    md = "\n".join([
        "# The floor bound beside the open loop, the periodic optimum and the policies", "",
        f"Regenerate: `{cmd}`", "",
        f"Machine: {_machine()}; this run {wall / 60:.1f} min, the walks it read from its "
        f"cache took (when walked, with other jobs sharing the cores) "
        + ", ".join(f"{nm} {results[nm]['seconds'] / 60:.1f} min" for nm in shown)
        + (f" (the periodic search before its walk: "
           f"{results['periodic']['search_seconds'] / 60:.1f} min)"
           if "search_seconds" in results["periodic"] else " (the periodic search's own time "
           "was not recorded)")
        + f". Robots: seeds {seeds[0]}..{seeds[-1]} "
        f"(randomised physics and chain start), the same for every controller; each walk "
        f"until the chain is straight, a fall or 30 s. Mean ± 95 % CI over {len(seeds)} "
        f"robots; in brackets the paired difference with the open loop and the ratio of "
        f"means. Bound: predictive sampling on the true simulator, residual scale "
        f"{args.residual_scale_mm:g} mm, gait modulation {'on' if mod else 'off'}, "
        f"{args.samples} samples, horizon {args.horizon} steps ({args.horizon * 0.02:g} s), "
        f"re-planned every {args.replan_every} steps, noise {args.noise}; periodic: "
        f"2 harmonics, cross-entropy, {args.periodic_rounds} rounds of "
        f"{args.periodic_samples} per robot. Cost: `rwd_env.mpc.FloorCost()` (each term over "
        f"the open loop's validation figure; safe tension 120 N a hard limit).", "",
        tab, "", "## Is it a bound", "", *checks, "",
        *(["## Convergence (twice the samples, twice the horizon)", "", *conv_lines, ""]
          if conv else []),
        "Paths: `floor_bound_paths.png`; contact per gait phase: `floor_bound_contacts.png`; "
        "video (open loop, periodic, bound on the first robot): `floor_bound.mp4`."])
    info = {"robots": [{"seed": s, **{nm: {k: results[nm]["episodes"][i][k] for k in
                                          [f[0] for f in FIGURES] + ["steps",
                                                                     "contact_by_phase"]}
                                      for nm in shown}} for i, s in enumerate(seeds)],
            "summary": summary, "convergence": conv, "bound_checks": checks,
            "periodic_coeffs": coeffs.tolist(), "periodic_history": results["periodic"]["history"],
            "seconds": {nm: results[nm]["seconds"] for nm in shown},
            "config": {k: v for k, v in vars(args).items() if k != "func"} | {
                "policy": [str(p) for p in args.policy], "out": str(out)},
            "machine": _machine(), "minutes": wall / 60, "command": cmd}
    write_report(out, "floor_bound", md, info)
    plot_paths(results, shown, out, "floor_bound")
    plot_contacts(results, shown, out, "floor_bound")
    if not args.no_video:
        video([Controller(None), PeriodicResidual(coeffs[:1], scale, mod), _mpc(args)],
              seeds[0], out, "floor_bound.mp4", args.steps)
    return 0


def run_authority(args) -> int:
    """The bound at each residual scale, gait modulation on and off."""
    seeds = list(range(args.seed, args.seed + args.robots))
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    base = walks(Controller(None), seeds, args.steps)["episodes"]
    rows, info = [], {"robots": seeds, "open_loop": base, "runs": []}
    head = ("| scale [mm] | modulation | speed | roll | pitch | drag | falls | peak T [N] | "
            "robots over 120 N | clamped steps | trot match | cost |\n"
            "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")

    def ratio(eps, k):
        return np.mean([e[k] for e in eps]) / np.mean([e[k] for e in base])

    for mod in (True, False):
        for s in args.scales:
            eps = walks(_mpc(args, scale=s, modulation=mod), seeds, args.steps)["episodes"]
            r = {"scale_mm": s, "gait_modulation": mod, "episodes": eps,
                 **{f"{k}_ratio": ratio(eps, k) for k in ("speed_cm_s", "roll_rms_rad",
                                                         "pitch_rms_rad", "drag_fraction")}}
            info["runs"].append(r)
            peak = [e["peak_tension_N"] for e in eps]
            rows.append(f"| {s:g} | {'on' if mod else 'off'} | {r['speed_cm_s_ratio']:.2f}x | "
                        f"{r['roll_rms_rad_ratio']:.2f}x | {r['pitch_rms_rad_ratio']:.2f}x | "
                        f"{r['drag_fraction_ratio']:.2f}x | "
                        f"{int(sum(e['fell'] for e in eps))} | {max(peak):.0f} | "
                        f"{sum(p > SAFE_TENSION_N for p in peak)} | "
                        f"{np.mean([e['clamp_fraction'] for e in eps]):.3f} | "
                        f"{np.mean([e['trot_match'] for e in eps]):.3f} | "
                        f"{np.mean([e['cost'] for e in eps]):.2f} |")
            print(rows[-1])
    wall = time.time() - t0
    cmd = (f"python -m rwd_env.experiments.floor_bound authority --robots {args.robots} "
           f"--seed {args.seed} --scales {' '.join(f'{s:g}' for s in args.scales)} "
           f"--out {out}")
    md = "\n".join([
        "# The bound's balance against the residual's authority", "",
        f"Regenerate: `{cmd}`", "",
        f"Machine: {_machine()}; {wall / 60:.1f} min. Robots: seeds {seeds[0]}..{seeds[-1]} "
        f"(randomised). The bound (predictive sampling, {args.samples} samples, horizon "
        f"{args.horizon}, re-planned every {args.replan_every}) at each residual scale; "
        f"ratios of the means to the open loop on the same robots (open-loop cost "
        f"{np.mean([e['cost'] for e in base]):.2f}); peak T the highest over the robots; "
        f"clamped steps: the fraction of steps where the wire envelope (planned range ± "
        f"15 mm) cut a command.", "", head, *rows])
    info.update(machine=_machine(), minutes=wall / 60, command=cmd)
    write_report(out, "authority", md, info)
    _plot_authority(info, out)
    return 0


def _plot_authority(info: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for mod, ls in ((True, "-"), (False, "--")):
        runs = [r for r in info["runs"] if r["gait_modulation"] == mod]
        s = [r["scale_mm"] for r in runs]
        for k, c in (("roll_rms_rad", "C0"), ("pitch_rms_rad", "C1"), ("drag_fraction", "C2")):
            axes[0].plot(s, [r[f"{k}_ratio"] for r in runs], ls, color=c, marker="o",
                         label=f"{k.split('_')[0]}, modulation {'on' if mod else 'off'}")
        axes[1].plot(s, [max(e["peak_tension_N"] for e in r["episodes"]) for r in runs], ls,
                     color="C3", marker="o", label=f"modulation {'on' if mod else 'off'}")
    axes[0].axhline(1, color="grey", lw=0.8)
    axes[0].set_xlabel("residual scale [mm]")
    axes[0].set_ylabel("bound / open loop (mean over the robots)")
    axes[0].set_ylim(0, 1.1)
    axes[0].legend(fontsize=6)
    axes[1].axhline(SAFE_TENSION_N, color="k", lw=0.8, ls=":",
                    label=f"safe limit ({SAFE_TENSION_N:g} N)")
    axes[1].set_ylim(0, 140)
    axes[1].set_xlabel("residual scale [mm]")
    axes[1].set_ylabel("peak tension over the robots [N]")
    axes[1].legend(fontsize=6)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "authority.png", dpi=110)
    plt.close(fig)


def run_refs(args) -> int:
    """The open loop's figures on the validation robots (``OPEN_LOOP_REFS``)."""
    from rwd_env.envs.config import EnvConfig

    seeds = list(range(VALIDATION_SEED, VALIDATION_SEED + args.robots))
    eps = rollout(EnvConfig(task="floor", domain_randomization=True), STEPS,
                  seeds=seeds)["episodes"]
    refs = {k: float(np.mean([e[s] for e in eps])) for k, s in
            (("speed_cm_s", "free_speed_cm_s"), ("roll_rms_rad", "roll_rms_rad"),
             ("pitch_rms_rad", "pitch_rms_rad"), ("drag_fraction", "drag_fraction"),
             ("abs_lateral_m", "abs_lateral_m"), ("heading_error_rad", "heading_error_rad"))}
    print(json.dumps(refs, indent=2))
    return 0


def _common(ap: argparse.ArgumentParser, robots: int) -> None:
    ap.add_argument("--robots", type=int, default=robots, help="robots (seeds) to walk")
    ap.add_argument("--seed", type=int, default=TEST_SEED,
                    help="first seed (default: the test split's)")
    ap.add_argument("--out", type=Path, default=Path("results/bound"))
    ap.add_argument("--samples", type=int, default=16, help="MPC candidates a re-plan")
    ap.add_argument("--horizon", type=int, default=50, help="MPC horizon, control steps")
    ap.add_argument("--replan-every", type=int, default=5, help="control steps a plan runs")
    ap.add_argument("--noise", type=float, default=0.3, help="MPC sampling std, action units")
    ap.add_argument("--plan-seed", type=int, default=0, help="the planners' sampling seed")
    ap.add_argument("--steps", type=int, default=STEPS,
                    help="control steps a walk may last (default: the episode's 30 s)")
    ap.add_argument("--residual-scale-mm", type=float, default=FLOOR_RESIDUAL_SCALE * 1000,
                    help="the bound's residual scale, mm of wire per unit action (default: "
                         "the floor task's)")
    ap.add_argument("--no-modulation", action="store_true",
                    help="the bound without the gait modulation (4 action entries, not 6)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.floor_bound",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    _common(ap, 20)
    ap.add_argument("--policy", type=Path, nargs="+", action="extend", default=[],
                    help="policy directories to walk beside the bound")
    ap.add_argument("--periodic-rounds", type=int, default=8)
    ap.add_argument("--periodic-samples", type=int, default=16)
    ap.add_argument("--convergence", action="store_true",
                    help="also run the MPC with twice the samples and twice the horizon")
    ap.add_argument("--no-video", action="store_true")
    ap.add_argument("--fresh", action="store_true",
                    help="walk everything again (ignore <out>/floor_bound_cache.json)")
    sub = ap.add_subparsers(dest="cmd")
    au = sub.add_parser("authority", help="the bound at several residual scales")
    _common(au, 10)
    au.add_argument("--scales", type=float, nargs="+", default=[5.0, 10.0, 15.0],
                    help="residual scales, mm")
    rf = sub.add_parser("refs", help="the open loop's figures that normalise the cost")
    rf.add_argument("--robots", type=int, default=100)
    args = ap.parse_args(argv)
    if args.cmd == "authority":
        return run_authority(args)
    if args.cmd == "refs":
        return run_refs(args)
    if args.robots < 1:
        ap.error(f"--robots must be >= 1, got {args.robots}")
    return run_bound(args)


if __name__ == "__main__":
    raise SystemExit(main())
