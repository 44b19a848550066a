"""Does the Warp backend simulate the same robot as MuJoCo C? Measured, not assumed.

    python -m rwd_env.experiments.backend_check --out results/warp  # 4 min, 2 cores (Warp CPU)

Both backends replay the paper's open-loop wire plan (the env's zero action) on the same
robots, robot i on ``params[i]`` (nominal, and randomised draws from the env's ranges),
and record what the motor unit and the evaluation read: wire tensions, drum positions,
torso position and attitude, foot contacts. The walk on a floor is a contact-rich,
chaotic system, so two correct simulators drift apart; the yardstick is how far MuJoCo C
drifts from *itself* when the start state is moved by float32's resolution (``PERTURB``
rad on every joint, either way, about what Warp's float32 arithmetic does at the first
step). The start is a knife edge: in the home pose two feet touch the floor at exactly
zero distance, so a push of +1e-9 rad already makes two contacts that the exact state does
not have, and randomised starts have such edges too. The Warp-vs-C difference is reported
beside both C-vs-C drifts, and Warp's difference to the nearest of the three C runs, per
quantity and horizon.

``trace`` is also what ``tests/test_warp_backend.py`` calls, over a shorter horizon.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from rwd_env import names
from rwd_env.gait import plan_gait
from rwd_env.model import home_qpos, load_model, sample_params
from rwd_env.params import CONTROL_DT, PhysicsParams, RandomizationRanges
from rwd_env.physics import make_backend
from rwd_env.sim import BatchedWireDriveSim
from rwd_env.tether import randomised_start

PERTURB = 1e-7  # rad: float32's spacing near 1 rad is 1.2e-7
QUANTITIES = ("tension_N", "drum_m", "torso_pos_m", "torso_rpy_rad", "contacts")


@dataclass
class Trace:
    """(T, N, k) arrays, one row per control step, and the walks' end state."""

    tension_N: np.ndarray
    drum_m: np.ndarray
    torso_pos_m: np.ndarray
    torso_rpy_rad: np.ndarray
    contacts: np.ndarray  # bool
    progress_m: np.ndarray  # (N,) along the start heading
    failed: np.ndarray  # (N,) bool
    wall_s: float


def _solver(m: mujoco.MjModel) -> str:
    """The model's solver settings in words, as both backends run them."""
    o = m.opt
    return (f"{mujoco.mjtSolver(o.solver).name.removeprefix('mjSOL_').title()}, "
            f"{mujoco.mjtIntegrator(o.integrator).name.removeprefix('mjINT_').lower()}, "
            f"{mujoco.mjtCone(o.cone).name.removeprefix('mjCONE_').lower()} cone, "
            f"{o.iterations} iterations, tolerance {o.tolerance:g}, {o.ls_iterations} "
            f"line-search iterations, dt {o.timestep * 1e3:g} ms (PhysicsParams)")


def robots(n_random: int, seed: int = 0) -> tuple[list[PhysicsParams], np.ndarray]:
    """The nominal robot and ``n_random`` randomised ones (params, start qpos (N, nq))."""
    rng = np.random.default_rng(seed)
    model = load_model("floor")
    home = home_qpos(model)
    tether = np.array([model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]
                       for j in names.RWD_JOINTS])
    params, qpos = [PhysicsParams()], [home]
    for _ in range(n_random):
        p, offset = sample_params(rng)  # the tether start as the env draws it: offsets
        params.append(p)  # from the home pose, scaled into the joint range
        q = home.copy()
        q[tether] = randomised_start(home[tether], offset, RandomizationRanges(),
                                     p.rwd_joint_range)
        qpos.append(q)
    return params, np.array(qpos)


