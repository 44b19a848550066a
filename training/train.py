"""Train a residual PPO policy on the remotely wire-driven quadruped.

    python training/train.py                                  # small default, a few minutes
    python training/train.py --config training/configs/floor.yaml --run-name floor_v1

Every hyperparameter and env setting lives in one YAML file (``--config``); command-line
options override its top-level entries. One run name names every output:

    results/<run>/   monitor CSVs, progress.csv, TensorBoard (tb/), evaluations.npz,
                     learning_curve.png
    policies/<run>/  model.zip, vecnormalize.pkl, env_config.json, train_config.yaml,
                     metadata.json, checkpoints/

The untrained policy is the open-loop gait: SB3 initialises the action layer with gain
0.01 and ``log_std_init`` keeps exploration small; the residual at start is measured and
stored in metadata.json (``initial_residual_max_abs``).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
TOP_KEYS = {"env_id", "total_timesteps", "n_envs", "n_threads", "vec_env", "torch_threads",
            "seed", "env", "ppo", "eval", "checkpoint_freq"}
VEC_ENVS = ("native", "subproc")  # native: all envs in one batched core (rwd_env.sb3)
PPO_KEYS = {"learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
            "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "policy_kwargs"}
EVAL_KEYS = {"freq", "episodes", "seed_offset"}


class ConfigError(ValueError):
    """A training config that cannot be used, with the offending key or value."""


def load_config(path: Path) -> dict:
    """Read and validate a training YAML; unknown keys raise ConfigError by name."""
    if not path.is_file():
        raise ConfigError(f"config file {path} does not exist")
    try:
        cfg = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as e:
        raise ConfigError(f"config file {path} is not valid YAML: {e}") from None
    if not isinstance(cfg, dict):
        raise ConfigError(f"config file {path} must hold a mapping, got {type(cfg).__name__}")
    for section, keys in ((cfg, TOP_KEYS), (cfg.get("ppo", {}), PPO_KEYS),
                          (cfg.get("eval", {}), EVAL_KEYS)):
        unknown = sorted(set(section) - keys)
        if unknown:
            raise ConfigError(f"unknown config key(s) {unknown} in {path}; known: {sorted(keys)}")
    return cfg


def config_hash(cfg: dict) -> str:
    """sha256 of the canonical JSON of a training config."""
    return hashlib.sha256(json.dumps(cfg, sort_keys=True).encode()).hexdigest()


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", type=Path, default=REPO / "training/configs/default.yaml",
                    help="YAML with all hyperparameters and env settings")
    ap.add_argument("--env", default=None, help="env id, overrides the config's env_id")
    ap.add_argument("--total-timesteps", type=int, default=None,
                    help="env steps to train, overrides the config")
    ap.add_argument("--n-envs", type=int, default=None,
                    help="parallel envs, overrides the config")
    ap.add_argument("--vec-env", choices=VEC_ENVS, default=None,
                    help="native: one batched core stepping every env (default); subproc: "
                         "one single env per worker process (SB3 SubprocVecEnv)")
    ap.add_argument("--seed", type=int, default=None, help="training seed, overrides the config")
    ap.add_argument("--run-name", default=None,
                    help="names results/<run>/ and policies/<run>/ (default: config name)")
    ap.add_argument("--device", default="cpu", help="torch device for PPO (cpu, cuda, auto)")
    ap.add_argument("--resume", type=Path, default=None,
                    help="policies/<run> directory to continue training from")
    ap.add_argument("--results-dir", type=Path, default=REPO / "results",
                    help="parent of results/<run>")
    ap.add_argument("--policies-dir", type=Path, default=REPO / "policies",
                    help="parent of policies/<run>")
    ap.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return ap.parse_args(argv)


def make_env_fn(env_id: str, env_kwargs: dict, seed: int, log_dir: Path | None, rank: int):
    def _init():
        import gymnasium as gym
        from stable_baselines3.common.monitor import Monitor

        import rwd_env  # noqa: F401  (registers the envs)

        env = gym.make(env_id, **env_kwargs)
        env = Monitor(env, str(log_dir / f"monitor_{rank}") if log_dir else None)
        env.reset(seed=seed + rank)
        env.action_space.seed(seed + rank)
        return env

    return _init


def make_vec_env(env_id, env_kwargs, n_envs, seed, log_dir, kind: str = "subproc",
                 n_threads: int | None = None):
    """SB3 VecEnv of ``n_envs`` envs seeded seed + i: the native batched core (episode
    statistics by VecMonitor into ``log_dir``/monitor_0) or one process per env."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if kind == "native":
        from rwd_env.sb3 import RwdVecEnv

        venv = RwdVecEnv(env_id, n_envs, env_kwargs, num_threads=n_threads)
        venv.seed(seed)
        venv.action_space.seed(seed)
        return VecMonitor(venv, str(log_dir / "monitor_0") if log_dir else None)
    fns = [make_env_fn(env_id, env_kwargs, seed, log_dir, i) for i in range(n_envs)]
    return SubprocVecEnv(fns) if n_envs > 1 else DummyVecEnv(fns)


