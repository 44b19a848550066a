"""Why do robots that miss the goal by far miss it? (issue 28, the 3 cm target;
validation only)

    python results/goal_walk/approach/approach.py --robots 100 --seed 500000 \
        --out results/goal_walk/approach/500000

The deployable stack (``policies/floor_command_goal``, ``--clock-floor 0.5 --stop-hold
--wire-speed-limit 0.05``, the default tracker and operator, goal seed 2828) ends 79 % of
the test goals within 3 cm. ``../stop_drift/`` found that the stop's timing is not what
loses the rest: a sixth of the robots end more than 6 cm off, having walked the whole
30 s. This probe walks the stack's goal walk on validation robots, records each step's
true pose, the tracker's newest report and the operator's command, and asks what those
robots do.

The plain walk (``GoalOperator``'s law, as the stack runs it) is the reference. The
operator asks for forward 0 with a turn (a yaw rate, no forward speed) whenever the goal
lies more than 90 degrees off the torso's heading as the tracker reports it: a turn on
the spot. The probe counts the robots that are ever asked for one and where that
first happened. It also measures what the robots do while asked: the yaw rate they walk
in the direction asked and their speed over the floor. Three operators are walked beside
the plain one on the same robots. Each is paired against it: within 3 cm, the mean
difference and its 95 % interval over the robots.

- ``no_spin``: a command with no forward speed becomes zero (the stack's held stop)
  instead of a turn.
- ``behind``: once the tracker reports the goal within ``BEHIND_M`` of the robot and more
  than 90 degrees off its heading, the robot is held (zero command) for the rest of the
  walk.
- ``course``: the operator's bearing error is taken against the course over the floor,
  not the torso's heading. The course is the heading plus a crab estimate: the
  direction of the tracker's displacement over the last ``COURSE_S`` s, less the mean
  reported heading over them, smoothed by ``CRAB_GAIN`` per report, while that
  displacement is at least ``COURSE_MIN_M``.

And it asks whether a crab estimate of this kind could work: on the plain walk's reports,
it compares the course the robot walks over the next ``window`` s, taken against its
heading now, with the same estimate made from the ``window`` s before, for each window.

Writes ``<out>/approach.{md,json,png}``. The png has the paths of the robots that end
more than 3 cm off, with the steps where they are asked to turn on the spot in red, and
their distance to the goal over time.
"""

from __future__ import annotations

import argparse
import functools
import platform
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import Controller, WireSpeedLimited, mean_ci
from rwd_env.experiments import goal_walk as gw
from rwd_env.experiments.report import machine, write_report
from rwd_env.operator import ARRIVED_M, Tracker, planar_pose, to_world, wrap
from rwd_env.params import CONTROL_DT

POLICY = Path("policies/floor_command_goal")
GOAL_SEED = 2828  # the stack's goal walks' goals (and tracker noise)
WIRE_LIMIT = 0.05  # m/s: the stack's wire speed limit
RULES = ("plain", "no_spin", "behind", "course")
BEHIND_M = 0.03  # m: ``behind`` holds a robot passed by its goal within this
COURSE_S = 3.0  # s of reports ``course``'s crab is measured over
CRAB_GAIN = 0.1  # per report: the crab estimate's smoothing
COURSE_MIN_M = 0.02  # m: the least displacement a crab is measured from
BRISK_M = 0.05  # m: the crab test again on displacements walked, not swayed (sway 1.6 cm)
WINDOWS_S = (2.0, 3.0, 4.5)  # the crab test's windows
FAR_M = 0.06  # m: a far miss
ENTRY_BINS_M = (0.0, 0.02, 0.03, 0.05, np.inf)  # where the first turn on the spot was asked


