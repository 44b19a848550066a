"""The balance bound for commanded walking: how little roll, pitch and swing-drag wire
commands can leave while a robot walks to the env's random commands (issue 28's balance
target), beside the command policy and ``policies/floor``.

    python -m rwd_env.experiments.command_balance --robots 100 --seed 900000 \
        --balance-weight 16 --balance-weight 0.25 \
        --policy policies/floor_command_goal --clock-floor 0.5 --stop-hold \
        --reference policies/floor --out results/goal_walk/balance_bound

Every controller walks the same randomised robots (env seeds ``--seed`` + i), each one
30 s episode (or to the chain's end or a fall) as ``training/evaluate.py`` walks it. The
controllers that take commands walk to the commands the env draws (forward speed and yaw
rate, new every ``command_period``, zero with ``command_zero_probability``: the same
draws for each, as the seeds are the same):

- ``mpc_command_balance<w>``, one per ``--balance-weight`` w: the steering bound
  (``rwd_env.mpc.CommandSampling``, predictive sampling on the true simulator and state)
  with ``CommandCost``'s roll, pitch and swing-drag weights all w (the committed steering
  bound's are 0.25). Not deployable: what wire commands can do;
- the command policies (``--policy``, repeatable; ``--clock-floor`` and ``--stop-hold``
  govern each, as ``training/evaluate.py``'s);
- ``--reference`` (``policies/floor``): the balance target's yardstick, a policy that
  takes no command and walks straight ahead.

``--wire-speed-limit`` walks the bounds (their planners' copies too) and the command
policies under ``EnvConfig.wire_speed_limit``, as the deployable stack walks; the
reference walks as it is, the yardstick the target names.

Figures per walk: ``EpisodeMetrics``' roll and pitch RMS and swing-drag fraction, and for
the controllers with commands how well they followed them: over every gait-period window
that lies wholly within one command (the tracking terms' measure, as
``command_tracking``'s), the RMS over the walk of the forward-speed and yaw-rate errors
against the command, as a fraction of each command range (issue 28's tracking target,
<= 0.3, is per command bin, ``command_tracking``'s; here it is over each walk's random
commands). A controller meets the balance target where its paired difference against the
reference reaches zero or below on all three. Where the balance goes: pitch and
swing-drag over the steps walked to a nonzero command, and the share of steps at a zero
command.

Writes ``<out>/command_balance.{md,json,png}``. Each controller's walks are kept in
``<out>/command_balance_cache.json`` by a key naming what they depend on (a rerun with
one more weight walks only that one; ``--fresh`` walks everything again); not committed.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import (
    TEST_SEED,
    ClockGoverned,
    Controller,
    StopHeld,
    WireSpeedLimited,
    mean_ci,
    paired,
    rollout,
)
from rwd_env.experiments.report import WalkCache, machine, policy_key, tick_label
from rwd_env.export import PolicyFileError
from rwd_env.params import CONTROL_DT

STEPS = int(round(30.0 / CONTROL_DT))
BALANCE = (("roll_rms_rad", "roll RMS", "rad"), ("pitch_rms_rad", "pitch RMS", "rad"),
           ("drag_fraction", "swing-drag", "fraction of the swing"))
TRACKING = (("forward_error", "forward-speed RMS error", "of the range"),
            ("yaw_error", "yaw-rate RMS error", "of the range"))
# context: where the balance goes, split by the command (the yardstick walks every step)
WALKING = (("pitch_walking_rms_rad", "pitch RMS walking", "rad"),
           ("drag_walking_fraction", "swing-drag walking", "fraction of the swing"))
STOPPED = ("stopped_fraction", "steps at a zero command", "fraction")
TRACKING_TARGET = 0.3  # issue 28: each error <= 0.3 of its command range


def tracking_errors(pose: np.ndarray, command: np.ndarray, period_steps: int,
                    forward_range: float, yaw_range: float) -> tuple[float, float]:
    """RMS forward-speed and yaw-rate errors (fractions of ``forward_range`` m/s and
    ``yaw_range`` rad/s) of one walk: ``pose[t]`` (T, 3: x, y, yaw unwrapped) the torso's
    pose after step t, which walked to ``command[t]`` (T, 2); over every window of
    ``period_steps`` steps that all walked to one command (pose j to pose j +
    ``period_steps``). NaN where no window fits (no command lasted a gait period)."""
    from rwd_env.envs.core import pose_velocity

    if not (isinstance(period_steps, int | np.integer) and period_steps >= 1):
        raise ValueError(f"period_steps must be an int >= 1, got {period_steps!r}")
    pose, command = np.asarray(pose, dtype=float), np.asarray(command, dtype=float)
    if pose.shape[:1] != command.shape[:1]:
        raise ValueError(f"pose and command must cover the same steps, got {len(pose)} "
                         f"and {len(command)}")
    fe, ye = [], []
    change = np.flatnonzero(np.any(np.diff(command, axis=0) != 0, axis=1)) + 1
    starts = np.concatenate([[0], change, [len(pose)]])
    for a, b in zip(starts[:-1], starts[1:], strict=True):
        lo = max(a - 1, 0)  # the pose before the command's first step, where there is one
        if b - period_steps <= lo:
            continue
        f, y = pose_velocity(pose[lo:b - period_steps], pose[lo + period_steps:b],
                             period_steps * CONTROL_DT)
        fe.append((f - command[a, 0]) / forward_range)
        ye.append((y - command[a, 1]) / yaw_range)
    if not fe:
        return float("nan"), float("nan")
    fe, ye = np.concatenate(fe), np.concatenate(ye)
    return float(np.sqrt(np.mean(fe ** 2))), float(np.sqrt(np.mean(ye ** 2)))


def walks(ctrl: Controller, seeds: list[int], steps: int = STEPS) -> dict:
    """``ctrl``'s episodes on randomised robots ``seeds`` (the env's own command draws),
    each with its tracking errors where ``ctrl`` takes commands, its pitch RMS and
    swing-drag over the steps it walked to a nonzero command (every step, without
    commands) and the fraction of its steps at a zero command; and the first robots'
    torso paths (x, y m, world) for the figure."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.gait import PAPER_FINAL_DESIGN, plan_gait

    cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
    n, commands = len(seeds), cfg.commands
    pose = np.zeros((steps, n, 3))
    cmd = np.zeros((steps, n, 2))
    # per robot over its walking steps: pitch^2, swing feet planned, dragged; and its
    # steps at a zero command
    acc = {k: np.zeros(n) for k in ("pitch_sq", "swing", "drag", "walking", "stopped")}
    live = np.ones(n, dtype=bool)

    def on_step(t, info, ended):
        pose[t] = np.stack([info["x_position"], info["y_position"], info["yaw"]], axis=1)
        if commands:
            cmd[t] = info["command"]
        ok = live & ~info["sim_error"]  # the steps EpisodeMetrics counts
        still = ~np.any(cmd[t] != 0, axis=1) if commands else np.zeros(n, dtype=bool)
        w = ok & ~still
        acc["pitch_sq"][w] += info["pitch"][w] ** 2
        acc["swing"][w] += info["swing_feet_planned"][w]
        acc["drag"][w] += info["swing_feet_on_floor"][w]
        acc["walking"][w] += 1
        acc["stopped"][ok & still] += 1
        live[:] = ~ended

    t0 = time.time()
    r = rollout(cfg, steps, seeds=seeds, controller=ctrl, on_step=on_step)
    eps = r["episodes"]
    period = int(round(plan_gait(PAPER_FINAL_DESIGN).period / CONTROL_DT))
    for i, e in enumerate(eps):
        if commands:
            yaw = np.unwrap(pose[:e["steps"], i, 2])
            p = np.concatenate([pose[:e["steps"], i, :2], yaw[:, None]], axis=1)
            e["forward_error"], e["yaw_error"] = tracking_errors(
                p, cmd[:e["steps"], i], period, cfg.command_forward_max,
                2 * cfg.command_yaw_rate_max)
        else:
            e["forward_error"] = e["yaw_error"] = None
        walked = acc["walking"][i]
        e["pitch_walking_rms_rad"] = float(np.sqrt(acc["pitch_sq"][i] / walked)) if walked \
            else float("nan")
        e["drag_walking_fraction"] = float(acc["drag"][i] / max(acc["swing"][i], 1))
        e["stopped_fraction"] = float(acc["stopped"][i] / max(walked + acc["stopped"][i], 1))
    paths = [pose[:eps[i]["steps"], i, :2].round(4).tolist() for i in range(min(n, 4))]
    return {"episodes": eps, "paths": paths, "seconds": time.time() - t0,
            "takes_commands": bool(commands)}


