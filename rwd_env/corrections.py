"""What the drums can correct of a robot's tying errors, and what must be re-tied.

Each drive wire runs from its drum through the branch unit to a front and a back leg of
one side, and is knotted at each leg (a *wire end*, named ``"<wire>@<leg>"``). A knot tied
off by a length s shifts that leg's tied-state joint angles: per leg,
q0' = q0 + e with G e the two wire ends' length errors (G the leg's 2 x 2 tendon Jacobian,
m/rad; ``rwd_env.model``: the tension is k (G (q - q0) - G e + e0 - l_drum)). A drum moves
both ends of its wire together, so four drums (one constant offset each) cannot cancel
eight joint offsets:

* ``drum_correction``: the constant wire offset per drum (m, added to the plan's wire
  lengths) that least-squares cancels the joint errors of both legs of each side, the
  remaining joint error of a leg being e + G^-1 delta;
* ``retie_advice``: for that remaining error, how many mm to shorten (+) or lengthen (-)
  each wire end; applied, what is left of the tying errors is exactly what the drum
  correction cancels;
* ``plan_correction``: the corrected plan's offsets for a believed robot (a ``rwd_env.sysid``
  result): the drum correction plus its wires' stretch under the plan's tensions, wound
  in ahead of time. The env (``EnvConfig.robot``) and the hardware runner (``deploy
  --robot``) add it to the open loop, under any residual policy.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from rwd_env import names
from rwd_env.gait import PAPER_FINAL_DESIGN, GaitDesign, plan_gait
from rwd_env.params import (
    SYSID_EFFICIENCY_BOUNDS,
    SYSID_MAX_LATENCY,
    SYSID_TYING_BOUND,
    IdentificationError,
    PhysicsParams,
)

SIDES = ((0, 1), (2, 3))  # (front, back) leg indices of each side in names.LEGS


def _legs(tying_error) -> np.ndarray:
    e = np.asarray(tying_error, dtype=float)
    if e.shape != (8,) or not np.all(np.isfinite(e)):
        raise ValueError(f"tying_error must be 8 finite angles in rad (names.LEG_JOINTS "
                         f"order), got {tying_error!r}")
    return e.reshape(4, 2)


def leg_jacobians(design: GaitDesign = PAPER_FINAL_DESIGN) -> list[np.ndarray]:
    """The 2 x 2 tendon Jacobian G (m/rad) of each leg, ``names.LEGS`` order."""
    return [design.G_front if names.LEGS[i].startswith("front") else design.G_back
            for i in range(4)]


def drum_correction(tying_error, design: GaitDesign = PAPER_FINAL_DESIGN) -> np.ndarray:
    """(4,) m per wire (``names.WIRES`` order), to add to the planned wire lengths: the
    least-squares cancellation of the tying errors' joint errors over both legs a drum
    moves."""
    e = _legs(tying_error)
    g = leg_jacobians(design)
    out = np.zeros(4)
    for side, (front, back) in enumerate(SIDES):
        a = np.vstack([np.linalg.inv(g[front]), np.linalg.inv(g[back])])
        out[2 * side:2 * side + 2] = -np.linalg.lstsq(
            a, np.concatenate([e[front], e[back]]), rcond=None)[0]
    return out


def residual_joint_error(tying_error, delta: np.ndarray,
                         design: GaitDesign = PAPER_FINAL_DESIGN) -> np.ndarray:
    """(8,) rad, the joint errors left with the wire offsets ``delta`` (4,) m applied:
    e + G^-1 delta per leg."""
    e = _legs(tying_error)
    g = leg_jacobians(design)
    d = np.asarray(delta, dtype=float)
    out = e.copy()
    for side, (front, back) in enumerate(SIDES):
        for leg in (front, back):
            out[leg] = e[leg] + np.linalg.solve(g[leg], d[2 * side:2 * side + 2])
    return out.ravel()


def wire_ends() -> list[str]:
    """The 8 wire-end names, "<wire>@<leg>", in the order ``retie_advice`` gives them."""
    return [f"{w}@{leg}" for w in names.WIRES for leg in names.wire_legs(w)]


def retie_advice(tying_error, design: GaitDesign = PAPER_FINAL_DESIGN) -> dict[str, float]:
    """mm to shorten (+) or lengthen (-) each wire end so that what is left of the tying
    errors is the part ``drum_correction`` cancels: G e_left per leg, e_left the joint
    error the drum correction leaves."""
    left = residual_joint_error(tying_error, drum_correction(tying_error, design),
                                design).reshape(4, 2)
    g = leg_jacobians(design)
    out = {}
    for w in names.WIRES:
        row = names.wire_row(w)
        for leg in names.wire_legs(w):
            i = names.LEGS.index(leg)
            out[f"{w}@{leg}"] = float(1e3 * g[i][row] @ left[i])
    return out


def apply_retie(tying_error, retie_mm: dict[str, float], round_mm: float = 0.0,
                design: GaitDesign = PAPER_FINAL_DESIGN) -> np.ndarray:
    """(8,) rad, the tying errors after each wire end is shortened by ``retie_mm`` (each
    rounded to ``round_mm`` first, as a hand would: 0 keeps them exact)."""
    e = _legs(tying_error).copy()
    g = leg_jacobians(design)
    missing = sorted(set(wire_ends()) - set(retie_mm))
    if missing:
        raise ValueError(f"retie_mm lacks wire end(s) {missing}")
    for i, leg in enumerate(names.LEGS):
        side = leg.split("_")[1]
        s = np.array([retie_mm[f"{side}_{k}@{leg}"] for k in (1, 2)], dtype=float)
        if round_mm > 0:
            s = np.round(s / round_mm) * round_mm
        e[i] = e[i] - np.linalg.solve(g[i], s * 1e-3)
    return e.ravel()


# ---- the corrected plan ---------------------------------------------------------------
STRETCH_SAMPLES = 256  # entries of the stretch table over one gait period
STRETCH_PERIODS = 3  # gait periods simulated per iteration; the last one is tabulated
STRETCH_ITERATIONS = 2  # simulate, tabulate, command, simulate again


@dataclass(frozen=True)
class PlanCorrection:
    """Wire offsets (m) added to the open-loop plan for a believed robot: a constant per
    wire (the drum-correctable part of its tying errors) and a periodic table by gait
    time (its wires' and servos' stretch under the tension the plan pulls above the
    preload, (T - P0) / k_series, wound in ahead of time)."""

    constant: np.ndarray  # (4,) m, names.WIRES order
    period: float  # s, the plan's gait period (walking scale 1)
    stretch: np.ndarray  # (STRETCH_SAMPLES, 4) m at gait times k period / samples

    def at(self, tau) -> np.ndarray:
        """(n, 4) m of offsets at gait times ``tau`` (n,) s (periodic, linear between the
        table's entries)."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        return offsets_at(self.constant[None], self.stretch[None], self.period, tau,
                          np.zeros(len(tau), dtype=np.int64))


