"""The floor task's room, the layouts searched for more of it, and the tether's share of balance.

    python -m rwd_env.experiments.floor_room room --out results/floor_room
    python -m rwd_env.experiments.floor_room tether-share --out results/floor_room

``room``: for each candidate lay of the chain, the walking room (``rwd_env.tether.
walking_room``: how far the torso can go along its start heading, within +-2 cm of its
start line, heading held, inside the joint ranges, before the slack drops below the
env's ``tether_taut_slack``), and the calibrated open loop on it: its 30 s walk on nominal
physics (the paper's floor experiment: 21-39 cm, upright, >= 4 tether joints moving
> 0.2 rad) and over randomised robots (falls, how many reach the chain's end and when).
Writes ``room.{md,json}`` and ``layouts.png`` (the start poses from above, with the lay
at the room's end).

``tether-share``: the open loop with the chain as modelled against an ideal chain (no
link mass, damping, friction or joint limits) and with each of the four restored on
its own: roll and pitch RMS, the time to fall, progress; nominal and randomised physics.
Writes ``tether_share.{md,json,png}``.

``reward``: the return of an ideal walk over the room at several speeds, undiscounted and
discounted: why the floor task's reward still pays for speed when the room is fixed.
Writes ``reward.{md,json}``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np

from rwd_env import names
from rwd_env.envs.config import TAUT_SLACK, EnvConfig
from rwd_env.evaluation import VALIDATION_SEED, rollout
from rwd_env.experiments.calibration import ACCEPT_PROGRESS_M, TETHER_CHANGE_RAD
from rwd_env.experiments.report import machine, write_report
from rwd_env.model import load_model, sample_params
from rwd_env.params import CONTROL_DT, PhysicsParams
from rwd_env.tether import (
    DEFAULT_LAYOUT,
    MIN_START_DRAW,
    START_MARGIN,
    TETHER_LAYOUTS,
    TetherLayout,
    register_layout,
    walking_room,
)

STEPS = int(round(30.0 / CONTROL_DT))  # the paper's 30 s walk
MIN_JOINTS_MOVED = 4  # tether joints moving > TETHER_CHANGE_RAD (the paper's Fig. 12 shows 6)
SEARCH_FOLDS = (0.8, 0.9, 1.0, 1.05, 1.1, 1.15)  # rad, the S-curve's yaw-joint angle
RANGE_SWEEP = (0.8, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5707963267948966)  # rad, tether joint range


def candidates() -> list[TetherLayout]:
    """The lays searched: the S-curve (+a, -a, -a, +a on the yaw joints 1, 4, 5, 7) folded
    to each of ``SEARCH_FOLDS``, outlet behind-right; and its mirror, outlet behind-left.
    (A planar grid over every lay of the four yaw joints with the heading held, 0.1 rad
    apart inside +-1.2 rad, finds none with more room than the S-curve of the same
    fold: its segments 0.52, 0.17, 0.35 and 0.51 m long unfold from it straight ahead.)"""
    out = []
    for a in SEARCH_FOLDS:
        for sign, side in ((1, "right"), (-1, "left")):
            ang = (sign * a, 0.0, 0.0, -sign * a, -sign * a, 0.0, sign * a)
            have = [lay for lay in TETHER_LAYOUTS.values() if lay.start_angles == ang]
            out.append(have[0] if have else register_layout(TetherLayout(
                f"s_curve_{a:.2f}_{side}", ang,
                f"S-curve folded to {a} rad, outlet behind-{side}")))
    return out


def _layout_figure(path: Path, rows: list[dict], params: PhysicsParams) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    show = [r for r in rows if r["shown"]]
    fig, axes = plt.subplots(1, len(show), figsize=(6.0 * len(show), 3.3), squeeze=False)
    for ax, r in zip(axes[0], show, strict=True):
        m = load_model("floor", params, tether_layout=r["layout"])
        for angles, style, label in ((r["start_angles_rad"], "-", "start"),
                                     (r["room_angles_rad"], "--", "room's end")):
            pts, box = _chain_xy(m, np.array(angles))
            ax.plot(pts[:, 0], pts[:, 1], style, marker="o", ms=3, color="tab:blue"
                    if style == "-" else "tab:orange", label=f"chain at {label}")
            ax.fill(box[:, 0], box[:, 1], alpha=0.35 if style == "-" else 0.15,
                    color="tab:green" if style == "-" else "tab:orange")
        ax.plot(*pts[0], "s", color="saddlebrown", ms=9, label="outlet (joint 1)")
        ax.annotate("", xy=(0.25, 0), xytext=(0.0, 0),
                    arrowprops={"arrowstyle": "->", "color": "k"})
        ax.axhspan(-0.02, 0.02, color="grey", alpha=0.15, label="start line +-2 cm")
        ax.set_aspect("equal")
        ax.set_title(f"{r['layout']}: room {r['room_m'] * 100:.1f} cm\n"
                     f"open loop 30 s: {r['nominal_progress_m'] * 100:.1f} cm")
        ax.set_xlabel("x [m] (start heading)")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="lower right")
    fig.suptitle("Tether layouts from above: the start pose and the lay at the room's end")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _chain_xy(m: mujoco.MjModel, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(joint positions 1..7 and the torso frame (8, 2), torso box outline (5, 2)) from
    above for tether ``angles``, legs at home."""
    d = mujoco.MjData(m)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)
    d.qpos[:] = m.key_qpos[key]
    for jn, v in zip(names.RWD_JOINTS, angles, strict=True):
        d.qpos[m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn)]] = v
    mujoco.mj_kinematics(m, d)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b)
           for b in (*names.RWD_LINKS, names.TORSO)]
    pts = d.xpos[ids, :2].copy()
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, names.TORSO_GEOM)
    sx, sy = m.geom_size[g, :2]
    corners = np.array([[sx, sy, 0], [sx, -sy, 0], [-sx, -sy, 0], [-sx, sy, 0], [sx, sy, 0]])
    box = (d.geom_xpos[g] + corners @ d.geom_xmat[g].reshape(3, 3).T)[:, :2]
    return pts, box


