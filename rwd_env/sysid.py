"""System identification from the motor unit's own log.

    python -m rwd_env.sysid LOG.jsonl [--task floor|midair] --out params.json

Reads the JSON-lines log that ``python -m rwd_env.deploy run --log`` (or ``sim --log``)
writes, replays the logged goal positions through the model and fits what the motor side
can reveal, in two stages:

1. **command latency and servo stiffness, without physics.** The drum sits at its target
   (the command, delayed by the latency and slew-limited at the motor's no-load speed,
   ``rwd_env.sim.DrumPath``) plus T / k_servo under the wire's tension T. For each
   candidate latency (whole sim steps) the logged positions minus the replayed targets are
   regressed on the logged tensions through the origin; the latency with the smallest
   residual wins and the slope is 1 / k_servo (standard error from the regression).
2. **wire stiffness, transmission efficiency, the thigh and shank mass scales and the 8
   tying errors, by replay.**
   Levenberg-Marquardt on the logged tensions: each iteration replays the log on a batch of
   robots (the current estimate and one finite-difference step per parameter, then the
   trial steps) in one ``BatchedWireDriveSim``. The uncertainty of each value is from the
   Gauss-Newton covariance sigma^2 (J^T J)^-1 at the optimum, sigma the RMS tension
   residual. Stage 2 runs at the latency found and one sim step either side (the latency
   and the stage-2 values trade off into local minima), one step further while the best
   is at an edge, and keeps the lowest posterior cost; a value whose standard deviation
   exceeds a quarter of its plausible range or half its prior's, or that ends on its
   bound (``at_bound``), is flagged ``determined: false`` (the log does not pin it down);
   each value's ``posterior`` is the Gaussian of its MAP value and standard deviation.

The output is a ``PhysicsParams`` JSON: every field (the base params with the fitted values
written in), plus a ``sysid`` entry with the fit report and ``retie_mm``: per wire end, the
mm to shorten (+) or lengthen (-) it by for the part of the identified tying errors the
drums cannot correct (``rwd_env.corrections``), both ignored by ``PhysicsParams.from_dict``;
it loads wherever physics does (``gymnasium.make(..., physics=...)``, a training config's
``physics:`` key, ``python -m rwd_env.deploy sim --physics``). A figure of logged against
simulated drum positions and tensions, before and after the fit, goes beside it.
Nothing is written unless the whole fit succeeds.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rwd_env.corrections import retie_advice
from rwd_env.deploy import runlog
from rwd_env.deploy.config import MotorConfig
from rwd_env.deploy.runlog import RunLog
from rwd_env.params import (
    MOTOR_NO_LOAD_SPEED,
    RETIE_KEY,
    SYSID_EFFICIENCY_BOUNDS,
    SYSID_KEY,
    SYSID_MAX_LATENCY,
    SYSID_TYING_BOUND,
    PhysicsParams,
    load_physics,
)

LOG = logging.getLogger(__name__)
MIN_CYCLES = 100  # a log shorter than this (2 s at 50 Hz) cannot separate the parameters
# the walking scale to log the midair open loop at (deploy run --walking-scale): the
# fastest the runner accepts. At the gait's own 1.0 the leg's inertia hardly shows beside
# its weight, and the fit trades the leg link masses against an equal offset of every
# joint of a side: on the hardest 7 validation robots (seed 2026) 30 of 56 tying errors
# met their tolerance at 1.0, 39 at 1.5 and 45 at 2.0 (a 12 s log each; 53 at 2.0 with the
# latency search widened below; the runner refuses a walking scale above 2)
CALIBRATION_WALKING_SCALE = 2.0
MAX_LATENCY_FITS = 9  # stage-2 fits at most, over the latency steps tried
MAX_LATENCY = SYSID_MAX_LATENCY  # s, the longest command latency considered
# the thigh's and the shank's mass scales are fitted beside the tying errors: midair both
# act on the wires through the legs' weight, and with the masses held at nominal a robot
# 10 % off in link mass had every tying error wrong by up to 0.16 rad (issue 19)
STAGE2 = ("wire_stiffness", "efficiency", "thigh_mass_scale", "shank_mass_scale",
          *(f"tying_error_{i}" for i in range(8)))
LOG_SCALED = ("wire_stiffness", "thigh_mass_scale", "shank_mass_scale")  # as logarithms
# plausible range of each fitted value; a standard deviation above a quarter of it means
# the log does not determine the value
PLAUSIBLE = {"command_latency": 0.04, "servo_stiffness": 3.0e4, "wire_stiffness": 3.0e4,
             "efficiency": 0.2, "thigh_mass_scale": 0.3, "shank_mass_scale": 0.3,
             **{f"tying_error_{i}": 0.16 for i in range(8)}}
FD_STEP = {"wire_stiffness": 0.02, "efficiency": 0.005,  # log-stiffness, efficiency
           "thigh_mass_scale": 0.02, "shank_mass_scale": 0.02,  # log-scale
           **{f"tying_error_{i}": 0.003 for i in range(8)}}  # rad
# prior standard deviation of each stage-2 value around its base (the randomisation ranges
# as spreads): the fit is the maximum a posteriori estimate, so a direction the log does
# not inform stays at the base instead of wandering to a bound
PRIOR_STD = {"wire_stiffness": 0.5, "efficiency": 0.05,  # log-stiffness, efficiency
             # log-scale: the std of the +-15 % uniform range, 0.15 / sqrt(3)
             "thigh_mass_scale": 0.087, "shank_mass_scale": 0.087,
             **{f"tying_error_{i}": 0.05 for i in range(8)}}  # rad
BOUNDS = {"wire_stiffness": (np.log(3.0e3), np.log(3.0e5)),
          "efficiency": SYSID_EFFICIENCY_BOUNDS,
          "thigh_mass_scale": (np.log(0.5), np.log(1.5)),
          "shank_mass_scale": (np.log(0.5), np.log(1.5)),
          **{f"tying_error_{i}": (-SYSID_TYING_BOUND, SYSID_TYING_BOUND) for i in range(8)}}


def read_log(path: Path, task: str | None = None,
             motor_config: MotorConfig | None = None) -> RunLog:
    """A runner log (``rwd_env.deploy.runlog.read_log``) long enough to identify from."""
    return runlog.read_log(path, task, motor_config, min_cycles=MIN_CYCLES)


# ---- stage 1: latency and servo stiffness --------------------------------------------
def drum_targets(log: RunLog, latencies_steps: np.ndarray, sim_dt: float,
                 drum0: np.ndarray) -> np.ndarray:
    """(L, K, 4) m: the drum target at the end of each logged period, per latency."""
    from rwd_env.sim import DrumPath

    nsub = int(round(log.control_dt / sim_dt))
    n = len(latencies_steps)
    path = DrumPath(n, nsub)
    rate = MOTOR_NO_LOAD_SPEED * log.motor_config.drum_radius * sim_dt
    for i, lat in enumerate(latencies_steps):
        path.configure(i, int(lat), rate)
    path.reset(np.arange(n), np.tile(drum0, (n, 1)))
    out = np.empty((n, len(log.command), 4))
    rows = np.arange(n)
    for k, c in enumerate(log.command):
        out[:, k] = path.advance(np.tile(c, (n, 1)), rows)[:, -1]
    return out


def fit_latency_and_servo(log: RunLog, sim_dt: float, k_guess: float) -> dict:
    """Stage 1; returns latency (s), servo stiffness (N/m), their std and the SSE curve."""
    lats = np.arange(0, int(round(MAX_LATENCY / sim_dt)) + 1)
    x = log.tension[1:].ravel()
    k = k_guess
    for _ in range(3):  # the start target depends on k through the first reading
        drum0 = log.drum[0] - log.tension[0] / k
        tg = drum_targets(log, lats, sim_dt, drum0)
        y = (log.drum[1:][None] - tg[:, :-1]).reshape(len(lats), -1)
        c = (y @ x) / (x @ x)  # slope through the origin per latency
        sse = ((y - c[:, None] * x[None]) ** 2).sum(axis=1)
        best = int(np.argmin(sse))
        k = 1.0 / c[best]
    n = len(x)
    se_c = math.sqrt(sse[best] / (n - 1) / (x @ x))
    # latency: the model quantises it to sim steps; its uncertainty is the half step unless
    # the SSE curve is flat over more (then the spread of near-minimal latencies)
    near = lats[sse <= sse[best] * (1 + 4.0 / n) + 1e-30]
    lat_std = max(0.5 * sim_dt, float(np.ptp(near)) * sim_dt / 2)
    return {"command_latency": float(lats[best] * sim_dt), "command_latency_std": lat_std,
            "servo_stiffness": float(k), "servo_stiffness_std": float(se_c / c[best] ** 2),
            "latency_curve_s": (lats * sim_dt).tolist(), "latency_sse": sse.tolist(),
            "drum_rms_mm": float(math.sqrt(sse[best] / n) * 1e3)}


# ---- stage 2: replay ---------------------------------------------------------------------
def _params_from(base: PhysicsParams, theta: np.ndarray) -> PhysicsParams:
    """``base`` with stage 2's values: theta = (log wire stiffness, efficiency, log of the
    thigh's and of the shank's mass over ``base``'s, 8 tying errors)."""
    return replace(base, wire_stiffness=float(np.exp(theta[0])), efficiency=float(theta[1]),
                   thigh_mass=base.thigh_mass * float(np.exp(theta[2])),
                   shank_mass=base.shank_mass * float(np.exp(theta[3])),
                   tying_error=tuple(float(v) for v in theta[4:12]))


