"""The goal walk over the emulated Dynamixel bus against the same walk in the env.

    python -m rwd_env.experiments.goal_bus --policy policies/floor_command --robots 20 \
        --seed 1818 --out results/goal_walk/bus

Issue 28's last target: the hardware runner, steered by a tracker's poses over UDP, gets
its robot where the env's goal walk gets the same robot. For each of ``--robots`` robots
drawn by ``rwd_env.model.sample_params`` (this script's own ``--seed``, as
``deploy_check`` draws them; never a training or evaluation seed) and one goal each
(``goal_walk.draw_goals``, numpy seed ``--goal-seed``):

* **env**: ``goal_walk.run`` on that robot's physics from the home pose, without the
  observation's sensor noise (the runner reads quantised registers instead), the simulated
  tracker (``rwd_env.operator.Tracker``: 10 Hz, 100 ms, 5 mm, 0.02 rad) reporting to a
  ``GoalOperator``; the walk ends after ``--seconds``, at the chain's end, a fall, or a
  second inside the operator's stop radius (``--ramp-to-stop``: every walk's operator,
  the runner's too, slows to zero at that radius, ``GoalOperator.ramp_to_stop``);
* **bus**: ``python -m rwd_env.deploy sim --policy DIR --commands udp:PORT --goal X Y
  --tracker --physics <the robot>``, ending by the env's rule on the emulated robot's own
  true torso (``SettleAt``: a second inside the stop radius) or after ``--seconds``, not
  at the env's walk's time (which cut short the bus walks slower to their goal): the runner
  (ONNX policy, Protocol 2.0 packets to emulated motors coupled to the simulator) reads
  the poses a ``PoseFeed`` sends it over a real UDP socket, its own ``GoalOperator``
  (``rwd_env.deploy.commands.CommandGate``) turning them into commands. The feed's noise
  is the env tracker's draw (seed 10000 + robot), so both walks see the same noise
  sequence as long as they walk the same path.

A third walk sets the scale: the env's walk again with the sensor noise the policy was
trained with (one draw), no bus in between. The physics amplifies any difference that
small (the goals' quantisation to 0.02 mm, a sensor noise draw) and a policy that reads
tensions through a 4-step memory walks apart from the reference (``tests/test_deploy.py``:
2.6 cm aside after 4 s without an operator); the operator pulls walks that reach the goal
back together. Per robot (``"robots"`` in the JSON): the goal, each walk's end point (m,
start frame) and distance to the goal, the bus's and the noisy walk's distance from the
reference's end point (``bus_to_env_m``, the target 1 cm; ``noisy_to_env_m``), the bus
run's UDP counts and the motors left torqued after it. Writes
``<out>/goal_bus.{md,json}`` and ``goal_bus.png`` (the first robots' three walks from
above).
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.deploy.simrun import POSE_FEED_SEED as TRACKER_SEED
from rwd_env.evaluation import Controller, WireSpeedLimited, mean_ci
from rwd_env.experiments import goal_walk as gw
from rwd_env.experiments.report import machine, write_report
from rwd_env.operator import GoalOperator, Tracker, wrap

AGREE_M = 0.01  # the target: the bus's end within 1 cm of the env's


NO_SENSOR_NOISE = {"obs_noise_drum_pos": 0.0, "obs_noise_drum_vel": 0.0,
                   "obs_noise_tension": 0.0}


class NoiselessSensors(Controller):
    """A policy (``Controller(run_dir)``) in an env whose observation carries no sensor
    noise: the runner reads the emulated motors' quantised registers, not noisy ones, and
    the env's noise would be one more draw the two walks do not share."""

    def env_kwargs(self) -> dict:
        return {**super().env_kwargs(), **NO_SENSOR_NOISE}


def approach_settings(yaw_gain: float, slow_radius: float,
                      stop_behind: float = GoalOperator.stop_behind,
                      switch_band: float = GoalOperator.switch_band) -> dict:
    """The operator's ``yaw_gain``, ``slow_radius``, ``stop_behind`` and ``switch_band``
    that are not ``GoalOperator``'s defaults (what every walk's operator is given, and
    what the JSON records)."""
    return {k: v for k, v in (("yaw_gain", yaw_gain), ("slow_radius", slow_radius),
                              ("stop_behind", stop_behind), ("switch_band", switch_band))
            if v != getattr(GoalOperator, k)}


