"""Vector-env throughput against its physics ceiling, and train.py's throughput, in one run.

    python benchmarks/bench_env.py [--steps 200] [--train-steps 65536]

For N = 1, 8, 32, 64 robots of ``RemoteWireDrive-v0`` with randomised physics (each robot
its own MjModel, as in training): env steps/s of the native vector env
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``, zero residual), and
beside it two physics-only ceilings measured in the same run: ``mujoco.rollout`` of the
same models, same N, same substeps, same number of threads, persistent thread pool,
from one state with its controls held (``ceiling``), and replaying the walk's own states
and controls period by period (``walk_ceiling``). Then the
single env and SB3's ``SubprocVecEnv`` (2 workers), and ``training/train.py`` on
``training/configs/floor.yaml`` for ``--train-steps`` steps (its metadata's
``env_steps_per_s``, evaluation callbacks included). Best of 3 for every env row.
Writes results/benchmarks/env.{md,json}.

    python benchmarks/bench_env.py --backend warp [--device cuda] [--worlds 1024 4096 16384]

The MuJoCo Warp backend instead: for each number of worlds, env steps/s of the vector env
on ``backend="warp"`` and, beside it, of the Warp physics alone (``WarpBackend.run`` with
the same per-substep controls, no env logic), then ``train.py`` on
``training/configs/floor_warp.yaml`` with as many worlds as the largest row (PPO on
``--torch-device``). Kernel compilation is excluded (one warm-up period first). On Warp's
CPU device (no GPU here) use a few worlds: it is a correctness device, not a fast one.
Writes results/benchmarks/env_warp.{md,json}.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
from _report import write_report
from mujoco import rollout

import rwd_env  # noqa: F401
from rwd_env.params import CONTROL_DT, PhysicsParams

ENV_ID = "RemoteWireDrive-v0"
REPO = Path(__file__).resolve().parents[1]


def vector_env(n: int, steps: int, **kw) -> tuple[float, gym.vector.VectorEnv]:
    """Seconds per vector step of n robots (zero residual)."""
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                        domain_randomization=True, **kw)
    venv.reset(seed=0)
    a = np.zeros((n, 4), np.float32)
    for _ in range(10):
        venv.step(a)
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(a)
    return (time.perf_counter() - t0) / steps, venv


def ceiling(venv, steps: int) -> float:
    """Seconds per control period of mujoco.rollout on the same models, N, substeps and
    threads, from the vector env's current states with its current drum targets."""
    core = venv.unwrapped.core
    models, n = core.models, core.n
    nthread = core.sim.backend.nthread
    datas = [mujoco.MjData(models[0]) for _ in range(max(1, nthread))]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((n, mujoco.mj_stateSize(models[0], spec)))
    for i in range(n):
        mujoco.mj_getState(models[i], core.sim.data(i), state[i], spec)
    ctrl = np.repeat(core.sim.fields["ctrl"][:, None, :], core.sim.n_substeps, axis=1).copy()
    kw = {"persistent_pool": True} if nthread > 1 else {}
    d = datas if nthread > 1 else datas[0]
    rollout.rollout(models, d, state, ctrl, **kw)
    t0 = time.perf_counter()
    for _ in range(steps):
        rollout.rollout(models, d, state, ctrl, **kw)
    return (time.perf_counter() - t0) / steps


