"""What limits the heading at the goal: the gait's turn, or the chain's room to turn in.

    MUJOCO_GL=egl python -m rwd_env.experiments.turn_probe spin --robots 16 \
        --out results/goal_walk/turn --video
    python -m rwd_env.experiments.turn_probe room --out results/goal_walk/turn

Issue 28 asks the robot to end within 0.05 rad of the bearing from its start to its goal;
no controller has come within 0.26 rad (``results/goal_walk/targets/``). Two probes, no
policy and no choice in either:

``spin``: the open loop's turns past the pivot. ``rwd_env.gait.turn_scales``: up to a turn
of +-1 the inner side's amplitude shrinks to 0 (a pivot, the most the gait had turned);
past it the inner side runs its cycle backward, +-2 a turn on the spot. Each turn walks
``--robots`` randomised validation robots (env seeds 500000 + i) for ``--seconds`` s: the
yaw rate over the walk and over its first ``EARLY_S`` s, the most yaw reached toward the
turn, how far the yaw swings within a gait cycle (its RMS about its one-period running
mean), the roll and pitch (RMS over the walk), how far the torso went, and for how much of
the walk a yaw joint of the chain stood within ``LIMIT_NEAR`` of its range (the robot's
own). Then a spin to a heading: each robot turns on the spot (turn +-2) toward each of
``TARGETS`` until its true yaw is within ``HEADING_TARGET`` of it (an oracle's stop: the
true pose), then its wires are held ``HOLD_S`` s: how long it took, the heading error
after the hold, and how far the torso moved. Writes ``spin.{md,json,png}`` (the yaw and
roll traces); ``--video`` also ``spin.gif`` (one robot from above at ``VIDEO_TURNS``).

``room``: the chain's room to turn in, kinematically (``rwd_env.tether.yaw_room``: the
least and the most torso yaw over tether angles inside the joint ranges with the torso at
a floor point, level and at its home height, the chain not straight). Over a grid of the
goal region of ``goal_walk`` on the nominal model, and at every goal of the committed test
walks of the deployable stack (``--walks``; the randomisation leaves the chain's geometry
and joint ranges nominal, so that room is each robot's): the heading error no command can
get under there (the bearing's distance outside the room), set beside the stack's own (a
lower bound: 0 says only that the chain's geometry does not rule the bearing out), and
the stack's heading error by how far its goals lie off the start heading
(``BEARING_BINS``). Reads the committed walks; walks nothing. Writes
``room.{md,json,png}`` (the room over the region, the goals' bearings against it).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import VALIDATION_SEED, Controller, rollout
from rwd_env.experiments.report import machine, write_report
from rwd_env.params import CONTROL_DT

TURNS = (-2.0, -1.5, -1.0, 0.0, 1.0, 1.5, 2.0)
TARGETS = (-0.35, -0.2, 0.2, 0.35)  # rad, headings to spin to (the goals' bearings: +-0.35)
TARGET_MAX_S = 15.0  # s, the longest a spin to a heading may take
HOLD_S = 2.0  # s the wires are held after it
VIDEO_TURNS = (0.0, 1.0, 2.0)  # straight, the pivot, the spin
VIDEO_S = 15.0  # s of the GIF
EARLY_S = 5.0  # s, the span of the early yaw rate (the turn before the chain's room ends)
LIMIT_NEAR = 0.02  # rad: a tether joint this close to its range's end counts as at it
HEADING_TARGET = 0.05  # rad, issue 28's heading error at the goal
WALKS = ("results/goal_walk/wire_limit/test/hold/goal_walk.json",
         "results/goal_walk/wire_limit/test/more/hold/goal_walk.json")
BEARING_BINS = ((0.0, 0.1), (0.1, 0.2), (0.2, np.inf))  # rad, |bearing| of the goals
GRID_X = 13  # grid points along the start heading over the goal region
GRID_Y = 5  # and across it


def cycle_swing(yaw: np.ndarray, period: int) -> float:
    """RMS (rad) of a yaw trace (T,) about its running mean over one gait cycle of
    ``period`` steps, centred on each step that has a whole cycle around it (an odd
    period: the period's samples; an even one: period + 1 with the ends half weighted),
    so a periodic swing about any linear trend gives its own RMS; NaN without two cycles."""
    y = np.asarray(yaw, dtype=float)
    if len(y) < 2 * period + 1:
        return float("nan")
    if period % 2:
        w = np.ones(period)
    else:
        w = np.ones(period + 1)
        w[0] = w[-1] = 0.5
    mean = np.convolve(y, w / period, mode="valid")
    h = (len(w) - 1) // 2
    return float(np.sqrt(np.mean((y[h:h + len(mean)] - mean) ** 2)))


class _Watch(Controller):
    """The open loop, keeping the batched core to read each robot's joint range."""

    def __init__(self):
        super().__init__(None)
        self.core = None

    def bind(self, core) -> None:
        self.core = core


def spin(robots: int, seconds: float, turns=TURNS, walking_scale: float = 1.0) -> list[dict]:
    """One row per turn: means (and sd) over the robots; with each robot's yaw and roll
    trace every 0.1 s under ``"trace"``."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.gait import plan_gait
    from rwd_env.model import load_model
    from rwd_env.tether import is_yaw

    yaw_joint = is_yaw(load_model("floor"))
    seeds = [VALIDATION_SEED + i for i in range(robots)]
    steps = int(round(seconds / CONTROL_DT))
    early = int(round(EARLY_S / CONTROL_DT))
    every = int(round(0.1 / CONTROL_DT))
    period = int(round(plan_gait(walking_scale=walking_scale).period / CONTROL_DT))
    rows = []
    for turn in turns:
        rec: dict[str, list] = {"yaw": [], "roll": [], "pitch": [], "near": [], "alive": []}
        ctrl = _Watch()

        def on_step(t, info, ended, rec=rec, ctrl=ctrl):
            rng = np.array([p.rwd_joint_range for p in ctrl.core.params])
            ang = np.abs(np.asarray(info["tether_angles"])[:, yaw_joint])
            rec["near"].append((ang >= rng[:, None] - LIMIT_NEAR).any(axis=1))
            rec["alive"].append(~np.asarray(ended))
            for k in ("yaw", "roll", "pitch"):
                rec[k].append(np.asarray(info[k], dtype=float).copy())

        cfg = EnvConfig(task="floor", domain_randomization=True, walking_scale=walking_scale,
                        turn=turn)
        r = rollout(cfg, steps, seeds=seeds, controller=ctrl, paths=True, on_step=on_step)
        n = np.array([e["steps"] for e in r["episodes"]])
        yaw = np.unwrap(np.array(rec["yaw"]), axis=0)
        roll, pitch = np.array(rec["roll"]), np.array(rec["pitch"])
        near = np.array(rec["near"])
        sign = np.sign(turn) if turn else 1.0
        per = []
        for i, k in enumerate(n):
            y = yaw[:k, i] - yaw[0, i]
            e = min(early, k) - 1
            path = np.asarray(r["paths"][i])[:k + 1]
            per.append({"seed": seeds[i], "steps": int(k),
                        "yaw_rate_rad_s": float(y[-1] / ((k - 1) * CONTROL_DT)),
                        "early_yaw_rate_rad_s": float(y[e] / (e * CONTROL_DT)),
                        "most_yaw_rad": float(sign * (sign * y).max()),
                        "end_yaw_rad": float(y[-1]),
                        "cycle_swing_rad": cycle_swing(y, period),
                        "roll_rms_rad": float(np.sqrt(np.mean(roll[:k, i] ** 2))),
                        "pitch_rms_rad": float(np.sqrt(np.mean(pitch[:k, i] ** 2))),
                        "moved_cm": float(100 * np.hypot(*(path[-1] - path[0]))),
                        "at_limit": float(near[:k, i].mean()),
                        "fell": bool(r["episodes"][i]["fell"])})
        row = {"turn": turn, "walking_scale": walking_scale, "robots": per}
        for key in ("yaw_rate_rad_s", "early_yaw_rate_rad_s", "most_yaw_rad",
                    "cycle_swing_rad", "roll_rms_rad",
                    "pitch_rms_rad", "moved_cm", "at_limit"):
            v = np.array([p[key] for p in per])
            row[key], row[key + "_sd"] = float(v.mean()), float(v.std())
        row["falls"] = int(sum(p["fell"] for p in per))
        row["trace"] = {"t_s": (np.arange(0, steps, every) * CONTROL_DT).round(3).tolist(),
                        "yaw_rad": (yaw[::every] - yaw[0]).round(4).T.tolist(),
                        "roll_rad": roll[::every].round(4).T.tolist()}
        rows.append(row)
        print(f"turn {turn:+g}: yaw rate {row['yaw_rate_rad_s']:+.4f} rad/s "
              f"(first {EARLY_S:g} s {row['early_yaw_rate_rad_s']:+.4f}), roll RMS "
              f"{row['roll_rms_rad']:.3f}, at a limit {row['at_limit']:.2f}", flush=True)
    return rows


def spin_to(robots: int, targets=TARGETS, tol: float = HEADING_TARGET,
            max_s: float = TARGET_MAX_S, hold_s: float = HOLD_S) -> list[dict]:
    """One row per target heading (rad, + left): each robot spins toward it until its true
    yaw is within ``tol``, then the sim holds its last wire command ``hold_s`` s."""
    import gymnasium as gym

    from rwd_env import FLOOR_ENV_ID
    from rwd_env.operator import wrap

    seeds = [VALIDATION_SEED + i for i in range(robots)]
    rows = []
    for target in targets:
        per = []
        for s in seeds:
            env = gym.make(FLOOR_ENV_ID, turn=2.0 * np.sign(target),
                           domain_randomization=True).unwrapped
            env.reset(seed=s)
            core = env.core
            p0, y0 = core.start_pos[0, :2].copy(), float(core.heading[0])
            zero = np.zeros(env.action_space.shape, np.float32)
            k, reached, ended, info = 0, False, None, {}
            while k < int(round(max_s / CONTROL_DT)):
                _, _, term, _, info = env.step(zero)
                k += 1
                if term:  # a fall, the chain straight, a wire's limit
                    ended = str(np.ravel(info["termination"])[0])
                    break
                if abs(float(wrap(float(np.ravel(info["yaw"])[0]) - y0 - target))) < tol:
                    reached = True
                    break
            held = np.ravel(info["wire_command"])[None].copy()
            for _ in range(int(round(hold_s / CONTROL_DT))) if ended is None else ():
                core.sim.step(held)
            yaw = float(core.sim.torso_rpy()[0, 2])
            pos = core.sim.torso_pos()[0, :2]
            per.append({"seed": s, "reached": reached, "ended": ended,
                        "time_s": k * CONTROL_DT,
                        "error_rad": float(wrap(yaw - y0 - target)),
                        "moved_cm": float(100 * np.hypot(*(pos - p0)))})
            env.close()
        err = np.abs([p["error_rad"] for p in per])
        rows.append({"target_rad": target, "robots": per,
                     "reached": int(sum(p["reached"] for p in per)),
                     "within_after_hold": int(np.sum(err <= tol)),
                     "error_rad": float(err.mean()),
                     "time_s": float(np.mean([p["time_s"] for p in per])),
                     "moved_cm": float(np.mean([p["moved_cm"] for p in per])),
                     "moved_max_cm": float(np.max([p["moved_cm"] for p in per])),
                     "ended": int(sum(p["ended"] is not None for p in per))})
        print(f"spin to {target:+g} rad: {rows[-1]['within_after_hold']}/{robots} within "
              f"{tol:g} rad after the hold, moved {rows[-1]['moved_cm']:.1f} cm", flush=True)
    return rows


def spin_report(rows: list[dict], robots: int, seconds: float, wall: float, cmd: str,
                to: list[dict] | None = None) -> str:
    """The spin table and what it says."""
    from rwd_env.gait import plan_gait

    period = plan_gait(walking_scale=rows[0]["walking_scale"]).period
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; {wall:.0f} s. The open loop (no policy) at walking "
             f"scale {rows[0]['walking_scale']:g} on {robots} randomised validation robots "
             f"(env seeds {VALIDATION_SEED}..{VALIDATION_SEED + robots - 1}), each walk "
             f"{seconds:g} s; mean (sd) over the robots. A turn of +-1 is the pivot (the "
             f"inner side still); past it the inner side runs its cycle backward, +-2 a "
             f"turn on the spot (`rwd_env.gait.turn_scales`). Yaw is against the start "
             f"heading, + left; the most yaw is the largest reached toward the turn (left "
             f"at 0); at a limit: the share of the walk a yaw joint of the chain stood "
             f"within {LIMIT_NEAR:g} rad of its range's end; the swing in a cycle: the "
             f"yaw's RMS about its running mean over one gait cycle ({period:.2f} s).", "",
             f"| turn | yaw rate over the walk [rad/s] | over the first {EARLY_S:g} s "
             f"[rad/s] | most yaw [rad] | swing in a cycle [rad] | roll RMS [rad] | "
             f"pitch RMS [rad] | moved [cm] | at a limit | falls |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['turn']:+g} | {r['yaw_rate_rad_s']:+.4f} ({r['yaw_rate_rad_s_sd']:.4f}) | "
            f"{r['early_yaw_rate_rad_s']:+.4f} ({r['early_yaw_rate_rad_s_sd']:.4f}) | "
            f"{r['most_yaw_rad']:+.3f} ({r['most_yaw_rad_sd']:.3f}) | "
            f"{r['cycle_swing_rad']:.3f} ({r['cycle_swing_rad_sd']:.3f}) | "
            f"{r['roll_rms_rad']:.3f} ({r['roll_rms_rad_sd']:.3f}) | "
            f"{r['pitch_rms_rad']:.3f} ({r['pitch_rms_rad_sd']:.3f}) | "
            f"{r['moved_cm']:.1f} ({r['moved_cm_sd']:.1f}) | {r['at_limit']:.2f} | "
            f"{r['falls']} |")
    by = {r["turn"]: r for r in rows}
    best = max((r for r in rows if r["turn"]), key=lambda r: abs(r["yaw_rate_rad_s"]))
    lines += ["", f"The fastest turn over the walk is {best['turn']:+g}, "
                  f"{best['yaw_rate_rad_s']:+.4f} rad/s."]
    if 0.0 in by:
        lines[-1] += (f" The straight gait (turn 0) itself yaws "
                      f"{by[0.0]['early_yaw_rate_rad_s']:+.4f} rad/s over its first "
                      f"{EARLY_S:g} s and swings {by[0.0]['cycle_swing_rad']:.3f} rad (RMS) "
                      f"in each cycle.")
    for t in (1.0, -1.0):
        if t in by and 2 * t in by:
            p, s = by[t], by[2 * t]
            lines[-1] += (f" Turning {'left' if t > 0 else 'right'}, the spin against the "
                          f"pivot: {s['yaw_rate_rad_s']:+.4f} against "
                          f"{p['yaw_rate_rad_s']:+.4f} rad/s over the walk, "
                          f"{s['early_yaw_rate_rad_s']:+.4f} against "
                          f"{p['early_yaw_rate_rad_s']:+.4f} over its first {EARLY_S:g} s, "
                          f"roll RMS {s['roll_rms_rad']:.3f} against "
                          f"{p['roll_rms_rad']:.3f} rad.")
    if to:
        from rwd_env.operator import ARRIVED_M

        lines += ["", f"Spinning to a heading (turn +-2 toward it until the true yaw is within "
                      f"{HEADING_TARGET:g} rad, at most {TARGET_MAX_S:g} s; then the wires "
                      f"held {HOLD_S:g} s; the same robots):", "",
                  "| target heading [rad] | reached | within after the hold | mean heading "
                  "error after it [rad] | time to turn [s] | torso moved, mean / most [cm] "
                  "| episodes ended (a fall, the chain straight) |",
                  "|---:|---:|---:|---:|---:|---:|---:|"]
        lines += [f"| {r['target_rad']:+g} | {r['reached']}/{robots} | "
                  f"{r['within_after_hold']}/{robots} | {r['error_rad']:.3f} | "
                  f"{r['time_s']:.1f} | {r['moved_cm']:.1f} / {r['moved_max_cm']:.1f} | "
                  f"{r['ended']} |" for r in to]
        moved = np.mean([r["moved_cm"] for r in to])
        lines += ["", f"Over the targets a spin moves the torso {moved:.1f} cm on average, "
                      f"against the {ARRIVED_M * 100:g} cm a goal is reached within."]
    return "\n".join(lines)


def spin_figure(rows: list[dict], path: Path) -> None:
    """Yaw (top) and roll (bottom) against time per turn: the robots' median and their
    10-90 % band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for r in rows:
        t = np.array(r["trace"]["t_s"])
        for a, key in zip(ax, ("yaw_rad", "roll_rad"), strict=True):
            v = np.array(r["trace"][key], dtype=float)  # (robots, T)
            line, = a.plot(t, np.median(v, axis=0), label=f"turn {r['turn']:+g}")
            a.fill_between(t, np.percentile(v, 10, axis=0), np.percentile(v, 90, axis=0),
                           color=line.get_color(), alpha=0.15)
    ax[0].set_ylabel("yaw from the start heading [rad]")
    ax[1].set_ylabel("roll [rad]")
    ax[1].set_xlabel("time [s]")
    ax[0].legend(ncol=3, fontsize=8)
    ax[0].set_title("The open loop's turns past the pivot (median, 10-90 % band)")
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def video(path: Path, turns=VIDEO_TURNS, seconds: float = VIDEO_S,
          seed: int = VALIDATION_SEED) -> Path | None:
    """A GIF of one robot (validation seed ``seed``) under each turn side by side, seen
    from above by a camera fixed over its start (yaw and travel show against the floor),
    every 10th step, labelled; None with a message where rendering is not available."""
    try:
        import imageio.v2 as imageio
        import mujoco
        from PIL import Image, ImageDraw

        from rwd_env.envs.config import EnvConfig
    except ImportError as e:
        print(f"video skipped: {e}")
        return None
    steps = int(round(seconds / CONTROL_DT))
    views = []
    try:
        for turn in turns:
            ctrl, frames, hold = _Watch(), [], {}

            def grab(t, info, ended, ctrl=ctrl, frames=frames, hold=hold, turn=turn):
                if t % 10 and not ended[0]:
                    return
                core = ctrl.core
                if "r" not in hold:
                    hold["r"] = mujoco.Renderer(core.models[0], 200, 200)
                    cam = mujoco.MjvCamera()
                    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
                    cam.lookat[:] = [*core.start_pos[0, :2], 0.1]
                    cam.distance, cam.azimuth, cam.elevation = 0.9, 180.0, -75.0
                    hold["cam"], hold["p0"] = cam, core.start_pos[0, :2].copy()
                    hold["y0"] = float(core.heading[0])
                hold["d"] = core.sim.data(0, hold.get("d"))
                hold["r"].update_scene(hold["d"], hold["cam"])
                img = Image.fromarray(hold["r"].render())
                draw = ImageDraw.Draw(img)
                draw.rectangle((0, 0, 200, 26), fill=(0, 0, 0))
                pos = core.sim.torso_pos()[0, :2]
                yaw = float(np.ravel(info["yaw"])[0]) - hold["y0"]
                draw.text((4, 2), f"turn {turn:+g}  t {(t + 1) * CONTROL_DT:4.1f} s",
                          fill="white")
                draw.text((4, 13), f"yaw {yaw:+.2f} rad  moved "
                          f"{100 * np.hypot(*(pos - hold['p0'])):.1f} cm", fill="white")
                frames.append(np.asarray(img))

            cfg = EnvConfig(task="floor", domain_randomization=True, turn=turn)
            rollout(cfg, steps, seeds=[seed], controller=ctrl, on_step=grab)
            if "r" in hold:
                hold["r"].close()
            views.append(frames)
    except Exception as e:  # rendering needs EGL or OSMesa
        print(f"video skipped: {e}")
        return None
    n = max(len(v) for v in views)
    frames = [np.concatenate([v[min(i, len(v) - 1)] for v in views], axis=1) for i in range(n)]
    imageio.mimsave(path, frames, duration=0.2, loop=0)
    return path


def outside(bearing: np.ndarray, room: np.ndarray) -> np.ndarray:
    """The heading error (rad) no heading inside ``room`` (n, 2: least, most yaw) gets
    under for ``bearing`` (n,): 0 inside, else the distance to the nearer end; NaN where
    the room is unknown."""
    b = np.asarray(bearing, dtype=float)
    lo, hi = room[:, 0], room[:, 1]
    return np.where(np.isnan(lo) | np.isnan(hi), np.nan,
                    np.maximum(np.maximum(lo - b, b - hi), 0.0))


def room(walks, starts: int = 6) -> dict:
    """The room over a grid of the goal region and at each committed goal, with the
    goal's bearing and the stack's heading error there. The nominal model's room is every
    robot's: the randomisation (``RandomizationRanges``) draws the chain's start angles,
    masses and damping, not its joint ranges, link lengths or outlet."""
    from rwd_env.experiments.goal_pair import load_walk
    from rwd_env.model import load_model
    from rwd_env.operator import GOAL_FAR, GOAL_LATERAL, GOAL_NEAR, goal_room
    from rwd_env.params import PhysicsParams
    from rwd_env.tether import TAUT_SLACK, yaw_room

    span = goal_room()
    model = load_model("floor")
    xs = np.linspace(0.0, GOAL_FAR * span, GRID_X)
    ys = np.linspace(-GOAL_LATERAL, GOAL_LATERAL, GRID_Y)
    grid = np.array([[x, y] for x in xs for y in ys])
    grid_room = yaw_room(model, grid, TAUT_SLACK, starts=starts)
    # the home lay's own room at the start: a local search from it alone
    home = yaw_room(model, np.zeros((1, 2)), TAUT_SLACK, starts=2)[0]
    rows = []
    for w in walks:
        rows += load_walk(Path(w))
    pts = np.array([r["goal"] for r in rows], dtype=float)
    order = np.lexsort((pts[:, 1], pts[:, 0]))  # neighbours in turn: the warm start helps
    rm = np.empty((len(rows), 2))
    rm[order] = yaw_room(model, pts[order], TAUT_SLACK, starts=starts)
    bearing = np.arctan2(pts[:, 1], pts[:, 0])
    bound = outside(bearing, rm)
    goals = [{"seed": r["seed"], "goal": r["goal"], "room_rad": rm[i].tolist(),
              "bearing_rad": float(bearing[i]), "bound_rad": float(bound[i]),
              "error_m": r["error_m"], "heading_error_rad": r["heading_error_rad"],
              "fell": r["fell"]} for i, r in enumerate(rows)]
    return {"walking_room_m": span, "goal_near": GOAL_NEAR, "goal_far": GOAL_FAR,
            "goal_lateral_m": GOAL_LATERAL, "joint_range_rad": PhysicsParams().rwd_joint_range,
            "grid": grid.tolist(), "grid_room_rad": grid_room.tolist(),
            "home_lay_room_rad": home.tolist(), "goals": goals}


def room_report(res: dict, walks, wall: float, cmd: str) -> str:
    """The room table and what it says."""
    from rwd_env.operator import ARRIVED_M

    g = res["goals"]
    bound = np.array([x["bound_rad"] for x in g])
    known = ~np.isnan(bound)
    within = np.array([x["error_m"] <= ARRIVED_M and not x["fell"] for x in g])
    hd = np.array([x["heading_error_rad"] for x in g])
    grid, gr = np.array(res["grid"]), np.array(res["grid_room_rad"])
    start = gr[np.argmin(np.hypot(*grid.T))]
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; {wall:.0f} s. Kinematic (`rwd_env.tether.yaw_room`): "
             f"the least and the most torso yaw over tether angles inside the joint ranges, "
             f"the torso at the point, level, at its home height, the chain not straight; "
             f"yaw against the start heading, + left. Goals: every robot of "
             + ", ".join(f"`{w}`" for w in walks)
             + f" ({len(g)} robots, test seeds, the deployable stack's walks; the "
             f"randomisation draws neither the chain's joint ranges, +-"
             f"{res['joint_range_rad']:g} rad, nor its geometry, so the nominal room is "
             f"each robot's). The bound is the bearing's distance outside the room at the "
             f"goal: no command ends with less heading error there (a lower bound; 0 says "
             f"only that the chain does not rule the bearing out). The room counts any lay "
             f"found, also one the chain would have to fold over into.", "",
             "| | robots | value |", "|---|---:|---:|",
             f"| the chain's yaw room at the start (nominal model) | | "
             f"{start[0]:+.3f} to {start[1]:+.3f} rad |",
             f"| the same, searched from the home lay alone (the lay the chain starts in) | | "
             f"{res['home_lay_room_rad'][0]:+.3f} to {res['home_lay_room_rad'][1]:+.3f} rad |",
             f"| goals whose bearing lies in the room (bound 0) | {len(g)} | "
             f"{int(np.sum(bound[known] == 0))} |",
             f"| goals whose bound exceeds the target's {HEADING_TARGET:g} rad | {len(g)} | "
             f"{int(np.sum(bound[known] > HEADING_TARGET))} |",
             f"| goals no start of the optimiser reached | {len(g)} | "
             f"{int(np.sum(~known))} |",
             f"| the bound's mean, robots ending within {ARRIVED_M * 100:g} cm | "
             f"{int(within.sum())} | {np.nanmean(bound[within]):.3f} rad |",
             f"| the stack's heading error there | {int(within.sum())} | "
             f"{hd[within].mean():.3f} rad |"]
    bearing = np.abs([x["bearing_rad"] for x in g])
    for lo, hi in BEARING_BINS:
        sel = within & (bearing >= lo) & (bearing < hi)
        span = f"{lo:g}-{hi:g} rad" if np.isfinite(hi) else f"{lo:g} rad or more"
        lines.append(f"| the stack's heading error there, goals {span} off the start "
                     f"heading | {int(sel.sum())} | "
                     + (f"{hd[sel].mean():.3f} rad |" if sel.any() else "|"))
    lines += ["",
             "The room over the goal region (nominal model), least / most yaw [rad], rows "
             "along the start heading, columns across it:", "",
             "| ahead [m] | " + " | ".join(f"{y * 100:+.1f} cm" for y in
                                          sorted(set(grid[:, 1]))) + " |",
             "|---:|" + "---:|" * len(set(grid[:, 1]))]
    ys = sorted(set(grid[:, 1]))
    for x in sorted(set(grid[:, 0])):
        cells = []
        for y in ys:
            k = int(np.argmin(np.hypot(grid[:, 0] - x, grid[:, 1] - y)))
            cells.append(f"{gr[k, 0]:+.2f} / {gr[k, 1]:+.2f}")
        lines.append(f"| {x:.3f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def room_figure(res: dict, path: Path) -> None:
    """Left: the most yaw to the left and to the right over the goal region; right: each
    goal's bearing against its room, and the stack's heading error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid, gr = np.array(res["grid"]), np.array(res["grid_room_rad"])
    g = res["goals"]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
    x = 100 * grid[:, 0]
    ax[0].plot(x[grid[:, 1] == 0], gr[grid[:, 1] == 0, 1], "C0-o", ms=3,
               label="most yaw left, on the start line")
    ax[0].plot(x[grid[:, 1] == 0], gr[grid[:, 1] == 0, 0], "C3-o", ms=3,
               label="most yaw right, on the start line")
    for y0, st in ((grid[:, 1].min(), ":"), (grid[:, 1].max(), "--")):
        s = grid[:, 1] == y0
        ax[0].plot(x[s], gr[s, 1], "C0" + st, lw=1, label=f"left, {100 * y0:+.0f} cm aside")
        ax[0].plot(x[s], gr[s, 0], "C3" + st, lw=1, label=f"right, {100 * y0:+.0f} cm aside")
    near = res["goal_near"] * res["walking_room_m"] * 100
    ax[0].axvspan(near, res["goal_far"] * res["walking_room_m"] * 100, color="0.9",
                  label="where goals are drawn")
    ax[0].set_xlabel("ahead of the start [cm]")
    ax[0].set_ylabel("torso yaw the chain allows [rad]")
    ax[0].legend(fontsize=7)
    ax[0].grid(alpha=0.3)
    b = np.array([q["bearing_rad"] for q in g])
    rm = np.array([q["room_rad"] for q in g])
    order = np.argsort(b)
    k = np.arange(len(g))
    ax[1].vlines(k, rm[order, 0], rm[order, 1], color="0.75", lw=1, label="the chain's room")
    ax[1].plot(k, b[order], "k.", ms=3, label="the goal's bearing")
    ax[1].set_ylim(-1.6, 1.6)
    ax[1].set_xlabel("goals, by bearing")
    ax[1].set_ylabel("yaw [rad]")
    ax[1].set_title("The chain's room at each committed goal")
    ax[1].legend(fontsize=8, loc="lower right")
    ax[1].grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.turn_probe",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    sp = sub.add_parser("spin", help="the open loop's turns past the pivot")
    sp.add_argument("--robots", type=int, default=16)
    sp.add_argument("--seconds", type=float, default=30.0, help="s per walk at most")
    sp.add_argument("--out", type=Path, default=Path("results/goal_walk/turn"))
    sp.add_argument("--video", action="store_true",
                    help=f"also spin.gif: one robot at turns {VIDEO_TURNS} from above")
    rp = sub.add_parser("room", help="the chain's yaw room over the goals")
    rp.add_argument("--walks", nargs="+", default=list(WALKS),
                    help="goal walk JSONs whose goals to bound")
    rp.add_argument("--starts", type=int, default=6, help="optimiser starts per extreme")
    rp.add_argument("--out", type=Path, default=Path("results/goal_walk/turn"))
    a = ap.parse_args(argv)
    t0 = time.time()
    if a.what == "spin":
        if a.robots < 2 or not a.seconds > EARLY_S:
            ap.error(f"need --robots >= 2 and --seconds > {EARLY_S:g}, got {a.robots}, "
                     f"{a.seconds}")
        rows = spin(a.robots, a.seconds)
        to = spin_to(a.robots)
        cmd = (f"python -m rwd_env.experiments.turn_probe spin --robots {a.robots} "
               f"--seconds {a.seconds:g} --out {a.out}" + (" --video" if a.video else ""))
        table = spin_report(rows, a.robots, a.seconds, time.time() - t0, cmd, to)
        write_report(a.out, "spin", table, {"command": cmd, "machine": machine(),
                                            "seconds": a.seconds, "rows": rows,
                                            "spin_to": to})
        spin_figure(rows, a.out / "spin.png")
        if a.video:
            video(a.out / "spin.gif")
        return 0
    if a.starts < 2:
        ap.error(f"need --starts >= 2, got {a.starts}")
    res = room(a.walks, a.starts)
    cmd = (f"python -m rwd_env.experiments.turn_probe room --walks {' '.join(a.walks)} "
           f"--starts {a.starts} --out {a.out}")
    table = room_report(res, a.walks, time.time() - t0, cmd)
    write_report(a.out, "room", table, {"command": cmd, "machine": machine(), **res})
    room_figure(res, a.out / "room.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
