"""Where issue 28's targets stand: one table from the committed runs, each beside its bound.

    python -m rwd_env.experiments.goal_targets --out results/goal_walk/targets

It walks nothing: it reads the JSON that the committed experiments wrote (the paths are
``SOURCES``, relative to ``--results``) and puts, for each of the issue's targets, what the
deployable stack reaches on the test robots next to what a controller that reads the
true state reaches (the stop oracle, ``stop_oracle``; the steering bound,
``rwd_env.mpc.CommandSampling``), so that a target beyond the bound reads as such:

- the goal walk: ``policies/floor_command_goal`` with ``--clock-floor 0.5 --stop-hold
  --back-up 0.5 --stop-behind 0.03 --switch-band 0.35 --wire-speed-limit 0.05``
  (``STACK``) on 300 test goals (env seeds 900000+ and 900100+): the share within 3 cm,
  the heading error of the robots that ended there, the speed along the path against the
  open loop's, falls; the same walk with a perfect tracker (the true pose every control
  step, ``goal_walk --tracker-hz 50 --tracker-latency 0 --tracker-noise 0
  --tracker-yaw-noise 0``) and with a motion-capture system's reports (50 Hz, 10 ms,
  1 mm, 0.005 rad: deployable, not the true state), and with the stop oracle, all as the
  stack walks, and the stop oracle with a heading tolerance on the first 100; the
  steering bound's goal walk (``goal_walk --mpc --wire-speed-limit``: it plans its own
  wire commands under the same limit);
- fixed commands (``command_tracking``): the worst bin's RMS error over the command range;
- balance under the env's random commands (``training/evaluate.py``, the same test seeds):
  roll, pitch and swing-drag paired against ``policies/floor``; beside it the balance
  bound (``command_balance``: the steering bound with its balance weights raised, under the
  same commands, robots and wire speed limit), its paired differences and how well it
  followed the commands;
- the emulated bus (``goal_bus``): the bus's end against the env's on the same robot, and
  how far one draw of sensor noise moves the env's own end.

A figure is only as current as the file it is read from: each row names it, and that
file names the command that regenerates it. Which sources ran under a wire speed limit is
read from each (``wire_limits``), which backed up at a turn on the spot (``back_ups``),
whose operator stopped at a passed goal (``stops_behind``) and whose switched with
hysteresis (``switch_bands``), and said above the table.
Writes ``<out>/targets.{md,json}``.
"""

from __future__ import annotations

import argparse
import json
import platform
import re
from pathlib import Path

import numpy as np

from rwd_env.evaluation import mean_ci
from rwd_env.operator import ARRIVED_M

# the committed runs each figure is read from, relative to --results
SOURCES = {
    "walk": ("goal_walk/switch_band/test/goal_walk.json",
             "goal_walk/switch_band/test/more/goal_walk.json"),
    "oracle": ("goal_walk/switch_band/test/stop_oracle/stop_oracle.json",
               "goal_walk/switch_band/test/more/stop_oracle/stop_oracle.json"),
    "oracle_heading": ("goal_walk/switch_band/test/stop_oracle/heading/stop_oracle.json",),
    "perfect_tracker": ("goal_walk/switch_band/test/perfect/goal_walk.json",
                        "goal_walk/switch_band/test/more/perfect/goal_walk.json"),
    # the stack's walk with a motion-capture system's reports instead of the camera's
    "mocap": ("goal_walk/switch_band/test/mocap/goal_walk.json",
              "goal_walk/switch_band/test/more/mocap/goal_walk.json"),
    "bound": ("goal_walk/wire_limit/test/bound/goal_walk.json",),
    "tracking": ("goal_walk/wire_limit/test/tracking/command_tracking.json",),
    "bound_tracking": ("goal_walk/wire_limit/test/bound/command_tracking.json",),
    "balance": ("goal_walk/wire_limit/test/balance/eval.json",),
    "balance_bound": ("goal_walk/wire_limit/test/balance_bound/command_balance.json",),
    "bus": ("goal_walk/switch_band/test/bus100/goal_bus.json",),
    # the heading against the chain's room and a spin on the true pose (turn_probe)
    "room": ("goal_walk/turn/room.json",),
    "spin": ("goal_walk/turn/spin.json",),
}
# the deployable stack the walk, tracking, balance and bus sources ran (which sources ran
# under its wire speed limit is read from each: wire_limits)
STACK = ("`policies/floor_command_goal` with `--clock-floor 0.5 --stop-hold --back-up 0.5 "
         "--stop-behind 0.03 --switch-band 0.35 --wire-speed-limit 0.05`")