def walk_ceiling(n: int, steps: int) -> float:
    """Seconds per control period of ``mujoco.rollout`` replaying the walk itself: the
    vector env's own states and per-substep drum controls of ``steps`` periods of a zero-
    residual walk (recorded in a separate run, untimed), one rollout call per period, on
    the same models, N, substeps and threads (``ceiling`` holds one state's controls)."""
    venv = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                        domain_randomization=True)
    venv.reset(seed=0)
    a = np.zeros((n, 4), np.float32)
    for _ in range(10):
        venv.step(a)
    core = venv.unwrapped.core
    models, b = core.models, core.sim.backend
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(models[0], spec)
    states, controls = [], []
    run = b.run

    def recording_run(control, ids=None):
        st = np.zeros((n, size))
        for i in range(n):
            mujoco.mj_getState(models[i], core.sim.data(i), st[i], spec)
        states.append(st)
        controls.append(np.array(control, copy=True))
        return run(control, ids)

    b.run = recording_run
    for _ in range(steps):
        venv.step(a)
    b.run = run
    nthread = b.nthread
    datas = [mujoco.MjData(models[0]) for _ in range(max(1, nthread))]
    kw = {"persistent_pool": True} if nthread > 1 else {}
    d = datas if nthread > 1 else datas[0]
    rollout.rollout(models, d, states[0], controls[0], **kw)
    t0 = time.perf_counter()
    for st, ctrl in zip(states, controls, strict=True):
        rollout.rollout(models, d, st, ctrl, **kw)
    dt = (time.perf_counter() - t0) / steps
    venv.close()
    return dt


def single_env(steps: int) -> float:
    env = gym.make(ENV_ID, domain_randomization=True)
    env.reset(seed=0)
    a = np.zeros(4, np.float32)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(a)
    return (time.perf_counter() - t0) / steps


def subproc(steps: int, workers: int = 2) -> float:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = SubprocVecEnv([lambda: gym.make(ENV_ID, domain_randomization=True)
                          for _ in range(workers)])
    venv.reset()
    a = np.zeros((workers, 4), np.float32)
    t0 = time.perf_counter()
    for _ in range(steps):
        venv.step(a)
    dt = time.perf_counter() - t0
    venv.close()
    return dt / (steps * workers)


def warp_physics(venv, steps: int) -> float:
    """Seconds per control period of the Warp backend alone, from the vector env's state
    with its current drum targets held (the same per-substep control layout)."""
    core = venv.unwrapped.core
    b = core.sim.backend
    ctrl = np.repeat(b.fields["ctrl"][:, None, :], core.sim.n_substeps, axis=1)
    b.run(ctrl)
    t0 = time.perf_counter()
    for _ in range(steps):
        b.run(ctrl)
    return (time.perf_counter() - t0) / steps


