"""How still can the robot stop? The goal walk's 3 cm target against the stop itself.

    python -m rwd_env.experiments.stop_probe --policy policies/floor_command --robots 100 \
        --seed 900000 --out results/goal_walk/stop

A perfect operator: each robot (randomised physics, env seed ``--seed`` + i) walks
straight at ``FORWARD`` m/s under the command policy, and at a time drawn between
``STOP_FROM`` and ``STOP_TO`` s (numpy seed ``--stop-seed``) it is stopped where it stands,
its true pose known exactly (no tracker, no latency). Then, by each of ``STOPS``, on the
same robots and the same stop times (the walks up to the stop are the same bits):

* ``zero``: the zero command to the policy, what the goal walk's operator sends inside its
  stop radius: the gait goes on, the policy steps in place;
* ``freeze``: the gait clock at its slowest (the modulation's lowest walking scale,
  1 - ``modulation_scale``: 0.01 for the command policy) with the residual and the turn
  held where they were (``rwd_env.envs.action.stop_hold``, the law of the goal walk's and
  the runner's ``--stop-hold``): the wires stop, near enough, in the gait pose of the
  moment;
* ``rest``: the wires ramped over ``RAMP_S`` to ``rwd_env.gait.rest_pose``, the one pose
  with all four feet down (no gait pose has: the gait always stands on a diagonal pair),
  and held there.

``HOLD_S`` s later: where the torso is against where it was stopped, in the frame of its
heading at the stop (+x ahead), its tilt, and whether a link of the chain lies on the
floor then (a robot that holds still might be propped on its own drive). The share of
robots within ``ARRIVED_M`` of the stop point is what an operator that stops every robot
exactly on its goal would score on the goal walk's first target. ``--clock-floor`` walks
the policy to the stop with its gait clock governed as the goal walk's ``--clock-floor``
does. The gait phase at the stop (the plan's phase of the gait clock then, the left
side's; the same for every stop of a robot) splits the robots into ``--phase-bins`` equal
bins of the cycle: which pose of the gait a stop holds best. Writes
``<out>/stop_probe.{md,json}`` and ``stop_probe.png`` (the displacements from above).
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.envs.action import stop_hold
from rwd_env.evaluation import TEST_SEED, Controller, mean_ci
from rwd_env.experiments.goal_walk import ARRIVED_M, CommandedController, to_world
from rwd_env.experiments.report import machine, write_report
from rwd_env.names import FLOOR, RWD_LINK_PREFIX
from rwd_env.operator import planar_pose
from rwd_env.params import CONTROL_DT

FORWARD = 0.03  # m/s, the command walked before the stop (3/4 of the range)
STOP_FROM, STOP_TO = 4.0, 12.0  # s, the stop time's range (the goal walk's arrivals: 5-23 s)
HOLD_S = 5.0  # s after the stop
RAMP_S = 1.0  # s, the rest stop's ramp from the wires of the moment to the rest pose
STOPS = ("zero", "freeze", "rest")
PHASE_BINS = 5  # equal bins of the gait cycle in the phase table


def chain_on_floor(model, data) -> bool:
    """Whether a link of the chain (``RWD_LINK_PREFIX`` + i geoms) touches the floor geom in
    ``data``: a robot standing on two feet and a link is propped on its own drive."""
    import mujoco

    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
    for c in data.contact[:data.ncon]:
        if floor in (c.geom1, c.geom2):
            other = c.geom2 if c.geom1 == floor else c.geom1
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, other) or ""
            if name.startswith(RWD_LINK_PREFIX):
                return True
    return False


def walk_and_stop(policy: Controller, robots: int, seed: int, stop_seed: int, stop: str,
                  hold_s: float = HOLD_S, window: tuple[float, float] = (STOP_FROM, STOP_TO),
                  clock_floor: float | None = None) -> dict:
    """``policy`` walks ``robots`` randomised robots (env seeds ``seed`` + i) straight at
    ``FORWARD`` and stops each by ``stop`` at its time drawn from ``window`` (s). Returns
    per robot the pose at the stop (x, y, yaw; world), the torso's path from the stop on
    (T, 2, world), the end's roll and pitch (rad), whether all four feet touch the floor
    at the end, whether a chain link touches the floor then (``chain_on_floor``), the drums'
    targets at the stop and at the end (m), whether the episode ended (a fall or a
    limit), whether the chain went straight and the gait phase at the stop (the plan's
    phase of the gait clock, in [0, 1)). ``freeze`` needs a policy with the gait
    modulation (its clock). ``clock_floor``: the walk to the stop with the policy's gait
    clock governed (``CommandedController``'s); the stop itself is not."""
    from gymnasium.utils import seeding

    from rwd_env.envs.config import EnvConfig
    from rwd_env.envs.core import WireDriveCore
    from rwd_env.gait import rest_pose

    if stop not in STOPS:
        raise ValueError(f"stop must be one of {STOPS}, got {stop!r}")
    ctrl = CommandedController(policy, clock_floor)
    cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
    if stop == "freeze" and not cfg.gait_modulation:
        raise ValueError(f"{policy.name} has no gait modulation: the freeze stop slows the "
                         f"gait clock through it")
    core = WireDriveCore(cfg, robots)
    ctrl.bind(core)
    rows = np.arange(robots)
    rngs = [seeding.np_random(int(seed + i))[0] for i in rows]
    obs, _ = core.reset(rows, rngs)
    act_dim = core.act_dim
    g = np.random.default_rng(stop_seed)
    t_stop = np.round(g.uniform(window[0], window[1], robots) / CONTROL_DT).astype(int)
    hold = int(round(hold_s / CONTROL_DT))
    ramp = max(1, int(round(RAMP_S / CONTROL_DT)))
    rest = rest_pose(core.plan)
    walking = np.tile([FORWARD, 0.0], (robots, 1))
    live = np.ones(robots, dtype=bool)
    taut = np.zeros(robots, dtype=bool)
    at_stop = np.zeros((robots, 3))
    phase = np.zeros(robots)
    wire0 = np.zeros((robots, 4))  # the drums' targets at the stop (rest)
    last = np.zeros((robots, act_dim))  # the last action before the stop (freeze)
    after: list[np.ndarray] = []
    for t in range(int(t_stop.max()) + hold):
        pose = planar_pose(core.sim)
        new = t == t_stop
        at_stop[new] = pose[new]
        phase[new] = core.plan.phase_at(core.tau[new])
        wire0[new] = core.sim.drum_target[new]
        if t >= t_stop.min():
            after.append(pose[:, :2].copy())
        stopped = t >= t_stop
        active = live & (t < t_stop + hold)
        cmd = np.where(stopped[:, None], 0.0, walking)
        a = np.asarray(ctrl.walk_to(obs, cmd, act_dim), dtype=float)
        if stop == "freeze":  # the stopped robots' last action, turn included, clock slowest
            a = stop_hold(a, cmd, last)
        last[~stopped] = a[~stopped]
        if stop == "rest":  # the wires straight to the drums, the policy out of the loop
            resting = np.flatnonzero(active & stopped)
            if len(resting):
                k = np.minimum(1.0, (t - t_stop[resting] + 1) / ramp)[:, None]
                failed = core.sim.step(wire0[resting] + k * (rest - wire0[resting]), resting)
                live[resting[failed[resting]]] = False
            active &= ~stopped
        ids = np.flatnonzero(active)
        if len(ids):
            o, _, term, info = core.step(a[ids], ids, [rngs[i] for i in ids])
            obs = obs.copy()
            obs[ids] = o
            live[ids[term]] = False
            taut[ids[info["tether_taut"]]] = True
    after.append(planar_pose(core.sim)[:, :2])
    path = np.stack(after, axis=1)  # (n, T, 2) from the first stop on
    t0 = int(t_stop.min())
    paths = [path[i, t_stop[i] - t0:] for i in rows]
    rpy = core.sim.torso_rpy()
    chain = np.array([chain_on_floor(core.models[i], core.sim.data(i)) for i in rows])
    return {"t_stop_s": (t_stop * CONTROL_DT).tolist(), "at_stop": at_stop,
            "paths": paths, "roll": np.abs(rpy[:, 0]), "pitch": np.abs(rpy[:, 1]),
            "four_feet": core.sim.foot_contacts().all(axis=1), "chain_on_floor": chain,
            "wires_at_stop": wire0, "wires_end": core.sim.drum_target.copy(),
            "ended": ~live, "taut": taut,
            "phase_at_stop": phase}


def by_phase(dist: np.ndarray, phase: np.ndarray, bins: int) -> list[dict]:
    """Per equal bin of the gait cycle (``bins`` of them, [lo, hi) each): the robots whose
    stop came in that phase, the share of them that ended within ``ARRIVED_M`` and 1 cm of
    the stop point, and their median distance (m); None for a bin with no robot."""
    if not (isinstance(bins, int | np.integer) and bins >= 1):
        raise ValueError(f"bins must be an int >= 1, got {bins!r}")
    dist, phase = np.asarray(dist, dtype=float), np.asarray(phase, dtype=float)
    if dist.shape != phase.shape or np.any((phase < 0) | (phase >= 1)):
        raise ValueError(f"need one phase in [0, 1) per distance, got {phase.tolist()} for "
                         f"{len(dist)} distances")
    k = np.minimum((phase * bins).astype(int), bins - 1)
    rows = []
    for b in range(bins):
        m = k == b
        rows.append({"phase": [b / bins, (b + 1) / bins], "robots": int(m.sum()),
                     "within_3cm": float(np.mean(dist[m] <= ARRIVED_M)) if m.any() else None,
                     "within_1cm": float(np.mean(dist[m] <= 0.01)) if m.any() else None,
                     "median_distance_m": float(np.median(dist[m])) if m.any() else None})
    return rows


def summarise(r: dict, phase_bins: int = PHASE_BINS) -> dict:
    """The displacements (n, 2) m in each stop's heading frame and their figures; with
    the walks' ``phase_at_stop``, the same split by the gait phase at the stop
    (``by_phase``, ``phase_bins`` bins)."""
    d = np.stack([to_world(p[-1] - s[:2], -s[2])
                  for p, s in zip(r["paths"], r["at_stop"], strict=True)])
    dist = np.hypot(d[:, 0], d[:, 1])
    centred = np.hypot(*(d - d.mean(axis=0)).T)
    phased = {} if "phase_at_stop" not in r else {
        "phase_at_stop": np.asarray(r["phase_at_stop"]).round(5).tolist(),
        "by_phase": by_phase(dist, r["phase_at_stop"], phase_bins)}
    return {**phased, "displacement_m": d.round(5).tolist(),
            "within_3cm": float(np.mean(dist <= ARRIVED_M)),
            "within_1cm": float(np.mean(dist <= 0.01)),
            "within_3cm_of_mean_offset": float(np.mean(centred <= ARRIVED_M)),
            "distance_m": mean_ci(dist), "median_distance_m": float(np.median(dist)),
            "mean_offset_m": d.mean(axis=0).round(5).tolist(),
            "sd_m": d.std(axis=0, ddof=1).round(5).tolist(),
            "roll_rad": mean_ci(r["roll"]), "pitch_rad": mean_ci(r["pitch"]),
            "four_feet_down": float(np.mean(r["four_feet"])),
            "chain_on_floor": float(np.mean(r["chain_on_floor"])),
            "ended": float(np.mean(r["ended"])), "chain_straight": float(np.mean(r["taut"]))}


def figure(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(4 * len(results), 4), sharex=True,
                             sharey=True)
    for ax, (name, s) in zip(np.atleast_1d(axes), results.items(), strict=True):
        d = 100 * np.asarray(s["displacement_m"])
        ax.add_patch(plt.Circle((0, 0), 100 * ARRIVED_M, fill=False, ls="--", color="k"))
        ax.scatter(d[:, 1], d[:, 0], s=10)
        ax.plot(0, 0, "r+", ms=12)
        ax.set_title(f"{name}: {100 * s['within_3cm']:.0f}% within 3 cm")
        ax.set_xlabel("lateral, + left [cm]")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel("ahead [cm]")
    lim = 100 * max(np.abs(np.asarray(s["displacement_m"])).max() for s in results.values())
    ax.set_xlim(lim * 1.05, -lim * 1.05)  # + left drawn on the left, as seen from above
    ax.set_ylim(-lim * 1.05, lim * 1.05)
    # one 4-inch panel is narrower than the title's line
    fig.suptitle(f"where the torso is {HOLD_S:g} s after"
                 f"{chr(10) if len(results) == 1 else ' '}a perfect stop (red +), heading up")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--policy", type=Path, default=Path("policies/floor_command"))
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=TEST_SEED)
    ap.add_argument("--stop-seed", type=int, default=3030)
    ap.add_argument("--stops", nargs="+", default=list(STOPS), choices=STOPS)
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="the walk to the stop with the policy's gait clock at this walking "
                         "scale or faster (as goal_walk --clock-floor); the stop is not governed")
    ap.add_argument("--phase-bins", type=int, default=PHASE_BINS,
                    help="equal bins of the gait cycle the phase table splits the stops into")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/stop"))
    args = ap.parse_args(argv)
    if args.robots < 2:
        ap.error(f"--robots must be >= 2 (a spread is reported), got {args.robots}")
    if args.phase_bins < 1:
        ap.error(f"--phase-bins must be >= 1, got {args.phase_bins}")
    policy = Controller(args.policy)
    t0 = time.time()
    try:
        results = {s: summarise(walk_and_stop(policy, args.robots, args.seed, args.stop_seed,
                                              s, clock_floor=args.clock_floor),
                                args.phase_bins)
                   for s in args.stops}
    except ValueError as e:
        ap.error(str(e))
    secs = time.time() - t0
    floor = "" if args.clock_floor is None else f" --clock-floor {args.clock_floor:g}"
    bins = "" if args.phase_bins == PHASE_BINS else f" --phase-bins {args.phase_bins}"
    cmd = ("python -m rwd_env.experiments.stop_probe --policy "
           f"{args.policy.as_posix()} --robots {args.robots} --seed {args.seed} --stop-seed "
           f"{args.stop_seed} --stops {' '.join(args.stops)}{floor}{bins} "
           f"--out {args.out.as_posix()}")
    cm = lambda v: f"{100 * v:+.1f}"  # noqa: E731
    lines = [f"Regenerate: `{cmd}`",
             f"Policy: `{args.policy.as_posix()}` walking straight at {100 * FORWARD:g} cm/s"
             + ("" if args.clock_floor is None else
                f", its gait clock at walking scale {args.clock_floor:g} or faster until the "
                f"stop") + ".",
             f"Machine: {machine()}; {secs:.0f} s. "
             f"{args.robots} randomised robots (env seeds {args.seed}.."
             f"{args.seed + args.robots - 1}), each stopped where it stands at a time drawn "
             f"from {STOP_FROM:g}-{STOP_TO:g} s (numpy seed {args.stop_seed}), the same "
             f"robots and times for every stop; the torso {HOLD_S:g} s later against where "
             f"it was stopped, in its heading frame then (+x ahead, +y left).", "",
             "| stop | within 3 cm | within 1 cm | distance [cm] | median [cm] | mean offset "
             "ahead, left [cm] | sd ahead, left [cm] | within 3 cm of the mean offset | "
             "roll, pitch at the end [rad] | four feet down | a chain link on the floor | ended |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for name, s in results.items():
        (m, h), o, sd = s["distance_m"], s["mean_offset_m"], s["sd_m"]
        lines.append(
            f"| {name} | {100 * s['within_3cm']:.0f}% | {100 * s['within_1cm']:.0f}% | "
            f"{100 * m:.1f} ± {100 * h:.1f} | {100 * s['median_distance_m']:.1f} | "
            f"{cm(o[0])}, {cm(o[1])} | {100 * sd[0]:.1f}, {100 * sd[1]:.1f} | "
            f"{100 * s['within_3cm_of_mean_offset']:.0f}% | {s['roll_rad'][0]:.3f}, "
            f"{s['pitch_rad'][0]:.3f} | {100 * s['four_feet_down']:.0f}% | "
            f"{100 * s['chain_on_floor']:.0f}% | {100 * s['ended']:.0f}% |")
    best = max(results.values(), key=lambda s: s["within_3cm"])["within_3cm"]
    lines += ["", f"Against issue 28's first target (>= 90 % of robots end within 3 cm of "
              f"their goal): an operator that stopped every robot exactly on its goal would "
              f"score {100 * best:.0f}% with the best of these stops "
              f"({'below' if best < 0.9 else 'at or above'} the target). "
              f"`within 3 cm of the mean offset`: the same if the operator also aimed off by "
              f"the stop's mean offset. The picture: `stop_probe.png`."]
    first = next(iter(results.values()))["by_phase"]
    lines += ["", "By the gait phase at the stop (the plan's phase of the gait clock, left "
              "side; the right side runs half a cycle later; every stop of a robot comes at "
              "the same phase): the robots stopped in each bin, and per stop the share "
              f"within 3 cm / 1 cm of the stop point {HOLD_S:g} s later.", "",
              "| phase at the stop | robots | " + " | ".join(
                  f"{name} within 3 / 1 cm" for name in results) + " |",
              "|---|---:|" + "---:|" * len(results)]
    for i, b in enumerate(first):
        cells = []
        for s in results.values():
            c = s["by_phase"][i]
            cells.append("-" if c["robots"] == 0 else
                         f"{100 * c['within_3cm']:.0f} / {100 * c['within_1cm']:.0f}%")
        lines.append(f"| {b['phase'][0]:.2f}-{b['phase'][1]:.2f} | {b['robots']} | "
                     + " | ".join(cells) + " |")
    args.out.mkdir(parents=True, exist_ok=True)
    figure(results, args.out / "stop_probe.png")
    write_report(args.out, "stop_probe", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "seconds": secs,
                  "forward_m_s": FORWARD, "hold_s": HOLD_S, "ramp_s": RAMP_S,
                  "clock_floor": args.clock_floor, "phase_bins": args.phase_bins,
                  "stop_window_s": [STOP_FROM, STOP_TO], "stops": results})


if __name__ == "__main__":
    main()
