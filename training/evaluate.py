"""Policies against the open-loop gait, paired on the same seeds, nominal and randomised.

    python training/evaluate.py --env RemoteWireDrive-v0 --policy policies/floor \
        --split test --episodes 100 --out results/eval_floor

Seeds come from two disjoint ranges: ``validation`` (``VALIDATION_SEED`` + i) for every
choice (checkpoint, config, reward weight, which run to commit) and ``test``
(``TEST_SEED`` + i) only for the reported table. Training never sees either (train.py
seeds its envs from the config's seed, its evaluations from seed + 10000). Episode i of
every controller runs with seed start + i, so open loop and policy meet the same
randomised physics, tether start and observation noise; the table gives each mean with
its 95 % interval and, per policy, the paired difference policy - open loop with its 95 %
interval. All episodes of one controller run side by side in the native vector env.

Metrics (floor), in the start-heading frame: progress along the start heading; the speed
until the tether is first straight (the Remote Wire Drive lets the torso get only about
0.4 m from its start, so the 30 s progress is capped, and a policy can get there by
lunging in the first seconds and then stand) and the fraction of episodes that ended with
it straight (slack under 4 cm); signed and
absolute lateral offset at the end, absolute final heading error, roll and pitch RMS,
swing-drag fraction (planned-swing feet on the floor over planned-swing foot-steps), falls
(terminated before the time limit), peak wire tension. Midair: foot RMS per leg and over
all legs (after the first fifth of the episode), peak tension.

Writes ``<out>/eval.md``, ``<out>/eval.json`` (every episode), ``<out>/eval.png`` (means
with intervals), ``<out>/paths.png`` (floor: torso paths of every test episode in the
start-heading frame, open loop beside each policy) and with ``--video`` a labelled
side-by-side MP4 (640 x 480 per view) of the first seed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

VALIDATION_SEED = 500_000  # first seed of the validation range
TEST_SEED = 900_000  # first seed of the test range
SPLITS = {"validation": VALIDATION_SEED, "test": TEST_SEED}
MAX_BATCH = 128  # episodes stepped side by side
TETHER_END_SLACK = 0.04  # m: the chain counts as straight below this slack (97 % of it)

FLOOR_METRICS = [  # key, label, unit, better
    ("progress_m", "progress along start heading", "m", "higher"),
    # the tether lets the torso get only about 0.4 m from its start (training/probes.py
    # tether-reach): the speed until the chain is straight, and how often it ended so
    ("free_speed_cm_s", "speed until the tether is straight", "cm/s", "higher"),
    ("tether_end", "ended with the tether straight", "fraction", "context: progress capped"),
    ("lateral_m", "signed lateral offset", "m", "closer to 0"),
    ("abs_lateral_m", "abs lateral offset", "m", "lower"),
    ("heading_error_rad", "abs final heading error", "rad", "lower"),
    ("roll_rms_rad", "roll RMS", "rad", "lower"),
    ("pitch_rms_rad", "pitch RMS", "rad", "lower"),
    ("drag_fraction", "swing-drag fraction", "-", "lower"),
    ("fell", "falls", "fraction", "lower"),
    ("peak_tension_N", "peak wire tension", "N", "lower"),
]
MIDAIR_METRICS = [
    ("foot_rms_mm", "foot RMS (all legs)", "mm", "lower"),
    ("foot_rms_front_left_mm", "foot RMS front_left", "mm", "lower"),
    ("foot_rms_back_left_mm", "foot RMS back_left", "mm", "lower"),
    ("foot_rms_front_right_mm", "foot RMS front_right", "mm", "lower"),
    ("foot_rms_back_right_mm", "foot RMS back_right", "mm", "lower"),
    ("peak_tension_N", "peak wire tension", "N", "lower"),
]
# env options a policy brings with it; physics, ranges and randomisation are the
# evaluation's, the same for every controller, so that the pairing holds
POLICY_ENV_KEYS = ("gait_modulation", "residual_scale", "modulation_scale", "privileged",
                   "mirror_half_cycle",
                   "history_steps", "walking_scale", "turn", "obs_latency_steps",
                   "wire_margin", "control_dt", "obs_noise_drum_pos", "obs_noise_drum_vel",
                   "obs_noise_tension")


class Controller:
    """Open loop (policy=None) or a trained policy acting on raw observations (N, dim)."""

    def __init__(self, run_dir: Path | None):
        self.name = "open_loop" if run_dir is None else Path(run_dir).name
        self.run_dir = run_dir
        if run_dir is not None and Path(run_dir).suffix == ".zip":
            self._load_checkpoint(Path(run_dir))
        elif run_dir is not None:
            from rwd_env.export import load_policy

            self.model, self.vn, self.cfg = load_policy(Path(run_dir))

    def _load_checkpoint(self, ck: Path) -> None:
        """A checkpoint zip from policies/<run>/checkpoints/, its statistics beside it and
        the run's env_config.json (to choose a checkpoint on the validation seeds)."""
        import pickle

        from stable_baselines3 import PPO

        from rwd_env.envs import EnvConfig
        from rwd_env.export import CHECKPOINT_RE, PolicyFileError, checkpoint_statistics

        vn = checkpoint_statistics(ck)
        cfg = ck.parent.parent / "env_config.json"
        if not (ck.is_file() and vn is not None and vn.is_file() and cfg.is_file()):
            raise PolicyFileError(f"{ck}: expected a checkpoint <prefix>_<steps>_steps.zip "
                                  f"with its vecnormalize pickle beside it and the run's "
                                  f"env_config.json two levels up")
        self.name = f"{ck.parent.parent.name}@{CHECKPOINT_RE.match(ck.name)['steps']}"
        self.model = PPO.load(str(ck), device="cpu")
        with open(vn, "rb") as f:
            self.vn = pickle.load(f)
        self.cfg = EnvConfig.from_dict(json.loads(cfg.read_text()))

    def env_kwargs(self) -> dict:
        if self.run_dir is None:
            return {}
        c = self.cfg.to_dict()
        return {k: c[k] for k in POLICY_ENV_KEYS}

    def bind(self, core) -> None:
        """Called with the batched core before its episodes start; a controller that reads
        the simulation (training/probes.py) keeps it."""

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        if self.run_dir is None:
            return np.zeros((len(obs), act_dim), np.float32)
        from rwd_env.export import sb3_action

        return sb3_action(self.model, self.vn, obs)