def offsets_at(constant: np.ndarray, stretch: np.ndarray, period: float, tau: np.ndarray,
               which: np.ndarray) -> np.ndarray:
    """(n, 4) m: ``PlanCorrection.at`` for n robots with their own corrections, robot k's
    being ``constant[which[k]]`` (4,) and ``stretch[which[k]]`` (samples, 4), at gait
    times ``tau`` (n,) s."""
    k = stretch.shape[1]
    x = np.mod(tau / period, 1.0) * k
    i0 = np.floor(x).astype(np.int64) % k
    f = (x - np.floor(x))[:, None]
    return (constant[which] + (1 - f) * stretch[which, i0]
            + f * stretch[which, (i0 + 1) % k])


def plan_correction(robot: PhysicsParams, task: str, control_dt: float,
                    stretch: bool = True, tether_layout: str | None = None) -> PlanCorrection:
    """The corrected plan's offsets for ``robot`` (what the controller believes: a
    ``rwd_env.sysid`` result) on ``task`` ("floor" or "midair"): the drum correction of
    its tying errors, and (``stretch``) the stretch it shows under the plan's tensions,
    found by simulating the robot on the corrected plan ``STRETCH_ITERATIONS`` times (the
    tensions change as the commands do), each time ``STRETCH_PERIODS`` gait periods from
    home and tabulating the last (floor: with the chain laid as ``tether_layout``, default
    the default layout)."""
    from rwd_env.model import home_qpos, load_model
    from rwd_env.sim import WireDriveSim

    if task not in ("floor", "midair"):
        raise ValueError(f"task must be 'floor' or 'midair', got {task!r}")
    plan = plan_gait(PAPER_FINAL_DESIGN)
    const = drum_correction(robot.tying_error)
    table = np.zeros((STRETCH_SAMPLES, 4))
    corr = PlanCorrection(const, plan.period, table)
    if not stretch:
        return corr
    model = (load_model(task, robot, tether_layout=tether_layout) if tether_layout
             else load_model(task, robot))
    sim = WireDriveSim(model, robot, control_dt)
    steps = int(round(STRETCH_PERIODS * plan.period / control_dt))
    tau = np.arange(steps + 1) * control_dt
    cmd = plan.wire_length_at(tau)
    last = tau >= (STRETCH_PERIODS - 1) * plan.period
    grid = np.arange(STRETCH_SAMPLES) * plan.period / STRETCH_SAMPLES
    for _ in range(STRETCH_ITERATIONS):
        off = corr.at(tau)
        sim.reset(home_qpos(model), cmd[0] + off[0])
        tension = np.zeros((steps + 1, 4))
        tension[0] = sim.wire_tension()
        for k in range(1, steps + 1):
            sim.step(cmd[k] + off[k])
            tension[k] = sim.wire_tension()
        # the plan's wire lengths assume the preload's tension (the actuator's pre-stretch
        # holds it at the tied state): above it the wire and servo give (T - P0) / k_s,
        # which the drum winds in ahead (a smaller command pays out less)
        stretch_m = -(tension[last] - robot.antagonist_preload) / robot.series_stiffness
        phase = np.mod(tau[last], plan.period)
        order = np.argsort(phase)
        table = np.stack([np.interp(grid, phase[order], stretch_m[order, w],
                                    period=plan.period) for w in range(4)], axis=1)
        corr = PlanCorrection(const, plan.period, table)
    return corr