def _theta_of(p: PhysicsParams) -> np.ndarray:
    """theta of ``p`` itself (its link masses are the scales' 1)."""
    return np.array([np.log(p.wire_stiffness), p.efficiency, 0.0, 0.0, *p.tying_error])


def replay(log: RunLog, params: list[PhysicsParams], nthread: int | None = None) -> dict:
    """Replay the logged commands on one robot per ``params``; simulated drum positions and
    tensions (M, K, 4) aligned with the log (index k: after command k - 1)."""
    from rwd_env.model import home_qpos, load_model
    from rwd_env.sim import BatchedWireDriveSim

    variant = "floor" if log.task == "floor" else "midair"
    models = [load_model(variant, p) for p in params]
    sim = BatchedWireDriveSim(models, params, log.control_dt, nthread=nthread)
    m = len(params)
    home = np.tile(home_qpos(models[0]), (m, 1))
    k_servo = np.array([p.servo_stiffness for p in params])[:, None]
    start = log.drum[0] - log.tension[0] / k_servo  # the drum targets at the first reading
    sim.reset(np.arange(m), home, start)
    drum = np.empty((m, len(log.command), 4))
    ten = np.empty_like(drum)
    drum[:, 0], ten[:, 0] = sim.drum_position(), sim.wire_tension()
    failed = np.zeros(m, dtype=bool)
    for k in range(len(log.command) - 1):
        failed |= sim.step(np.tile(log.command[k], (m, 1)))
        drum[:, k + 1], ten[:, k + 1] = sim.drum_position(), sim.wire_tension()
    ten[failed] = np.nan
    return {"drum": drum, "tension": ten, "failed": failed}