def trace(backend: str, params: list[PhysicsParams], qpos: np.ndarray, duration: float,
          perturb: float = 0.0, device: str | None = None) -> Trace:
    """Replay the open-loop plan for ``duration`` s on ``backend`` ("mujoco", "warp");
    ``perturb`` rad is added to every joint of the start state."""
    models = [load_model("floor", p) for p in params]
    n = len(params)
    sim = BatchedWireDriveSim(models, params, CONTROL_DT,
                              backend=make_backend(backend, models, device=device))
    plan = plan_gait()
    sim.reset(np.arange(n), qpos + perturb, np.tile(plan.wire_length_at(0.0), (n, 1)))
    start, heading = sim.torso_pos(), sim.torso_rpy()[:, 2]
    rec: dict[str, list] = {q: [] for q in QUANTITIES}
    steps = int(round(duration / CONTROL_DT))
    t0 = time.perf_counter()
    failed = np.zeros(n, dtype=bool)
    for k in range(1, steps + 1):
        failed |= sim.step(np.tile(plan.wire_length_at(k * CONTROL_DT), (n, 1)))
        rec["tension_N"].append(sim.wire_tension().copy())
        rec["drum_m"].append(sim.drum_position().copy())
        rec["torso_pos_m"].append(sim.torso_pos())
        rec["torso_rpy_rad"].append(sim.torso_rpy().copy())
        rec["contacts"].append(sim.foot_contacts().copy())
    wall = time.perf_counter() - t0
    d = sim.torso_pos() - start
    progress = d[:, 0] * np.cos(heading) + d[:, 1] * np.sin(heading)
    return Trace(**{q: np.array(v) for q, v in rec.items()}, progress_m=progress,
                 failed=failed, wall_s=wall)


def differences(a: Trace, b: Trace, upto: int | None = None) -> dict:
    """Largest |a - b| over the first ``upto`` steps and all robots, per quantity (the
    fraction of foot-contact flags that differ, for contacts); and the progress gap."""
    out = {}
    for q in QUANTITIES:
        x, y = getattr(a, q)[:upto], getattr(b, q)[:upto]
        out[q] = float(np.mean(x != y)) if q == "contacts" else float(np.abs(x - y).max())
    out["progress_m"] = float(np.abs(a.progress_m - b.progress_m).max())
    return out


def nearest_c(warp: Trace, c_runs: list[Trace], upto: int | None = None) -> dict:
    """Per quantity, the largest over robots of the smallest of Warp's differences to the
    C runs (C and C +-δ): how far Warp is from the nearest trajectory that MuJoCo C itself
    takes from a start within float32 rounding of the same state (a start on a knife edge
    has several). Later knife edges can still split them: over long horizons compare the
    walks' outcomes (progress) instead."""
    out: dict = {}
    for i in range(warp.progress_m.shape[0]):  # each robot may take its own branch
        diffs = [differences(select(warp, [i]), select(c, [i]), upto) for c in c_runs]
        for q in diffs[0]:
            out[q] = max(out.get(q, 0.0), min(d[q] for d in diffs))
    return out


def check(out: Path, duration: float, n_random: int, horizons: tuple[float, ...],
          device: str | None) -> dict:
    params, qpos = robots(n_random)
    runs = {
        "mujoco": trace("mujoco", params, qpos, duration),
        "mujoco_plus": trace("mujoco", params, qpos, duration, perturb=PERTURB),
        "mujoco_minus": trace("mujoco", params, qpos, duration, perturb=-PERTURB),
        "warp": trace("warp", params, qpos, duration, device=device),
    }
    c = runs["mujoco"]
    rows = []
    for h in horizons:
        k = int(round(h / CONTROL_DT))
        for label, idx in (("nominal", [0]), ("randomised", list(range(1, len(params))))):
            sub = {name: select(r, idx) for name, r in runs.items()}
            rows.append({"horizon_s": h, "physics": label,
                         "warp_vs_c": differences(sub["warp"], sub["mujoco"], k),
                         "warp_vs_nearest_c": nearest_c(
                             sub["warp"], [sub[name] for name in ("mujoco", "mujoco_plus",
                                                                  "mujoco_minus")], k),
                         "c_plus_vs_c": differences(sub["mujoco_plus"], sub["mujoco"], k),
                         "c_minus_vs_c": differences(sub["mujoco_minus"], sub["mujoco"], k)})
    res = {
        "command": (f"python -m rwd_env.experiments.backend_check --out {out} "
                    f"--duration {duration:g} "
                    f"--random {n_random}"),
        "machine": platform.platform(), "cpu_count": os.cpu_count(),
        "warp_device": device or "default", "perturbation_rad": PERTURB,
        "robots": len(params), "params_seed": 0,
        "progress_m": {name: r.progress_m.tolist() for name, r in runs.items()},
        "failed": {name: r.failed.tolist() for name, r in runs.items()},
        "wall_s": {name: r.wall_s for name, r in runs.items()},
        "rows": rows,
        "solver": f"both: {_solver(load_model('floor', params[0]))}; C float64, Warp float32",
    }
    out.mkdir(parents=True, exist_ok=True)
    (out / "equivalence.json").write_text(json.dumps(res, indent=2))
    (out / "equivalence.md").write_text(_markdown(res, c))
    return res