def train_throughput(steps: int, config: str = "training/configs/floor.yaml",
                     extra: tuple[str, ...] = ()) -> dict:
    """train.py on ``config`` for ``steps`` env steps in a scratch directory."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, str(REPO / "training/train.py"), "--config",
               str(REPO / config), "--run-name", "bench",
               "--total-timesteps", str(steps), "--results-dir", tmp, "--policies-dir", tmp,
               "--no-progress", *extra]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        meta = json.loads((Path(tmp) / "bench" / "metadata.json").read_text())
    return {k: meta[k] for k in ("steps_this_run", "wall_time_s", "env_steps_per_s", "n_envs",
                                 "vec_env")}


def warp_train(a, worlds: int) -> dict:
    """train.py on floor_warp.yaml with ``worlds`` worlds on the benchmark's Warp device;
    PPO's minibatch is cut to one rollout where the config's is larger (few worlds)."""
    import yaml

    cfg = yaml.safe_load((REPO / "training/configs/floor_warp.yaml").read_text())
    cfg["n_envs"] = worlds
    cfg["ppo"]["batch_size"] = min(cfg["ppo"]["batch_size"], worlds * cfg["ppo"]["n_steps"])
    if a.device:
        cfg["env"]["backend_device"] = a.device
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "floor_warp_bench.yaml"
        path.write_text(yaml.safe_dump(cfg))
        out = train_throughput(a.train_steps, str(path), ("--device", a.torch_device))
    out["batch_size"] = cfg["ppo"]["batch_size"]
    return out


def warp_main(a) -> int:
    """The Warp rows: vector env and physics-only steps/s per number of worlds, train.py."""
    from rwd_env.physics_warp import WarpBackend

    kw = {"backend": "warp", "backend_device": a.device}
    rows, device = [], None
    for n in a.worlds:
        env_s, phys_s = [], []
        for _ in range(a.repeats):
            t, venv = vector_env(n, a.steps, **kw)
            env_s.append(t)
            phys_s.append(warp_physics(venv, a.steps))
            b = venv.unwrapped.core.sim.backend
            assert isinstance(b, WarpBackend)
            device = str(b.device)
            venv.close()
        e, p = min(env_s), min(phys_s)
        rows.append({"worlds": n, "env_steps_per_s": n / e, "physics_steps_per_s": n / p,
                     "ratio": p / e, "graph": b.graph, "nconmax": b.nconmax,
                     "njmax": b.njmax})
        print(rows[-1], flush=True)
    train = None
    if a.train_steps:
        train = warp_train(a, max(a.worlds))
    import mujoco_warp
    import warp

    on_gpu = device is not None and device.startswith("cuda")
    args = (f" --device {a.device}" if a.device else "") + " --worlds " + " ".join(
        map(str, a.worlds)) + (f" --steps {a.steps} --repeats {a.repeats} --train-steps "
                               f"{a.train_steps} --torch-device {a.torch_device}")
    info = {
        "command": "python benchmarks/bench_env.py --backend warp" + args,
        "machine": platform.platform(), "cpu_count": os.cpu_count(), "warp_device": device,
        "mujoco": mujoco.__version__, "mujoco_warp": mujoco_warp.__version__,
        "warp": warp.__version__, "env": ENV_ID, "domain_randomization": True,
        "vector_env": rows, "train": train,
        "targets_on_one_h100": {"env_steps_per_s": 100000, "train_env_steps_per_s": 30000},
    }
    lines = [
        f"Regenerate: `{info['command']}` on {info['machine']}, {info['cpu_count']} cores, "
        f"Warp device **{device}**; MuJoCo {mujoco.__version__}, MuJoCo Warp "
        f"{mujoco_warp.__version__}, Warp {warp.__version__}; {ENV_ID}, randomised physics, "
        f"zero residual; best of {a.repeats}, compilation excluded.", ""]
    if not on_gpu:
        lines += ["**Not a GPU figure.** Warp's CPU device runs the kernels serially; these "
                  "rows show that the backend runs and what its env logic costs, not what a "
                  "GPU gives. The targets (one H100: >= 100 000 env steps/s, >= 30 000 "
                  "training steps/s) are still to be measured on a GPU.", ""]
    lines += ["| worlds | vector env steps/s | Warp physics alone steps/s | ratio | CUDA graph |"
              " contacts / rows per world |", "|---:|---:|---:|---:|---|---:|"]
    for r in rows:
        lines.append(f"| {r['worlds']} | {r['env_steps_per_s']:.0f} | "
                     f"{r['physics_steps_per_s']:.0f} | {r['ratio']:.2f} | {r['graph']} | "
                     f"{r['nconmax']} / {r['njmax']} |")
    if train:
        lines += ["", f"`train.py` on floor_warp.yaml, {train['n_envs']} worlds, "
                  f"minibatch {train['batch_size']}, "
                  f"{train['steps_this_run']} steps, PPO on {a.torch_device} (updates and "
                  f"evaluations on MuJoCo C included): **{train['env_steps_per_s']:.0f} env "
                  f"steps/s** ({train['wall_time_s']:.0f} s)."]
    write_report(a.out, "env_warp", "\n".join(lines), info)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200, help="vector steps per measurement")
    ap.add_argument("--train-steps", type=int, default=65536,
                    help="env steps of the train.py run (0: skip it)")
    ap.add_argument("--out", type=Path, default=REPO / "results/benchmarks")
    ap.add_argument("--backend", choices=("mujoco", "warp"), default="mujoco")
    ap.add_argument("--device", default=None, help="Warp device (default: Warp's own)")
    ap.add_argument("--worlds", type=int, nargs="+", default=[1024, 4096, 16384],
                    help="numbers of Warp worlds")
    ap.add_argument("--repeats", type=int, default=3, help="best of this many (Warp rows)")
    ap.add_argument("--torch-device", default="cuda", help="PPO's device (Warp train row)")
    a = ap.parse_args()
    if a.backend == "warp":
        return warp_main(a)
    rows = []
    for n in (1, 8, 32, 64):
        steps = max(20, a.steps * 8 // max(n, 8))
        env_s, ceil_s, walk_s = [], [], []
        for _ in range(3):  # interleaved, so a noisy neighbour hits all alike
            t, venv = vector_env(n, steps)
            env_s.append(t)
            ceil_s.append(ceiling(venv, steps))
            threads = venv.unwrapped.num_threads
            venv.close()
            walk_s.append(walk_ceiling(n, steps))
        e, c, w = min(env_s), min(ceil_s), min(walk_s)
        rows.append({"n": n, "threads": threads, "env_steps_per_s": n / e,
                     "ceiling_env_steps_per_s": n / c, "ratio": c / e,
                     "walk_ceiling_env_steps_per_s": n / w, "walk_ratio": w / e})
        print(rows[-1], flush=True)
    one = min(single_env(a.steps * 5) for _ in range(3))
    substeps = int(round(CONTROL_DT / PhysicsParams().sim_dt))
    sub = subproc(a.steps * 3)
    train = train_throughput(a.train_steps) if a.train_steps else None
    info = {
        "command": "python benchmarks/bench_env.py" + (f" --train-steps {a.train_steps}"
                                                       if a.train_steps != 65536 else ""),
        "machine": platform.platform(), "cpu_count": os.cpu_count(),
        "mujoco": mujoco.__version__, "env": ENV_ID, "domain_randomization": True,
        "vector_env": rows, "single_env_steps_per_s": 1 / one,
        "subproc2_steps_per_s": 1 / sub, "train": train,
        "targets": {"ratio_at_32": 0.8, "ratio_at_1": 0.5, "train_env_steps_per_s": 5000},
    }
    lines = [
        f"Regenerate: `{info['command']}` on {info['machine']}, {info['cpu_count']} cores, "
        f"MuJoCo {mujoco.__version__}; {ENV_ID}, randomised physics, zero residual; best of 3.",
        "", "| N robots | threads | vector env steps/s | physics ceiling steps/s | ratio | "
        "walk ceiling steps/s | ratio to it |",
        "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['n']} | {r['threads']} | {r['env_steps_per_s']:.0f} | "
                     f"{r['ceiling_env_steps_per_s']:.0f} | {r['ratio']:.2f} | "
                     f"{r['walk_ceiling_env_steps_per_s']:.0f} | {r['walk_ratio']:.2f} |")
    lines += ["", f"Physics ceiling: `mujoco.rollout` of the same models, N, {substeps} "
              "substeps and threads, from the env's state after the measurement with its "
              "drum controls held. Walk ceiling: `mujoco.rollout` replaying the env's own "
              "states and per-substep controls of a zero-residual walk of as many periods, "
              "one call per period: the physics of the walk itself. Targets: ratio >= 0.8 "
              "at N = 32, >= 0.5 at N = 1.", "",
              "| other | env steps/s |", "|---|---:|",
              f"| single env (`gymnasium.make`) | {1 / one:.0f} |",
              f"| SB3 SubprocVecEnv, 2 workers of single envs | {1 / sub:.0f} |"]
    if train:
        lines += [f"| `train.py` on floor.yaml ({train['vec_env']}, {train['n_envs']} envs, "
                  f"{train['steps_this_run']} steps, PPO updates and evaluations included) | "
                  f"{train['env_steps_per_s']:.0f} |"]
    write_report(a.out, "env", "\n".join(lines), info)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