def _residuals(log: RunLog, sim_tension: np.ndarray, skip: int) -> np.ndarray:
    """(M, R) tension residuals in N after the first ``skip`` cycles (settling)."""
    r = sim_tension[:, skip:] - log.tension[None, skip:]
    return np.where(np.isfinite(r), r, 1e3).reshape(len(sim_tension), -1)


def fit_replay(log: RunLog, base: PhysicsParams, iterations: int = 8, skip: int = 25,
               verbose: bool = True, noise_N: float | None = None) -> dict:
    """Stage 2: Levenberg-Marquardt (maximum a posteriori, prior ``PRIOR_STD`` about
    ``base``) over (log wire stiffness, efficiency, log thigh and shank mass scales, tying
    errors). ``noise_N``: the tension measurement noise; by default the RMS residual of a
    first fit without the prior's weight is not known, so the current-sensor resolution
    from the log is used."""
    theta0 = theta = _theta_of(base)
    prior = np.array([PRIOR_STD[n] for n in STAGE2])
    if noise_N is None:  # the finest nonzero step between logged tensions: the resolution
        d = np.abs(np.diff(np.sort(np.unique(log.tension.round(9)))))
        noise_N = float(max(np.min(d[d > 0]) / math.sqrt(12), 0.05)) if d.size else 0.1

    def total(r: np.ndarray, t: np.ndarray) -> float:
        return float(r @ r) / noise_N**2 + float((((t - theta0) / prior) ** 2).sum())
    steps = np.array([FD_STEP[n] for n in STAGE2])
    lo = np.array([BOUNDS[n][0] for n in STAGE2])
    hi = np.array([BOUNDS[n][1] for n in STAGE2])
    lam = 1e-2
    history = []
    r0 = _residuals(log, replay(log, [_params_from(base, theta)])["tension"], skip)[0]
    cost = total(r0, theta)
    rms_before = math.sqrt(float(r0 @ r0) / len(r0))

    def fd(t: np.ndarray) -> np.ndarray:
        """Finite-difference steps at ``t``, each away from a bound it would cross."""
        return np.where(t + steps > hi, -steps, steps)

    for it in range(iterations):
        h = fd(theta)
        thetas = [theta] + [theta + np.eye(len(theta))[j] * h[j] for j in range(len(theta))]
        res = _residuals(log, replay(log, [_params_from(base, t) for t in thetas])["tension"],
                         skip)
        r = res[0]
        J = ((res[1:] - r) / h[:, None]).T  # (R, P)
        A = J.T @ J / noise_N**2 + np.diag(1.0 / prior**2)
        g = J.T @ r / noise_N**2 + (theta - theta0) / prior**2
        trials, lams = [], [lam * f for f in (0.1, 1.0, 10.0, 100.0)]
        for la in lams:
            delta = -np.linalg.solve(A + la * np.diag(np.diag(A) + 1e-12), g)
            trials.append(np.clip(theta + delta, lo, hi))
        tr = _residuals(log, replay(log, [_params_from(base, t) for t in trials])["tension"],
                        skip)
        costs = np.array([total(tr[i], trials[i]) for i in range(len(trials))])
        j = int(np.argmin(costs))
        improved = costs[j] < cost
        history.append({"iteration": it, "objective": float(min(costs[j], cost)),
                        "rms_tension_N": math.sqrt(float(tr[j] @ tr[j]) / len(r))
                        if improved else math.sqrt(float(r @ r) / len(r)),
                        "lambda": lams[j] if improved else lam * 10})
        if verbose:
            LOG.info("iteration %d: RMS tension error %.3f N", it,
                     history[-1]["rms_tension_N"])
        if improved:
            rel = (cost - costs[j]) / cost
            theta, cost, lam = trials[j], float(costs[j]), max(lams[j], 1e-6)
            if rel < 1e-4:
                break
        else:
            lam *= 10.0
    # covariance at the optimum
    h = fd(theta)
    thetas = [theta] + [theta + np.eye(len(theta))[j] * h[j] for j in range(len(theta))]
    res = _residuals(log, replay(log, [_params_from(base, t) for t in thetas])["tension"], skip)
    r = res[0]
    J = ((res[1:] - r) / h[:, None]).T
    # posterior covariance, the noise taken as the larger of the resolution and the RMS
    # residual (model error counts as noise)
    sigma2 = max(noise_N**2, float(r @ r) / max(len(r) - len(theta), 1))
    info = J.T @ J / sigma2
    cov = np.linalg.inv(info + np.diag(1.0 / prior**2))
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return {"theta": theta, "std_theta": std, "prior_std": prior, "rms_before_N": rms_before,
            "rms_after_N": math.sqrt(float(r @ r) / len(r)), "history": history,
            "noise_N": noise_N, "information_eigenvalues": np.linalg.eigvalsh(info).tolist()}