def run(policy: Path, robots: int, seed: int, goal_seed: int, seconds: float,
        ramp_to_stop: bool = False, clock_floor: float | None = None,
        stop_hold: bool = False, wire_speed_limit: float | None = None,
        yaw_gain: float = GoalOperator.yaw_gain,
        slow_radius: float = GoalOperator.slow_radius, back_up: float | None = None,
        stop_behind: float = GoalOperator.stop_behind,
        switch_band: float = GoalOperator.switch_band) -> dict:
    """Env and bus goal walks of ``policy`` on each drawn robot; ``ramp_to_stop``: every
    walk's operator (``GoalOperator.ramp_to_stop``), the env's and the runner's, as
    ``yaw_gain``, ``slow_radius``, ``stop_behind`` and ``switch_band`` are
    (``GoalOperator``'s);
    ``clock_floor``: every walk's policy clock governed (``--clock-floor``); ``stop_hold``:
    every walk's wires held at the operator's stop (``--stop-hold``); ``wire_speed_limit``
    (m/s): every walk's wire commands moved at most that far a second
    (``--wire-speed-limit``: ``WireSpeedLimited`` in the env, the runner's own flag);
    ``back_up``: every walk's turn on the spot walked backward (``--back-up``).
    ``"wire_speed_limit"`` in the result: the limit the walks ran under (that, or the
    policy's own; None: none)."""
    from rwd_env.deploy.config import MotorConfig
    from rwd_env.deploy.simrun import run_over_emulated_bus
    from rwd_env.model import sample_params

    rng = np.random.default_rng(seed)
    params = [sample_params(rng)[0] for _ in range(robots)]
    goals = gw.draw_goals(robots, gw.room_ahead(), goal_seed)
    steps = int(round(seconds / gw.CONTROL_DT))
    approach = approach_settings(yaw_gain, slow_radius, stop_behind, switch_band)
    operator = {**({"ramp_to_stop": True} if ramp_to_stop else {}), **approach} or None

    def limited(ctrl: Controller) -> Controller:
        return ctrl if wire_speed_limit is None else WireSpeedLimited(ctrl, wire_speed_limit)
    # the env's walks side by side, robot k's tracker drawing what the bus run's draws
    env = gw.run(limited(NoiselessSensors(policy)), robots, 0, goal_seed, Tracker(), steps=steps,
                 params=params, goals=goals,
                 tracker_seed=[TRACKER_SEED + k for k in range(robots)], operator=operator,
                 clock_floor=clock_floor, stop_hold=stop_hold, back_up=back_up)
    # the same walks with the sensor noise the policy was trained with (one draw): how far
    # apart an imperceptible difference puts the ends, with no bus in between
    ctrl = limited(Controller(policy))
    noisy = gw.run(ctrl, robots, 0, goal_seed, Tracker(), steps=steps,
                   params=params, goals=goals,
                   tracker_seed=[TRACKER_SEED + k for k in range(robots)], operator=operator,
                   clock_floor=clock_floor, stop_hold=stop_hold, back_up=back_up)
    rows, bus_paths = [], []
    for k in range(robots):
        e = env["robots"][k]
        start = env["start"][k]  # x, y, heading: the home pose, the same on the bus
        walk_s = e["walk_s"]
        end_rule = SettleAt(env["world_goals"][k], gw.STOP_RADIUS)
        s = run_over_emulated_bus(policy, seconds, MotorConfig(), seed=k,
                                  physics=params[k].to_dict(), commands="udp:0",
                                  goal=tuple(float(v) for v in env["world_goals"][k]),
                                  tracker=True, path=True, ramp_to_stop=ramp_to_stop,
                                  operator=approach,
                                  clock_floor=clock_floor, stop_hold=stop_hold,
                                  wire_speed_limit=wire_speed_limit, back_up=back_up,
                                  until=end_rule)
        sim = s["coupling"].sim
        end = gw.to_world(sim.torso_pos()[:2] - start[:2], -start[2])
        yaw = float(sim.torso_rpy()[2])
        g = goals[k]
        bus_err = float(np.hypot(*(end - g)))
        rows.append({
            "robot": k, "goal": g.round(4).tolist(), "walk_s": walk_s,
            "bus_walk_s": s["coupling"].steps * gw.CONTROL_DT,
            "env": {"end": e["end"], "error_m": e["error_m"], "settled_s": e["settled_s"],
                    "heading_error_rad": e["heading_error_rad"], "fell": e["fell"]},
            "bus": {"end": end.round(4).tolist(), "error_m": bus_err,
                    "heading_error_rad": float(abs(wrap(yaw - start[2]
                                                        - np.arctan2(g[1], g[0])))),
                    "commands_received": s["commands_received"],
                    "commands_rejected": s["commands_rejected"],
                    "command_stale_events": s["command_stale_events"],
                    "tracker_poses_sent": s["tracker_poses_sent"],
                    "stopped_by": s["stopped_by"],
                    "settled_s": end_rule.settled_s,
                    "chain_straight_at_s": s["chain_straight_at_s"],
                    "peak_tension_N": s["peak_tension_N"],
                    "torque_enabled_after": s["torque_enabled_after"]},
            "bus_to_env_m": float(np.hypot(*(end - np.array(e["end"])))),
            "env_noisy": {"end": noisy["robots"][k]["end"],
                          "error_m": noisy["robots"][k]["error_m"]},
            "noisy_to_env_m": float(np.hypot(*(np.array(noisy["robots"][k]["end"])
                                               - np.array(e["end"]))))})
        poses = np.array(s["torso_path_m"]).reshape(-1, 2)
        bus_paths.append(gw.to_world(np.vstack([start[:2], poses]) - start[:2], -start[2]))
        print(f"robot {k}: env {e['error_m'] * 100:.1f} cm from its goal, bus "
              f"{bus_err * 100:.1f} cm; ends {rows[-1]['bus_to_env_m'] * 100:.1f} cm apart",
              flush=True)
    return {"robots": rows, "env_paths": list(env["paths"]), "bus_paths": bus_paths,
            "noisy_paths": list(noisy["paths"]), "wire_speed_limit": gw.wire_limit(ctrl)}


