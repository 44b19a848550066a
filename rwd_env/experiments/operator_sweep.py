"""Choosing the goal operator's settings: a grid of ``GoalOperator`` gains on validation goals.

    python -m rwd_env.experiments.operator_sweep --policy policies/floor_command \
        --robots 100 --seed 500000 --out results/goal_walk/operator_sweep

The simulated operator (``rwd_env.operator.GoalOperator``) is a choice like a reward
weight, so it is chosen on validation robots (env seeds from ``--seed``, 500000 by
default) and reported on test robots by ``goal_walk``. Every setting of the grid
(``--yaw-gain`` x ``--slow-radius`` x ``--stop-radius`` x ``--forward-max``) walks the
same robots to the same goals (``goal_walk.draw_goals``, numpy seed ``--goal-seed``) with
the same tracker noise, so the rows differ only by the operator. Per row: the share that
ends within 3 cm of its goal, the share that comes within 3 cm at some moment, the mean
distance at the end, the heading error of those that arrived and their speed along the
straight path. The chosen row is the one with the most robots ending within 3 cm, ties
broken by the mean distance. Writes ``<out>/operator_sweep.{md,json}``.
"""

from __future__ import annotations

import argparse
import itertools
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import VALIDATION_SEED, Controller, WireSpeedLimited, mean_ci
from rwd_env.experiments import goal_walk as gw
from rwd_env.experiments.report import machine, write_report
from rwd_env.operator import ARRIVED_M, GoalOperator, Tracker
from rwd_env.params import CONTROL_DT

# one setting's figures from goal_walk.run's rows (goal_walk's own table reads the same)
summarise = gw.summarise


def best(settings: list[dict]) -> int:
    """Index of the chosen setting: most ending within 3 cm, then the least mean distance."""
    return min(range(len(settings)),
               key=lambda i: (-settings[i]["ended_within"], settings[i]["error_m"]))