def run_episodes(env_id: str, ctrl: Controller, seeds: np.ndarray, randomized: bool) -> dict:
    """One episode per seed, side by side; per-episode metrics and the floor paths."""
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env import names

    n = len(seeds)
    if not np.array_equal(seeds, seeds[0] + np.arange(n)):
        raise ValueError("seeds must be consecutive")
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        domain_randomization=randomized, **ctrl.env_kwargs())
    u = venv.unwrapped
    core = u.core
    ctrl.bind(core)
    limit = u.max_episode_steps
    obs, info = venv.reset(seed=int(seeds[0]))
    act_dim = venv.single_action_space.shape[0]
    done = np.zeros(n, dtype=bool)
    fell = np.zeros(n, dtype=bool)
    steps = np.zeros(n, dtype=np.int64)
    rp_sq = np.zeros((n, 2))
    swing_n = np.zeros(n)
    drag_n = np.zeros(n)
    peak_t = np.zeros(n)
    foot_sq = np.zeros((n, 4))
    foot_cnt = np.zeros(n)
    last = {k: np.zeros(n) for k in ("progress", "lateral", "yaw")}
    last_slack = np.full(n, np.inf)
    bound_at = np.zeros(n, dtype=np.int64)  # first step with the tether straight (0: never)
    bound_progress = np.zeros(n)  # progress then
    heading = core.heading.copy()
    paths = [[(0.0, 0.0)] for _ in range(n)]
    floor = core.config.task == "floor"
    for t in range(limit):
        obs, _, term, trunc, info = venv.step(ctrl.act(obs, act_dim))
        live = ~done
        steps[live] += 1
        ok = live & ~info.get("sim_error", np.zeros(n, dtype=bool))
        for k in last:
            last[k][ok] = info[k][ok]
        if floor:
            last_slack[ok] = info["tether_slack"][ok]
            new = ok & (bound_at == 0) & (info["tether_slack"] < TETHER_END_SLACK)
            bound_at[new] = t + 1
            bound_progress[new] = info["progress"][new]
        rp_sq[ok] += np.stack([info["roll"], info["pitch"]], axis=1)[ok] ** 2
        swing_n[ok] += info["swing_feet_planned"][ok]
        drag_n[ok] += info["swing_feet_on_floor"][ok]
        peak_t[ok] = np.maximum(peak_t[ok], info["wire_tension"][ok].max(axis=1))
        if not floor and t >= limit // 5:  # skip the start transient
            err = core.sim.feet_in_body() - core.planned_feet(np.arange(n))
            foot_sq[ok] += (err[ok] ** 2).sum(axis=2)
            foot_cnt[ok] += 1
        if floor:
            for i in np.flatnonzero(ok):
                paths[i].append((float(info["progress"][i]), float(info["lateral"][i])))
        fell |= live & term
        done |= term | trunc
        if done.all():
            break
    venv.close()
    eps = []
    for i in range(n):
        e = {"seed": int(seeds[i]), "steps": int(steps[i]), "fell": float(fell[i]),
             "peak_tension_N": float(peak_t[i])}
        if floor:
            yaw_err = (last["yaw"][i] - heading[i] + np.pi) % (2 * np.pi) - np.pi
            # the walk until the chain was first straight (or the whole episode)
            k_free = bound_at[i] if bound_at[i] else steps[i]
            p_free = bound_progress[i] if bound_at[i] else last["progress"][i]
            dt = core.config.control_dt
            e.update(progress_m=float(last["progress"][i]),
                     free_speed_cm_s=float(100 * p_free / max(k_free * dt, dt)),
                     tether_end=float(last_slack[i] < TETHER_END_SLACK),
                     lateral_m=float(last["lateral"][i]),
                     abs_lateral_m=abs(float(last["lateral"][i])),
                     heading_error_rad=abs(float(yaw_err)),
                     roll_rms_rad=float(np.sqrt(rp_sq[i, 0] / max(steps[i], 1))),
                     pitch_rms_rad=float(np.sqrt(rp_sq[i, 1] / max(steps[i], 1))),
                     drag_fraction=float(drag_n[i] / max(swing_n[i], 1)))
        else:
            c = max(foot_cnt[i], 1)
            e["foot_rms_mm"] = float(np.sqrt(foot_sq[i].sum() / (4 * c)) * 1e3)
            for j, leg in enumerate(names.LEGS):
                e[f"foot_rms_{leg}_mm"] = float(np.sqrt(foot_sq[i, j] / c) * 1e3)
        eps.append(e)
    return {"episodes": eps, "paths": paths if floor else None}


