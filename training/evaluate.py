"""Policies against the open-loop gait, paired on the same seeds, nominal and randomised.

    python training/evaluate.py --env RemoteWireDrive-v0 --policy policies/floor \
        --split test --episodes 100 --out results/eval_floor

Seeds come from two disjoint ranges: ``validation`` (``VALIDATION_SEED`` + i) for every
choice (checkpoint, config, reward weight, which run to commit) and ``test``
(``TEST_SEED`` + i) only for the reported table. Training never sees either (train.py
seeds its envs from the config's seed, its evaluations from seed + 10000). Episode i of
every controller runs with seed start + i, so open loop and policy meet the same
randomised physics, tether start and observation noise; the table gives each mean with
its 95 % interval and, per policy, the paired difference policy - open loop with its 95 %
interval. All episodes of one controller run side by side in the native vector env.

Metrics (floor), in the start-heading frame, over the walk: an episode ends where the
chain is straight (slack under ``EnvConfig.tether_taut_slack``, 3 cm: the room, ``python -m
rwd_env.experiments.floor_room room``), at a fall or at 30 s. The speed along the start
heading over the walk, the progress (capped by the room), the fraction of walks that
reached the chain's end; signed and absolute lateral offset where the walk ends, absolute
heading error there, roll and pitch RMS, swing-drag fraction (planned-swing feet on the
floor over planned-swing foot-steps), falls (terminated: flipped, torso down, a wire at its
limit), peak wire tension, and the walk's cost on the floor bound's own terms
(``rwd_env.mpc.walk_cost``). With randomised physics the floor table ends with issue 18's
and issue 27's targets (the latter beside the bound's ratios, from
``results/bound/floor_bound.json``), each met or not by the paired figures. Midair: foot
RMS per leg and over all legs (after the first fifth of the episode), peak tension.

Writes ``<out>/eval.md``, ``<out>/eval.json`` (every episode), ``<out>/eval.png`` (means
with intervals), ``<out>/paths.png`` (floor: torso paths of every test episode in the
start-heading frame, open loop beside each policy) and with ``--video`` a labelled
side-by-side MP4 (640 x 480 per view) of the first seed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

# offscreen rendering for --video on the CPU; MuJoCo reads it when first imported (the
# rwd_env import below), so it is set first; a value of the user's is kept
os.environ.setdefault("MUJOCO_GL", "egl")
REPO = Path(__file__).resolve().parents[1]

# the episode runner, controllers, metrics and seed ranges live in the library
from rwd_env.evaluation import (  # noqa: E402, F401  (re-exported for scripts and tests)
    FLOOR_METRICS,
    MAX_BATCH,
    MIDAIR_METRICS,
    SPLITS,
    TEST_SEED,
    TETHER_END_SLACK,
    VALIDATION_SEED,
    ClockGoverned,
    Controller,
    StopHeld,
    WireSpeedLimited,
    mean_ci,
    paired,
    run_episodes,
)
from rwd_env.experiments.report import machine, tick_label  # noqa: E402  (eval.png's bar labels)

# floor: the floor bound's cost of each walk (rwd_env.mpc.walk_cost), the one number the
# bound, the reward search and the choice of a floor policy minimise
COST_METRIC = [("walk_cost", "walk cost (the bound's)", "-", "lower")]


def with_walk_cost(episode: dict) -> dict:
    """A floor episode's figures with its ``walk_cost``."""
    from rwd_env.mpc import walk_cost

    return dict(episode, walk_cost=walk_cost(episode))


