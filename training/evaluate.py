"""Evaluate the open-loop gait against trained policies, nominal and randomised physics.

    python training/evaluate.py --env RemoteWireDrive-v0 --policy policies/floor_v1 \
        --episodes 20 --out results/eval_floor

Every policy (and the open loop: a zero residual, no modulation) runs the same seeded
episodes. Writes ``<out>/eval.md`` (table, means with 95 % confidence intervals),
``<out>/eval.json`` (per-episode numbers), ``<out>/eval.png`` and, with ``--video``, a GIF
of the open loop and the first policy side by side.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

FLOOR_METRICS = [  # key, label, unit, better
    ("speed_cm_s", "forward speed", "cm/s", "higher"),
    ("distance_30s_m", "distance in 30 s", "m", "higher"),
    ("lateral_drift_m", "abs lateral drift", "m", "lower"),
    ("yaw_error_rad", "abs yaw error at end", "rad", "lower"),
    ("roll_rms_rad", "roll RMS", "rad", "lower"),
    ("pitch_rms_rad", "pitch RMS", "rad", "lower"),
    ("drag_fraction", "swing-drag fraction", "-", "lower"),
    ("fell", "falls", "fraction", "lower"),
    ("peak_tension_N", "peak wire tension", "N", "lower"),
]
MIDAIR_METRICS = [
    ("foot_rms_mm", "foot tracking RMS (all legs)", "mm", "lower"),
    ("foot_rms_front_left_mm", "foot RMS front_left", "mm", "lower"),
    ("foot_rms_back_left_mm", "foot RMS back_left", "mm", "lower"),
    ("foot_rms_front_right_mm", "foot RMS front_right", "mm", "lower"),
    ("foot_rms_back_right_mm", "foot RMS back_right", "mm", "lower"),
    ("peak_tension_N", "peak wire tension", "N", "lower"),
]


class Controller:
    """Open loop (policy=None) or an exported/trained policy acting on raw observations."""

    def __init__(self, run_dir: Path | None):
        self.name = "open_loop" if run_dir is None else Path(run_dir).name
        self.run_dir = run_dir
        if run_dir is not None:
            from rwd_env.export import load_policy

            self.model, self.vn, self.cfg = load_policy(Path(run_dir))

    def env_kwargs(self) -> dict:
        if self.run_dir is None:
            return {}
        c = self.cfg
        return {"gait_modulation": c.gait_modulation, "residual_scale": c.residual_scale,
                "modulation_scale": c.modulation_scale, "privileged": c.privileged}

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        if self.run_dir is None:
            return np.zeros(act_dim, np.float32)
        from rwd_env.export import sb3_action

        return sb3_action(self.model, self.vn, obs[None])[0]


def run_episode(env_id: str, ctrl: Controller, seed: int, randomized: bool,
                frames: list | None = None) -> dict:
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.params import GROUND_DEPTH

    env = gym.make(env_id, domain_randomization=randomized,
                   render_mode="rgb_array" if frames is not None else None,
                   **ctrl.env_kwargs())
    u = env.unwrapped
    obs, info = env.reset(seed=seed)
    x0, y0 = info["x_position"], info["y_position"]
    heading = u.heading  # progress, drift and yaw error are measured against it
    last_xy = (x0, y0)
    rpy, feet_err, tension, swing_n, drag_n = [], [], [], 0, 0
    fell = False
    steps = 0
    while True:
        obs, _, term, trunc, info = env.step(ctrl.act(obs, u.act_dim))
        steps += 1
        if np.isfinite(info["x_position"]):
            last_xy = (info["x_position"], info["y_position"])
        if info.get("sim_error"):
            fell = True
            break
        sim = u.sim
        rpy.append(sim.torso_rpy())
        feet_err.append(np.linalg.norm(sim.feet_in_body() - u._planned_feet(), axis=1))
        tension.append(info["wire_tension"].max())
        swing = u._planned_feet()[:, 1] > -GROUND_DEPTH + 0.005
        swing_n += int(swing.sum())
        drag_n += int((swing & sim.foot_contacts()).sum())
        if frames is not None and steps % 5 == 0:
            frames.append(env.render())
        if term or trunc:
            fell = bool(term)
            break
    env.close()
    rpy = np.array(rpy) if rpy else np.zeros((1, 3))
    fe = np.array(feet_err) if feet_err else np.zeros((1, 4))
    dur = steps * u.config.control_dt
    ex, ey = last_xy[0] - x0, last_xy[1] - y0  # the last finite pose
    ch, sh = np.cos(heading), np.sin(heading)
    dx, dy = ex * ch + ey * sh, -ex * sh + ey * ch  # along and across the start heading
    out = {"seed": seed, "steps": steps, "duration_s": dur, "fell": float(fell),
           "peak_tension_N": float(max(tension) if tension else 0.0)}
    if u.config.task == "floor":
        out.update(speed_cm_s=100 * dx / dur, distance_30s_m=dx * 30.0 / dur,
                   lateral_drift_m=abs(dy),
                   yaw_error_rad=abs(float(np.angle(np.exp(1j * (rpy[-1, 2] - heading))))),
                   roll_rms_rad=float(np.sqrt((rpy[:, 0] ** 2).mean())),
                   pitch_rms_rad=float(np.sqrt((rpy[:, 1] ** 2).mean())),
                   drag_fraction=drag_n / max(swing_n, 1))
    else:
        from rwd_env import names

        keep = fe[len(fe) // 5:]  # skip the first fifth (start transient)
        out["foot_rms_mm"] = float(np.sqrt((keep**2).mean()) * 1e3)
        for i, leg in enumerate(names.LEGS):
            out[f"foot_rms_{leg}_mm"] = float(np.sqrt((keep[:, i] ** 2).mean()) * 1e3)
    return out


def mean_ci(x) -> tuple[float, float]:
    """Mean and 95 % confidence half-width (Student t)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return float(x.mean()), float("nan")
    return float(x.mean()), float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1)
                                  / np.sqrt(len(x)))