def refine_latency(log: RunLog, params: PhysicsParams, around: float, span_steps: int = 6,
                   skip: int = 25) -> dict:
    """The latency (whole sim steps within +-``span_steps`` of ``around``) whose replay fits
    the logged tensions best, the others at ``params``; with the residual curve. The
    tensions see the latency far more sharply than the drum positions do (the wire
    couples it to the legs' motion)."""
    dt = params.sim_dt
    c = int(round(around / dt))
    steps = np.arange(max(0, c - span_steps), c + span_steps + 1)
    cands = [replace(params, command_latency=float(k * dt)) for k in steps]
    res = _residuals(log, replay(log, cands)["tension"], skip)
    sse = (res**2).sum(axis=1)
    best = int(np.argmin(sse))
    # uncertainty: the latencies whose residual is within the noise of the best
    n = res.shape[1]
    near = steps[sse <= sse[best] * (1 + 4.0 / math.sqrt(n))]
    return {"command_latency": float(steps[best] * dt),
            "command_latency_std": max(0.5 * dt, float(np.ptp(near)) * dt / 2),
            "latency_s": (steps * dt).tolist(), "tension_sse": sse.tolist()}


def identify(log: RunLog, base: PhysicsParams | None = None, iterations: int = 8,
             verbose: bool = True) -> tuple[PhysicsParams, dict]:
    """Both stages, the latency refined on the replayed tensions before and after the
    replay fit; (fitted params, report)."""
    base = base or PhysicsParams()
    t0 = time.time()
    s1 = fit_latency_and_servo(log, base.sim_dt, base.servo_stiffness)
    if verbose:
        LOG.info("stage 1: latency %.0f ms, servo stiffness %.0f N/m",
                 s1["command_latency"] * 1e3, s1["servo_stiffness"])
    current = replace(base, command_latency=s1["command_latency"],
                      servo_stiffness=s1["servo_stiffness"])
    lat = refine_latency(log, current, s1["command_latency"])
    current = replace(current, command_latency=lat["command_latency"])
    if verbose:
        LOG.info("latency from the tensions: %.0f ms", lat["command_latency"] * 1e3)
    # the latency and the stage-2 values trade off: one substep off, the others settle
    # in a local minimum (issue 19's validation: a 28 ms robot fitted at 30 ms left 4x the
    # truth's tension residual and 2 of 8 tying errors met; at 27.5 ms, 1x and 6 of 8).
    # So stage 2 runs at the latency found and one substep either side, and the one with
    # the lowest objective (posterior cost) is kept.
    # If the best is at the edge of the steps tried, the next step beyond it is tried too,
    # until the best has a worse neighbour on both sides (or a latency limit): at walking
    # scale 2 the soft-wire robot's stage-1 latency was two steps off.
    by_step: dict[int, dict] = {}

    def fit_at(k: int) -> None:
        lat_k = current.command_latency + k * base.sim_dt
        if k in by_step or not -1e-12 <= lat_k <= MAX_LATENCY + 1e-12:
            return
        start = replace(current, command_latency=max(lat_k, 0.0))
        s2_k = fit_replay(log, start, iterations, verbose=verbose and k == 0)
        cost_k = s2_k["history"][-1]["objective"] if s2_k["history"] else math.inf
        by_step[k] = {"command_latency": start.command_latency, "objective": cost_k,
                      "rms_tension_N": s2_k["rms_after_N"], "_fit": (start, s2_k)}

    for k in (0, -1, 1):
        fit_at(k)
    while True:
        kb = min(by_step, key=lambda k: by_step[k]["objective"])
        edge = [k for k in (kb - 1, kb + 1) if k not in by_step]
        n_before = len(by_step)
        for k in edge:
            fit_at(k)
        if len(by_step) == n_before or len(by_step) > MAX_LATENCY_FITS:
            break
    candidates = [by_step[k] for k in sorted(by_step)]
    best = min(candidates, key=lambda c: c["objective"])
    current, s2 = best["_fit"]
    for c in candidates:
        del c["_fit"]
    fitted = _params_from(current, s2["theta"])
    lat = refine_latency(log, fitted, fitted.command_latency, span_steps=3)
    if abs(lat["command_latency"] - fitted.command_latency) > 1e-12:  # moved: fit again
        current = replace(fitted, command_latency=lat["command_latency"])
        s2 = fit_replay(log, current, iterations, verbose=verbose)
        fitted = _params_from(current, s2["theta"])
    th, sd = s2["theta"], s2["std_theta"]
    values = {"command_latency": (lat["command_latency"], lat["command_latency_std"]),
              "servo_stiffness": (s1["servo_stiffness"], s1["servo_stiffness_std"]),
              "wire_stiffness": (float(np.exp(th[0])), float(np.exp(th[0]) * sd[0])),
              "efficiency": (float(th[1]), float(sd[1])),
              # over the base's link masses: the fit's thigh and shank are base x these
              "thigh_mass_scale": (float(np.exp(th[2])), float(np.exp(th[2]) * sd[2])),
              "shank_mass_scale": (float(np.exp(th[3])), float(np.exp(th[3]) * sd[3]))}
    for i in range(8):
        values[f"tying_error_{i}"] = (float(th[4 + i]), float(sd[4 + i]))
    fitted_report = report_values(values, s2, base)
    report = {"log": str(log.path), "task": log.task, "cycles": len(log.command),
              "log_walking_scale": log.walking_scale,
              "fitted": fitted_report,
              # re-tying advice from tying errors the log does not pin down can make a
              # robot worse (results/pipeline): the CLI warns when this is not empty
              "retie_undetermined_joints": [i for i in range(8) if not
                                            fitted_report[f"tying_error_{i}"]["determined"]],
              "series_stiffness_N_per_m": fitted.series_stiffness,
              "rms_drum_error_mm_stage1": s1["drum_rms_mm"],
              "rms_tension_error_N": {"base": s2["rms_before_N"], "fitted": s2["rms_after_N"]},
              "latency_curve_drum": {"latency_s": s1["latency_curve_s"],
                                     "sse": s1["latency_sse"]},
              "latency_curve_tension": {"latency_s": lat["latency_s"],
                                        "sse": lat["tension_sse"]},
              "iterations": s2["history"], "tension_noise_N": s2["noise_N"],
              "latency_candidates": candidates,
              "information_eigenvalues": s2["information_eigenvalues"],
              "not_fitted": "the body mass, friction, damping, antagonist and the tether: "
                            "held at the base params (the motor side sees them only mixed "
                            "into the tensions)",
              "wall_time_s": time.time() - t0}
    return fitted, report