def evaluate(env_id: str, policies: list[Path], episodes: int, out: Path, split: str,
             conditions: list[str], video: bool, physics: Path | None = None,
             identified_robot: bool = False, design: Path | None = None,
             clock_floor: float | None = None, stop_hold: bool = False,
             wire_speed_limit: float | None = None) -> dict:
    """Every controller on the same seeds; ``physics``: a PhysicsParams JSON for every
    controller instead of the default (the base of the randomised draws too);
    ``identified_robot``: every controller believes each episode's robot as identified
    (``EnvConfig.identified_robot``: the same drawn belief per seed for all), the open loop
    being the plan corrected for that belief; ``design``: a ``RobotDesign`` JSON every
    controller runs on (the open loop its plan; a policy trained on it brings it too);
    ``clock_floor``: each policy trained with commands runs under ``ClockGoverned``;
    ``stop_hold``: each such policy runs as ``StopHeld`` (under the floor too, with both);
    ``wire_speed_limit``: each such policy runs as ``WireSpeedLimited`` (m/s)."""
    from rwd_env.design import load_design
    from rwd_env.params import load_physics

    extra = {"physics": load_physics(physics)} if physics else {}
    if design:
        extra["design"] = load_design(design)
    if identified_robot:
        extra["identified_robot"] = True
    ctrls = [Controller(None)] + [Controller(p) for p in policies]
    if stop_hold:
        ctrls = [StopHeld(c) if c.cfg is not None and c.cfg.commands else c for c in ctrls]
    if clock_floor is not None:
        ctrls = [ClockGoverned(c, clock_floor) if c.cfg is not None and c.cfg.commands else c
                 for c in ctrls]
    if wire_speed_limit is not None:
        ctrls = [WireSpeedLimited(c, wire_speed_limit) if c.cfg is not None and c.cfg.commands
                 else c for c in ctrls]
    names = [c.name for c in ctrls]
    if len(set(names)) != len(names):  # results are keyed by name: two would overwrite
        raise ValueError(f"policies must have distinct directory names, got {names}")
    floor = "Midair" not in env_id
    metrics = FLOOR_METRICS + COST_METRIC if floor else MIDAIR_METRICS
    start = SPLITS[split]
    results, paths = {}, {}
    t0 = time.time()
    for cond in conditions:
        for c in ctrls:
            eps, pth = [], []
            for b in range(0, episodes, MAX_BATCH):
                seeds = start + np.arange(b, min(episodes, b + MAX_BATCH))
                r = run_episodes(env_id, c, seeds, cond == "randomized", **extra)
                eps += [with_walk_cost(e) for e in r["episodes"]] if floor else r["episodes"]
                pth += r["paths"] or []
            results[f"{c.name}/{cond}"] = eps
            paths[f"{c.name}/{cond}"] = pth
            print(f"{c.name:>14s} {cond:>10s}: " + ", ".join(
                f"{k}={mean_ci([e[k] for e in eps])[0]:.3g}" for k, *_ in metrics[:3]),
                flush=True)
    wall = time.time() - t0
    summary = {key: {m: dict(zip(("mean", "ci95"), mean_ci([e[m] for e in eps]), strict=True))
                     for m, *_ in metrics} for key, eps in results.items()}
    pairs = {f"{c.name}/{cond}": {m: paired(results[f"{c.name}/{cond}"],
                                             results[f"open_loop/{cond}"], m)
                                  for m, *_ in metrics}
             for cond in conditions for c in ctrls[1:]}
    cmd = (f"python training/evaluate.py --env {env_id} "
           + " ".join(f"--policy {p}" for p in policies)
           + f" --split {split} --episodes {episodes} --conditions {' '.join(conditions)}"
           + f" --out {out}" + (" --video" if video else "")
           + (f" --physics {physics}" if physics else "")
           + (" --identified-robot" if identified_robot else "")
           + (f" --design {design}" if design else "")
           + (f" --clock-floor {clock_floor:g}" if clock_floor is not None else "")
           + (" --stop-hold" if stop_hold else "")
           + (f" --wire-speed-limit {wire_speed_limit:g}" if wire_speed_limit is not None
              else ""))
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}. Split `{split}`: "
             f"seeds {start}..{start + episodes - 1}, the same for every controller; "
             f"mean ± 95 % CI over {episodes} episodes; {wall:.0f} s.", ""]
    for cond in conditions:
        keys = [f"{c.name}/{cond}" for c in ctrls]
        lines += [f"### {cond} physics", "",
                  "| metric | " + " | ".join(c.name for c in ctrls)
                  + "".join(f" | {c.name} − open loop (paired) | ratio" for c in ctrls[1:])
                  + " |",
                  "|---|" + "---:|" * (len(ctrls) + 2 * (len(ctrls) - 1))]
        for m, label, unit, better in metrics:
            cells = [f"{summary[k][m]['mean']:.3g} ± {summary[k][m]['ci95']:.2g}" for k in keys]
            for c in ctrls[1:]:
                p = pairs[f"{c.name}/{cond}"][m]
                cells += [f"{p['diff_mean']:+.3g} ± {p['diff_ci95']:.2g}",
                          f"{p['ratio_of_means']:.2f}"]
            lines.append(f"| {label} [{unit}] ({better}) | " + " | ".join(cells) + " |")
        lines.append("")
        if floor and cond == "randomized":
            bound = bound_ratios()
            for c in ctrls[1:]:
                lines += floor_targets(c.name, summary[f"open_loop/{cond}"],
                                       summary[f"{c.name}/{cond}"], pairs[f"{c.name}/{cond}"])
                lines += balance_targets(c.name, summary[f"open_loop/{cond}"],
                                         summary[f"{c.name}/{cond}"], pairs[f"{c.name}/{cond}"],
                                         results[f"{c.name}/{cond}"], bound)
    table = "\n".join(lines)
    out.mkdir(parents=True, exist_ok=True)
    (out / "eval.md").write_text(table + "\n")
    (out / "eval.json").write_text(json.dumps({
        "env_id": env_id, "episodes": episodes, "split": split, "first_seed": start,
        "command": cmd, "machine": platform.platform(), "wall_time_s": wall,
        "summary": summary, "paired": pairs, "per_episode": results}, indent=2))
    _plot(summary, metrics, out)
    if any(paths.values()):
        _plot_paths(paths, conditions, ctrls, out)
    if video and policies:
        _video(env_id, ctrls[0], ctrls[1], start, out, extra)
    print(table)
    return {"summary": summary, "paired": pairs}