BALANCE = (("roll_rms_rad", "roll RMS [rad]"), ("pitch_rms_rad", "pitch RMS [rad]"),
           ("drag_fraction", "swing-drag [fraction of the swing]"))
BUS_TOL_M = 0.01  # issue 28: the bus's end within 1 cm of the env's own
HEADING_TOL = 0.05  # rad, issue 28: the heading error at the goal


def _load(root: Path, key: str) -> list[dict]:
    out = []
    for rel in SOURCES[key]:
        p = root / rel
        if not p.is_file():
            raise FileNotFoundError(f"{key}: {p} is missing (regenerate it with the command "
                                    f"docs/steering.md gives for it)")
        out.append(json.loads(p.read_text()))
    return out


def _setting_of(run: dict, key: str, flag: str) -> float | None:
    """One run's numeric setting: its JSON's ``key`` (the runs that record it), else the
    value after ``flag`` in its command, else None (not set)."""
    if run.get(key) is not None:
        return float(run[key])
    m = re.search(rf"{flag} (\S+)", run.get("command", ""))
    return None if m is None else float(m.group(1))


def _per_source(runs: dict[str, list[dict]], of, differ: str) -> dict[str, float | None]:
    """Per source of ``runs`` the setting ``of(run)`` its runs share; refused, with
    ``differ`` saying how, where a source's files disagree."""
    out = {}
    for key, rels in SOURCES.items():
        got = [of(run) for run in runs[key]]
        if len(set(got)) > 1:
            raise ValueError(f"{key}: its files {differ} "
                             f"({', '.join(f'{r}: {g}' for r, g in zip(rels, got, strict=True))})"
                             f"; a target read from them would mix two stacks")
        out[key] = got[0]
    return out


def wire_limit_of(run: dict) -> float | None:
    """m/s: the wire speed limit one source's run walked under: its JSON's
    ``wire_speed_limit`` (the walks that record it), else its command's
    ``--wire-speed-limit`` (``training/evaluate.py``'s), else None (none)."""
    return _setting_of(run, "wire_speed_limit", "--wire-speed-limit")


def back_up_of(run: dict) -> float | None:
    """The turn input one source's run backed up with at a turn on the spot: its JSON's
    ``back_up`` (``goal_walk``, ``goal_bus``), else its command's ``--back-up``, else None
    (it did not back up)."""
    return _setting_of(run, "back_up", "--back-up")


def back_ups(runs: dict[str, list[dict]]) -> dict[str, float | None]:
    """Per source of ``runs`` the ``back_up`` its runs walked with (None: none); refused
    where a source's files differ."""
    return _per_source(runs, back_up_of, "backed up differently")


def back_up_sentence(backs: dict[str, float | None]) -> str:
    """Which sources backed up at a turn on the spot (``--back-up``) and which did not."""
    return _setting_sentence(
        backs, lambda turn: f"backing up at a turn on the spot (`--back-up {turn:g}`)",
        lambda rest: f"without it: {rest} (`tracking`'s fixed commands and `balance`'s "
                     f"random ones, with no goal episodes, never ask for a turn on the spot, "
                     f"so it changes none of their walks)")


def operator_setting_of(run: dict, key: str) -> float | None:
    """One source's ``GoalOperator`` setting ``key`` (``stop_behind``, ``switch_band``): the
    JSON's ``operator.<key>`` (``goal_walk``), else its ``<key>`` (``goal_bus``,
    ``stop_oracle``), else its command's ``--<key with dashes>``, else None (off)."""
    op = run.get("operator")
    if isinstance(op, dict) and op.get(key) is not None:
        return float(op[key])
    return _setting_of(run, key, "--" + key.replace("_", "-"))


def stop_behind_of(run: dict) -> float | None:
    """m: how near a passed goal one source's operator stopped its robots (None: it did
    not; ``operator_setting_of``)."""
    return operator_setting_of(run, "stop_behind")


def switch_band_of(run: dict) -> float | None:
    """rad: the hysteresis of one source's operator's forward/backward switch (None:
    none; ``operator_setting_of``)."""
    return operator_setting_of(run, "switch_band")


