"""Sim-to-sim: the runner driving the simulated robot through the emulated bus."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rwd_env.deploy import control_table as ct
from rwd_env.deploy.config import MotorConfig
from rwd_env.deploy.emulator import EmulatedBus, SimCoupling
from rwd_env.deploy.runner import Calibration, PolicyController, Runner
from rwd_env.envs.config import EnvConfig
from rwd_env.operator import PoseTracker, Tracker
from rwd_env.params import PhysicsParams

# s: the emulated motors answer once the simulation has stepped, on this same host; a busy
# host can take far longer than a real bus's few ms, and the emulated bus's clock is the
# simulation's, so the runner waits this long for a status packet before it retries
EMULATED_PACKET_TIMEOUT_S = 0.25
# the simulated tracker's noise of the run with seed k is drawn from seed this + k
POSE_FEED_SEED = 10_000


def emulated_robot(cfg: MotorConfig, seed: int = 0, task: str = "floor",
                   domain_randomization: bool = False, physics: dict | None = None,
                   drop_every: int | None = None, design=None):
    """(EmulatedBus coupled to a fresh env's simulator, the env, motor zeros); ``physics``
    a ``PhysicsParams`` dict (e.g. a ``rwd_env.sysid`` result) for the simulated robot;
    ``drop_every``: the bus loses one status packet in this many; ``design``: the robot's
    ``RobotDesign`` (default the paper's)."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    if task not in ("floor", "midair"):
        raise ValueError(f"task must be 'floor' or 'midair', got {task!r}")
    env_id = "RemoteWireDrive-v0" if task == "floor" else "RemoteWireDriveMidair-v0"
    kw = {"physics": physics} if physics is not None else {}
    if design is not None:
        kw["design"] = design
    env = gym.make(env_id, domain_randomization=domain_randomization, **kw).unwrapped
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    zeros = {i: int(rng.integers(-200_000, 200_000)) for i in cfg.ids}  # lost at power-up
    bus = EmulatedBus(cfg.ids, drop_every=drop_every)
    coupling = SimCoupling(env.sim, cfg, zeros)
    coupling.attach(bus)
    # the tied state (wire displacement 0) is where calibration reads the zeros
    return bus, env, zeros, coupling


class PoseFeed:
    """The simulated robot's torso pose as an overhead tracker reports it (``Tracker``),
    sent as JSON ``{"x", "y", "yaw"}`` over UDP to ``address`` after each control step of
    the emulated robot and once before the first (the tracker's clock is the
    simulation's: the frames fall when ``goal_walk``'s tracker takes them)."""

    def __init__(self, tracker: Tracker, sim, address, seed: int):
        import socket

        self.sim, self.address = sim, address
        self.tracker = PoseTracker(tracker, 1, np.random.default_rng(POSE_FEED_SEED + seed))
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sent = 0

    def __call__(self, steps: int, dt: float) -> None:
        x, y, _ = self.sim.torso_pos()
        yaw = self.sim.torso_rpy()[2]
        seen, new = self.tracker.observe(steps * dt, np.array([[x, y, yaw]]))
        if new:
            self.sock.sendto(json.dumps({"x": float(seen[0, 0]), "y": float(seen[0, 1]),
                                         "yaw": float(seen[0, 2])}).encode(), self.address)
            self.sent += 1

    def close(self) -> None:
        self.sock.close()


class _WalkWatch:
    """After each simulated step: the peak wire tension until the chain is first straight
    (slack under ``taut_slack``, where the env's floor episode ends and the runner goes
    on), and when that was (s; None while it has not been)."""

    def __init__(self, sim, taut_slack: float | None):
        self.sim = sim
        self.taut_slack = taut_slack if sim.batch.rwd_first_id >= 0 else None  # no tether
        self.peak, self.straight_at = 0.0, None

    def __call__(self, steps: int, dt: float) -> None:
        if self.straight_at is not None:
            return
        self.peak = max(self.peak, float(self.sim.wire_tension().max()))
        if self.taut_slack is not None and \
                float(self.sim.batch.tether_slack()[0]) < self.taut_slack:
            self.straight_at = steps * dt


def run_over_emulated_bus(policy_dir: Path | None, duration: float, cfg: MotorConfig,
                          seed: int = 0, log_path: Path | None = None, ramp_time: float = 0.0,
                          walking_scale: float | None = None, task: str = "floor",
                          physics: dict | None = None, drop_every: int | None = None,
                          robot: PhysicsParams | None = None, commands: str | None = None,
                          goal=None, tracker: bool | Tracker = False,
                          path: bool = False, ramp_to_stop: bool = False,
                          clock_floor: float | None = None, stop_hold: bool = False,
                          wire_speed_limit: float | None = None,
                          operator: dict | None = None, back_up: float | None = None,
                          until=None, turn: float | None = None) -> dict:
    """Run the runner for ``duration`` s over the emulated bus; returns a summary.
    ``drop_every``: the bus loses one status packet in this many; ``robot``: what the
    controller believes (the corrected plan, ``deploy --robot``), ``physics`` the truth.
    Midair the summary has ``foot_rms_m``, the simulated feet against the plan as
    ``training/evaluate.py`` measures it (after the first fifth of the gait). ``commands``
    (a ``--commands`` source) and ``goal`` steer a policy trained with commands
    (``ramp_to_stop``: the operator's, ``GoalOperator.ramp_to_stop``; ``operator``: its
    ``yaw_gain`` and ``slow_radius``, ``command_gate``'s; ``clock_floor``: the
    policy's gait clock governed, ``stop_hold`` its wires held at a zero command,
    ``wire_speed_limit`` each wire command's speed limited, ``back_up`` a turn on the spot
    walked backward, ``Runner``'s);
    ``tracker`` (True: ``Tracker()``) sends the simulated torso's pose, as an overhead
    tracker would, to the ``udp:PORT`` source over a real socket. ``path``: the summary
    has ``torso_path_m``, the torso's (x, y) in the world after every simulated step.
    ``turn``: the open loop's turn input (``Runner``'s, the runner's ``--turn``).
    ``until``: called (the simulator, steps so far) after every simulated step; the first
    reason it returns (a non-empty str; None goes on) ends the run at the runner's next
    cycle, before it writes, as the summary's ``"stopped_by"`` (``Runner.run``'s
    ``until``): an end the simulated robot's true state decides, as an env episode's."""
    from rwd_env.deploy.bus import DynamixelBus

    cfg = MotorConfig(**{**cfg.to_dict(), "ramp_time": ramp_time})
    policy = PolicyController(policy_dir, cfg) if policy_dir else None
    # the simulated robot is the one the policy was trained on (its design, if any)
    design = policy.env_cfg.design if policy else None
    bus_emu, env, zeros, coupling = emulated_robot(cfg, seed, task, physics=physics,
                                                   drop_every=drop_every, design=design)
    with bus_emu:
        dxl = DynamixelBus(bus_emu.port, 1_000_000, EMULATED_PACKET_TIMEOUT_S)
        gate = feed = None
        try:
            from rwd_env.deploy.commands import command_gate

            gate = command_gate(commands, goal, policy, ramp_to_stop, operator)
            if tracker:
                if gate is None or not hasattr(gate.source, "address"):
                    raise ValueError("the simulated tracker sends poses to a udp:PORT source")
                feed = PoseFeed(Tracker() if tracker is True else tracker, env.sim,
                                gate.source.address, seed)
                feed(0, 0.0)  # the camera's first frame: the start pose at 0 s, as the env's
                coupling.after_step.append(feed)
            walk = _WalkWatch(env.sim, policy.env_cfg.tether_taut_slack if policy else
                              EnvConfig().tether_taut_slack) if task == "floor" else None
            if walk is not None:
                coupling.after_step.append(walk)
            ended: list[str] = []  # the first reason until gave
            if until is not None:
                def watch(steps, dt):
                    if not ended:
                        reason = until(env.sim, steps)
                        if reason is not None:
                            ended.append(reason)
                coupling.after_step.append(watch)
            torso_path: list[list[float]] = []
            if path:
                coupling.after_step.append(
                    lambda steps, dt: torso_path.append(env.sim.torso_pos()[:2].tolist()))
            runner = Runner(dxl, cfg, Calibration(zeros, cfg.drum_radius), policy,
                            walking_scale=walking_scale, log_path=log_path, pace=False,
                            task=task, robot=robot, commands=gate,
                            clock_floor=clock_floor, stop_hold=stop_hold,
                            wire_speed_limit=wire_speed_limit, back_up=back_up, turn=turn)
            x0 = env.sim.torso_pos()
            summary = runner.run(duration, until=(lambda: ended[0] if ended else None)
                                 if until is not None else None)
            x1 = env.sim.torso_pos()
        finally:
            dxl.close()
            if gate is not None:
                gate.source.close()
            if feed is not None:
                feed.close()
    summary.update(task=task, distance_m=float(x1[0] - x0[0]), lateral_m=float(x1[1] - x0[1]),
                   sim_steps=coupling.steps, status_packets_dropped=bus_emu.dropped,
                   peak_tension_N=coupling.peak_tension,
                   cycle_time_ms_median=float(np.median(runner.cycle_times) * 1e3),
                   torque_enabled_after=[i for i, m in bus_emu.motors.items() if m.torque_on],
                   goal_limit_counts=ct.POSITION_LIMIT_COUNTS)
    summary["foot_rms_m"] = (_foot_rms(runner, coupling) if task == "midair" else None)
    if walk is not None:  # the env's walk ends where the chain is first straight
        summary.update(chain_straight_at_s=walk.straight_at, peak_tension_walk_N=walk.peak)
    if feed is not None:
        summary["tracker_poses_sent"] = feed.sent
    if path:
        summary["torso_path_m"] = torso_path
    summary["runner"] = runner
    summary["coupling"] = coupling
    return summary


def _foot_rms(runner, coupling) -> float | None:
    """RMS over the gait's cycles after its first fifth (``rwd_env.evaluation``'s
    ``MIDAIR_SKIP``) and over the four feet of each foot's distance from the plan's at the
    runner's gait time; None if the run stepped the robot on other cycles than it ran."""
    from rwd_env.evaluation import MIDAIR_SKIP

    taus = runner.gait_times
    if len(coupling.feet) != len(taus):
        return None
    gait = [k for k, t in enumerate(taus) if t is not None]
    gait = gait[int(len(gait) * MIDAIR_SKIP):]
    if not gait:
        return None
    planned = runner.plan.feet_at(np.array([taus[k] for k in gait]))
    err = np.stack([coupling.feet[k] for k in gait]) - planned
    return float(np.sqrt((err**2).sum(axis=2).mean()))