def select(t: Trace, idx: list[int]) -> Trace:
    return Trace(**{q: getattr(t, q)[:, idx] for q in QUANTITIES},
                 progress_m=t.progress_m[idx], failed=t.failed[idx], wall_s=t.wall_s)


def _markdown(res: dict, c: Trace) -> str:
    lines = [
        "# MuJoCo Warp against MuJoCo C: the same open-loop walk",
        "",
        f"Regenerate: `{res['command']}`  ",
        f"Machine: {res['machine']}, {res['cpu_count']} cores; Warp device "
        f"{res['warp_device']}. Robots: 1 nominal + {res['robots'] - 1} randomised "
        f"(`sample_params`, seed {res['params_seed']}). Solver: {res['solver']}.",
        "",
        "Largest difference over the horizon and the robots (contacts: fraction of foot "
        "flags that differ). `C ±δ` is MuJoCo C against itself with every joint of "
        f"the start state moved by ±{res['perturbation_rad']:g} rad: the drift any float32 "
        "rounding starts (the home pose is a knife edge: two feet touch the floor at zero "
        "distance, so +δ adds two contacts at once).",
        "",
        "| horizon | physics | quantity | Warp vs C | C +δ vs C | C −δ vs C | Warp vs nearest "
        "of the three C |",
        "|---:|---|---|---:|---:|---:|---:|",
    ]
    for r in res["rows"]:
        for q in QUANTITIES:
            lines.append(f"| {r['horizon_s']:g} s | {r['physics']} | {q} | "
                         f"{r['warp_vs_c'][q]:.3g} | {r['c_plus_vs_c'][q]:.3g} | "
                         f"{r['c_minus_vs_c'][q]:.3g} | {r['warp_vs_nearest_c'][q]:.3g} |")
    lines += ["", "Progress along the start heading at the end "
              f"({c.tension_N.shape[0] * CONTROL_DT:g} s), m:", "",
              "| robot | C | C +δ | C −δ | Warp |", "|---:|---:|---:|---:|---:|"]
    p = res["progress_m"]
    for i in range(res["robots"]):
        lines.append(f"| {i} | {p['mujoco'][i]:.4f} | {p['mujoco_plus'][i]:.4f} | "
                     f"{p['mujoco_minus'][i]:.4f} | {p['warp'][i]:.4f} |")
    lines += ["", "Wall time of each replay: " + ", ".join(
        f"{k} {v:.1f} s" for k, v in res["wall_s"].items()), ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m rwd_env.experiments.backend_check", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("results/warp"))
    ap.add_argument("--duration", type=float, default=30.0, help="s of walking")
    ap.add_argument("--random", type=int, default=3, help="randomised robots")
    ap.add_argument("--device", default=None, help="Warp device (default: Warp's)")
    a = ap.parse_args(argv)
    if not a.duration > 0 or a.random < 0:
        ap.error(f"need --duration > 0 and --random >= 0, got {a.duration}, {a.random}")
    horizons = tuple(h for h in (1.0, 3.0, 10.0, 30.0) if h < a.duration) + (a.duration,)
    res = check(a.out, a.duration, a.random, horizons, a.device)
    print((a.out / "equivalence.md").read_text())
    return 0 if not any(any(v) for v in res["failed"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