def stops_behind(runs: dict[str, list[dict]]) -> dict[str, float | None]:
    """Per source of ``runs`` the ``stop_behind`` its operators stopped at (None: none);
    refused where a source's files differ."""
    return _per_source(runs, stop_behind_of, "stopped at a passed goal differently")


def switch_bands(runs: dict[str, list[dict]]) -> dict[str, float | None]:
    """Per source of ``runs`` the ``switch_band`` its operators switched with (None: none);
    refused where a source's files differ."""
    return _per_source(runs, switch_band_of, "switched with different hysteresis")


# what a source without an operator setting means for the two that walk no goal operator
# (training/evaluate.py keeps EnvConfig's evaluation defaults: no goal episodes, no turn on
# the spot; tests/test_training.py checks it)
WITHOUT_OPERATOR = ("(`tracking` walks fixed commands and `balance` the env's random ones, "
                    "with no goal episodes: no operator, so it changes none of their walks)")


def _setting_sentence(values: dict[str, float | None], label, without=None) -> str:
    """Which sources ran with each value of a setting (``label(value)`` names it) and which
    without it (``without(their names)``: the clause; by default "without it" and
    ``WITHOUT_OPERATOR``)."""
    parts = []
    for v in sorted({v for v in values.values() if v is not None}):
        keys = ", ".join(f"`{k}`" for k, got in values.items() if got == v)
        parts.append(f"{label(v)}: {keys}")
    rest = ", ".join(f"`{k}`" for k, v in values.items() if v is None)
    if rest:
        parts.append(without(rest) if without else f"without it: {rest} {WITHOUT_OPERATOR}")
    return "Sources run " + "; ".join(parts) + "."


def stop_behind_sentence(stops: dict[str, float | None]) -> str:
    """Which sources' operators stopped at a passed goal (``--stop-behind``) and which
    did not."""
    return _setting_sentence(stops, lambda m: f"stopping within {m * 100:g} cm of a goal "
                                              f"behind the robot (`--stop-behind {m:g}`)")


def switch_band_sentence(bands: dict[str, float | None]) -> str:
    """Which sources' operators switched between forward and backing with hysteresis
    (``--switch-band``) and which did not."""
    return _setting_sentence(bands, lambda h: f"switching between walking forward and "
                                              f"backing up with {h:g} rad of hysteresis "
                                              f"(`--switch-band {h:g}`)")


def load_sources(root: Path) -> dict[str, list[dict]]:
    """Every source's runs (``SOURCES``' keys), each file read once."""
    return {key: _load(root, key) for key in SOURCES}


def wire_limits(runs: dict[str, list[dict]]) -> dict[str, float | None]:
    """Per source of ``runs`` (``load_sources``) the wire speed limit its runs walked under
    (m/s; None: none); refused where a source's files ran under different limits."""
    return _per_source(runs, wire_limit_of, "ran under different wire speed limits")


def limits_sentence(limits: dict[str, float | None]) -> str:
    """Which sources ran under the wire speed limit and which without it, for the table's
    header."""
    return _setting_sentence(limits,
                             lambda lim: f"under the wire speed limit of {lim * 100:g} cm/s",
                             lambda free: f"without a wire speed limit: {free}")


def worst_bin(tracking: dict) -> float:
    """The largest per-bin RMS error (forward or yaw rate, over its range) of a
    ``command_tracking`` JSON, as its table gives it."""
    from rwd_env.experiments.command_tracking import bin_errors, ranges_of_bins

    bins = bin_errors(tracking, *ranges_of_bins(tracking["forward_bins"], tracking["yaw_bins"]))
    return max(max(b["forward_error"], b["yaw_error"]) for b in bins)