class SettleAt:
    """The env's goal walk's end rule (``goal_walk.settle``, no linger) on the emulated
    robot's true torso, for ``run_over_emulated_bus``'s ``until``: the bus walk ends once
    the robot has stood ``goal_walk.SETTLE_S`` within ``stop_radius`` (m) of ``goal``
    (world x, y, m), as the env's walk of the same robot ends, and not at the env's walk's
    time (a bus walk slower to its goal would be cut short, a faster one walked on)."""

    REASON = "settled at the goal"

    def __init__(self, goal, stop_radius: float):
        self.goal = np.asarray(goal, dtype=float)
        if self.goal.shape != (2,) or not np.all(np.isfinite(self.goal)):
            raise ValueError(f"goal must be a finite world (x, y) in m, got {goal!r}")
        if not (np.isfinite(stop_radius) and stop_radius > 0):
            raise ValueError(f"stop_radius must be > 0 m, got {stop_radius!r}")
        self.stop_radius = float(stop_radius)
        self.inside, self.settled = np.zeros(1), np.full(1, np.nan)
        self.done = np.zeros(1, dtype=bool)

    @property
    def settled_s(self) -> float | None:
        """s after the first step when the robot had stood there (None: not yet)."""
        return None if np.isnan(self.settled[0]) else float(self.settled[0])

    def __call__(self, sim, steps: int) -> str | None:
        near = np.hypot(*(sim.torso_pos()[:2] - self.goal)) <= self.stop_radius
        gw.settle(np.array([near]), steps - 1, self.done, self.inside, self.settled, 0.0)
        return self.REASON if self.done[0] else None


PLOTTED = 8  # robots drawn, one panel each