def room(out: Path, episodes: int = 20) -> dict:
    """Room and open loop on every candidate layout; the figure of today's and the best."""
    t0 = time.time()
    base = PhysicsParams()
    seeds = list(range(VALIDATION_SEED, VALIDATION_SEED + episodes))
    rows = []
    for lay in candidates():
        m = load_model("floor", base, tether_layout=lay.name)
        r = walking_room(m, TAUT_SLACK)
        free = EnvConfig(task="floor", tether_layout=lay.name, tether_taut_slack=0.0)
        nom = rollout(free, STEPS, params=[base])["episodes"][0]
        rand = rollout(replace(free, domain_randomization=True), STEPS, seeds=seeds)["episodes"]
        taut = rollout(replace(free, domain_randomization=True, tether_taut_slack=TAUT_SLACK),
                       STEPS, seeds=seeds)["episodes"]
        moved = int((np.array(nom["tether_end_change_rad"]) > TETHER_CHANGE_RAD).sum())
        reached = [e for e in taut if e["reached_chain"]]
        row = {
            "layout": lay.name, "start_angles_rad": list(lay.start_angles),
            "room_m": r["room_m"], "room_angles_rad": r["angles_rad"],
            "start_slack_m": r["start_slack_m"],
            "nominal_progress_m": nom["progress_m"], "nominal_fell": bool(nom["fell"]),
            "nominal_joints_moved": moved,
            "random_progress_m": float(np.mean([e["progress_m"] for e in rand])),
            "random_falls": int(sum(e["fell"] for e in rand)),
            "random_reached_chain": len(reached),
            "random_time_to_chain_s": (float(np.mean([e["steps"] * CONTROL_DT
                                                      for e in reached]))
                                       if reached else None),
        }
        row["walks"] = bool(ACCEPT_PROGRESS_M[0] <= nom["progress_m"] <= ACCEPT_PROGRESS_M[1]
                            and not nom["fell"] and row["random_falls"] == 0
                            and moved >= MIN_JOINTS_MOVED)
        # outward start randomisation left to the most folded joint
        row["start_draw_rad"] = float(base.rwd_joint_range - START_MARGIN
                                      - np.abs(lay.start_angles).max())
        row["chosen_if"] = row["walks"] and row["start_draw_rad"] >= MIN_START_DRAW - 1e-9
        rows.append(row)
        print(f"{lay.name}: room {r['room_m']:.3f} m, 30 s {nom['progress_m']:.3f} m, "
              f"moved {moved}, random falls {row['random_falls']}", flush=True)
    ok = [r for r in rows if r["chosen_if"]]
    best = max(ok, key=lambda r: r["room_m"]) if ok else None
    for r in rows:
        r["shown"] = r["layout"] == "s_curve" or (best is not None
                                                        and r["layout"] == best["layout"])
    out.mkdir(parents=True, exist_ok=True)
    _layout_figure(out / "layouts.png", rows, base)
    cmd = f"python -m rwd_env.experiments.floor_room room --out {out}"
    lines = [
        f"Regenerate: `{cmd}`",
        f"Machine: {machine()}; {time.time() - t0:.0f} s. "
        f"Nominal physics for the room and the 30 s walk; randomised: validation seeds "
        f"{seeds[0]}..{seeds[-1]} (the same robots on every layout).",
        "",
        f"Room: how far the torso can go along its start heading (within +-2 cm of its "
        f"start line, heading held, level, at its start height, joints inside +-"
        f"{base.rwd_joint_range} rad) before the slack is below {TAUT_SLACK} m "
        f"(`rwd_env.tether.walking_room`). A layout walks if its nominal open loop goes "
        f"{ACCEPT_PROGRESS_M[0] * 100:.0f}-{ACCEPT_PROGRESS_M[1] * 100:.0f} cm in 30 s "
        f"upright with >= {MIN_JOINTS_MOVED} tether joints moving > {TETHER_CHANGE_RAD} rad "
        f"and none of the {episodes} randomised walks falls; it can be chosen if it also "
        f"leaves >= {MIN_START_DRAW} rad of outward start randomisation (the most folded "
        f"joint's start at most range - {START_MARGIN} - {MIN_START_DRAW} rad).",
        "",
        "| layout | yaw joints at start [rad] | start slack [m] | room [m] | open loop 30 s "
        "[m] | joints moved | randomised: 30 s [m] | falls | reach the chain | at [s] | "
        "walks | start draw left [rad] |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|",
    ]
    for r in rows:
        yaw = ", ".join(f"{r['start_angles_rad'][j]:+.2f}" for j in (0, 3, 4, 6))
        at = f"{r['random_time_to_chain_s']:.1f}" if r["random_time_to_chain_s"] else "-"
        lines.append(f"| {r['layout']} | {yaw} | {r['start_slack_m']:.3f} | "
                     f"{r['room_m']:.3f} | {r['nominal_progress_m']:.3f} | "
                     f"{r['nominal_joints_moved']} | {r['random_progress_m']:.3f} | "
                     f"{r['random_falls']}/{episodes} | {r['random_reached_chain']}/{episodes} "
                     f"| {at} | {'yes' if r['walks'] else 'no'} | {r['start_draw_rad']:.2f} |")
    lines += ["", f"Most room among the layouts that walk and leave the start draw: "
              f"**{best['layout'] if best else 'none'}**"
              + (f" ({best['room_m']:.3f} m)." if best else ".")]
    info = {"command": cmd, "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "seeds": seeds, "taut_slack_m": TAUT_SLACK, "layouts": rows,
            "best": best["layout"] if best else None}
    write_report(out, "room", "\n".join(lines), info)
    return info