def mean_ci(x) -> tuple[float, float]:
    """Mean and 95 % confidence half-width (Student t)."""
    from scipy import stats

    x = np.asarray(x, dtype=float)
    if len(x) < 2:
        return float(x.mean()), float("nan")
    return float(x.mean()), float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1)
                                  / np.sqrt(len(x)))


def evaluate(env_id: str, policies: list[Path], episodes: int, out: Path, split: str,
             conditions: list[str], video: bool) -> dict:
    ctrls = [Controller(None)] + [Controller(p) for p in policies]
    names = [c.name for c in ctrls]
    if len(set(names)) != len(names):  # results are keyed by name: two would overwrite
        raise ValueError(f"policies must have distinct directory names, got {names}")
    metrics = FLOOR_METRICS if "Midair" not in env_id else MIDAIR_METRICS
    start = SPLITS[split]
    results, paths = {}, {}
    t0 = time.time()
    for cond in conditions:
        for c in ctrls:
            eps, pth = [], []
            for b in range(0, episodes, MAX_BATCH):
                seeds = start + np.arange(b, min(episodes, b + MAX_BATCH))
                r = run_episodes(env_id, c, seeds, cond == "randomized")
                eps += r["episodes"]
                pth += r["paths"] or []
            results[f"{c.name}/{cond}"] = eps
            paths[f"{c.name}/{cond}"] = pth
            print(f"{c.name:>14s} {cond:>10s}: " + ", ".join(
                f"{k}={mean_ci([e[k] for e in eps])[0]:.3g}" for k, *_ in metrics[:3]),
                flush=True)
    wall = time.time() - t0
    summary = {key: {m: dict(zip(("mean", "ci95"), mean_ci([e[m] for e in eps]), strict=True))
                     for m, *_ in metrics} for key, eps in results.items()}
    paired = {}
    for cond in conditions:
        base = results[f"open_loop/{cond}"]
        for c in ctrls[1:]:
            pol = results[f"{c.name}/{cond}"]
            paired[f"{c.name}/{cond}"] = {}
            for m, *_ in metrics:
                d = [p[m] - b[m] for p, b in zip(pol, base, strict=True)]
                mean_b = float(np.mean([b[m] for b in base]))
                mean_d, ci = mean_ci(d)
                paired[f"{c.name}/{cond}"][m] = {
                    "diff_mean": mean_d, "diff_ci95": ci,
                    "ratio_of_means": (float(np.mean([p[m] for p in pol])) / mean_b
                                       if mean_b else float("nan"))}
    cmd = (f"python training/evaluate.py --env {env_id} "
           + " ".join(f"--policy {p}" for p in policies)
           + f" --split {split} --episodes {episodes} --conditions {' '.join(conditions)}"
           + f" --out {out}" + (" --video" if video else ""))
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {platform.platform()}, {os.cpu_count()} cores. Split `{split}`: "
             f"seeds {start}..{start + episodes - 1}, the same for every controller; "
             f"mean ± 95 % CI over {episodes} episodes; {wall:.0f} s.", ""]
    for cond in conditions:
        keys = [f"{c.name}/{cond}" for c in ctrls]
        lines += [f"### {cond} physics", "",
                  "| metric | " + " | ".join(c.name for c in ctrls)
                  + "".join(f" | {c.name} − open loop (paired) | ratio" for c in ctrls[1:])
                  + " |",
                  "|---|" + "---:|" * (len(ctrls) + 2 * (len(ctrls) - 1))]
        for m, label, unit, better in metrics:
            cells = [f"{summary[k][m]['mean']:.3g} ± {summary[k][m]['ci95']:.2g}" for k in keys]
            for c in ctrls[1:]:
                p = paired[f"{c.name}/{cond}"][m]
                cells += [f"{p['diff_mean']:+.3g} ± {p['diff_ci95']:.2g}",
                          f"{p['ratio_of_means']:.2f}"]
            lines.append(f"| {label} [{unit}] ({better}) | " + " | ".join(cells) + " |")
        lines.append("")
    table = "\n".join(lines)
    out.mkdir(parents=True, exist_ok=True)
    (out / "eval.md").write_text(table + "\n")
    (out / "eval.json").write_text(json.dumps({
        "env_id": env_id, "episodes": episodes, "split": split, "first_seed": start,
        "command": cmd, "machine": platform.platform(), "wall_time_s": wall,
        "summary": summary, "paired": paired, "per_episode": results}, indent=2))
    _plot(summary, metrics, out)
    if any(paths.values()):
        _plot_paths(paths, conditions, ctrls, out)
    if video and policies:
        _video(env_id, ctrls[0], ctrls[1], start, out)
    print(table)
    return {"summary": summary, "paired": paired}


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