def _floats(text: str, name: str, low: float, high: float) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name} must be comma-separated numbers, got "
                                         f"{text!r}") from None
    for v in vals:
        if not low <= v <= high:
            raise argparse.ArgumentTypeError(f"{name} values must be in [{low}, {high}], "
                                             f"got {v}")
    return vals


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.operator_sweep",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    who = ap.add_mutually_exclusive_group(required=True)
    who.add_argument("--policy", type=Path,
                     help="a floor policy trained with commands (policies/floor_command)")
    who.add_argument("--steer-open-loop", action="store_true",
                     help="the open loop steered by its gait inputs (goal_walk's "
                          "OpenLoopSteering: the baseline gets an operator of its own)")
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=VALIDATION_SEED,
                    help="first env seed (validation robots by default)")
    ap.add_argument("--goal-seed", type=int, default=2828, help="the goals' draw")
    ap.add_argument("--yaw-gain", default=f"{GoalOperator.yaw_gain:g}",
                    type=lambda t: _floats(t, "--yaw-gain", 1e-3, 100.0),
                    help="rad/s per rad of bearing error, comma-separated")
    ap.add_argument("--slow-radius", default=f"{GoalOperator.slow_radius:g}",
                    type=lambda t: _floats(t, "--slow-radius", 1e-3, 1.0),
                    help="m: the operator slows inside it, comma-separated")
    ap.add_argument("--stop-radius", default=f"{gw.STOP_RADIUS:g}",
                    type=lambda t: _floats(t, "--stop-radius", 0.0, 0.05),
                    help="m: the operator stops inside it, comma-separated")
    ap.add_argument("--forward-max", default=None,
                    type=lambda t: _floats(t, "--forward-max", 1e-3, 1.0),
                    help="m/s: the operator's fastest command, comma-separated (at most the "
                         "controller's forward range, which is the default)")
    ap.add_argument("--seconds", type=float, default=gw.STEPS * CONTROL_DT,
                    help="s: each walk's length (goal_walk's by default)")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="the policy's gait clock at this walking scale or faster while it "
                         "is asked forward (goal_walk's flag)")
    ap.add_argument("--stop-hold", action="store_true",
                    help="the wires held where they are at a zero command (goal_walk's flag)")
    ap.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                    help="each wire command at most this many m/s from the last "
                         "(goal_walk's flag)")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/operator_sweep"))
    a = ap.parse_args(argv)
    if a.robots < 2:
        ap.error(f"need --robots >= 2, got {a.robots}")
    if not 0 < a.seconds <= 600:
        ap.error(f"need --seconds in (0, 600], got {a.seconds}")
    steps = max(1, int(round(a.seconds / CONTROL_DT)))
    if a.steer_open_loop:
        if a.clock_floor is not None or a.stop_hold or a.wire_speed_limit is not None:
            ap.error("--clock-floor, --stop-hold and --wire-speed-limit govern a policy: "
                     "they need --policy")
        policy = gw.OpenLoopSteering()
    else:
        policy = Controller(a.policy)
        if policy.cfg is None or not policy.cfg.commands:
            ap.error(f"{a.policy} takes no command: sweep a policy trained with commands")
        if a.wire_speed_limit is not None:
            try:
                policy = WireSpeedLimited(policy, a.wire_speed_limit)
            except ValueError as e:
                ap.error(str(e))
    fmax = policy.cfg.command_forward_max
    if a.forward_max is None:
        a.forward_max = [fmax]
    grid = list(itertools.product(a.yaw_gain, a.slow_radius, a.stop_radius, a.forward_max))
    for _g, slow, stop, fwd in grid:
        if stop >= slow:
            ap.error(f"--stop-radius {stop} must be below --slow-radius {slow}")
        if fwd > fmax + 1e-12:
            ap.error(f"--forward-max {fwd} is beyond the controller's forward range {fmax} m/s")
    tracker = Tracker()
    t0 = time.time()
    settings, hits = [], []
    for g, slow, stop, fwd in grid:
        try:
            res = gw.run(policy, a.robots, a.seed, a.goal_seed, tracker, steps,
                         stop_radius=stop,
                         operator={"yaw_gain": g, "slow_radius": slow, "forward_max": fwd},
                         open_loop=False, clock_floor=a.clock_floor, stop_hold=a.stop_hold)
        except ValueError as e:
            ap.error(str(e))
        s = {"yaw_gain": g, "slow_radius_m": slow, "stop_radius_m": stop,
             "forward_max_m_s": fwd, **summarise(res["robots"]),
             "errors_m": [round(r["error_m"], 4) for r in res["robots"]]}
        # which robots ended within 3 cm, from the exact errors (as ended_within counts)
        hits.append(np.array([r["error_m"] <= ARRIVED_M for r in res["robots"]]))
        settings.append(s)
        print(f"yaw gain {g:g}, slow {slow:g} m, stop {stop:g} m, forward {fwd:g} m/s: "
              f"{s['ended_within']:.0%} within 3 cm, {s['error_m'] * 100:.1f} cm",
              flush=True)
    k = best(settings)
    who = "--steer-open-loop" if a.steer_open_loop else f"--policy {a.policy}"
    cmd = (f"python -m rwd_env.experiments.operator_sweep {who} --robots "
           f"{a.robots} --seed {a.seed} --goal-seed {a.goal_seed} --yaw-gain "
           f"{','.join(f'{v:g}' for v in a.yaw_gain)} --slow-radius "
           f"{','.join(f'{v:g}' for v in a.slow_radius)} --stop-radius "
           f"{','.join(f'{v:g}' for v in a.stop_radius)} --forward-max "
           f"{','.join(f'{v:g}' for v in a.forward_max)}"
           + ("" if steps == gw.STEPS else f" --seconds {a.seconds:g}")
           + gw.clock_floor_flag(a.clock_floor) + (" --stop-hold" if a.stop_hold else "")
           + gw.wire_speed_flag(a.wire_speed_limit) + f" --out {a.out}")
    for s, h in zip(settings, hits, strict=True):
        s["paired_points_vs_first"] = mean_ci(100.0 * (h.astype(float) - hits[0]))

    def cell(v, fmt):
        return "-" if v is None else format(v, fmt)

    lines = [
        f"Regenerate: `{cmd}`",
        f"Machine: {machine()}; {time.time() - t0:.0f} s. "
        f"Controller `{policy.name}`; {a.robots} randomised robots (env seeds {a.seed}.."
        f"{a.seed + a.robots - 1}), one goal each (numpy seed {a.goal_seed}, as goal_walk "
        f"draws them), the same tracker noise in every row (tracker {tracker.rate_hz:g} Hz, "
        f"{tracker.latency_s * 1e3:.0f} ms, {tracker.position_noise_m * 1e3:g} mm, "
        f"{tracker.yaw_noise_rad} rad); walks of {steps * CONTROL_DT:g} s or until the "
        f"robot has stood a second inside the stop radius{gw.clock_floor_note(a.clock_floor)}"
        f"{gw.stop_hold_note(a.stop_hold)}{gw.wire_speed_note(a.wire_speed_limit)}. "
        f"Chosen (**bold**): the most ending within 3 cm, then the least mean distance. "
        f"Paired: each row − the first on the same robots, mean ± 95 % interval.", "",
        "| yaw gain [rad/s per rad] | slow radius [cm] | stop radius [cm] | forward max "
        "[cm/s] | ended within 3 cm | − first row [points] | came within 3 cm | distance "
        "at the end [cm] | heading error, arrived [rad] | path speed, arrived [cm/s] | "
        "falls |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for i, s in enumerate(settings):
        b = "**" if i == k else ""
        lines.append(
            f"| {b}{s['yaw_gain']:g}{b} | {s['slow_radius_m'] * 100:g} | "
            f"{s['stop_radius_m'] * 100:g} | {s['forward_max_m_s'] * 100:g} | "
            f"{b}{s['ended_within']:.0%}{b} | "
            f"{'' if i == 0 else '{:+.0f} ± {:.0f}'.format(*s['paired_points_vs_first'])} | "
            f"{s['came_within']:.0%} | "
            f"{s['error_m'] * 100:.1f} ± {s['error_ci_m'] * 100:.1f} | "
            f"{cell(s['heading_error_rad'], '.3f')} | {cell(s['path_speed_cm_s'], '.2f')} | "
            f"{s['fell']:.2f} |")
    write_report(a.out, "operator_sweep", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "controller": policy.name,
                  "seeds": [a.seed, a.seed + a.robots - 1], "goal_seed": a.goal_seed,
                  "clock_floor": a.clock_floor, "stop_hold": a.stop_hold,
                  "wire_speed_limit": a.wire_speed_limit,
                  "chosen": k, "settings": settings})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