def fixed_room_return(speed: float, room_m: float, weights, gamma: float,
                      control_dt: float = CONTROL_DT, max_steps: int = STEPS) -> float:
    """The return of an ideal straight walk at ``speed`` m/s (no drift, level, nothing
    dragged) over ``room_m``: the env's per-step forward and alive terms, weighted by
    ``weights`` (``RewardWeights``), discounted by ``gamma``, until the room is used up
    (the chain's end: nothing bootstrapped beyond it) or ``max_steps``."""
    if not (speed > 0 and room_m > 0 and 0 < gamma <= 1):
        raise ValueError(f"need speed > 0, room > 0 and gamma in (0, 1], got {speed}, "
                         f"{room_m}, {gamma}")
    steps = min(int(np.ceil(room_m / (speed * control_dt))), max_steps)
    per_step = weights.forward * speed + weights.alive
    if gamma == 1:
        return per_step * steps
    return per_step * (1 - gamma**steps) / (1 - gamma)


def reward(out: Path, gamma: float = 0.99) -> dict:
    """Returns over the default layout's room at multiples of the open loop's speed."""
    from rwd_env.envs.config import RewardWeights
    from rwd_env.tether import get_layout

    base = PhysicsParams()
    r = walking_room(load_model("floor", base), TAUT_SLACK)["room_m"]
    ol = rollout(EnvConfig(task="floor"), STEPS, params=[base])["episodes"][0]
    v0 = ol["free_speed_cm_s"] / 100
    w = RewardWeights()
    rows = []
    for k in (0.5, 1, 2, 3, 5, 10):
        v = k * v0
        rows.append({"speed_ratio": k, "speed_cm_s": 100 * v,
                     "steps": min(int(np.ceil(r / (v * CONTROL_DT))), STEPS),
                     "return_undiscounted": fixed_room_return(v, r, w, 1.0),
                     "return_discounted": fixed_room_return(v, r, w, gamma)})
    cmd = f"python -m rwd_env.experiments.floor_room reward --out {out}"
    lines = [f"Regenerate: `{cmd}`", "",
             f"An ideal straight walk over the room of layout `{get_layout(DEFAULT_LAYOUT).name}` "
             f"({r:.3f} m, `walking_room`) at multiples of the nominal open loop's speed "
             f"({100 * v0:.2f} cm/s), the episode ending at the chain's end with nothing "
             f"bootstrapped, default weights (forward {w.forward} x m/s, alive {w.alive} a "
             f"step), 30 s at most:", "",
             f"| speed [x open loop] | speed [cm/s] | steps | return, gamma = 1 | "
             f"return, gamma = {gamma} |", "|---:|---:|---:|---:|---:|"]
    for x in rows:
        lines.append(f"| {x['speed_ratio']} | {x['speed_cm_s']:.2f} | {x['steps']} | "
                     f"{x['return_undiscounted']:.0f} | {x['return_discounted']:.0f} |")
    lines += ["", "Summed without discounting, the forward term gives the same total at any "
              "speed (the room is fixed) and the alive term pays for taking longer: the "
              "return falls with speed once the walk reaches the chain inside 30 s. "
              f"Discounted at the training's gamma = {gamma} (what PPO's advantages "
              "estimate), the same walk is worth more the sooner the room is covered: "
              "the return rises with speed at every speed. So the floor task keeps its "
              "terms, ends the episode at the chain's end as a truncation that the learner "
              "does not bootstrap (`rwd_env.sb3`: `TimeLimit.truncated` is False there), "
              "and relies on the discount to pay for speed; a time cost (a negative alive "
              "term) would also pay for speed but pays a fall for ending the episode."]
    info = {"command": cmd, "room_m": r, "open_loop_speed_cm_s": 100 * v0, "gamma": gamma,
            "rows": rows}
    write_report(out, "reward", "\n".join(lines), info)
    return info


