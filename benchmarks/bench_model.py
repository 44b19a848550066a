"""Raw physics throughput and stiff-wire stability of the model.

    python benchmarks/bench_model.py [--seconds 10]

Prints a table and writes results/benchmarks/model.{md,json}: mj_step steps/s of the full
model (robot + 7-link tether), the robot without the tether, and the midair model, with
the real-time factor, all in one run on one core; then, for each integrator, timestep and
wire stiffness, whether 10 s of open-loop walking stayed finite with tension within
[0, 200] N and no chatter between slack and the force limit.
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
from _report import write_report

from rwd_env.gait import plan_gait
from rwd_env.model import home_qpos, load_model
from rwd_env.params import PhysicsParams
from rwd_env.sim import SimulationError, WireDriveSim


def steps_per_second(variant: str, seconds: float) -> float:
    m = load_model(variant)
    d = mujoco.MjData(m)
    d.qpos[:] = home_qpos(m)
    plan = plan_gait()
    act = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, w) for w in plan.wire_names]
    n = int(seconds / m.opt.timestep)
    ctrl = plan.wire_length_at(np.arange(n) * m.opt.timestep)
    t0 = time.perf_counter()
    for k in range(n):
        d.ctrl[act] = ctrl[k]
        mujoco.mj_step(m, d)
    return n / (time.perf_counter() - t0)


def stability(integrator: str, dt: float, k_series: float, seconds: float = 10.0) -> dict:
    p = replace(PhysicsParams(), sim_dt=dt, wire_stiffness=2 * k_series,
                servo_stiffness=2 * k_series)
    m = load_model("floor", p)
    m.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    control_dt = 0.02 if abs(0.02 / dt - round(0.02 / dt)) < 1e-9 else dt * round(0.02 / dt)
    sim = WireDriveSim(m, p, control_dt)
    plan = plan_gait()
    sim.reset(home_qpos(m), plan.wire_length_at(0.0))
    T = []
    try:
        for k in range(int(seconds / control_dt)):
            sim.step(plan.wire_length_at((k + 1) * control_dt))
            T.append(sim.wire_tension())
    except SimulationError:
        return {"stable": False, "reason": "non-finite"}
    T = np.array(T)
    # chatter: tension jumping between slack and the limit from one control step to the next
    chatter = int(((T[1:] > 190) & (T[:-1] < 10)).sum() + ((T[1:] < 10) & (T[:-1] > 190)).sum())
    return {"stable": bool(chatter == 0 and T.max() <= 200 + 1e-9), "max_tension_N":
            float(T.max()), "chatter_events": chatter}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per timing")
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    a = ap.parse_args()
    rows = []
    for variant, label in (("floor", "robot + 7-link tether (full)"),
                           ("free", "robot on a free joint, no tether"),
                           ("midair", "robot fixed midair")):
        sps = steps_per_second(variant, a.seconds)
        rows.append({"model": label, "variant": variant, "steps_per_s": sps,
                     "real_time_factor": sps * PhysicsParams().sim_dt})
    stab = []
    for integ in ("implicitfast", "discrete"):
        for dt in (0.002, 0.0025, 0.005):
            for k in (1.2e4, 1e5, 3e5):
                stab.append({"integrator": integ, "dt_s": dt, "series_stiffness_N_m": k,
                             **stability(integ, dt, k)})
    info = {"command": "python benchmarks/bench_model.py", "machine": platform.platform(),
            "processor": platform.processor(), "cpu_count": os.cpu_count(),
            "mujoco": mujoco.__version__, "timestep_s": PhysicsParams().sim_dt,
            "integrator": "implicitfast", "throughput": rows, "stiff_wire_stability": stab}
    lines = ["| model | steps/s | real-time factor |", "|---|---:|---:|"]
    lines += [f"| {r['model']} | {r['steps_per_s']:.0f} | {r['real_time_factor']:.1f}x |"
              for r in rows]
    lines += ["", "| integrator | dt [s] | series k [N/m] | stable | max T [N] |",
              "|---|---:|---:|---|---:|"]
    lines += [f"| {s['integrator']} | {s['dt_s']} | {s['series_stiffness_N_m']:.0e} | "
              f"{s['stable']} | {s.get('max_tension_N', float('nan')):.1f} |" for s in stab]
    table = "\n".join(lines)
    table = (f"Regenerate: `{info['command']}` on {info['machine']}, {info['cpu_count']} "
             f"cores, MuJoCo {info['mujoco']}.\n\n" + table)
    write_report(a.out, "model", table, info)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