def figures(root: Path) -> dict:
    """Every figure of the table, read from the committed JSON under ``root``."""
    from rwd_env.experiments.goal_walk import summarise

    runs = load_sources(root)
    walk = [r for w in runs["walk"] for r in w["robots"]]
    ended = np.array([r["error_m"] for r in walk]) <= ARRIVED_M
    summary = summarise(walk)  # the heading of the robots that ended within 3 cm, the speed
    ol_speed = np.mean([r["open_loop_speed_cm_s"] for r in walk])
    oracle = [r for o in runs["oracle"] for r in o["robots"]]
    o_err = np.array([r["error_m"] for r in oracle])
    perfect = np.array([r["error_m"] for w in runs["perfect_tracker"] for r in w["robots"]])
    mocap = np.array([r["error_m"] for w in runs["mocap"] for r in w["robots"]])
    mocap_tracker = runs["mocap"][0].get("tracker", {})
    (oh,) = runs["oracle_heading"]
    oh_rows = [r for r in oh["robots"] if r["error_m"] <= ARRIVED_M]
    (bound,) = runs["bound"]
    b = bound["robots"]
    (room,) = runs["room"]
    (spin,) = runs["spin"]
    spin_to = spin["spin_to"]
    b_err = np.array([r["error_m"] for r in b])
    (bal,) = runs["balance"]
    pol = next((k for k in bal["per_episode"] if k.startswith("floor_command_goal")), None)
    if pol is None or "floor/randomized" not in bal["per_episode"]:
        raise ValueError(f"balance: {SOURCES['balance'][0]} must hold floor_command_goal's "
                         f"and floor/randomized's episodes, got {sorted(bal['per_episode'])}")
    balance = {}
    seeds = [e["seed"] for e in bal["per_episode"][pol]]
    if seeds != [e["seed"] for e in bal["per_episode"]["floor/randomized"]]:
        raise ValueError(f"balance: {pol} and floor/randomized are not on the same seeds")
    for key, _ in BALANCE:
        p = np.array([e[key] for e in bal["per_episode"][pol]])
        f = np.array([e[key] for e in bal["per_episode"]["floor/randomized"]])
        d, ci = mean_ci(p - f)
        balance[key] = {"policy": float(p.mean()), "floor": float(f.mean()), "diff": d,
                        "ci": ci, "met": bool(d - ci <= 0.0)}
    (bb,) = runs["balance_bound"]
    if bb["reference"] != "floor" or bb["seeds"] != seeds:
        raise ValueError(f"balance_bound: {SOURCES['balance_bound'][0]} must pair against "
                         f"floor on the balance run's seeds ({seeds[0]}+{len(seeds)}), got "
                         f"{bb['reference']} on {bb['seeds'][0]}+{len(bb['seeds'])}")
    balance_bound = {}
    for name in bb["controllers"]:
        if not name.startswith("mpc_command_balance"):
            continue
        s = bb["summary"][name]
        # the weight, without the suffix a bound walked under a wire speed limit carries
        weight = name.removeprefix("mpc_command_balance").split("_wire")[0]
        balance_bound[weight] = {
            **{key: {"diff": s["paired"][key]["diff_mean"], "ci": s["paired"][key]["diff_ci95"]}
               for key, _ in BALANCE},
            "forward_error": s["forward_error"][0], "yaw_error": s["yaw_error"][0]}
    (bus,) = runs["bus"]
    to_env = np.array([r["bus_to_env_m"] for r in bus["robots"]])
    noisy = np.array([r["noisy_to_env_m"] for r in bus["robots"]])
    torqued = sum(bool(r["bus"]["torque_enabled_after"]) for r in bus["robots"])
    # each walk's end against its goal, the bus's and the env's reference (no sensor noise)
    bus_ended = sum(r["bus"]["error_m"] <= ARRIVED_M for r in bus["robots"])
    env_ended = sum(r["env"]["error_m"] <= ARRIVED_M for r in bus["robots"])
    return {
        "within_3cm": {"robots": len(walk), "ended": int(ended.sum()),
                       "oracle_robots": len(oracle),
                       "oracle_ended": int((o_err <= ARRIVED_M).sum()),
                       "perfect_robots": len(perfect),
                       "perfect_ended": int((perfect <= ARRIVED_M).sum()),
                       "mocap_robots": len(mocap), "mocap_ended": int((mocap <= ARRIVED_M).sum()),
                       "mocap_tracker": mocap_tracker,
                       "bound_robots": len(b), "bound_ended": int((b_err <= ARRIVED_M).sum())},
        "heading_error_rad": {"walk": summary["heading_error_rad"], "arrived": int(ended.sum()),
                              "oracle": float(np.mean([r["heading_error_rad"] for r in oh_rows])),
                              "oracle_arrived": len(oh_rows),
                              "bound": summarise(b)["heading_error_rad"],
                              "bound_arrived": int((b_err <= ARRIVED_M).sum()),
                              "room_goals": len(room["goals"]),
                              "room_ruled_out": int(sum(g["bound_rad"] > HEADING_TOL
                                                        for g in room["goals"])),
                              "spin_robots": int(sum(len(r["robots"]) for r in spin_to)),
                              "spin_within": int(sum(r["within_after_hold"] for r in spin_to)),
                              "spin_moved_cm": float(np.mean([r["moved_cm"] for r in spin_to]))},
        "speed_ratio": {"walk": float(summary["path_speed_cm_s"] / ol_speed),
                        "path_speed_cm_s": summary["path_speed_cm_s"],
                        "open_loop_cm_s": float(ol_speed)},
        "falls": {"walk": int(sum(r["fell"] for r in walk)),
                  "open_loop": int(sum(r["open_loop_fell"] for r in walk))},
        "tracking_worst_bin": {"policy": worst_bin(runs["tracking"][0]),
                               "bound": worst_bin(runs["bound_tracking"][0])},
        "balance": balance,
        "balance_bound": balance_bound,
        "bus": {"robots": len(to_env), "within_1cm": int((to_env <= BUS_TOL_M).sum()),
                "mean_to_env_m": float(to_env.mean()), "noise_to_env_m": float(noisy.mean()),
                "torque_left_on": torqued, "bus_ended": int(bus_ended),
                "env_ended": int(env_ended)},
        "wire_speed_limit": wire_limits(runs),
        "back_up": back_ups(runs),
        "stop_behind": stops_behind(runs),
        "switch_band": switch_bands(runs),
    }