def floor_targets(name: str, base: dict, pol: dict, pair: dict) -> list[str]:
    """Issue 18's floor targets for policy ``name`` from the summary of the open loop and
    the policy and their paired differences: a markdown list, each met or not."""
    def mean(s, k):
        return s[k]["mean"]

    speed = pair["free_speed_cm_s"]
    checks = [
        ("speed >= 3x the open loop's, paired interval above 0",
         speed["ratio_of_means"] >= 3 and speed["diff_mean"] - speed["diff_ci95"] > 0,
         f"{speed['ratio_of_means']:.2f}x, {speed['diff_mean']:+.2f} ± "
         f"{speed['diff_ci95']:.2f} cm/s"),
        ("|lateral| where the walk ends <= open loop's + 0.02 m",
         mean(pol, "abs_lateral_m") <= mean(base, "abs_lateral_m") + 0.02,
         f"{mean(pol, 'abs_lateral_m'):.3f} vs {mean(base, 'abs_lateral_m'):.3f} m"),
        ("|heading error| there <= open loop's + 0.05 rad",
         mean(pol, "heading_error_rad") <= mean(base, "heading_error_rad") + 0.05,
         f"{mean(pol, 'heading_error_rad'):.3f} vs {mean(base, 'heading_error_rad'):.3f} rad"),
        ("roll RMS <= 0.8x", pair["roll_rms_rad"]["ratio_of_means"] <= 0.8,
         f"{pair['roll_rms_rad']['ratio_of_means']:.2f}x"),
        ("pitch RMS <= 0.8x", pair["pitch_rms_rad"]["ratio_of_means"] <= 0.8,
         f"{pair['pitch_rms_rad']['ratio_of_means']:.2f}x"),
        ("swing-drag <= 0.5x", pair["drag_fraction"]["ratio_of_means"] <= 0.5,
         f"{pair['drag_fraction']['ratio_of_means']:.2f}x"),
        ("falls <= open loop's", mean(pol, "fell") <= mean(base, "fell"),
         f"{mean(pol, 'fell'):.2f} vs {mean(base, 'fell'):.2f}"),
    ]
    out = [f"Targets (issue 18), `{name}` against the open loop, randomised physics:", ""]
    out += [f"- {'met' if ok else '**not met**'}: {what} ({fig})" for what, ok, fig in checks]
    return out + [""]


BOUND_JSON = REPO / "results/bound/floor_bound.json"
# issue 27's targets, ratios to the open loop: speed at least, the balance figures at most
BALANCE_TARGETS = {"roll_rms_rad": 0.6, "pitch_rms_rad": 0.8, "drag_fraction": 0.5}
BOUND_SLACK = 1.25  # where the bound misses a target, the policy's is 1.25x the bound's


def bound_ratios(path: Path = BOUND_JSON) -> dict | None:
    """The floor bound's (MPC's) ratios to the open loop on its test robots, by metric,
    from the committed run (``rwd_env.experiments.floor_bound``); None without it."""
    if not path.is_file():
        return None
    summary = json.loads(path.read_text())["summary"]["mpc"]
    return {m: summary[m]["ratio"] for m in BALANCE_TARGETS}