def ideal_chain(base: PhysicsParams, keep: tuple[str, ...] = ()) -> PhysicsParams:
    """``base`` with the tether made ideal except for the properties in ``keep`` (any of
    mass, damping, friction, limits): links of 1 mg, no damping, no friction, +-3.1 rad."""
    p = {"rwd_link_mass": 1e-6, "rwd_joint_damping": 0.0, "rwd_joint_frictionloss": 0.0,
         "rwd_joint_range": 3.1}
    own = {"mass": "rwd_link_mass", "damping": "rwd_joint_damping",
           "friction": "rwd_joint_frictionloss", "limits": "rwd_joint_range"}
    for k in keep:
        p.pop(own[k])
    return replace(base, **p)


def tether_share(out: Path, episodes: int = 20) -> dict:
    """The open loop with the chain as modelled, ideal, and ideal but for one property."""
    t0 = time.time()
    base = PhysicsParams()
    cases = {"as modelled": None, "ideal": (), "ideal + mass": ("mass",),
             "ideal + damping": ("damping",), "ideal + friction": ("friction",),
             "ideal + limits": ("limits",)}
    rng_seeds = list(range(VALIDATION_SEED, VALIDATION_SEED + episodes))
    # randomised robots: drawn from the ranges with the validation seeds, each made ideal
    # in the same way as the nominal one
    drawn = [sample_params(np.random.default_rng(s), base)[0] for s in rng_seeds]
    rows = {}
    traces = {}
    for name, keep in cases.items():
        nominal = base if keep is None else ideal_chain(base, keep)
        robots = [nominal] + [p if keep is None else ideal_chain(p, keep) for p in drawn]
        roll: list = []

        def trace(t, info, ended, roll=roll):
            roll.append(float(info["roll"][0]) if not ended[0] else np.nan)

        cfg = EnvConfig(task="floor", physics=nominal, tether_taut_slack=0.0)
        eps = rollout(cfg, STEPS, params=robots, on_step=trace)["episodes"]
        traces[name] = roll
        nom, rand = eps[0], eps[1:]
        fell_t = [e["steps"] * CONTROL_DT for e in rand if e["fell"]]
        rows[name] = {
            "nominal_roll_rms_rad": nom["roll_rms_rad"],
            "nominal_pitch_rms_rad": nom["pitch_rms_rad"],
            "nominal_progress_m": nom["progress_m"],
            "nominal_fell_at_s": nom["steps"] * CONTROL_DT if nom["fell"] else None,
            "random_roll_rms_rad": float(np.mean([e["roll_rms_rad"] for e in rand])),
            "random_pitch_rms_rad": float(np.mean([e["pitch_rms_rad"] for e in rand])),
            "random_falls": len(fell_t),
            "random_mean_fall_s": float(np.mean(fell_t)) if fell_t else None,
        }
        print(name, rows[name], flush=True)
    # the joint range, our estimate: the open loop over it (a layout that does not fit
    # a range lies scaled into it, rwd_env.tether.fitted_layout)
    from rwd_env.experiments.calibration import open_loop_walks

    ranges = {}
    for r in RANGE_SWEEP:
        robots = [replace(p, rwd_joint_range=r) for p in [base] + drawn]
        w = open_loop_walks(robots, STEPS * CONTROL_DT)
        fell = w["flipped"] | w["failed"]
        ranges[f"{r:.3f}"] = {
            "range_rad": r, "nominal_progress_m": float(w["progress_m"][0]),
            "nominal_roll_rms_rad": float(w["roll_rms_rad"][0]),
            "nominal_pitch_rms_rad": float(w["pitch_rms_rad"][0]),
            "nominal_fell": bool(fell[0]),
            "random_progress_m": float(w["progress_m"][1:].mean()),
            "random_roll_rms_rad": float(w["roll_rms_rad"][1:].mean()),
            "random_pitch_rms_rad": float(w["pitch_rms_rad"][1:].mean()),
            "random_falls": int(fell[1:].sum())}
        print(f"range {r:.3f}", ranges[f"{r:.3f}"], flush=True)
    out.mkdir(parents=True, exist_ok=True)
    _share_figure(out / "tether_share.png", traces)
    cmd = f"python -m rwd_env.experiments.floor_room tether-share --out {out}"
    lines = [
        f"Regenerate: `{cmd}`",
        f"Machine: {machine()}; {time.time() - t0:.0f} s. "
        f"Layout `{DEFAULT_LAYOUT}`, 30 s open loop, no truncation at the chain's end; "
        f"randomised: robots drawn by `sample_params` with numpy seeds {rng_seeds[0]}.."
        f"{rng_seeds[-1]}, "
        f"made ideal in the same way. Ideal chain: links of 1 mg, no joint damping or "
        f"friction, joint range +-3.1 rad (the pulleys' armature stays).",
        "",
        "| chain | nominal: roll RMS [rad] | pitch RMS [rad] | 30 s [m] | fell at [s] | "
        "randomised: roll RMS [rad] | pitch RMS [rad] | falls | mean time to fall [s] |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, r in rows.items():
        fa = f"{r['nominal_fell_at_s']:.2f}" if r["nominal_fell_at_s"] else "-"
        mf = f"{r['random_mean_fall_s']:.2f}" if r["random_mean_fall_s"] else "-"
        lines.append(f"| {name} | {r['nominal_roll_rms_rad']:.3f} | "
                     f"{r['nominal_pitch_rms_rad']:.3f} | {r['nominal_progress_m']:.3f} | {fa} "
                     f"| {r['random_roll_rms_rad']:.3f} | {r['random_pitch_rms_rad']:.3f} | "
                     f"{r['random_falls']}/{episodes} | {mf} |")
    lines += ["", "Roll and pitch RMS are over each walk until it ends (a fall ends it).", "",
              "The tether joint range (our estimate, +-1.2 rad nominal), the chain otherwise "
              "as modelled, the same robots; below 1.15 rad the layout's start lies scaled "
              "into the range (`rwd_env.tether.fitted_layout`):", "",
              "| range [rad] | nominal: 30 s [m] | roll RMS [rad] | pitch RMS [rad] | fell | "
              "randomised: 30 s [m] | roll RMS [rad] | pitch RMS [rad] | falls |",
              "|---:|---:|---:|---:|---|---:|---:|---:|---:|"]
    for r in ranges.values():
        lines.append(f"| {r['range_rad']:.2f} | {r['nominal_progress_m']:.3f} | "
                     f"{r['nominal_roll_rms_rad']:.3f} | {r['nominal_pitch_rms_rad']:.3f} | "
                     f"{'yes' if r['nominal_fell'] else 'no'} | {r['random_progress_m']:.3f} | "
                     f"{r['random_roll_rms_rad']:.3f} | {r['random_pitch_rms_rad']:.3f} | "
                     f"{r['random_falls']}/{episodes} |")
    info = {"command": cmd, "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "seeds": rng_seeds, "cases": rows, "joint_range": ranges}
    write_report(out, "tether_share", "\n".join(lines), info)
    return info


def _share_figure(path: Path, traces: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 3.8))
    for name, roll in traces.items():
        t = np.arange(1, len(roll) + 1) * CONTROL_DT
        ax.plot(t, roll, lw=1.2 if name == "as modelled" else 0.9, label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torso roll [rad]")
    ax.set_title("Open loop, nominal physics: torso roll, chain as modelled and ideal\n"
                 "(a line ends where the robot falls)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.floor_room",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("room", "tether-share", "reward"))
    ap.add_argument("--out", type=Path, default=Path("results/floor_room"))
    ap.add_argument("--episodes", type=int, default=20, help="randomised robots")
    a = ap.parse_args(argv)
    if a.episodes < 1:
        ap.error(f"--episodes must be >= 1, got {a.episodes}")
    if a.what == "reward":
        reward(a.out)
    else:
        (room if a.what == "room" else tether_share)(a.out, a.episodes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