def report_values(values: dict, s2: dict, base: PhysicsParams) -> dict:
    """Per fitted value (``values``: key -> (value, std)): the value, its standard
    deviation, its posterior (Gaussian about the MAP value with the Laplace standard
    deviation from the posterior cost's curvature: the prior's where the log is silent),
    whether it lies on its bound (stage 2, ``s2["theta"]`` against ``BOUNDS``: where the
    fit stopped, not what the log says) and whether the log determines it (never on a
    bound)."""
    th = np.asarray(s2["theta"])
    lo = np.array([BOUNDS[n][0] for n in STAGE2])
    hi = np.array([BOUNDS[n][1] for n in STAGE2])
    on = np.isclose(th, lo, rtol=0, atol=1e-9) | np.isclose(th, hi, rtol=0, atol=1e-9)
    on_bound = dict(zip(STAGE2, on.tolist(), strict=True))
    out = {}
    for k, (v, sd) in values.items():
        b = bool(on_bound.get(k, False))
        out[k] = {"value": v, "std": sd, "determined": _determined(k, sd, s2) and not b,
                  "at_bound": b, "posterior": {"kind": "gaussian", "mean": v, "std": sd},
                  "base": _base_value(base, k)}
    return out


def _determined(key: str, std: float, s2: dict) -> bool:
    """Pinned down by the log: the standard deviation under a quarter of the plausible
    range and (stage 2) under half the prior's, i.e. the data, not the prior, decided."""
    if std >= PLAUSIBLE[key] / 4:
        return False
    if key in STAGE2:
        j = STAGE2.index(key)
        # a log-scaled value's std is reported in its own unit: the prior's too
        prior = s2["prior_std"][j] * (np.exp(s2["theta"][j]) if key in LOG_SCALED else 1.0)
        return bool(std < 0.5 * prior)
    return True