def believed_robot(truth: PhysicsParams, base: PhysicsParams, rng: np.random.Generator,
                   error: IdentificationError | None = None) -> PhysicsParams:
    """What ``rwd_env.sysid`` would report for ``truth``, drawn: ``base`` with the values
    the motor log reveals taken from ``truth`` (command latency, servo and wire stiffness,
    efficiency, the leg link masses, the tying errors), each but the masses and the servo
    stiffness (their errors not measured) off by a Gaussian of ``error``'s size (default
    ``IdentificationError()``, the validation's); everything else stays ``base``'s, as the
    identification holds it. Latency clipped to [0, 0.06] s, efficiency to [0.5, 1],
    tying errors to +-0.25 rad (the identification's own limits)."""
    e = error or IdentificationError()
    lo, hi = -SYSID_TYING_BOUND, SYSID_TYING_BOUND
    elo, ehi = SYSID_EFFICIENCY_BOUNDS
    z = rng.standard_normal(11)
    return replace(
        base,
        command_latency=float(np.clip(truth.command_latency + e.command_latency * z[0],
                                      0.0, SYSID_MAX_LATENCY)),
        servo_stiffness=truth.servo_stiffness,
        wire_stiffness=float(truth.wire_stiffness * np.exp(e.wire_stiffness * z[1])),
        efficiency=float(np.clip(truth.efficiency + e.efficiency * z[2], elo, ehi)),
        thigh_mass=truth.thigh_mass, shank_mass=truth.shank_mass,
        tying_error=tuple(float(x) for x in np.clip(np.asarray(truth.tying_error)
                                                    + e.tying_error * z[3:], lo, hi)))


def outside_ranges(robot: PhysicsParams, ranges, base: PhysicsParams | None = None
                   ) -> list[str]:
    """Where ``robot`` lies outside the randomisation ``ranges`` a policy was trained on
    (around ``base``, the training physics): one line per parameter naming it, its value
    and the range; empty if inside."""
    base = base or PhysicsParams()
    out = []
    direct = {"wire_stiffness": "wire_stiffness", "efficiency": "efficiency",
              "command_latency": "command_latency", "floor_friction": "floor_friction"}
    scaled = {"body_mass": ("body_mass_scale", base.body_mass),
              "thigh_mass": ("link_mass_scale", base.thigh_mass),
              "shank_mass": ("link_mass_scale", base.shank_mass),
              "servo_stiffness": ("servo_gain_scale", base.servo_stiffness)}
    for field, rng_name in direct.items():
        iv, v = getattr(ranges, rng_name), getattr(robot, field)
        if not iv.low - 1e-12 <= v <= iv.high + 1e-12:
            out.append(f"{field} = {v:.6g} outside the trained range [{iv.low:.6g}, "
                       f"{iv.high:.6g}]")
    for field, (rng_name, b) in scaled.items():
        iv, v = getattr(ranges, rng_name), getattr(robot, field)
        if not iv.low * b - 1e-12 <= v <= iv.high * b + 1e-12:
            out.append(f"{field} = {v:.6g} outside the trained range [{iv.low * b:.6g}, "
                       f"{iv.high * b:.6g}]")
    iv = ranges.tying_error
    for i, v in enumerate(robot.tying_error):
        if not iv.low - 1e-12 <= v <= iv.high + 1e-12:
            out.append(f"tying_error[{i}] = {v:.4g} rad outside the trained range "
                       f"[{iv.low:.4g}, {iv.high:.4g}]")
    return out