class Steered(gw.SteeredController):
    """``GoalOperator``'s commands from the tracker's reports, changed by ``rule`` (one
    of ``RULES``; the module docstring says each), with every step's true pose, newest
    report and command kept in ``trace`` (steps, n, 8: x, y, yaw true; x, y, yaw
    reported, NaN before the first; forward m/s, yaw rate rad/s). One tracker draw for
    all robots (a scalar seed), as the goal walk's."""

    def __init__(self, *args, rule: str = "plain", **kwargs):
        if rule not in RULES:
            raise ValueError(f"rule must be one of {RULES}, got {rule!r}")
        super().__init__(*args, **kwargs)
        self.rule = rule

    def bind(self, core) -> None:
        super().bind(core)
        if len(self.trackers) != 1:
            raise ValueError("one tracker for all robots: a scalar tracker seed")
        self.trace: list[np.ndarray] = []
        self.reports: list[np.ndarray] = []
        self.crab = np.zeros(core.n)
        self.held = np.zeros(core.n, dtype=bool)
        self.held_at = np.full(core.n, -1)  # the step ``behind`` first held each robot

    def steer(self, seen: np.ndarray, new: bool, obs: np.ndarray) -> np.ndarray:
        """(n, 2) commands from the newest reports ``seen`` (n, 3) by ``rule``; ``new``:
        they arrived this step."""
        if new:
            self.reports.append(seen.copy())
        pose = seen.copy()
        if self.rule == "course":
            if new:
                self.crab = crab_update(self.crab, self.reports, self.tracker_cfg.rate_hz)
            pose[:, 2] = wrap(pose[:, 2] + self.crab)
        cmd = super().steer(pose, new, obs)
        if self.rule == "no_spin":
            cmd[cmd[:, 0] <= 0.0] = 0.0
        elif self.rule == "behind":
            new_held = passed(self.world_goals, pose, BEHIND_M) & ~self.held
            self.held_at[new_held] = self.t
            self.held |= new_held
            cmd[self.held] = 0.0
        return cmd

    def walk_to(self, obs: np.ndarray, commands: np.ndarray, act_dim: int) -> np.ndarray:
        poses, seen = planar_pose(self.core.sim), self.trackers[0].latest
        self.trace.append(np.concatenate(
            [poses, np.full_like(poses, np.nan) if seen is None else seen, commands], axis=1))
        return super().walk_to(obs, commands, act_dim)


def passed(goals: np.ndarray, pose: np.ndarray, within: float) -> np.ndarray:
    """(n,) bool: the goal (n, 2) lies within ``within`` m of the pose (n, 3) and more than
    90 degrees off its heading."""
    d = np.hypot(*(goals - pose[:, :2]).T)
    off = wrap(np.arctan2(goals[:, 1] - pose[:, 1], goals[:, 0] - pose[:, 0]) - pose[:, 2])
    return (d < within) & (np.abs(off) > np.pi / 2)