def plot_learning_curve(results: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for f in sorted(results.glob("monitor_*.monitor.csv")):
        if len(f.read_text().splitlines()) < 3:  # header lines only: no finished episode
            continue
        data = np.atleast_2d(np.genfromtxt(f, delimiter=",", skip_header=2))
        if len(data):
            axes[0].plot(np.cumsum(data[:, 1]), data[:, 0], ".", ms=3, label=f.stem)
    axes[0].set_xlabel("env steps (per worker)")
    axes[0].set_ylabel("episode return")
    axes[0].set_title("training episodes")
    ev = results / "evaluations.npz"
    if ev.exists():
        e = np.load(ev)
        r = e["results"]
        axes[1].errorbar(e["timesteps"], r.mean(1), yerr=r.std(1), fmt="o-")
        axes[1].set_xlabel("env steps")
        axes[1].set_title("evaluation return (separate seeds)")
    fig.tight_layout()
    fig.savefig(results / "learning_curve.png", dpi=110)
    plt.close(fig)


def initial_residual(model, vecnorm_env, n: int = 64) -> float:
    """Max |deterministic action| of the policy on fresh observations."""
    obs = vecnorm_env.reset()
    acts = []
    for _ in range(n // max(1, len(obs))):
        a, _ = model.predict(obs, deterministic=True)
        acts.append(np.abs(a).max())
        obs, *_ = vecnorm_env.step(a)
    return float(max(acts))


def train(args: argparse.Namespace) -> dict:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecNormalize

    import rwd_env  # noqa: F401
    from rwd_env.envs import EnvConfig

    cfg = load_config(args.config)
    for key, val in (("env_id", args.env), ("total_timesteps", args.total_timesteps),
                     ("n_envs", args.n_envs), ("seed", args.seed), ("vec_env", args.vec_env)):
        if val is not None:
            cfg[key] = val
    env_id = cfg.get("env_id", "RemoteWireDrive-v0")
    import gymnasium as gym

    if env_id not in gym.registry:
        raise ConfigError(f"env id {env_id!r} does not exist; registered rwd envs: "
                          f"{sorted(k for k in gym.registry if 'RemoteWire' in k)}")
    total = int(cfg.get("total_timesteps", 40000))
    n_envs = int(cfg.get("n_envs", 16))
    n_threads = cfg.get("n_threads")  # None: one per core
    vec_kind = cfg.get("vec_env", "native")
    seed = int(cfg.get("seed", 0))
    if total <= 0 or n_envs <= 0:
        raise ConfigError(f"total_timesteps ({total}) and n_envs ({n_envs}) must be > 0")
    if vec_kind not in VEC_ENVS:
        raise ConfigError(f"vec_env must be one of {VEC_ENVS}, got {vec_kind!r}")
    if n_threads is not None and not (isinstance(n_threads, int) and n_threads >= 1):
        raise ConfigError(f"n_threads must be an int >= 1 or absent, got {n_threads!r}")
    # PPO's small MLP gains nothing from intra-op threads on 2 cores and takes them from
    # the physics: 2846 vs 2071 steps/s with 1 vs 2 torch threads (32 envs, measured)
    torch_threads = cfg.get("torch_threads", 1)
    if not (isinstance(torch_threads, int) and torch_threads >= 1):
        raise ConfigError(f"torch_threads must be an int >= 1, got {torch_threads!r}")
    import torch

    torch.set_num_threads(torch_threads)
    env_kwargs = dict(cfg.get("env", {}))
    task = gym.spec(env_id).kwargs.get("task", "floor")
    env_config = EnvConfig.from_dict({**EnvConfig(task=task).to_dict(), **env_kwargs})
    run = args.run_name or args.config.stem
    results = args.results_dir / run
    policies = args.policies_dir / run
    results.mkdir(parents=True, exist_ok=True)
    (policies / "checkpoints").mkdir(parents=True, exist_ok=True)

    venv = make_vec_env(env_id, env_kwargs, n_envs, seed, results, vec_kind, n_threads)
    eval_cfg = {"freq": 10000, "episodes": 3, "seed_offset": 10000, **cfg.get("eval", {})}
    # evaluation episodes run side by side (one sub-env each) in the native core
    n_eval = int(eval_cfg["episodes"]) if vec_kind == "native" else 1
    eval_env = make_vec_env(env_id, env_kwargs, n_eval, seed + int(eval_cfg["seed_offset"]),
                            None, vec_kind, n_threads)
    if args.resume:
        vn_path = args.resume / "vecnormalize.pkl"
        if not (args.resume / "model.zip").is_file() or not vn_path.is_file():
            raise ConfigError(f"--resume {args.resume} lacks model.zip or vecnormalize.pkl")
        venv = VecNormalize.load(str(vn_path), venv)
        eval_env = VecNormalize.load(str(vn_path), eval_env)
        eval_env.training, eval_env.norm_reward = False, False
        # hyperparameters that may change on resume; the rest are the saved model's
        ppo = cfg.get("ppo", {})
        custom = {k: ppo[k] for k in ("learning_rate", "clip_range", "ent_coef", "n_epochs",
                                      "batch_size", "max_grad_norm") if k in ppo}
        model = PPO.load(str(args.resume / "model.zip"), env=venv, device=args.device,
                         custom_objects=custom)
    else:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0)
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, clip_obs=10.0,
                                training=False)
        ppo = dict(cfg.get("ppo", {}))
        model = PPO("MlpPolicy", venv, seed=seed, device=args.device, verbose=0, **ppo)
    model.set_logger(configure(str(results), ["csv", "tensorboard"]))
    init_res = initial_residual(model, eval_env)
    per_env = max(1, int(eval_cfg["freq"]) // n_envs)
    callbacks = [
        EvalCallback(eval_env, n_eval_episodes=int(eval_cfg["episodes"]), eval_freq=per_env,
                     log_path=str(results), best_model_save_path=None, deterministic=True),
        CheckpointCallback(max(1, int(cfg.get("checkpoint_freq", 100000)) // n_envs),
                           str(policies / "checkpoints"), name_prefix="ppo",
                           save_vecnormalize=True),
    ]
    start_steps = int(model.num_timesteps)  # > 0 when resuming
    t0 = time.time()
    model.learn(total_timesteps=total, callback=callbacks, progress_bar=not args.no_progress,
                reset_num_timesteps=args.resume is None)
    wall = time.time() - t0
    model.save(str(policies / "model.zip"))
    venv.save(str(policies / "vecnormalize.pkl"))
    (policies / "env_config.json").write_text(json.dumps(env_config.to_dict(), indent=2))
    (policies / "train_config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=True))
    meta = {
        "env_id": env_id, "run_name": run, "total_timesteps": int(model.num_timesteps),
        "steps_this_run": int(model.num_timesteps) - start_steps,
        "resumed_from": str(args.resume) if args.resume else None,
        "wall_time_s": wall,
        "env_steps_per_s": (model.num_timesteps - start_steps) / wall if wall else None,
        "n_envs": n_envs, "vec_env": vec_kind, "n_threads": n_threads, "seed": seed,
        "device": args.device,
        "train_config_sha256": config_hash(cfg),
        "initial_residual_max_abs": init_res,
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "machine": platform.platform(), "cpu_count": os.cpu_count(),
    }
    (policies / "metadata.json").write_text(json.dumps(meta, indent=2))
    plot_learning_curve(results)
    venv.close()
    eval_env.close()
    return meta


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        meta = train(args)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (TypeError, ValueError) as e:  # e.g. a bad env or PPO value
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps(meta, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