def mocap_label(w: dict) -> str:
    """The 3 cm row's clause on the walk with a motion-capture tracker (not the true state:
    a deployable tracker better than the camera)."""
    t = w.get("mocap_tracker") or {}
    spec = (f" ({t['rate_hz']:g} Hz, {t['latency_s'] * 1e3:g} ms, "
            f"{t['position_noise_m'] * 1e3:g} mm, {t['yaw_noise_rad']:g} rad)") if t else ""
    return (f"with a motion-capture tracker{spec}, deployable, {w['mocap_ended']} of "
            f"{w['mocap_robots']} ({w['mocap_ended'] / w['mocap_robots']:.1%})")


def table(fig: dict) -> list[str]:
    """The markdown table of ``figures``."""
    w, h, s, f = fig["within_3cm"], fig["heading_error_rad"], fig["speed_ratio"], fig["falls"]
    t, bus = fig["tracking_worst_bin"], fig["bus"]

    def met(ok: bool) -> str:
        return "met" if ok else "**not met**"

    share = w["ended"] / w["robots"]
    settings = (("--back-up", fig.get("back_up", {})), ("--stop-behind",
                                                          fig.get("stop_behind", {})),
                ("--switch-band", fig.get("switch_band", {})))

    def unlike(key: str) -> str:  # a true-state walk that does not walk as the stack does
        return "".join(f", without `{flag}`" for flag, got in settings
                       if got.get(key) != got.get("walk"))

    rows = [
        f"| >= 90 % of the goals within 3 cm | {w['ended']} of {w['robots']} "
        f"({share:.1%}) | {met(share >= 0.9)} | the operator on the true pose (a perfect "
        f"tracker{unlike('perfect_tracker')}) {w['perfect_ended']} of {w['perfect_robots']} "
        f"({w['perfect_ended'] / w['perfect_robots']:.1%}); {mocap_label(w)}; stop oracle"
        f"{unlike('oracle').replace(',', '')} {w['oracle_ended']} of "
        f"{w['oracle_robots']} ({w['oracle_ended'] / w['oracle_robots']:.1%}); steering bound "
        f"{w['bound_ended']} of {w['bound_robots']} | `walk`, `perfect_tracker`, `mocap`, "
        f"`oracle`, "
        f"`bound` |",
        f"| heading error at the goal <= 0.05 rad (the robots that ended within 3 cm) | "
        f"{h['walk']:.3f} rad ({h['arrived']} robots) | {met(h['walk'] <= 0.05)} | stop "
        f"oracle with `--heading-tol 0.05` {h['oracle']:.3f} ({h['oracle_arrived']} "
        f"robots); steering bound {h['bound']:.3f} ({h['bound_arrived']}); the chain's room "
        f"rules the bearing out at {h['room_ruled_out']} of {h['room_goals']} goals; a spin "
        f"to the heading on the true pose (validation robots) ends {h['spin_within']} of "
        f"{h['spin_robots']} within 0.05 rad but moves the torso {h['spin_moved_cm']:.1f} cm "
        f"| `walk`, "
        f"`oracle_heading`, `bound`, `room`, `spin` |",
        f"| >= 3x the open loop's speed along the path | {s['walk']:.2f}x "
        f"({s['path_speed_cm_s']:.2f} against {s['open_loop_cm_s']:.2f} cm/s) | "
        f"{met(s['walk'] >= 3)} | | `walk` |",
        f"| falls <= the open loop's | {f['walk']} against {f['open_loop']} | "
        f"{met(f['walk'] <= f['open_loop'])} | | `walk` |",
        f"| tracking: every bin's RMS error <= 0.3 of the range | worst bin {t['policy']:.2f} "
        f"| {met(t['policy'] <= 0.3)} | steering bound's worst bin {t['bound']:.2f} | "
        f"`tracking`, `bound_tracking` |",
    ]
    for key, label in BALANCE:
        b = fig["balance"][key]
        bb = fig["balance_bound"]
        bound = ("steering bound, balance weights " + ", ".join(
            f"{w}: {v[key]['diff']:+.3f} ± {v[key]['ci']:.3f}" for w, v in bb.items())
            + " (its tracking errors over the same random commands, forward / yaw rate: "
            + ", ".join(f"{v['forward_error']:.2f} / {v['yaw_error']:.2f}" for v in bb.values())
            + ")") if bb else ""
        rows.append(f"| balance no worse than `policies/floor`: {label} | {b['policy']:.3f} "
                    f"against {b['floor']:.3f} (paired {b['diff']:+.3f} ± {b['ci']:.3f}) | "
                    f"{met(b['met'])} | {bound} | `balance`, `balance_bound` |")
    rows.append(f"| over the bus: the goal reached as in the env (within 1 cm of its end) | "
                f"{bus['within_1cm']} of {bus['robots']} (the ends {bus['mean_to_env_m'] * 100:.1f}"
                f" cm apart on average; within 3 cm of the goal {bus['bus_ended']} of "
                f"{bus['robots']}, the env {bus['env_ended']}) | "
                f"{met(bus['within_1cm'] == bus['robots'])} | one draw "
                f"of sensor noise moves the env's own end {bus['noise_to_env_m'] * 100:.1f} cm on "
                f"average | `bus` |")
    rows.append(f"| over the bus: no motor left torqued | {bus['torque_left_on']} of "
                f"{bus['robots']} left on | {met(bus['torque_left_on'] == 0)} | | `bus` |")
    return ["| target (issue 28) | the deployable stack, held-out robots | | what the true state "
            "reaches | from |", "|---|---|---|---|---|", *rows]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.goal_targets",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", type=Path, default=Path("results"),
                    help="the folder the committed runs are under")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/targets"))
    a = ap.parse_args(argv)
    try:
        fig = figures(a.results)
    except (FileNotFoundError, ValueError) as e:
        ap.error(str(e))
    from rwd_env.experiments.report import write_report

    cmd = f"python -m rwd_env.experiments.goal_targets --out {a.out}" + (
        "" if a.results == Path("results") else f" --results {a.results}")
    src = "; ".join(f"`{k}`: " + ", ".join(f"`{p}`" for p in v) for k, v in SOURCES.items())
    lines = [f"Regenerate: `{cmd}` (reads the committed runs; walks nothing)",
             f"Machine: {platform.platform()} (for reading; each source names its own). "
             f"The deployable stack: {STACK}, the simulated tracker and operator. "
             f"{limits_sentence(fig['wire_speed_limit'])} "
             f"{back_up_sentence(fig['back_up'])} "
             f"{stop_behind_sentence(fig['stop_behind'])} "
             f"{switch_band_sentence(fig['switch_band'])} Balance: met where the "
             "paired difference's 95 % interval reaches zero or below.", "", *table(fig), "",
             f"Sources, under `{a.results}/`: {src}."]
    write_report(a.out, "targets", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(),
                  "sources": {k: list(v) for k, v in SOURCES.items()}, "figures": fig})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