def bound_name(weight: float, wire_speed_limit: float | None = None) -> str:
    return f"mpc_command_balance{weight:g}" + ("" if wire_speed_limit is None
                                               else f"_wire{wire_speed_limit:g}")


def summarise(results: dict, reference: str) -> dict:
    """Per controller: each figure's mean and 95 % interval (over the walks where it is a
    number), and the balance figures' paired differences against ``reference`` (its
    walks on the same seeds), over the whole walk and over the walking steps."""
    out = {}
    base = results[reference]["episodes"]
    for name, r in results.items():
        eps = r["episodes"]
        s = {"fell": mean_ci([e["fell"] for e in eps])}
        keys = BALANCE + WALKING + (STOPPED,) + (TRACKING if r["takes_commands"] else ())
        for k, *_ in keys:
            v = [e[k] for e in eps if e[k] is not None and np.isfinite(e[k])]
            s[k] = mean_ci(v) if v else (float("nan"), float("nan"))
        if name != reference:
            s["paired"] = {k: paired(eps, base, k) for k, *_ in BALANCE}
            walking = [(e, b) for e, b in zip(eps, base, strict=True)
                       if np.isfinite(e["pitch_walking_rms_rad"])]
            s["paired_walking"] = {
                k: paired([e for e, _ in walking], [b for _, b in walking], k)
                for k, *_ in WALKING}
        out[name] = s
    return out


