"""Env step cost against the raw physics of its substeps, in one run.

    python benchmarks/bench_env.py [--steps 3000]

Measures, on this machine in one process run: raw ``mj_step`` for the same simulated time
as the env steps (10 substeps of 2 ms per 20 ms env step, same model, same wire
commands); one ``RemoteWireDrive-v0`` env; SB3 ``SubprocVecEnv`` with 2 workers; and the
ratio of one env step to its raw physics. Writes results/benchmarks/env.{md,json}.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
from _report import write_report

import rwd_env  # noqa: F401
from rwd_env.model import home_qpos


def raw_physics(n_env_steps: int) -> float:
    env = gym.make("RemoteWireDrive-v0").unwrapped
    env.reset(seed=0)
    m, d = env.model, mujoco.MjData(env.model)
    d.qpos[:] = home_qpos(m)
    sub = env.sim.n_substeps
    act = env.sim.act_ids
    cmds = env.plan.wire_length_at(np.arange(1, n_env_steps + 1) * env.config.control_dt)
    t0 = time.perf_counter()
    for k in range(n_env_steps):
        d.ctrl[act] = cmds[k]
        mujoco.mj_step(m, d, nstep=sub)
    return (time.perf_counter() - t0) / n_env_steps


def one_env(n: int) -> float:
    env = gym.make("RemoteWireDrive-v0")
    env.reset(seed=0)
    a = np.zeros(4, np.float32)
    t0 = time.perf_counter()
    for _ in range(n):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return (time.perf_counter() - t0) / n


def subproc(n: int, workers: int = 2) -> float:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = SubprocVecEnv([lambda: gym.make("RemoteWireDrive-v0") for _ in range(workers)])
    venv.reset()
    a = np.zeros((workers, 4), np.float32)
    t0 = time.perf_counter()
    for _ in range(n // workers):
        venv.step(a)
    dt = time.perf_counter() - t0
    venv.close()
    return dt / (n // workers * workers)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--steps", type=int, default=3000, help="env steps per measurement")
    ap.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    a = ap.parse_args()
    raw = min(raw_physics(a.steps) for _ in range(3))
    env = min(one_env(a.steps) for _ in range(3))
    sub = subproc(a.steps)
    info = {
        "command": "python benchmarks/bench_env.py", "machine": platform.platform(),
        "cpu_count": os.cpu_count(), "mujoco": mujoco.__version__, "steps": a.steps,
        "raw_physics_ms_per_env_step": raw * 1e3, "env_ms_per_step": env * 1e3,
        "env_steps_per_s": 1 / env, "subproc2_steps_per_s": 1 / sub,
        "overhead_ratio": env / raw, "target_ratio": 1.25,
    }
    table = "\n".join([
        f"Regenerate: `{info['command']}` on {info['machine']}, {info['cpu_count']} cores "
        f"(best of 3 for the first two rows).", "",
        "| measurement | ms per env step | env steps/s |", "|---|---:|---:|",
        f"| raw mj_step, 10 substeps | {raw * 1e3:.3f} | {1 / raw:.0f} |",
        f"| RemoteWireDrive-v0, one env | {env * 1e3:.3f} | {1 / env:.0f} |",
        f"| SubprocVecEnv, 2 workers (total) | {sub * 1e3:.3f} | {1 / sub:.0f} |",
        "", f"Overhead ratio env / raw physics: **{env / raw:.2f}x** (target <= 1.25x)."])
    write_report(a.out, "env", table, info)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
