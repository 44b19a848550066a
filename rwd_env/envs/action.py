"""How a policy's action becomes a wire command: one batched mapping for env and robot.

The contract's second half. ``command`` takes N actions in [-1, 1] (clipped, and
mirrored back where the policy saw a mirrored observation), moves the gait clock (at the
modulated walking scale, with gait_modulation), evaluates the open-loop plan there (with
the modulated turn) and adds the wire residuals, clamped to the planned envelope. The
env core calls it with N robots and the hardware runner with N = 1.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from rwd_env.envs.config import N_RESIDUALS, EnvConfig, clock_floor_action
from rwd_env.envs.observation import mirror_action
from rwd_env.gait import GaitPlan, open_loop_commands

__all__ = ["WireCommand", "back_up", "backing", "clock_floor", "clock_floor_action", "command",
           "gait_clock", "modulation", "stop_hold", "turn_feedforward", "wire_speed"]


class WireCommand(NamedTuple):
    """One control period's command for N robots; every field is (N, ...)."""

    action: np.ndarray  # (N, act_dim) the action as applied: clipped, in the robot's frame
    action_clipped: np.ndarray  # (N,) bool, some entry was outside [-1, 1]
    walking_scale: np.ndarray  # (N,) the gait clock's rate this period (< 0: backing up)
    turn: np.ndarray  # (N,) in [-2, 2]: the base turn, or [-1, 1] with gait_modulation
    tau: np.ndarray  # (N,) s, gait time after this period
    open_loop: np.ndarray  # (N, 4) m, the plan's command at tau with the turn
    wire: np.ndarray  # (N, 4) m, open loop + residual, clamped to the envelope
    clamped: np.ndarray  # (N, 4) bool, where the clamp changed the command
    # (N, 4) bool, where the wire speed limit changed it (EnvConfig.wire_speed_limit;
    # all False without it)
    slowed: np.ndarray | None = None