def verdicts(summary: dict, reference: str) -> dict:
    """Per controller but the reference: whether each balance figure is no worse than
    the reference's (its paired interval reaches zero or below) and, where it takes
    commands, each tracking error's mean within the target."""
    out = {}
    for name, s in summary.items():
        if name == reference:
            continue
        v = {k: s["paired"][k]["diff_mean"] - s["paired"][k]["diff_ci95"] <= 0
             for k, *_ in BALANCE}
        if "forward_error" in s:
            v.update({k: bool(s[k][0] <= TRACKING_TARGET) for k, *_ in TRACKING})
        out[name] = v
    return out


LABEL_WIDTH = 32  # characters of a controller's name on one line of the figure


def _plot(results: dict, summary: dict, names: list[str], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = BALANCE + TRACKING
    many = len(names) > 6  # the paths' legend goes beside its panel, not over it
    # each panel's bars get about 0.16 in a controller, so that their names do not run
    # into each other; up to 15 controllers the figure is 7 in high, as it always was
    fig, axes = plt.subplots(2, 3, figsize=(15 if many else 13,
                                            2 * max(3.5, 1.0 + 0.16 * len(names))))
    axes = axes.ravel()
    for ax, (k, label, unit) in zip(axes, figs, strict=False):
        shown = [n for n in names if k in summary[n]]
        m = [summary[n][k][0] for n in shown]
        ci = [summary[n][k][1] for n in shown]
        ax.barh(range(len(shown)), m, xerr=ci, color="tab:blue", alpha=0.7)
        # names up to LABEL_WIDTH characters on one line, as the committed figures have
        # them; longer ones (a bound walked under a wire speed limit) broken after '_'
        ax.set_yticks(range(len(shown)), [tick_label(n, LABEL_WIDTH) for n in shown],
                      fontsize=7)
        ax.set_title(f"{label} [{unit}]", fontsize=9)
        if k in dict((t[0], t) for t in TRACKING):
            ax.axvline(TRACKING_TARGET, color="k", ls=":", lw=1)
    ax = axes[-1]
    colors = plt.get_cmap("tab20" if len(names) > 10 else "tab10").colors
    for c, n in enumerate(names):
        for j, p in enumerate(results[n]["paths"][:2]):
            p = np.asarray(p)
            if len(p):
                ax.plot(p[:, 0] - p[0, 0], p[:, 1] - p[0, 1], lw=1,
                        color=colors[c % len(colors)],
                        ls="-" if j == 0 else "--", label=n if j == 0 else None)
    ax.set_aspect("equal")
    ax.set_title("torso paths, robots 1 and 2 (solid, dashed) [m]", fontsize=9)
    # names longer than LABEL_WIDTH (a walk under a wire speed limit) make a legend as wide
    # as the panel: it goes below the panel then, as it goes beside it for many names
    long = max(len(n) for n in names) > LABEL_WIDTH
    if many:
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    elif long:
        ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    else:
        ax.legend(fontsize=6)
    fig.tight_layout()
    # a legend outside its panel lies outside the axes that tight_layout fits: the saved
    # box is grown to hold it
    fig.savefig(out / "command_balance.png", dpi=110,
                bbox_inches="tight" if many or long else None)
    plt.close(fig)


def _fmt(m: tuple[float, float], digits: str = ".3f") -> str:
    return f"{m[0]:{digits}} ± {m[1]:.3f}" if np.isfinite(m[0]) else "-"


def main(argv=None) -> int:
    from rwd_env.mpc import CommandCost, CommandSampling

    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.command_balance",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=20, help="randomised robots (seeds)")
    ap.add_argument("--seed", type=int, default=TEST_SEED, help="the first env seed")
    ap.add_argument("--balance-weight", type=float, action="append", default=[],
                    metavar="W", help="a steering bound with CommandCost's roll, pitch "
                    "and drag weights all W (repeat for more); none: 0.25, the committed "
                    "steering bound's")
    ap.add_argument("--samples", type=int, default=16, help="the bound's candidates a re-plan")
    ap.add_argument("--horizon", type=int, default=50, help="the bound's horizon, steps")
    ap.add_argument("--policy", type=Path, action="append", default=[],
                    help="a command policy walked to the same commands (repeatable)")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="each --policy's gait clock governed as training/evaluate.py's")
    ap.add_argument("--stop-hold", action="store_true",
                    help="each --policy walked with its stops held, as training/evaluate.py's")
    ap.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                    help="the bounds (and their planners' copies) and each --policy walked "
                         "with each wire command at most this far a second from the last "
                         "(EnvConfig.wire_speed_limit), as the deployable stack walks; the "
                         "reference walks as it is")
    ap.add_argument("--reference", type=Path, default=Path("policies/floor"),
                    help="the balance yardstick (a policy directory)")
    ap.add_argument("--steps", type=int, default=STEPS, help="control steps a walk")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/balance_bound"))
    ap.add_argument("--fresh", action="store_true", help="ignore the walks' cache")
    a = ap.parse_args(argv)
    weights = a.balance_weight or [0.25]
    if a.robots < 2:
        ap.error(f"--robots must be >= 2 (a paired interval), got {a.robots}")
    if a.steps < 1:
        ap.error(f"--steps must be >= 1, got {a.steps}")
    for w in weights:
        if not (np.isfinite(w) and w >= 0):
            ap.error(f"--balance-weight must be finite and >= 0, got {w!r}")
    if len(set(weights)) != len(weights):
        ap.error(f"--balance-weight given twice: {weights}")
    if (a.clock_floor is not None or a.stop_hold) and not a.policy:
        ap.error("--clock-floor and --stop-hold govern --policy: give one")
    if len(set(a.policy)) != len(a.policy):
        ap.error(f"--policy given twice: {[str(p) for p in a.policy]}")
    for p in [a.reference] + a.policy:
        if not (p / "env_config.json").is_file():
            ap.error(f"{p} is not a policy directory (no env_config.json)")
    try:
        for w in weights:  # the bound's settings refused before any walk
            CommandSampling(samples=a.samples, horizon=a.horizon,
                            cost=CommandCost(roll=w, pitch=w, drag=w),
                            wire_speed_limit=a.wire_speed_limit)
        reference = Controller(a.reference)
        if reference.cfg.commands:
            raise ValueError(f"--reference {a.reference} takes commands: the yardstick is "
                             f"a policy that walks straight ahead")
        policies = []
        for path in a.policy:
            policy = Controller(path)
            if not policy.cfg.commands:
                raise ValueError(f"--policy {path} takes no command")
            if a.stop_hold:
                policy = StopHeld(policy)
            if a.clock_floor is not None:
                policy = ClockGoverned(policy, a.clock_floor)
            if a.wire_speed_limit is not None:
                policy = WireSpeedLimited(policy, a.wire_speed_limit)
            policies.append((path, policy))
    except (PolicyFileError, ValueError) as e:
        ap.error(str(e))
    limit = a.wire_speed_limit
    taken = [bound_name(w, limit) for w in weights] + [reference.name]
    for path, policy in policies:
        if policy.name in taken:
            ap.error(f"--policy {path} is named {policy.name!r} as another controller is: "
                     f"the tables could not tell them apart (rename the directory)")
        taken.append(policy.name)
    seeds = list(range(a.seed, a.seed + a.robots))
    a.out.mkdir(parents=True, exist_ok=True)
    cache = WalkCache(a.out / "command_balance_cache.json", a.fresh)
    where = f"seeds {seeds[0]}+{len(seeds)} steps {a.steps}"
    wire = "" if limit is None else f" wire {limit!r}"  # walks without it keep their keys
    t0 = time.time()
    results, names = {}, []
    for w in weights:
        name = bound_name(w, limit)

        def walk_bound(w=w, name=name):
            return walks(CommandSampling(samples=a.samples, horizon=a.horizon, name=name,
                                         cost=CommandCost(roll=w, pitch=w, drag=w),
                                         wire_speed_limit=limit),
                         seeds, a.steps)

        results[name] = cache.get(f"bound w {w!r} K {a.samples} H {a.horizon}{wire} {where}",
                                  walk_bound)
        names.append(name)
        print(f"{name}: {results[name]['seconds']:.0f} s", flush=True)
    for path, policy in policies:
        key = (f"policy {policy_key(path)} clock {a.clock_floor!r} hold {a.stop_hold}{wire} "
               f"{where}")
        results[policy.name] = cache.get(key, lambda p=policy: walks(p, seeds, a.steps))
        names.append(policy.name)
    ref = reference.name
    results[ref] = cache.get(f"policy {policy_key(a.reference)} {where}",
                             lambda: walks(reference, seeds, a.steps))
    names.append(ref)
    summary = summarise(results, ref)
    checks = verdicts(summary, ref)
    cmd = (f"python -m rwd_env.experiments.command_balance --robots {a.robots} --seed {a.seed}"
           + "".join(f" --balance-weight {w:g}" for w in weights)
           + (f" --samples {a.samples}" if a.samples != 16 else "")
           + (f" --horizon {a.horizon}" if a.horizon != 50 else "")
           + "".join(f" --policy {p}" for p in a.policy)
           + (f" --clock-floor {a.clock_floor:g}" if a.clock_floor is not None else "")
           + (" --stop-hold" if a.stop_hold else "")
           + ("" if limit is None else f" --wire-speed-limit {limit:g}")
           + f" --reference {a.reference}"
           + (f" --steps {a.steps}" if a.steps != STEPS else "") + f" --out {a.out}")
    took = ", ".join(f"{n} {results[n]['seconds'] / 60:.1f} min" for n in names)
    lines = [
        f"Regenerate: `{cmd}`",
        f"Machine: {machine()}; this run "
        f"{(time.time() - t0) / 60:.1f} min, the walks (some from the cache, walked with "
        f"other jobs sharing the cores) {took}. {a.robots} randomised robots (env seeds "
        f"{seeds[0]}..{seeds[-1]}), the same for every controller, each one walk of "
        f"{a.steps * CONTROL_DT:g} s or to the chain's end or a fall; the controllers with "
        f"commands walk to the env's own random draws (the same for each). The bounds: "
        f"`rwd_env.mpc.CommandSampling`, {a.samples} samples, a {a.horizon}-step horizon, "
        f"on the true simulator and state (not deployable), with `CommandCost`'s roll, pitch "
        f"and drag weights all w"
        + ("" if limit is None else
           f"; the bounds (their planners' copies too) and the command policies walk with "
           f"each wire command at most {limit * 100:g} cm/s from the last "
           f"(`wire_speed_limit`), `{ref}` as it is")
        + ". Mean ± 95 % CI; tracking: RMS over the gait-period "
        "windows within one command, as a fraction of each range.", "",
        "| controller | " + " | ".join(f"{lab} [{u}]" for _, lab, u in BALANCE + TRACKING)
        + " | falls | " + " | ".join(f"{lab} − `{ref}` (paired)" for _, lab, _ in BALANCE)
        + " |",
        "|---|" + "---:|" * (len(BALANCE) * 2 + len(TRACKING) + 1)]
    for n in names:
        s = summary[n]
        cells = [_fmt(s[k]) for k, *_ in BALANCE]
        cells += [_fmt(s[k], ".2f") if k in s else "-" for k, *_ in TRACKING]
        cells.append(f"{s['fell'][0]:.2f}")
        cells += [f"{s['paired'][k]['diff_mean']:+.3f} ± {s['paired'][k]['diff_ci95']:.3f}"
                  if "paired" in s else "" for k, *_ in BALANCE]
        lines.append(f"| `{n}` | " + " | ".join(cells) + " |")
    lines += ["", "Where it goes: over the steps each walked to a nonzero command (the "
              "yardstick: every step), and the share of its steps at a zero command.", "",
              "| controller | " + " | ".join(f"{lab} [{u}]" for _, lab, u in WALKING)
              + f" | {STOPPED[1]} | "
              + " | ".join(f"{lab} − `{ref}` (paired)" for _, lab, _ in WALKING) + " |",
              "|---|" + "---:|" * (2 * len(WALKING) + 1)]
    for n in names:
        s = summary[n]
        cells = [_fmt(s[k]) for k, *_ in WALKING] + [f"{s[STOPPED[0]][0]:.2f}"]
        cells += [f"{s['paired_walking'][k]['diff_mean']:+.3f} ± "
                  f"{s['paired_walking'][k]['diff_ci95']:.3f}" if "paired_walking" in s
                  else "" for k, *_ in WALKING]
        lines.append(f"| `{n}` | " + " | ".join(cells) + " |")
    lines += ["", f"Issue 28's balance target (no worse than `{ref}` on roll, pitch and "
              f"swing-drag, paired; its interval reaching zero or below) and tracking target "
              f"(each error <= {TRACKING_TARGET} of its range; here the mean over the robots):",
              ""]
    for n, v in checks.items():
        lines.append(f"- `{n}`: " + "; ".join(
            f"{lab} {'met' if v[k] else '**not met**'}" for k, lab, _ in BALANCE + TRACKING
            if k in v))
    table = "\n".join(lines)
    (a.out / "command_balance.md").write_text(table + "\n")
    (a.out / "command_balance.json").write_text(json.dumps({
        "command": cmd, "machine": platform.platform(), "seeds": seeds, "steps": a.steps,
        **({} if limit is None else {"wire_speed_limit": limit}),
        "reference": ref, "controllers": names, "summary": summary, "targets": checks,
        "per_episode": {n: results[n]["episodes"] for n in names}}, indent=2))
    _plot(results, summary, names, a.out)
    print(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