def balance_targets(name: str, base: dict, pol: dict, pair: dict, episodes: list[dict],
                    bound: dict | None) -> list[str]:
    """Issue 27's floor targets for policy ``name``: speed >= 3x, falls <= the open loop's,
    roll <= 0.6x, pitch <= 0.8x and swing-drag <= 0.5x the open loop's, each target that
    the floor bound misses replaced by 1.25x the bound's ratio (the bound's beside it),
    and every episode's peak tension under the safe limit. A markdown list."""
    from rwd_env.mpc import SAFE_TENSION_N

    speed = pair["free_speed_cm_s"]
    checks = [("speed >= 3x the open loop's", speed["ratio_of_means"] >= 3,
               f"{speed['ratio_of_means']:.2f}x")]
    for m, target in BALANCE_TARGETS.items():
        r = pair[m]["ratio_of_means"]
        b = None if bound is None else bound[m]
        t = target if b is None or b <= target else BOUND_SLACK * b
        why = "" if b is None else (f"; bound {b:.2f}x" + ("" if b <= target else
                                    f", above {target}x: target {BOUND_SLACK} x bound"))
        checks.append((f"{m.replace('_rms_rad', ' RMS').replace('_fraction', '')} <= "
                       f"{t:.2f}x", r <= t, f"{r:.2f}x{why}"))
    checks.append(("falls <= open loop's", pol["fell"]["mean"] <= base["fell"]["mean"],
                   f"{pol['fell']['mean']:.2f} vs {base['fell']['mean']:.2f}"))
    peaks = np.array([e["peak_tension_N"] for e in episodes])
    checks.append((f"peak tension < {SAFE_TENSION_N:.0f} N on every robot",
                   bool(np.all(peaks < SAFE_TENSION_N)),
                   f"{int((peaks >= SAFE_TENSION_N).sum())} of {len(peaks)} at or above; "
                   f"max {peaks.max():.1f} N"))
    out = [f"Targets (issue 27), `{name}` against the open loop, randomised physics:", ""]
    out += [f"- {'met' if ok else '**not met**'}: {what} ({fig})" for what, ok, fig in checks]
    return out + [""]


MAX_NAMED_BARS = 3  # more bars than this to a panel: numbered, a legend names them


def bar_ticks(keys: list[str]) -> tuple[list[str], list[str]]:
    """(each bar's tick label, the legend's lines) for bars of ``keys``: up to
    ``MAX_NAMED_BARS`` bars are labelled with their wrapped keys (``tick_label``) and need
    no legend; more are numbered from 1, and the legend gives each number's whole key."""
    if len(keys) <= MAX_NAMED_BARS:
        return [tick_label(k) for k in keys], []
    return [str(i + 1) for i in range(len(keys))], [f"{i + 1}: {k}" for i, k in
                                                    enumerate(keys)]