def course_offset(reports: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """From reports (k + 1, n, 3) over a window: (n,) the direction of the displacement
    from the first to the last less the mean heading over them (rad), and (n,) the
    displacement's length (m)."""
    dx = reports[-1, :, :2] - reports[0, :, :2]
    head = np.angle(np.mean(np.exp(1j * reports[:, :, 2]), axis=0))
    return wrap(np.arctan2(dx[:, 1], dx[:, 0]) - head), np.hypot(*dx.T)


def crab_update(crab: np.ndarray, reports: list[np.ndarray], rate_hz: float,
                window_s: float = COURSE_S, gain: float = CRAB_GAIN,
                min_m: float = COURSE_MIN_M) -> np.ndarray:
    """``course``'s crab estimate (n,) rad after the newest of ``reports`` (each (n, 3)):
    moved ``gain`` of the way to the window's course offset where the robot moved at
    least ``min_m`` over the last ``window_s`` s of reports; as it was elsewhere and before
    a whole window has come."""
    w = int(round(window_s * rate_hz))
    if len(reports) <= w:
        return crab
    off, moved = course_offset(np.stack(reports[-w - 1:]))
    return np.where(moved >= min_m, crab + gain * wrap(off - crab), crab)


def spin_steps(trace: np.ndarray) -> np.ndarray:
    """(steps, n) bool: the operator asks for a turn on the spot (forward 0, a yaw rate)."""
    return (trace[:, :, 6] <= 0.0) & (trace[:, :, 7] != 0.0)


def spin_entries(trace: np.ndarray, goals: np.ndarray, walked: np.ndarray) -> np.ndarray:
    """(n,) m: each robot's true distance to its goal (n, 2) at the first step of its walk
    (the first ``walked`` (n,) steps) where it was asked to turn on the spot; NaN where
    it never was."""
    spin = spin_steps(trace) & (np.arange(len(trace))[:, None] < walked[None])
    first = np.argmax(spin, axis=0)
    d = np.hypot(*(goals - trace[first, np.arange(trace.shape[1]), :2]).T)
    return np.where(spin.any(axis=0), d, np.nan)


def spin_motion(trace: np.ndarray, goals: np.ndarray, walked: np.ndarray,
                span: int = int(round(1.0 / CONTROL_DT))) -> dict:
    """What the robots do while asked to turn on the spot, over ``span`` steps from each
    such step that has them within its walk: the yaw rate walked in the direction asked,
    the speed over the floor and the rate the distance to the goal changes at."""
    spin = spin_steps(trace)
    yaw_asked, speed, away = [], [], []
    for i in range(trace.shape[1]):
        yaw = np.unwrap(trace[:, i, 2])
        for k in np.flatnonzero(spin[:, i]):
            if k + span >= walked[i]:
                break
            p0, p1 = trace[k, i, :2], trace[k + span, i, :2]
            dt = span * CONTROL_DT
            yaw_asked.append(np.sign(trace[k, i, 7]) * (yaw[k + span] - yaw[k]) / dt)
            speed.append(np.hypot(*(p1 - p0)) / dt)
            away.append((np.hypot(*(goals[i] - p1)) - np.hypot(*(goals[i] - p0))) / dt)
    if not yaw_asked:
        return {"steps": 0}
    return {"steps": len(yaw_asked), "span_s": span * CONTROL_DT,
            "yaw_rate_asked_way_rad_s": mean_ci(yaw_asked),
            "speed_cm_s": mean_ci(100 * np.asarray(speed)),
            "distance_rate_cm_s": mean_ci(100 * np.asarray(away))}


def crab_test(trace: np.ndarray, walked: np.ndarray, rate_hz: float, window_s: float,
              gain: float = CRAB_GAIN, min_m: float = COURSE_MIN_M) -> dict:
    """On a walk's reports: at each report where the robot walks forward under the
    operator's command over the window before and the window after (forward > 0 all
    through, both within the walk) and moves at least ``min_m`` over each, the course it
    walks over the next ``window_s`` s (true pose) against its reported heading now; the
    RMS of that offset (what an operator steering on the heading misses by), and the
    RMS left after taking ``crab_update``'s estimate from the reports before off it."""
    every = int(round(1.0 / (rate_hz * CONTROL_DT)))
    w = int(round(window_s * rate_hz))
    n = trace.shape[1]
    ahead, left = [], []
    for i in range(n):
        steps = np.arange(0, int(walked[i]), every)
        reports = trace[steps, i:i + 1, 3:6]
        ok = ~np.isnan(reports[:, 0, 0])
        reports, steps = reports[ok], steps[ok]
        crab = np.zeros(1)
        for j in range(len(steps)):
            crab = crab_update(crab, list(reports[max(0, j - w):j + 1]), rate_hz, window_s,
                               gain, min_m)
            if j < w or j + w >= len(steps):
                continue
            k0, k1 = steps[j - w], steps[j + w]
            if trace[k0:k1, i, 6].min() <= 0.0:
                continue
            dx = trace[steps[j + w], i, :2] - trace[steps[j], i, :2]
            back = np.hypot(*(reports[j, 0, :2] - reports[j - w, 0, :2]))
            if np.hypot(*dx) < min_m or back < min_m:
                continue
            off = wrap(np.arctan2(dx[1], dx[0]) - reports[j, 0, 2])
            ahead.append(off)
            left.append(wrap(off - crab[0]))
    ahead, left = np.asarray(ahead), np.asarray(left)
    return {"window_s": window_s, "looks": len(ahead),
            "heading_rms_rad": float(np.sqrt(np.mean(ahead ** 2))) if len(ahead) else None,
            "estimate_rms_rad": float(np.sqrt(np.mean(left ** 2))) if len(left) else None}


def walk(rule: str, robots: int, seed: int, goal_seed: int, limit: float | None) -> dict:
    """The stack's goal walk of ``robots`` validation robots with the operator ``rule``."""
    policy = Controller(POLICY)
    if limit is not None:
        policy = WireSpeedLimited(policy, limit)
    res = gw.run(policy, robots, seed, goal_seed, Tracker(), clock_floor=0.5, stop_hold=True,
                 open_loop=False, steered=functools.partial(Steered, rule=rule))
    o = res["steered"]
    rows = res["robots"]
    walk_s = np.array([r["walk_s"] for r in rows])
    held = (o.held_at >= 0) & (o.held_at < np.round(walk_s / CONTROL_DT))
    return {"rule": rule, "error_m": np.array([r["error_m"] for r in rows]),
            "fell": np.array([r["fell"] for r in rows]), "walk_s": walk_s,
            "held": int(held.sum()), "trace": np.array(o.trace), "goals": o.world_goals,
            "start": o.start, "seconds": res["seconds"]}


def figure(plain: dict, path: Path) -> None:
    """The plain walk's robots that end beyond 3 cm: their paths about the goal (start
    frame: ahead up, left left) and their distance to the goal over time, the steps where
    the operator asks for a turn on the spot in red."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr, goals, start = plain["trace"], plain["goals"], plain["start"]
    miss = np.flatnonzero(plain["error_m"] > ARRIVED_M)
    spin = spin_steps(tr)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.4))
    reach = np.zeros(3)  # cm: the farthest left/right, behind and ahead of any path
    for i in miss:
        k = int(round(plain["walk_s"][i] / CONTROL_DT))
        rel = 100 * to_world(tr[:k, i, :2] - goals[i], -start[i, 2])
        d = 100 * np.hypot(*(goals[i] - tr[:k, i, :2]).T)
        t = np.arange(k) * CONTROL_DT
        s = spin[:k, i]
        reach = np.maximum(reach, [np.abs(rel[:, 1]).max(), -rel[:, 0].min(),
                                   rel[:, 0].max()])
        a.plot(-rel[:, 1], rel[:, 0], lw=0.6, color="0.6")
        a.scatter(-rel[s, 1], rel[s, 0], s=1, color="tab:red")
        a.plot(-rel[-1, 1], rel[-1, 0], "k.", ms=4)
        b.plot(t, d, lw=0.6, color="0.6")
        b.scatter(t[s], d[s], s=1, color="tab:red")
    for c in (1, 2, 3):
        a.add_patch(plt.Circle((0, 0), c, fill=False, lw=0.8, color="k" if c == 3 else "0.6"))
    a.set_aspect("equal")  # every path whole, the 3 cm circle always in view
    side = max(reach[0], 5.0) + 1.0
    a.set_xlim(-side, side)
    a.set_ylim(-max(reach[1], 5.0) - 1.0, max(reach[2], 5.0) + 1.0)
    a.set_xlabel("to the right of the goal [cm]")
    a.set_ylabel("ahead of the goal [cm]")
    a.set_title(f"{len(miss)} robots ending beyond 3 cm (ends: dots)", fontsize=9)
    b.axhline(100 * ARRIVED_M, color="k", lw=0.8)
    b.set_xlabel("time [s]")
    b.set_ylabel("distance to the goal [cm]")
    b.set_ylim(0, 20)  # the last 20 cm of the approach and what follows
    b.set_title("red: asked to turn on the spot (forward 0, a yaw rate)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(walks: list[dict], robots: int, seed: int, goal_seed: int, limit: float | None,
           out: Path, seconds: float) -> str:
    plain = next(w for w in walks if w["rule"] == "plain")
    base = plain["error_m"] <= ARRIVED_M
    walked = np.round(plain["walk_s"] / CONTROL_DT).astype(int)
    tr, goals = plain["trace"], plain["goals"]
    entry = spin_entries(tr, goals, walked)
    motion = spin_motion(tr, goals, walked)
    rate = Tracker().rate_hz
    crabs = [crab_test(tr, walked, rate, w) for w in WINDOWS_S]
    brisk = [crab_test(tr, walked, rate, w, min_m=BRISK_M) for w in WINDOWS_S]
    miss = ~base
    steps = np.arange(len(tr))[:, None]
    dist = np.where(steps < walked[None], np.hypot(*(goals[None] - tr[:, :, :2]).transpose(
        2, 0, 1)), np.inf)
    came = miss & (dist.min(axis=0) <= ARRIVED_M)
    end_rel = np.array([to_world(tr[k - 1, i, :2] - goals[i], -plain["start"][i, 2])
                        for i, k in enumerate(walked)])
    ahead = miss & (end_rel[:, 0] > 0)
    cmd = (f"python results/goal_walk/approach/approach.py --robots {robots} --seed {seed}"
           + (f" --goal-seed {goal_seed}" if goal_seed != GOAL_SEED else "")
           + ("" if limit == WIRE_LIMIT else gw.wire_speed_flag(limit))
           + ("" if [w["rule"] for w in walks] == list(RULES) else
              "".join(f" --rule {w['rule']}" for w in walks[1:])) + f" --out {out}")
    rows = []
    for w in walks:
        hit = w["error_m"] <= ARRIVED_M
        w["within_3cm"] = float(hit.mean())
        w["paired_points"] = mean_ci(100.0 * (hit.astype(float) - base))
    lines = [
        f"Regenerate: `{cmd}`",
        f"Machine: {machine()}; {seconds:.0f} s. "
        f"Validation robots: env seeds {seed}..{seed + robots - 1} (goal seed {goal_seed}); "
        f"`policies/floor_command_goal` with `--clock-floor 0.5 --stop-hold"
        f"{gw.wire_speed_flag(limit)}`, the default tracker (10 Hz, 100 ms, 5 mm, 0.02 rad) "
        f"and operator. Paired: the operator − plain on the same robots, mean ± 95 % "
        f"interval.",
        "",
        "| operator | within 3 cm | − plain [points] | beyond 6 cm | mean distance at the "
        "end [cm] | robots held by the rule within their walk | falls |",
        "|---|---:|---:|---:|---:|---:|---:|"]
    for w in walks:
        m, h = w["paired_points"]
        lines.append(
            f"| {w['rule']} | {w['within_3cm']:.0%} | "
            f"{'' if w['rule'] == 'plain' else f'{m:+.0f} ± {h:.0f}'} | "
            f"{int(np.sum(w['error_m'] > FAR_M))} | {100 * w['error_m'].mean():.1f} | "
            f"{w['held'] if w['rule'] == 'behind' else ''} | {int(w['fell'].sum())} |")
    ever = ~np.isnan(entry)
    lines += [
        "",
        f"The plain walk: {int(ever.sum())} of {robots} robots are asked to turn on the spot "
        f"(forward 0, a yaw rate) at some step of their walk; {int(np.sum(base & ever))} of "
        f"them end within 3 cm, and {int(np.sum(base & ~ever))} of the {int(np.sum(~ever))} "
        f"never asked. Of the {int(miss.sum())} that end beyond 3 cm, {int(came.sum())} had "
        f"come within 3 cm of the goal at some step, and {int(ahead.sum())} end ahead of it "
        f"(past it, along the start heading).",
        "",
        "| first asked at [cm from the goal] | robots | end within 3 cm | beyond 6 cm |",
        "|---|---:|---:|---:|"]
    for lo, hi in zip(ENTRY_BINS_M[:-1], ENTRY_BINS_M[1:], strict=True):
        m = ever & (entry >= lo) & (entry < hi)
        rows.append({"from_m": lo, "to_m": None if np.isinf(hi) else hi,
                     "robots": int(m.sum()), "within_3cm": int(np.sum(m & base)),
                     "beyond_6cm": int(np.sum(m & (plain["error_m"] > FAR_M)))})
        name = f"{100 * lo:g}+" if np.isinf(hi) else f"{100 * lo:g}-{100 * hi:g}"
        lines.append(f"| {name} | {rows[-1]['robots']} | {rows[-1]['within_3cm']} | "
                     f"{rows[-1]['beyond_6cm']} |")
    if motion["steps"]:
        y, s, r = (motion[k] for k in ("yaw_rate_asked_way_rad_s", "speed_cm_s",
                                       "distance_rate_cm_s"))
        lines += [
            "",
            f"While asked to turn on the spot ({motion['steps']} steps of the plain walk, each "
            f"followed {motion['span_s']:g} s): yaw rate the way asked {y[0]:+.4f} ± "
            f"{y[1]:.4f} rad/s (the command asks 0.05); speed over the floor {s[0]:.2f} ± "
            f"{s[1]:.2f} cm/s; distance to the goal changing at {r[0]:+.2f} ± {r[1]:.2f} "
            f"cm/s."]
    lines += [
        "",
        "The crab: the course walked over the next window against the reported heading "
        "now, RMS over the looks, and what is left after the crab estimated from the "
        "window before is taken off it (`course`'s estimator, smoothing "
        f"{CRAB_GAIN:g} per report, displacements of {100 * COURSE_MIN_M:g} cm or more):",
        "",
        f"| window [s] | looks | course − heading [rad RMS] | after the estimate [rad RMS] "
        f"| looks moving {100 * BRISK_M:g} cm or more | course − heading | after the "
        f"estimate |",
        "|---:|---:|---:|---:|---:|---:|---:|"]

    def rms(v):
        return "" if v is None else f"{v:.3f}"

    for c, b in zip(crabs, brisk, strict=True):
        lines.append(f"| {c['window_s']:g} | {c['looks']} | {rms(c['heading_rms_rad'])} | "
                     f"{rms(c['estimate_rms_rad'])} | {b['looks']} | "
                     f"{rms(b['heading_rms_rad'])} | {rms(b['estimate_rms_rad'])} |")
    table = "\n".join(lines)
    write_report(out, "approach", table, {
        "command": cmd, "machine": platform.platform(), "seed": seed, "robots": robots,
        "goal_seed": goal_seed, "wire_speed_limit": limit,
        "settings": {"behind_m": BEHIND_M, "course_s": COURSE_S, "crab_gain": CRAB_GAIN,
                     "course_min_m": COURSE_MIN_M},
        "walks": [{"rule": w["rule"], "within_3cm": w["within_3cm"],
                   "paired_points": w["paired_points"],
                   "error_m": w["error_m"].round(5).tolist(),
                   "fell": w["fell"].tolist(), "held": w["held"],
                   "seconds": w["seconds"]} for w in walks],
        "spin_entry_m": [None if np.isnan(v) else round(float(v), 5) for v in entry],
        "misses": int(miss.sum()), "misses_that_came_within_3cm": int(came.sum()),
        "misses_ending_ahead": int(ahead.sum()),
        "spin_entries": rows, "spin_motion": motion, "crab": crabs,
        f"crab_moving_{100 * BRISK_M:g}cm": brisk})
    figure(plain, out / "approach.png")
    return table


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=500000)
    ap.add_argument("--goal-seed", type=int, default=GOAL_SEED)
    ap.add_argument("--wire-speed-limit", type=float, default=WIRE_LIMIT)
    ap.add_argument("--rule", action="append", choices=RULES,
                    help="operators beside plain (repeat; default all)")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.seed >= 900000:
        ap.error(f"--seed {a.seed} is a test seed: this probe chooses, so it walks "
                 f"validation robots only")
    if a.robots < 2:
        ap.error(f"--robots must be at least 2 (a paired interval), got {a.robots}")
    t0 = time.time()
    rules = ["plain"] + [r for r in (a.rule or RULES) if r != "plain"]
    walks = [walk(r, a.robots, a.seed, a.goal_seed, a.wire_speed_limit) for r in rules]
    report(walks, a.robots, a.seed, a.goal_seed, a.wire_speed_limit, a.out, time.time() - t0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