def _base_value(base: PhysicsParams, key: str) -> float:
    if key.endswith("_mass_scale"):
        return 1.0
    if key.startswith("tying_error_"):
        return float(base.tying_error[int(key.rsplit("_", 1)[1])])
    return float(getattr(base, key))


def plot_fit(log: RunLog, base: PhysicsParams, fitted: PhysicsParams, path: Path) -> None:
    """Logged vs simulated drum positions and tensions, base and fitted params."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rwd_env import names

    r = replay(log, [base, fitted])
    t = np.arange(len(log.command)) * log.control_dt
    fig, axes = plt.subplots(2, 4, figsize=(16, 6), sharex=True)
    for w, wire in enumerate(names.WIRES):
        for row, (key, scale, unit) in enumerate((("drum", 1e3, "mm"),
                                                  ("tension", 1.0, "N"))):
            ax = axes[row, w]
            logged = (log.drum if key == "drum" else log.tension)[:, w] * scale
            ax.plot(t, logged, "k", lw=1.2, label="logged")
            ax.plot(t, r[key][0, :, w] * scale, "tab:red", lw=0.8, alpha=0.8,
                    label="model, base params")
            ax.plot(t, r[key][1, :, w] * scale, "tab:blue", lw=0.8, ls="--",
                    label="model, fitted params")
            ax.set_title(f"{wire}: {'drum position' if key == 'drum' else 'tension'}",
                         fontsize=9)
            ax.set_ylabel(unit)
            if row == 1:
                ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"System identification from {log.path.name} ({log.task})")
    fig.tight_layout()
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.sysid", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", type=Path, help="JSON-lines log of deploy run/sim --log")
    ap.add_argument("--task", choices=("floor", "midair"), default=None,
                    help="the experiment (default: the log header's)")
    ap.add_argument("--out", type=Path, required=True, help="PhysicsParams JSON to write")
    ap.add_argument("--base", type=Path, default=None,
                    help="PhysicsParams JSON of the values not fitted (default: nominal)")
    ap.add_argument("--motor-config", type=Path, default=None,
                    help="the motor configuration the log must match (default: standard)")
    ap.add_argument("--figure", type=Path, default=None,
                    help="figure path (default: <out stem>_fit.png beside --out)")
    ap.add_argument("--iterations", type=int, default=8, help="Levenberg-Marquardt steps")
    a = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="  %(message)s")
    try:
        base = load_physics(a.base) if a.base else PhysicsParams()
        cfg = MotorConfig.load(a.motor_config)
        log = read_log(a.log, a.task, cfg)
        print(f"{a.log}: {len(log.command)} cycles of the {log.task} experiment", flush=True)
        fitted, report = identify(log, base, a.iterations)
        fig = a.figure or a.out.with_name(f"{a.out.stem}_fit.png")
        a.out.parent.mkdir(parents=True, exist_ok=True)
        plot_fit(log, base, fitted, fig)
        report["figure"] = str(fig)
        retie = retie_advice(fitted.tying_error)
        out = {**fitted.to_dict(), RETIE_KEY: retie, SYSID_KEY: report}
        tmp = a.out.with_name(f".{a.out.stem}.tmp{a.out.suffix}")
        tmp.write_text(json.dumps(out, indent=2))
        os.replace(tmp, a.out)
    except ValueError as e:  # LogError, a bad params file or motor config
        print(f"error: {e}", file=sys.stderr)
        return 2
    for k, v in report["fitted"].items():
        flag = ("" if v["determined"] else "   (at the fit's bound: not determined by this "
                "log)" if v["at_bound"] else "   (not determined by this log)")
        print(f"  {k:>18s} = {v['value']:.6g} ± {v['std']:.2g}{flag}")
    print("re-tying advice, mm to shorten (+) or lengthen (-) each wire end, for the part "
          "of the tying errors the drums cannot correct:")
    for k, v in retie.items():
        print(f"  {k:>22s}: {v:+.1f} mm")
    if log.task == "midair" and (log.walking_scale or 0.0) < CALIBRATION_WALKING_SCALE:
        ws = "not recorded" if log.walking_scale is None else f"{log.walking_scale:g}"
        print(f"warning: this log's walking scale is {ws}: below "
              f"{CALIBRATION_WALKING_SCALE:g} the tying errors trade against the leg masses; "
              f"log at --walking-scale {CALIBRATION_WALKING_SCALE:g} for the re-tying advice")
    if report["retie_undetermined_joints"]:
        print(f"warning: this log does not determine tying errors "
              f"{report['retie_undetermined_joints']}: the advice rests on them; do not "
              f"re-tie by it before a longer log determines them")
    print(f"wrote {a.out} and {fig}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