def modulation(config: EnvConfig, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(walking scale (n,), turn (n,)) of clipped actions ``a`` (n, act_dim)."""
    c, n = config, len(a)
    if not c.gait_modulation:
        return np.full(n, c.walking_scale), np.full(n, c.turn)
    s = c.walking_scale * (1.0 + c.modulation_scale * a[:, 4])
    turn = np.minimum(np.maximum(c.turn + c.modulation_scale * a[:, 5], -1.0), 1.0)
    return s, turn


def clock_floor(config: EnvConfig, actions: np.ndarray, commands: np.ndarray,
                floor: float) -> np.ndarray:
    """Actions (n, act_dim) with the gait clock's rate held at ``floor`` (a walking scale)
    or faster for the robots whose command (n, 2: forward m/s, yaw rate rad/s) asks to walk
    forward (> 0); the others' as given. A governor for a command policy
    (``EnvConfig.commands`` with ``gait_modulation``) that slows its clock to a standstill
    while asked to walk and does not start it again (issue 28): the env's controllers and
    the hardware runner apply it to the policy's action before ``command``; they check
    the floor first with ``clock_floor_action``."""
    least = clock_floor_action(config, floor)
    a = np.array(actions, dtype=np.float64)
    go = np.asarray(commands, dtype=np.float64)[:, 0] > 0
    a[go, 4] = np.maximum(a[go, 4], least)
    return a


def turn_feedforward(config: EnvConfig, actions: np.ndarray, commands: np.ndarray) -> np.ndarray:
    """Actions (n, act_dim) in [-1, 1] with ``config.turn_feedforward`` x each command's yaw
    rate (n, 2: forward m/s, yaw rate rad/s) over ``command_yaw_rate_max`` added to the turn
    entry (5), clipped to [-1, 1] (``EnvConfig.turn_feedforward``)."""
    a = np.array(actions, dtype=np.float64)
    yaw = np.asarray(commands, dtype=np.float64)[:, 1]
    a[:, 5] = np.minimum(np.maximum(
        a[:, 5] + config.turn_feedforward * yaw / config.command_yaw_rate_max, -1.0), 1.0)
    return a


def stop_hold(actions: np.ndarray, commands: np.ndarray, previous: np.ndarray | None,
              walked: np.ndarray | None = None) -> np.ndarray:
    """Actions (n, act_dim) in [-1, 1] with the robots whose command (n, 2: forward m/s, yaw
    rate rad/s) is zero holding ``previous`` (n, act_dim), the last period's applied actions
    (zero where None), with the gait clock's action (entry 4) at -1, its slowest: the wires
    stay where they were (``EnvConfig.stop_hold``). ``walked`` (n,) bool: only the robots
    that have been asked to move since their reset are held (a stop, not a start: a robot
    held at home before its first command starts its gait later and walks slower; None:
    every robot). The others' as given."""
    a = np.array(actions, dtype=np.float64)
    c = np.asarray(commands, dtype=np.float64)
    still = (c[:, 0] == 0.0) & (c[:, 1] == 0.0)
    if walked is not None:
        still &= np.asarray(walked, dtype=bool)
    if still.any():
        p = np.zeros_like(a) if previous is None else np.asarray(previous, dtype=np.float64)
        a[still] = p[still]
        a[still, 4] = -1.0
    return a


def backing(commands: np.ndarray) -> np.ndarray:
    """(n,) bool: the walking commands (n, 2: forward m/s, yaw rate rad/s) that ask for a
    turn on the spot (forward 0, a yaw rate), the ones ``back_up`` walks backward."""
    c = np.asarray(commands, dtype=np.float64)
    return (c[:, 0] == 0.0) & (c[:, 1] != 0.0)


def back_up(config: EnvConfig, actions: np.ndarray, commands: np.ndarray) -> np.ndarray:
    """Actions (n, act_dim) in [-1, 1] with the robots whose command (n, 2) asks for a turn
    on the spot (``backing``) applying the plain walking scale (the clock's entry 4 at 0)
    and the turn input ``config.back_up`` x the yaw rate's sign (entry 5 at that over
    ``modulation_scale``), their wire residuals kept; ``command`` then runs their gait
    clock backward (``EnvConfig.back_up``). The others' as given."""
    a = np.array(actions, dtype=np.float64)
    back = backing(commands)
    if back.any():
        yaw = np.asarray(commands, dtype=np.float64)[back, 1]
        a[back, 4] = 0.0
        a[back, 5] = config.back_up / config.modulation_scale * np.sign(yaw)
    return a


def wire_speed(wire: np.ndarray, last: np.ndarray, limit: float, dt: float) -> np.ndarray:
    """Wire commands (n, 4) m moved from ``last`` (n, 4) m, the last period's commands,
    toward ``wire`` by at most ``limit`` (m/s) x ``dt`` (s) each
    (``EnvConfig.wire_speed_limit``)."""
    w = np.asarray(wire, dtype=np.float64)
    p = np.asarray(last, dtype=np.float64)
    if w.shape != p.shape:
        raise ValueError(f"last wire commands must be {w.shape}, got {p.shape}")
    if not np.isfinite(p).all():
        raise ValueError(f"last wire commands must be finite, got {p.tolist()}")
    step = limit * dt
    return p + np.minimum(np.maximum(w - p, -step), step)


def gait_clock(config: EnvConfig, tau: np.ndarray, steps: np.ndarray,
               scale: np.ndarray) -> np.ndarray:
    """Gait time after a period: ``tau`` + ``control_dt`` x ``scale`` with modulation (the
    rate changes step to step); without it ``steps`` (periods since reset, this one
    included) x ``control_dt`` x ``scale``, exact, so a zero action is the open loop
    exactly however long the walk."""
    if config.gait_modulation:
        return tau + config.control_dt * scale
    return steps * config.control_dt * scale


def command(config: EnvConfig, plan: GaitPlan, actions: np.ndarray, mirrored: np.ndarray,
            tau: np.ndarray, steps: np.ndarray, low: np.ndarray, high: np.ndarray,
            plan_wire: Callable[[np.ndarray], np.ndarray] | None = None,
            correction: Callable[[np.ndarray], np.ndarray] | None = None,
            previous: np.ndarray | None = None,
            walk: np.ndarray | None = None,
            walked: np.ndarray | None = None,
            last_wire: np.ndarray | None = None) -> WireCommand:
    """The wire commands of N robots for finite ``actions`` (N, act_dim), given as the
    policy produced them (``mirrored`` (N,) bool: the policy saw the mirrored observation);
    ``tau`` (N,) the gait time before this period, ``steps`` (N,) the periods since reset
    with this one; ``low``, ``high`` the clamp (4,) m. ``plan_wire(tau)`` gives the
    turn-free plan's wires (default ``plan.wire_length_at``; the env core caches it);
    ``correction(tau)`` (n, 4) m, the corrected plan's offsets (``EnvConfig.robot``), is
    part of the open loop. With ``config.residual_speed_limit``, the residual entries move
    at most that limit x ``control_dt`` (in m, so over ``residual_scale`` in action units)
    from ``previous`` (N, act_dim), the last period's applied actions (zero at the start):
    the applied action is the limited one. With ``config.clock_floor``, ``walk`` (N, 2) are
    the walking commands in force (forward m/s, yaw rate rad/s) and the gait clock's action
    is held at the floor while they ask forward (``clock_floor``): the applied action is the
    governed one. With ``config.stop_hold``, the robots whose ``walk`` is zero and that have
    been asked to move since their reset (``walked`` (N,) bool; None: all) apply
    ``previous`` (zero without it) with the clock's action at -1 instead of their own
    (``stop_hold``); ``action_clipped`` still tells of the policy's own action. With
    ``config.back_up``, the robots whose ``walk`` asks for a turn on the spot run their gait
    clock backward at the walking scale with the backing turn, their residuals kept
    (``back_up``: ``walking_scale`` is negative for them). With
    ``config.wire_speed_limit``, ``last_wire`` (N, 4) m are the last period's wire
    commands (at the first period, the command the robot was reset or ramped to): the
    clamped command moves from them at most that limit x ``control_dt`` (``wire_speed``),
    and ``slowed`` says where it changed."""
    clipped = (np.abs(actions) > 1.0).any(axis=1)
    governed = config.clock_floor is not None or config.stop_hold or \
        config.turn_feedforward or config.back_up is not None
    if governed and (walk is None or np.shape(walk) != (len(actions), 2)):
        what = f"clock_floor={config.clock_floor:g} governs the clock" \
            if config.clock_floor is not None else "stop_hold holds the wires" \
            if config.stop_hold else "turn_feedforward turns the gait" \
            if config.turn_feedforward else f"back_up={config.back_up:g} backs the gait up"
        raise ValueError(f"{what} by the walking command: give walk, (N, 2) = "
                         f"({len(actions)}, 2) commands, got "
                         f"{None if walk is None else np.shape(walk)}")
    if config.clock_floor is not None:
        actions = clock_floor(config, actions, walk, config.clock_floor)
    a = np.minimum(np.maximum(actions, -1.0), 1.0)
    if config.mirror_half_cycle and mirrored.any():  # a mirrored observation acts mirrored
        a[mirrored] = mirror_action(a[mirrored])
    if config.turn_feedforward:  # in the robot's frame, as the command is
        a = turn_feedforward(config, a, walk)
    if config.stop_hold:  # in the robot's frame, as previous is
        a = stop_hold(a, walk, previous, walked)
    if config.back_up is not None:  # in the robot's frame, as the command is
        a = back_up(config, a, walk)
    if config.residual_speed_limit is not None:
        step = config.residual_speed_limit * config.control_dt / config.residual_scale
        p = np.zeros_like(a[:, :N_RESIDUALS]) if previous is None else \
            np.asarray(previous, dtype=float)[:, :N_RESIDUALS]
        a[:, :N_RESIDUALS] = p + np.minimum(np.maximum(a[:, :N_RESIDUALS] - p, -step), step)
    s, turn = modulation(config, a)
    if config.back_up is not None:  # the backing robots' clock runs backward
        s = np.where(backing(walk), -s, s)
    tau = gait_clock(config, tau, steps, s)
    wire = plan_wire(tau) if plan_wire is not None else None
    ol = open_loop_commands(plan, tau, turn, wire)
    if correction is not None:
        ol = ol + correction(tau)
    raw = ol + config.residual_scale * a[:, :N_RESIDUALS]
    cmd = np.minimum(np.maximum(raw, low), high)
    clamped = raw != cmd
    slowed = np.zeros_like(clamped)
    if config.wire_speed_limit is not None:
        if last_wire is None:
            raise ValueError(f"wire_speed_limit={config.wire_speed_limit:g} m/s moves each "
                             f"wire from its last command: give last_wire, (N, 4) = "
                             f"({len(actions)}, 4) m")
        fast = cmd
        cmd = wire_speed(cmd, last_wire, config.wire_speed_limit, config.control_dt)
        slowed = cmd != fast
    return WireCommand(a, clipped, s, turn, tau, ol, cmd, clamped, slowed)