def _plot(res: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(PLOTTED, len(res["robots"]))
    cols = min(4, n)
    rows_ = -(-n // cols)
    fig, axes = plt.subplots(rows_, cols, figsize=(3.2 * cols, 2.6 * rows_), squeeze=False)
    for k in range(rows_ * cols):
        ax = axes.flat[k]
        if k >= n:
            ax.axis("off")
            continue
        row = res["robots"][k]
        for key, color, ls, label in (("env_paths", "C0", "-", "env"),
                                      ("bus_paths", "C1", "--", "emulated bus"),
                                      ("noisy_paths", "C2", ":", "env, sensor noise")):
            p = res[key][k]
            ax.plot(p[:, 0], p[:, 1], lw=0.9, color=color, ls=ls, label=label)
        ax.plot(*row["goal"], "k+", ms=8, mew=1.5)
        ax.set_title(f"robot {k}: ends {row['bus_to_env_m'] * 100:.1f} cm apart (bus), "
                     f"{row['noisy_to_env_m'] * 100:.1f} (noise)", fontsize=7)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
        if k == 0:
            ax.legend(fontsize=6)
    fig.supxlabel("x [m] (start heading)", fontsize=8)
    fig.supylabel("y [m]", fontsize=8)
    fig.suptitle("the same goal walk (+) in the env, over the emulated bus and in the env "
                 "with one draw of sensor noise", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "goal_bus.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.goal_bus",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", type=Path, required=True,
                    help="a floor policy trained with commands (policies/floor_command)")
    ap.add_argument("--robots", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1818, help="the robots' draw")
    ap.add_argument("--goal-seed", type=int, default=2828, help="the goals' draw")
    ap.add_argument("--seconds", type=float, default=gw.STEPS * gw.CONTROL_DT,
                    help="s: the longest walk")
    ap.add_argument("--ramp-to-stop", action="store_true",
                    help="every walk's operator slows to zero at its stop radius "
                         "(GoalOperator.ramp_to_stop), the runner's included")
    ap.add_argument("--yaw-gain", type=float, default=GoalOperator.yaw_gain,
                    help="rad/s per rad of bearing error: every walk's operator, the "
                         "runner's included")
    ap.add_argument("--slow-radius", type=float, default=GoalOperator.slow_radius,
                    help="m: every walk's operator slows the robot inside it, the runner's "
                         "included")
    ap.add_argument("--stop-behind", type=float, default=GoalOperator.stop_behind,
                    metavar="M", help="m: every walk's operator also stops the robot this "
                    "near a goal behind it (GoalOperator.stop_behind), the runner's included")
    ap.add_argument("--switch-band", type=float, default=GoalOperator.switch_band,
                    metavar="RAD", help="rad: every walk's operator switches between walking "
                    "forward and a turn on the spot with this hysteresis "
                    "(GoalOperator.switch_band), the runner's included")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="every walk's policy clock runs at this walking scale or faster "
                         "while the command asks it forward, the runner's included")
    ap.add_argument("--stop-hold", action="store_true",
                    help="every walk's wires held where the operator stops it "
                         "(EnvConfig.stop_hold), the runner's included")
    ap.add_argument("--back-up", type=float, default=None, metavar="TURN",
                    help="every walk's turn on the spot walks the gait backward with this "
                         "turn input (EnvConfig.back_up), the runner's included")
    ap.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                    help="every walk's wire commands move at most this far a second from "
                         "the last (EnvConfig.wire_speed_limit), the runner's included")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/bus"))
    a = ap.parse_args(argv)
    if a.robots < 1 or not a.seconds >= 1.0:
        ap.error(f"need --robots >= 1 and --seconds >= 1, got {a.robots}, {a.seconds}")
    t0 = time.time()
    try:
        res = run(a.policy, a.robots, a.seed, a.goal_seed, a.seconds, a.ramp_to_stop,
                  a.clock_floor, a.stop_hold, a.wire_speed_limit, a.yaw_gain, a.slow_radius,
                  a.back_up, a.stop_behind, a.switch_band)
    except ValueError as e:
        ap.error(str(e))
    rows = res["robots"]
    apart = np.array([r["bus_to_env_m"] for r in rows])
    noisy_apart = np.array([r["noisy_to_env_m"] for r in rows])
    env_err = np.array([r["env"]["error_m"] for r in rows])
    bus_err = np.array([r["bus"]["error_m"] for r in rows])
    noisy_err = np.array([r["env_noisy"]["error_m"] for r in rows])
    torqued = [r["robot"] for r in rows if r["bus"]["torque_enabled_after"]]
    counts = {k: sum(r["bus"][k] for r in rows) for k in
              ("commands_received", "commands_rejected", "command_stale_events",
               "tracker_poses_sent")}
    seconds = "" if a.seconds == gw.STEPS * gw.CONTROL_DT else f" --seconds {a.seconds:g}"
    flags = gw.operator_flags(a.yaw_gain, a.slow_radius, gw.STOP_RADIUS, False, a.stop_behind,
                              a.switch_band)
    cmd = (f"python -m rwd_env.experiments.goal_bus --policy {a.policy} --robots {a.robots} "
           f"--seed {a.seed} --goal-seed {a.goal_seed}{seconds}"
           f"{flags}"
           f"{' --ramp-to-stop' if a.ramp_to_stop else ''}"
           f"{gw.clock_floor_flag(a.clock_floor)}{' --stop-hold' if a.stop_hold else ''}"
           f"{gw.back_up_flag(a.back_up)}{gw.wire_speed_flag(a.wire_speed_limit)} "
           f"--out {a.out}")

    def cm(x):
        m, ci = mean_ci(x)
        return f"{m * 100:.1f} ± {ci * 100:.1f}" if len(x) > 1 else f"{m * 100:.1f}"

    def seconds_of(rows, key):
        m, ci = mean_ci(np.array([r[key] for r in rows]))
        return f"{m:.1f} ± {ci:.1f}" if len(rows) > 1 else f"{m:.1f}"

    def apart_row(name, x):
        return (f"| {name} | {cm(x)} | {np.median(x) * 100:.1f} | {x.max() * 100:.1f} | "
                f"{np.mean(x <= AGREE_M):.0%} |")

    lines = [
        f"Regenerate: `{cmd}`",
        f"Policy: `{a.policy}`. Machine: {machine()}; "
        f"{time.time() - t0:.0f} s. {a.robots} robots drawn by "
        f"`rwd_env.model.sample_params` (numpy seed {a.seed}), from the home pose, one goal "
        f"each (numpy seed {a.goal_seed}, as `goal_walk` draws them); walks up to "
        f"{a.seconds:g} s; tracker 10 Hz, 100 ms, 5 mm, 0.02 rad, robot k's noise drawn "
        f"from seed {TRACKER_SEED} + k in every walk (the bus run's sent over UDP on "
        f"127.0.0.1); the operator ("
        + (", ".join(f"`--{k.replace('_', '-')}`" for k in
                     approach_settings(a.yaw_gain, a.slow_radius, a.stop_behind,
                                       a.switch_band))
           or "`GoalOperator`'s defaults")
        + f", as the runner's) turns at "
        f"{a.yaw_gain:g} rad/s per rad of bearing error, slows the robot inside "
        f"{a.slow_radius * 100:g} cm and stops it within "
        f"{gw.STOP_RADIUS * 100:g} cm of its goal" + gw.stop_behind_note(a.stop_behind)
        + gw.switch_band_note(a.switch_band)
        + (", its forward command falling to zero at the stop (`--ramp-to-stop`)"
           if a.ramp_to_stop else "") + gw.clock_floor_note(a.clock_floor)
        + gw.stop_hold_note(a.stop_hold) + gw.back_up_note(a.back_up)
        + gw.wire_speed_note(res["wire_speed_limit"])
        + ".", "",
        f"Each walk ends when its robot has stood {gw.SETTLE_S:g} s within "
        f"{gw.STOP_RADIUS * 100:g} cm of its goal (its own true torso, the bus's too: "
        f"{sum(r['bus']['settled_s'] is not None for r in rows)} of {len(rows)} bus walks "
        f"and {sum(r['env']['settled_s'] is not None for r in rows)} env walks did) or "
        f"after {a.seconds:g} s; the bus walks took {seconds_of(rows, 'bus_walk_s')} s, the "
        f"env's {seconds_of(rows, 'walk_s')} s. Each walk's end against its goal:", "",
        "| walk | within 3 cm | distance to the goal [cm] |", "|---|---:|---:|",
        f"| env, no sensor noise (the reference) | {np.mean(env_err <= gw.ARRIVED_M):.0%} | "
        f"{cm(env_err)} |",
        f"| emulated bus (the runner) | {np.mean(bus_err <= gw.ARRIVED_M):.0%} | "
        f"{cm(bus_err)} |",
        f"| env, with the trained sensor noise | {np.mean(noisy_err <= gw.ARRIVED_M):.0%} | "
        f"{cm(noisy_err)} |", "",
        f"Bus minus env, paired: {cm(bus_err - env_err)} cm. Each end against the "
        f"reference's on the same robot:", "",
        "| walk | apart [cm] | median | largest | within 1 cm |", "|---|---:|---:|---:|---:|",
        apart_row("emulated bus", apart),
        apart_row("env with sensor noise", noisy_apart), "",
        f"The bus runs: {counts['tracker_poses_sent']} poses sent, "
        f"{counts['commands_received']} commands received, {counts['commands_rejected']} "
        f"rejected, {counts['command_stale_events']} stale events; motors left torqued: "
        f"{torqued if torqued else 'none'}.", "",
        "Target (issue 28): the bus's end within 1 cm of the env's on every robot: "
        + ("met" if np.all(apart <= AGREE_M) else
           f"**not met** ({np.sum(apart > AGREE_M)} of {len(rows)} farther)")
        + "; no motor left torqued: " + ("met" if not torqued else "**not met**") + ".",
    ]
    write_report(a.out, "goal_bus", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "robots": rows,
                  "seed": a.seed, "goal_seed": a.goal_seed, "seconds": a.seconds,
                  "ramp_to_stop": a.ramp_to_stop, "clock_floor": a.clock_floor,
                  "stop_hold": a.stop_hold,
                  # present only for walks that back up, so earlier reports stay current
                  **({} if a.back_up is None else {"back_up": a.back_up}),
                  # present only where they are not GoalOperator's defaults, as the limit
                  **approach_settings(a.yaw_gain, a.slow_radius, a.stop_behind,
                                      a.switch_band),
                  # present only for walks under a limit, so earlier reports stay current
                  **({} if res["wire_speed_limit"] is None else
                     {"wire_speed_limit": res["wire_speed_limit"]})})
    _plot(res, a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