def _plot_paths(paths: dict, conditions, ctrls, out: Path) -> None:
    """Top-down torso paths in the start-heading frame, one panel per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(conditions), len(ctrls), figsize=(4.5 * len(ctrls),
                                                                   3.8 * len(conditions)),
                             squeeze=False, sharex=True, sharey=True)
    for r, cond in enumerate(conditions):
        for c, ctrl in enumerate(ctrls):
            ax = axes[r, c]
            for p in paths[f"{ctrl.name}/{cond}"]:
                p = np.asarray(p)
                ax.plot(p[:, 0], p[:, 1], lw=0.5, alpha=0.5, color=f"C{c}")
                ax.plot(p[-1, 0], p[-1, 1], ".", ms=3, color="k")
            ax.axhline(0, color="grey", lw=0.8)
            ax.set_title(f"{ctrl.name}, {cond} ({len(paths[f'{ctrl.name}/{cond}'])} episodes)",
                         fontsize=9)
            ax.set_xlabel("progress along start heading [m]")
            ax.set_ylabel("lateral [m]")
            ax.set_aspect("equal", adjustable="box")
            ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "paths.png", dpi=110)
    plt.close(fig)


def _video(env_id, open_loop: Controller, policy: Controller, seed: int, out: Path) -> None:
    """Labelled side-by-side MP4, 640 x 480 per view, of one randomised episode."""
    try:
        import gymnasium as gym
        import imageio.v2 as imageio
        import mujoco
        from PIL import Image, ImageDraw

        import rwd_env  # noqa: F401

        views = []
        for ctrl in (open_loop, policy):
            env = gym.make(env_id, domain_randomization=True, **ctrl.env_kwargs()).unwrapped
            obs, _ = env.reset(seed=seed)
            r = mujoco.Renderer(env.model, 480, 640)
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
            cam.trackbodyid = env.core.sim.torso_id
            cam.distance, cam.azimuth, cam.elevation = 1.1, 120, -20
            frames, k, data = [], 0, None
            while True:
                obs, _, term, trunc, info = env.step(ctrl.act(obs[None], env.act_dim)[0])
                k += 1
                if k % 5 == 0 and env.sim is not None:
                    data = env.core.sim.data(0, data)
                    r.update_scene(data, cam)
                    img = Image.fromarray(r.render())
                    d = ImageDraw.Draw(img)
                    d.rectangle((0, 0, 640, 26), fill=(0, 0, 0))
                    d.text((8, 6), f"{ctrl.name}  seed {seed}  t = {k * env.dt:5.1f} s  "
                           f"progress {info['progress'] * 100:+.1f} cm  lateral "
                           f"{info['lateral'] * 100:+.1f} cm", fill=(255, 255, 255))
                    frames.append(np.asarray(img))
                if term or trunc or k >= 1500:
                    break
            r.close()
            views.append(frames)
        n = min(len(v) for v in views)
        frames = [np.concatenate([views[0][i], views[1][i]], axis=1) for i in range(n)]
        imageio.mimsave(out / "open_loop_vs_policy.mp4", frames, fps=10)
    except Exception as e:  # rendering needs EGL/OSMesa, MP4 needs imageio-ffmpeg
        print(f"video skipped: {e}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", default="RemoteWireDrive-v0", help="env id")
    ap.add_argument("--policy", type=Path, action="append", default=[],
                    help="policies/<run> directory or a checkpoint zip in its checkpoints/ "
                         "(repeatable)")
    ap.add_argument("--episodes", type=int, default=100, help="seeded episodes per condition")
    ap.add_argument("--split", choices=sorted(SPLITS), default="validation",
                    help="seed range: validation for choosing, test only for reporting")
    ap.add_argument("--conditions", nargs="+", default=["nominal", "randomized"],
                    choices=["nominal", "randomized"], help="physics conditions")
    ap.add_argument("--out", type=Path, default=REPO / "results/eval", help="output folder")
    ap.add_argument("--video", action="store_true", help="write a side-by-side MP4")
    a = ap.parse_args(argv)
    if a.video:  # offscreen rendering on the CPU; read by MuJoCo when it is first imported
        os.environ.setdefault("MUJOCO_GL", "egl")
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
        evaluate(a.env, a.policy, a.episodes, a.out, a.split, a.conditions, a.video)
    except (PolicyFileError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