def _plot(summary: dict, metrics, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = list(summary)
    ticks, legend = bar_ticks(keys)
    rows = -(-len(legend) // 4)  # the legend's rows, four entries a row
    height = 3.6 + 0.2 * rows  # inches: the panels' and the legend's
    fig, axes = plt.subplots(1, len(metrics), figsize=(2.6 * len(metrics), height))
    for ax, (m, label, unit, _) in zip(axes, metrics, strict=True):
        means = [summary[k][m]["mean"] for k in keys]
        ci = [summary[k][m]["ci95"] for k in keys]
        ax.bar(range(len(keys)), means, yerr=ci, color=[f"C{i}" for i in range(len(keys))])
        ax.set_xticks(range(len(keys)), ticks, fontsize=6)
        ax.set_title(f"{label}\n[{unit}]", fontsize=8)
    if legend:
        from matplotlib.patches import Patch

        fig.legend([Patch(color=f"C{i}") for i in range(len(keys))], legend, loc="lower center",
                   ncol=4, fontsize=8, frameon=False)
        fig.tight_layout(rect=(0, 0.2 * rows / height + 0.02, 1, 1))
    else:
        fig.tight_layout()
    fig.savefig(out / "eval.png", dpi=110)
    plt.close(fig)


def _plot_paths(paths: dict, conditions, ctrls, out: Path) -> None:
    """Top-down torso paths in the start-heading frame, one panel per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(conditions), len(ctrls), figsize=(4.5 * len(ctrls),
                                                                   3.8 * len(conditions)),
                             squeeze=False, sharex=True, sharey=True)
    for r, cond in enumerate(conditions):
        for c, ctrl in enumerate(ctrls):
            ax = axes[r, c]
            for p in paths[f"{ctrl.name}/{cond}"]:
                p = np.asarray(p)
                ax.plot(p[:, 0], p[:, 1], lw=0.5, alpha=0.5, color=f"C{c}")
                ax.plot(p[-1, 0], p[-1, 1], ".", ms=3, color="k")
            ax.axhline(0, color="grey", lw=0.8)
            ax.set_title(f"{ctrl.name}, {cond} ({len(paths[f'{ctrl.name}/{cond}'])} episodes)",
                         fontsize=9)
            ax.set_xlabel("progress along start heading [m]")
            ax.set_ylabel("lateral [m]")
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "paths.png", dpi=110)
    plt.close(fig)


def _video(env_id, open_loop: Controller, policy: Controller, seed: int, out: Path,
           extra: dict) -> None:
    """Labelled side-by-side MP4, 640 x 480 per view, of one randomised episode."""
    try:
        import gymnasium as gym
        import imageio.v2 as imageio
        import mujoco
        from PIL import Image, ImageDraw

        from rwd_env.model import torso_camera

        views = []
        limit = gym.spec(env_id).max_episode_steps  # the episode's length, floor or midair
        for ctrl in (open_loop, policy):
            env = gym.make(env_id, domain_randomization=True,
                           **{**ctrl.env_kwargs(), **extra}).unwrapped
            obs, _ = env.reset(seed=seed)
            r = mujoco.Renderer(env.model, 480, 640)
            cam = torso_camera(env.model, 1.1, 120, -20)
            frames, k = [], 0
            while True:
                obs, _, term, trunc, info = env.step(ctrl.act(obs[None], env.act_dim)[0])
                k += 1
                if k % 5 == 0 and env.sim is not None:
                    r.update_scene(env.data, cam)
                    img = Image.fromarray(r.render())
                    d = ImageDraw.Draw(img)
                    d.rectangle((0, 0, 640, 26), fill=(0, 0, 0))
                    d.text((8, 6), f"{ctrl.name}  seed {seed}  t = {k * env.dt:5.1f} s  "
                           f"progress {info['progress'] * 100:+.1f} cm  lateral "
                           f"{info['lateral'] * 100:+.1f} cm", fill=(255, 255, 255))
                    frames.append(np.asarray(img))
                if term or trunc or k >= limit:
                    break
            r.close()
            views.append(frames)
        n = min(len(v) for v in views)
        frames = [np.concatenate([views[0][i], views[1][i]], axis=1) for i in range(n)]
        imageio.mimsave(out / "open_loop_vs_policy.mp4", frames, fps=10)
    except Exception as e:  # rendering needs EGL/OSMesa, MP4 needs imageio-ffmpeg
        print(f"video skipped: {e}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="RemoteWireDrive-v0", help="env id")
    ap.add_argument("--policy", type=Path, action="append", default=[],
                    help="policies/<run> directory or a checkpoint zip in its checkpoints/ "
                         "(repeatable)")
    ap.add_argument("--episodes", type=int, default=100, help="seeded episodes per condition")
    ap.add_argument("--split", choices=sorted(SPLITS), default="validation",
                    help="seed range: validation for choosing, test only for reporting")
    ap.add_argument("--conditions", nargs="+", default=["nominal", "randomized"],
                    choices=["nominal", "randomized"], help="physics conditions")
    ap.add_argument("--out", type=Path, default=REPO / "results/eval", help="output folder")
    ap.add_argument("--video", action="store_true", help="write a side-by-side MP4")
    ap.add_argument("--physics", type=Path, default=None,
                    help="PhysicsParams JSON for every controller (default: PhysicsParams())")
    ap.add_argument("--identified-robot", action="store_true",
                    help="every controller runs on the plan corrected for each episode's "
                         "robot as identified, drawn with the identification's measured "
                         "error (EnvConfig.identified_robot); a robot-aware policy reads it")
    ap.add_argument("--design", type=Path, default=None,
                    help="RobotDesign JSON every controller runs on (rwd_env.design; default "
                         "the paper's robot)")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="each policy trained with commands runs with its gait clock at this "
                         "walking scale or faster while its drawn command asks it forward "
                         "(rwd_env.envs.action.clock_floor)")
    ap.add_argument("--stop-hold", action="store_true",
                    help="each policy trained with commands holds its wires where it stopped "
                         "while its drawn command is zero (EnvConfig.stop_hold)")
    ap.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                    help="each policy trained with commands moves each wire command at most "
                         "this far a second from the last (EnvConfig.wire_speed_limit)")
    a = ap.parse_args(argv)
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.export import PolicyFileError

    if a.env not in gym.registry:
        print(f"error: env id {a.env!r} does not exist", file=sys.stderr)
        return 2
    if a.episodes < 1:
        print(f"error: --episodes must be >= 1, got {a.episodes}", file=sys.stderr)
        return 2
    try:
        evaluate(a.env, a.policy, a.episodes, a.out, a.split, a.conditions, a.video,
                 a.physics, a.identified_robot, a.design, a.clock_floor, a.stop_hold,
                 a.wire_speed_limit)
    except (PolicyFileError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
