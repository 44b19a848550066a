"""The achievable bound midair: the best periodic four-drum wire correction per robot.

``trajectory_oracle`` knows each robot's true physics and sees its true foot error, and
learns, by iterative learning control over gait cycles, the periodic wire offsets
(a ``PlanCorrection`` table, added to the paper's plan) that bring its feet closest to the
plan. Four drums cannot cancel eight joint offsets, nor the stretch's every harmonic, so
what is left is what no wire command on this robot can remove: targets for the
identified pipeline and for the policies are set against it (issue 19).

One iteration simulates every robot ``ORACLE_PERIODS`` gait periods from home on its
current correction (batched, through ``rwd_env.evaluation.rollout``, so its feet are
measured as the evaluation measures them), averages each foot's error (body frame, against
the plan's feet) over the last periods by gait phase, and moves the correction by
``gain`` x the wire offsets that least-squares cancel that error a lead later
(each side's two wires against its two legs' four foot coordinates, through the feet's
kinematic Jacobian and the legs' tendon Jacobians, ``rwd_env.corrections``); the lead is
the robot's command latency plus one control period, the update smoothed over
``SMOOTH_SAMPLES`` table entries. It starts from the plan corrected for the true robot
(``rwd_env.corrections.plan_correction``) and keeps, per robot, the correction of the
iteration with the lowest foot RMS over its measured periods (by that measure never worse
than its start; the 30 s evaluation measures it again).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rwd_env import kinematics as kin
from rwd_env.corrections import (
    SIDES,
    STRETCH_SAMPLES,
    PlanCorrection,
    leg_jacobians,
    plan_correction,
)
from rwd_env.gait import PAPER_FINAL_DESIGN, plan_gait
from rwd_env.params import CONTROL_DT, PhysicsParams

ORACLE_PERIODS = 3  # gait periods simulated per iteration; the last two are averaged
ORACLE_ITERATIONS = 12
ORACLE_GAIN = 0.5
SMOOTH_SAMPLES = 3.0  # std, in table entries (of STRETCH_SAMPLES a period), of the smoothing
FD = 1e-6  # rad, the finite-difference step of the feet's Jacobian


def foot_to_wire(samples: int = STRETCH_SAMPLES) -> np.ndarray:
    """(samples, 2 sides, 2, 4): per gait-table entry, the least-squares map from a side's
    two legs' foot errors (front x, z, back x, z; m) to its two wire offsets (m) that
    cancel them: -pinv([J_front G_front^-1; J_back G_back^-1]), J a foot's Jacobian in its
    joint angles at the planned angles, G the leg's tendon Jacobian (a wire offset d moves
    the leg's joints by G^-1 d, ``rwd_env.corrections.residual_joint_error``)."""
    plan = plan_gait(PAPER_FINAL_DESIGN)
    q = plan.joint_angles_at(np.arange(samples) * plan.period / samples)  # (S, 4, 2)
    jac = np.empty((samples, 4, 2, 2))
    for j in range(2):
        dq = np.zeros(2)
        dq[j] = FD
        jac[..., j] = (kin.fk(q + dq) - kin.fk(q - dq)) / (2 * FD)
    g = leg_jacobians(PAPER_FINAL_DESIGN)
    out = np.empty((samples, 2, 2, 4))
    for side, (front, back) in enumerate(SIDES):
        m = np.concatenate([jac[:, front] @ np.linalg.inv(g[front]),
                            jac[:, back] @ np.linalg.inv(g[back])], axis=1)  # (S, 4, 2)
        out[:, side] = -np.linalg.pinv(m)
    return out


def _smooth(table: np.ndarray, sigma: float) -> np.ndarray:
    """Circular Gaussian smoothing of (n, S, 4) along the table axis."""
    s = table.shape[1]
    k = np.fft.rfftfreq(s) * s
    kernel = np.exp(-0.5 * (2 * np.pi * k * sigma / s) ** 2)
    return np.fft.irfft(np.fft.rfft(table, axis=1) * kernel[None, :, None], n=s, axis=1)


def trajectory_oracle(truths: Sequence[PhysicsParams], task: str = "midair",
                      control_dt: float = CONTROL_DT, iterations: int = ORACLE_ITERATIONS,
                      gain: float = ORACLE_GAIN) -> dict:
    """The oracle's corrections for robots ``truths`` (midair). Returns {"corrections":
    one ``PlanCorrection`` per robot (its best iteration's), "history": (iterations + 1,
    n) foot RMS in mm over the last ``ORACLE_PERIODS`` - 1 periods of each iteration,
    "best_iteration": (n,)}."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.evaluation import rollout

    if task != "midair":
        raise ValueError(f"the trajectory oracle is midair only (foot error against the "
                         f"plan), got task {task!r}")
    if not (isinstance(iterations, int) and iterations >= 0):
        raise ValueError(f"iterations must be an int >= 0, got {iterations!r}")
    if not 0 < gain <= 1:
        raise ValueError(f"gain must be in (0, 1], got {gain}")
    truths = list(truths)
    n = len(truths)
    plan = plan_gait(PAPER_FINAL_DESIGN)
    period, S = plan.period, STRETCH_SAMPLES
    start = [plan_correction(t, task, control_dt) for t in truths]
    table = np.stack([c.stretch + c.constant for c in start])  # (n, S, 4)
    best = table.copy()
    best_rms = np.full(n, np.inf)
    best_it = np.zeros(n, dtype=np.int64)
    history = []
    steps = int(round(ORACLE_PERIODS * period / control_dt))
    first = int(np.ceil(period / control_dt))  # the first period settles, unused
    cfg = EnvConfig(task=task, control_dt=control_dt)
    m = foot_to_wire(S)
    grid = np.arange(S) * period / S
    lead = np.array([t.command_latency for t in truths]) + control_dt
    for it in range(iterations + 1):
        err = np.zeros((n, steps, 4, 2))
        tau = np.zeros(steps)

        def collect(t, info, _ended, err=err, tau=tau):
            err[:, t] = info["feet"] - info["planned_feet"]
            tau[t] = info["gait_time"][0]

        corrs = [PlanCorrection(np.zeros(4), period, table[i]) for i in range(n)]
        rollout(cfg, steps, params=truths, corrections=corrs, on_step=collect)
        e = err[:, first:]
        rms = np.sqrt((e**2).sum(axis=3).mean(axis=(1, 2))) * 1e3
        history.append(rms)
        better = rms < best_rms
        best[better], best_rms[better], best_it[better] = table[better], rms[better], it
        if it == iterations:
            break
        # the error by gait phase, a lead later (the command acts after the latency)
        phase = np.mod(tau[first:], period)
        order = np.argsort(phase)
        ef = e.reshape(n, -1, 8)[:, order]
        upd = np.zeros((n, S, 4))
        for i in range(n):
            at = np.mod(grid + lead[i], period)
            eg = np.stack([np.interp(at, phase[order], ef[i, :, c], period=period)
                           for c in range(8)], axis=1).reshape(S, 4, 2)
            for side, (front, back) in enumerate(SIDES):
                fe = np.concatenate([eg[:, front], eg[:, back]], axis=1)  # (S, 4)
                upd[i, :, 2 * side:2 * side + 2] = np.einsum("sij,sj->si", m[:, side], fe)
        table = table + gain * _smooth(upd, SMOOTH_SAMPLES)
    return {"corrections": [PlanCorrection(np.zeros(4), period, best[i]) for i in range(n)],
            "history": np.array(history), "best_iteration": best_it}