def evaluate(env_id: str, policies: list[Path], episodes: int, out: Path, seed: int,
             conditions: list[str], video: bool) -> dict:
    ctrls = [Controller(None)] + [Controller(p) for p in policies]
    task_metrics = FLOOR_METRICS if "Midair" not in env_id else MIDAIR_METRICS
    results = {}
    for cond in conditions:
        for c in ctrls:
            eps = [run_episode(env_id, c, seed + i, cond == "randomized")
                   for i in range(episodes)]
            results[f"{c.name}/{cond}"] = eps
            print(f"{c.name:>14s} {cond:>10s}: " + ", ".join(
                f"{k}={mean_ci([e[k] for e in eps])[0]:.3g}" for k, *_ in task_metrics[:3]))
    summary = {key: {m: dict(zip(("mean", "ci95"), mean_ci([e[m] for e in eps]), strict=True))
                     for m, *_ in task_metrics} for key, eps in results.items()}
    lines = [f"Regenerate: `python training/evaluate.py --env {env_id} "
             + " ".join(f"--policy {p}" for p in policies)
             + f" --episodes {episodes} --seed {seed} --out {out}`",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores. Seeds {seed}.."
             f"{seed + episodes - 1}; mean +- 95 % CI over {episodes} episodes.", ""]
    header = "| metric | " + " | ".join(summary) + " |"
    lines += [header, "|---|" + "---|" * len(summary)]
    for m, label, unit, better in task_metrics:
        cells = [f"{summary[k][m]['mean']:.3g} ± {summary[k][m]['ci95']:.2g}" for k in summary]
        lines.append(f"| {label} [{unit}] ({better} is better) | " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    out.mkdir(parents=True, exist_ok=True)
    (out / "eval.md").write_text(table + "\n")
    (out / "eval.json").write_text(json.dumps({"env_id": env_id, "episodes": episodes,
                                               "seed": seed, "summary": summary,
                                               "per_episode": results}, indent=2))
    _plot(summary, task_metrics, out)
    if video and policies:
        _video(env_id, ctrls[0], ctrls[1], seed, out)
    print(table)
    return summary


def _plot(summary: dict, metrics, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(metrics), figsize=(2.6 * len(metrics), 3.6))
    keys = list(summary)
    for ax, (m, label, unit, _) in zip(axes, metrics, strict=True):
        means = [summary[k][m]["mean"] for k in keys]
        ci = [summary[k][m]["ci95"] for k in keys]
        ax.bar(range(len(keys)), means, yerr=ci, color=[f"C{i}" for i in range(len(keys))])
        ax.set_xticks(range(len(keys)), [k.replace("/", "\n") for k in keys], fontsize=6)
        ax.set_title(f"{label}\n[{unit}]", fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "eval.png", dpi=110)
    plt.close(fig)


def _video(env_id, open_loop, policy, seed, out: Path) -> None:
    try:
        a, b = [], []
        run_episode(env_id, open_loop, seed, True, a)
        run_episode(env_id, policy, seed, True, b)
        import imageio.v2 as imageio

        n = min(len(a), len(b))
        # every second recorded frame (10 control steps = 0.2 s), half resolution: ~1 MB
        frames = [np.concatenate([a[i], b[i]], axis=1)[::2, ::2] for i in range(0, n, 2)]
        imageio.mimsave(out / "open_loop_vs_policy.gif", frames, duration=0.2)
    except Exception as e:  # rendering needs EGL/OSMesa
        print(f"video skipped: {e}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="RemoteWireDrive-v0", help="env id")
    ap.add_argument("--policy", type=Path, action="append", default=[],
                    help="policies/<run> directory (repeatable)")
    ap.add_argument("--episodes", type=int, default=20, help="seeded episodes per condition")
    ap.add_argument("--seed", type=int, default=1000, help="first evaluation seed")
    ap.add_argument("--conditions", nargs="+", default=["nominal", "randomized"],
                    choices=["nominal", "randomized"], help="physics conditions")
    ap.add_argument("--out", type=Path, default=REPO / "results/eval", help="output folder")
    ap.add_argument("--video", action="store_true", help="write a side-by-side GIF")
    a = ap.parse_args(argv)
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.export import PolicyFileError

    if a.env not in gym.registry:
        print(f"error: env id {a.env!r} does not exist", file=sys.stderr)
        return 2
    if a.episodes < 1:
        print(f"error: --episodes must be >= 1, got {a.episodes}", file=sys.stderr)
        return 2
    try:
        evaluate(a.env, a.policy, a.episodes, a.out, a.seed, a.conditions, a.video)
    except PolicyFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
