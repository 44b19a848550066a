"""Train a residual PPO policy on the remotely wire-driven quadruped.

    python training/train.py                                  # small default, a few minutes
    python training/train.py --config training/configs/floor.yaml --run-name floor_v1

Every hyperparameter and env setting lives in one YAML file (``--config``); command-line
options override its top-level entries. One run name names every output:

    results/<run>/   monitor CSVs, progress.csv, TensorBoard (tb/), evaluations.npz,
                     learning_curve.png
    policies/<run>/  model.zip, vecnormalize.pkl, env_config.json, train_config.yaml,
                     metadata.json, checkpoints/ (ppo_<steps>_steps.zip with
                     ppo_vecnormalize_<steps>_steps.pkl beside each)

Nothing is lost and nothing is overwritten:

* Ctrl-C (SIGINT) or SIGTERM stops at the next env step and saves the run as a finished
  one would, with ``"interrupted": true`` in metadata.json, then exits with code 130. Every
  file is written under a temporary name and renamed, so a second signal cannot leave a
  half-written file.
* ``--resume`` takes a run directory (``policies/<run>``) or a checkpoint zip from its
  ``checkpoints/``; the step count goes on, and the run's logs (monitor CSVs,
  progress.csv, evaluations.npz, TensorBoard) are appended to, not truncated.
* A run name whose ``policies/<run>/`` or ``results/<run>/`` already holds files is
  refused (exit code 2, nothing touched) unless ``--overwrite`` is given, which deletes
  both first, or ``--resume`` points into that same run.

The untrained policy is the open-loop gait: SB3 initialises the action layer with gain
0.01 and ``log_std_init`` keeps exploration small; the residual at start is measured and
stored in metadata.json (``initial_residual_max_abs``).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import os
import platform
import shutil
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
TOP_KEYS = {"env_id", "total_timesteps", "n_envs", "n_threads", "vec_env", "torch_threads",
            "seed", "env", "ppo", "eval", "checkpoint_freq", "physics", "policy",
            "stagger_episodes", "init_from"}
POLICIES = ("mlp", "asymmetric")  # asymmetric: the critic also sees the privileged slice
VEC_ENVS = ("native", "subproc")  # native: all envs in one batched core (rwd_env.sb3)
PPO_KEYS = {"learning_rate", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
            "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "policy_kwargs"}
EVAL_KEYS = {"freq", "episodes", "seed_offset"}


EXIT_INTERRUPTED = 130  # as a shell reports a process ended by SIGINT


class ConfigError(ValueError):
    """A training config that cannot be used, with the offending key or value."""


class RunExists(ConfigError):
    """The run name already holds a run and neither --overwrite nor --resume says why."""


class Interrupt:
    """SIGINT/SIGTERM handler: the first signal asks training to stop and save; a signal
    during the save is reported and changes nothing (files are renamed into place)."""

    def __init__(self):
        self.signum: int | None = None
        self.saving = False
        self._old: dict = {}

    def __enter__(self) -> Interrupt:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, h in self._old.items():
            signal.signal(sig, h)

    def _handle(self, signum, frame) -> None:
        name = signal.Signals(signum).name
        if self.saving:
            print(f"\n{name}: still saving the run; every file is written whole or not at all",
                  file=sys.stderr, flush=True)
            return
        if self.signum is None:
            print(f"\n{name}: stopping at the next env step and saving the run",
                  file=sys.stderr, flush=True)
        self.signum = signum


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


@dataclass(frozen=True)
class TrainConfig:
    """A checked training config: the YAML's top-level keys with their defaults.

    Built by ``from_mapping`` (after command-line overrides); every value is checked here,
    with the key named, before anything is built or written."""

    env_id: str = "RemoteWireDrive-v0"
    total_timesteps: int = 40_000  # env steps to train (this segment, when resuming)
    n_envs: int = 16  # robots stepped side by side
    n_threads: int | None = None  # physics threads; None: one per core
    vec_env: str = "native"  # native: one batched core; subproc: a process per env
    # PPO's small MLP gains nothing from intra-op threads on 2 cores and takes them from
    # the physics: 2846 vs 2071 steps/s with 1 vs 2 torch threads (32 envs, measured)
    torch_threads: int = 1
    seed: int = 0  # training envs seed + i; evaluations seed + eval.seed_offset + i
    env: dict = field(default_factory=dict)  # EnvConfig fields (rwd_env.envs.config)
    ppo: dict = field(default_factory=dict)  # PPO keyword arguments (PPO_KEYS)
    eval: dict = field(default_factory=dict)  # freq, episodes, seed_offset (EVAL_KEYS)
    checkpoint_freq: int = 100_000  # env steps between checkpoints
    physics: str | None = None  # a PhysicsParams JSON, relative to the config file
    policy: str = "mlp"  # mlp, or asymmetric (the critic also sees the privileged slice)
    stagger_episodes: bool = False  # spread the envs over the gait cycle (native only)
    # a trained run (policies/<run>, relative to the repository root) whose weights start
    # this one: the same network, its observation the same pieces or fewer (a piece the
    # new observation adds, e.g. the command, starts with zero weights); see warm_start
    init_from: str | None = None

    def __post_init__(self) -> None:
        import gymnasium as gym

        import rwd_env  # noqa: F401  (registers the envs)

        if self.env_id not in gym.registry:
            raise ConfigError(f"env id {self.env_id!r} does not exist; registered rwd envs: "
                              f"{sorted(k for k in gym.registry if 'RemoteWire' in k)}")
        for key in ("total_timesteps", "n_envs", "torch_threads", "checkpoint_freq"):
            v = getattr(self, key)
            if not (isinstance(v, int) and not isinstance(v, bool) and v > 0):
                raise ConfigError(f"{key} must be an int > 0, got {v!r}")
        if self.vec_env not in VEC_ENVS:
            raise ConfigError(f"vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        if self.n_threads is not None and not (isinstance(self.n_threads, int)
                                               and self.n_threads >= 1):
            raise ConfigError(f"n_threads must be an int >= 1 or absent, got "
                              f"{self.n_threads!r}")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool):
            raise ConfigError(f"seed must be an int, got {self.seed!r}")
        if not isinstance(self.stagger_episodes, bool):
            raise ConfigError(f"stagger_episodes must be true or false, got "
                              f"{self.stagger_episodes!r}")
        if self.stagger_episodes and self.vec_env != "native":
            raise ConfigError("stagger_episodes needs vec_env: native")
        if self.init_from is not None and not isinstance(self.init_from, str):
            raise ConfigError(f"init_from must be a policies/<run> path, got "
                              f"{self.init_from!r}")
        if self.policy not in POLICIES:
            raise ConfigError(f"policy must be one of {POLICIES}, got {self.policy!r}")
        for key in ("env", "ppo", "eval"):  # their keys: load_config, with the file named
            v = getattr(self, key)
            if not isinstance(v, dict):
                raise ConfigError(f"{key} must be a mapping, got {v!r}")

    @classmethod
    def from_mapping(cls, cfg: dict) -> TrainConfig:
        """From a validated YAML mapping (``load_config``) with overrides applied."""
        return cls(**cfg)

    @property
    def eval_settings(self) -> dict:
        """The evaluation callback's settings with their defaults."""
        return {"freq": 10000, "episodes": 3, "seed_offset": 10000, **self.eval}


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
    ap.add_argument("--init-from", default=None,
                    help="a policy directory to start from, overrides the config's "
                         "init_from; 'none': fresh weights (e.g. a distillation's base)")
    ap.add_argument("--resume", type=Path, default=None,
                    help="continue from a run directory (policies/<run>) or a checkpoint "
                         "zip in its checkpoints/ (normalisation statistics beside it)")
    ap.add_argument("--overwrite", action="store_true",
                    help="delete an existing policies/<run>/ and results/<run>/ first")
    ap.add_argument("--results-dir", type=Path, default=REPO / "results",
                    help="parent of results/<run>")
    ap.add_argument("--policies-dir", type=Path, default=REPO / "policies",
                    help="parent of policies/<run>")
    ap.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return ap.parse_args(argv)


def make_env_fn(env_id: str, env_kwargs: dict, seed: int, log_dir: Path | None, rank: int,
                monitor_index: int | None = None):
    def _init():
        import gymnasium as gym
        from stable_baselines3.common.monitor import Monitor

        import rwd_env  # noqa: F401  (registers the envs)

        # the parent handles Ctrl-C and saves; a worker dying of it first would lose the run
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        env = gym.make(env_id, **env_kwargs)
        k = rank if monitor_index is None else monitor_index + rank
        env = Monitor(env, str(log_dir / f"monitor_{k}") if log_dir else None)
        env.reset(seed=seed + rank)
        env.action_space.seed(seed + rank)
        return env

    return _init


def make_vec_env(env_id, env_kwargs, n_envs, seed, log_dir, kind: str = "subproc",
                 n_threads: int | None = None, monitor_index: int = 0,
                 stagger: bool = False):
    """SB3 VecEnv of ``n_envs`` envs seeded seed + i: the native batched core (episode
    statistics by VecMonitor into ``log_dir``/monitor_<monitor_index>; ``stagger``: the
    first episodes truncated so that the envs spread over the gait cycle) or one process
    per env (monitor_<monitor_index + i>)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecMonitor

    if kind == "native":
        from rwd_env.sb3 import RwdVecEnv

        venv = RwdVecEnv(env_id, n_envs, env_kwargs, num_threads=n_threads,
                         stagger_episodes=stagger)
        venv.seed(seed)
        venv.action_space.seed(seed)
        return VecMonitor(venv, str(log_dir / f"monitor_{monitor_index}") if log_dir else None)
    fns = [make_env_fn(env_id, env_kwargs, seed, log_dir, i, monitor_index)
           for i in range(n_envs)]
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


def resolve_resume(path: Path) -> tuple[Path, Path, Path | None]:
    """(model zip, normalisation pickle, run directory or None) of a --resume path: a run
    directory or a checkpoint ``<prefix>_<steps>_steps.zip`` with
    ``<prefix>_vecnormalize_<steps>_steps.pkl`` beside it."""
    from rwd_env.export import checkpoint_statistics

    if path.is_dir():
        model, vn, run_dir = path / "model.zip", path / "vecnormalize.pkl", path
    elif path.is_file() and checkpoint_statistics(path) is not None:
        model, vn = path, checkpoint_statistics(path)
        run_dir = path.parent.parent if path.parent.name == "checkpoints" else None
    else:
        raise ConfigError(f"--resume {path}: expected a run directory (policies/<run>) or a "
                          f"checkpoint <prefix>_<steps>_steps.zip, found neither")
    for f in (model, vn):
        if not f.is_file():
            raise ConfigError(f"--resume {path}: {f} is missing")
    return model, vn, run_dir


def _holds_files(d: Path) -> bool:
    return d.is_dir() and any(p.is_file() for p in d.rglob("*"))


def prepare_run_dirs(results: Path, policies: Path, overwrite: bool,
                     resume_run: Path | None) -> bool:
    """Check and create the run's directories; True when continuing that same run.

    Refuses (RunExists) a run name that already holds files, unless ``overwrite`` (both
    directories are deleted first) or the resume path lies in this run. Touches nothing
    when it refuses."""
    same = resume_run is not None and resume_run.resolve() == policies.resolve()
    taken = [d for d in (policies, results) if _holds_files(d)]
    if taken and not same:
        if not overwrite:
            raise RunExists(f"run directories {[str(d) for d in taken]} already hold a run; "
                            f"pass --overwrite to replace it, --resume {policies} to "
                            f"continue it, or choose another --run-name")
        for d in taken:
            shutil.rmtree(d)
    results.mkdir(parents=True, exist_ok=True)
    (policies / "checkpoints").mkdir(parents=True, exist_ok=True)
    return same


def atomic(path: Path, write) -> None:
    """``write(tmp)`` to a temporary name beside ``path``, then rename it into place."""
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    write(tmp)
    os.replace(tmp, path)


def merge_csv(target: Path, segment: Path) -> None:
    """Append the rows of ``segment`` to ``target`` (columns unioned), then drop it."""
    rows, cols = [], []
    for f in (target, segment):
        if f.is_file() and f.stat().st_size:
            with f.open(newline="") as fh:
                r = csv.DictReader(fh)
                cols += [c for c in (r.fieldnames or []) if c not in cols]
                rows += list(r)

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols)
            w.writeheader()
            w.writerows(rows)

    atomic(target, write)
    segment.unlink(missing_ok=True)


@dataclass
class Run:
    """What ``build`` makes of a config: the envs, the model, its callbacks, the outputs."""

    cfg: TrainConfig
    raw: dict  # the config as given (with overrides): saved and hashed
    env_config: object  # rwd_env.envs.EnvConfig
    name: str
    results: Path
    policies: Path
    resume: tuple | None
    continuing: bool  # --resume into this same run: its logs are appended to
    venv: object
    eval_env: object
    model: object
    callbacks: list
    progress: Path
    segment: Path  # where this segment's progress.csv goes
    initial_residual: float
    start_steps: int
    target_steps: int


def _env_settings(cfg: TrainConfig, config_path: Path):
    """(env keyword arguments, EnvConfig) of a training config; the top-level physics
    file, if any, read into them."""
    import gymnasium as gym

    from rwd_env.envs import EnvConfig

    env_kwargs = dict(cfg.env)
    if cfg.physics is not None:  # a PhysicsParams JSON (e.g. from rwd_env.sysid), relative
        # to the config file or absolute; the env's own physics: entry cannot be given too
        from rwd_env.params import load_physics

        if "physics" in env_kwargs:
            raise ConfigError(f"{config_path}: give physics either as the top-level file key "
                              f"or under env:, not both")
        ppath = Path(cfg.physics)
        ppath = ppath if ppath.is_absolute() else config_path.parent / ppath
        try:
            env_kwargs["physics"] = load_physics(ppath).to_dict()
        except ValueError as e:
            raise ConfigError(str(e)) from None
    task = gym.spec(cfg.env_id).kwargs.get("task", "floor")
    env_config = EnvConfig.from_dict({**EnvConfig(task=task).to_dict(), **env_kwargs})
    if env_config.backend != "mujoco" and cfg.vec_env != "native":
        raise ConfigError(f"backend {env_config.backend!r} runs all robots in one batched "
                          f"core: use vec_env: native, not {cfg.vec_env!r}")
    return env_kwargs, env_config


def _model(cfg: TrainConfig, env_config, venv, device: str):
    """A new PPO model of the config's policy kind on ``venv``."""
    from stable_baselines3 import PPO

    ppo = dict(cfg.ppo)
    policy_cls = "MlpPolicy"
    if cfg.policy == "asymmetric":
        from rwd_env.envs import observation_layout
        from rwd_env.policies import AsymmetricActorCriticPolicy

        if not env_config.privileged:
            raise ConfigError("policy: asymmetric needs env: privileged: true (the "
                              "critic's extra observations)")
        deploy = [p for p in observation_layout(env_config) if p["deployable"]]
        policy_cls = AsymmetricActorCriticPolicy
        ppo["policy_kwargs"] = {**ppo.get("policy_kwargs", {}),
                                "actor_dim": deploy[-1]["stop"]}
    return PPO(policy_cls, venv, seed=cfg.seed, device=device, verbose=0, **ppo)


def warm_start(model, venv, run_dir: Path, env_config) -> dict:
    """Start ``model`` (new, on the VecNormalize ``venv``) from the trained run
    ``run_dir``: every weight copied, the first layers' columns by observation piece (a
    piece the run did not observe gets zero weights, so the start acts as the run did), and
    the observation statistics likewise (a new piece: mean 0, variance 1), their count
    reset so that they follow this env; the return statistics start afresh (the reward is
    this config's). ConfigError naming what does not match. Returns {piece: "copied" or
    "new"}."""
    import pickle

    import torch
    from stable_baselines3 import PPO

    from rwd_env.envs import EnvConfig, observation_layout

    run_dir = Path(run_dir)
    files = [run_dir / f for f in ("model.zip", "vecnormalize.pkl", "env_config.json")]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise ConfigError(f"init_from {run_dir}: missing {missing}")
    old_cfg = EnvConfig.from_dict(json.loads(files[2].read_text()))
    old = {p["name"]: p for p in observation_layout(old_cfg)}
    new = observation_layout(env_config)
    index = np.full(new[-1]["stop"], -1)
    pieces = {}
    for p in new:
        q = old.get(p["name"])
        if q is not None and q["stop"] - q["start"] != p["stop"] - p["start"]:
            raise ConfigError(f"init_from {run_dir}: observation piece {p['name']!r} has "
                              f"{q['stop'] - q['start']} entries there, "
                              f"{p['stop'] - p['start']} here")
        if q is not None:
            index[p["start"]:p["stop"]] = np.arange(q["start"], q["stop"])
        pieces[p["name"]] = "copied" if q is not None else "new"
    gone = sorted(set(old) - {p["name"] for p in new})
    if gone:
        raise ConfigError(f"init_from {run_dir}: observation pieces {gone} are not here")
    src = PPO.load(str(files[0]), device="cpu").policy.state_dict()
    dst = model.policy.state_dict()
    first = {"mlp_extractor.policy_net.0.weight", "mlp_extractor.value_net.0.weight"}
    for k, v in dst.items():
        if k not in src:
            raise ConfigError(f"init_from {run_dir}: its network has no {k!r}")
        w = src[k]
        if k in first:
            cols = index[:v.shape[1]]
            nw = torch.zeros_like(v)
            nw[:, cols >= 0] = w[:, cols[cols >= 0]].to(v.dtype)
            w = nw
        if w.shape != v.shape:
            raise ConfigError(f"init_from {run_dir}: {k} is {tuple(w.shape)} there, "
                              f"{tuple(v.shape)} here (net_arch must match)")
        dst[k] = w.clone()
    model.policy.load_state_dict(dst)
    with open(files[1], "rb") as f:
        vn = pickle.load(f)
    mean, var = np.zeros(len(index)), np.ones(len(index))
    mean[index >= 0] = vn.obs_rms.mean[index[index >= 0]]
    var[index >= 0] = vn.obs_rms.var[index[index >= 0]]
    venv.obs_rms.mean, venv.obs_rms.var = mean, var
    venv.obs_rms.count = float(len(index))  # a few steps' weight: they adapt to this env
    return pieces


def build(args: argparse.Namespace, interrupt: Interrupt) -> Run:
    """Check the config, prepare the run's directories, build envs, model and callbacks."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
    from stable_baselines3.common.logger import CSVOutputFormat, Logger, TensorBoardOutputFormat
    from stable_baselines3.common.vec_env import VecNormalize

    raw = load_config(args.config)
    for key, val in (("env_id", args.env), ("total_timesteps", args.total_timesteps),
                     ("n_envs", args.n_envs), ("seed", args.seed), ("vec_env", args.vec_env)):
        if val is not None:
            raw[key] = val
    if args.init_from is not None:  # "none": fresh weights, whatever the config names
        if args.init_from == "none":
            raw.pop("init_from", None)
        else:
            raw["init_from"] = args.init_from
    cfg = TrainConfig.from_mapping(raw)
    import torch

    torch.set_num_threads(cfg.torch_threads)
    env_kwargs, env_config = _env_settings(cfg, args.config)
    resume = resolve_resume(args.resume) if args.resume else None
    name = args.run_name or args.config.stem
    results, policies = args.results_dir / name, args.policies_dir / name
    continuing = prepare_run_dirs(results, policies, args.overwrite,
                                  resume[2] if resume else None)
    # the configs first, so that a checkpoint can be evaluated while the run goes on
    _save_configs(policies, env_config, raw)
    monitor_index = len(list(results.glob("monitor_*.monitor.csv")))  # never reuse a name
    venv = make_vec_env(cfg.env_id, env_kwargs, cfg.n_envs, cfg.seed, results, cfg.vec_env,
                        cfg.n_threads, monitor_index, cfg.stagger_episodes)
    ev = cfg.eval_settings
    # evaluation episodes run side by side (one sub-env each) in the native core
    n_eval = int(ev["episodes"]) if cfg.vec_env == "native" else 1
    # the evaluation episodes (a handful of robots) run on MuJoCo C whatever the training
    # backend: the same physics (rwd_env.experiments.backend_check), and faster for so few
    eval_kwargs = {**env_kwargs, "backend": "mujoco", "backend_device": None}
    eval_env = make_vec_env(cfg.env_id, eval_kwargs, n_eval, cfg.seed + int(ev["seed_offset"]),
                            None, cfg.vec_env, cfg.n_threads)
    if resume:
        model_zip, vn_path, _ = resume
        venv = VecNormalize.load(str(vn_path), venv)
        eval_env = VecNormalize.load(str(vn_path), eval_env)
        eval_env.training, eval_env.norm_reward = False, False
        # hyperparameters that may change on resume; the rest are the saved model's
        custom = {k: cfg.ppo[k] for k in ("learning_rate", "clip_range", "ent_coef",
                                          "n_epochs", "batch_size", "max_grad_norm")
                  if k in cfg.ppo}
        model = PPO.load(str(model_zip), env=venv, device=args.device, custom_objects=custom)
    else:
        venv = VecNormalize(venv, norm_obs=True, norm_reward=True, clip_obs=10.0)
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, clip_obs=10.0,
                                training=False)
        model = _model(cfg, env_config, venv, args.device)
        if cfg.init_from:
            pieces = warm_start(model, venv, REPO / cfg.init_from, env_config)
            print(f"init_from {cfg.init_from}: " + ", ".join(f"{k} {v}"
                                                          for k, v in pieces.items()))
    # progress.csv of a continued run: this segment is logged beside it and appended at
    # the end (SB3's CSV writer truncates the file it opens)
    progress = results / "progress.csv"
    segment = results / "progress.resume.csv" if continuing and progress.exists() else progress
    model.set_logger(Logger(str(results), [CSVOutputFormat(str(segment)),
                                           TensorBoardOutputFormat(str(results))]))
    init_res = initial_residual(model, eval_env)
    evaluation = EvalCallback(eval_env, n_eval_episodes=int(ev["episodes"]),
                              eval_freq=max(1, int(ev["freq"]) // cfg.n_envs),
                              log_path=str(results), best_model_save_path=None,
                              deterministic=True)
    ev_file = results / "evaluations.npz"
    if continuing and ev_file.is_file():  # EvalCallback rewrites the file from its lists
        old = np.load(ev_file)
        evaluation.evaluations_timesteps = old["timesteps"].tolist()
        evaluation.evaluations_results = old["results"].tolist()
        evaluation.evaluations_length = old["ep_lengths"].tolist()

    class StopOnSignal(BaseCallback):
        def _on_step(self) -> bool:
            return interrupt.signum is None

    callbacks = [StopOnSignal(), evaluation,
                 CheckpointCallback(max(1, cfg.checkpoint_freq // cfg.n_envs),
                                    str(policies / "checkpoints"), name_prefix="ppo",
                                    save_vecnormalize=True)]
    start = int(model.num_timesteps)  # > 0 when resuming
    return Run(cfg, raw, env_config, name, results, policies, resume, continuing, venv,
               eval_env, model, callbacks, progress, segment, init_res, start,
               start + cfg.total_timesteps if resume else cfg.total_timesteps)


def learn(run: Run, args: argparse.Namespace, interrupt: Interrupt) -> float:
    """Train until the step target or a signal; the wall time in s."""
    t0 = time.time()
    if interrupt.signum is None:
        run.model.learn(total_timesteps=run.cfg.total_timesteps, callback=run.callbacks,
                        progress_bar=not args.no_progress,
                        reset_num_timesteps=run.resume is None)
    return time.time() - t0


def _save_configs(policies: Path, env_config, raw: dict) -> None:
    atomic(policies / "env_config.json",
           lambda p: p.write_text(json.dumps(env_config.to_dict(), indent=2)))
    atomic(policies / "train_config.yaml",
           lambda p: p.write_text(yaml.safe_dump(raw, sort_keys=True)))


def save(run: Run, args: argparse.Namespace, interrupt: Interrupt, wall: float) -> dict:
    """Model, statistics, configs and metadata, each written whole; the learning curve."""
    import torch

    from rwd_env.experiments.report import cpu_model

    model, cfg, policies = run.model, run.cfg, run.policies
    interrupted = interrupt.signum is not None
    interrupt.saving = True
    atomic(policies / "model.zip", lambda p: model.save(str(p)))
    atomic(policies / "vecnormalize.pkl", lambda p: run.venv.save(str(p)))
    _save_configs(policies, run.env_config, run.raw)
    steps = int(model.num_timesteps) - run.start_steps
    meta = {
        "env_id": cfg.env_id, "run_name": run.name,
        "total_timesteps": int(model.num_timesteps), "target_timesteps": int(run.target_steps),
        "steps_this_run": steps, "interrupted": interrupted,
        "resumed_from": str(args.resume) if args.resume else None,
        "wall_time_s": wall, "env_steps_per_s": steps / wall if wall else None,
        "n_envs": cfg.n_envs, "vec_env": cfg.vec_env, "n_threads": cfg.n_threads,
        "seed": cfg.seed, "device": args.device,
        "train_config_sha256": config_hash(run.raw),
        "initial_residual_max_abs": run.initial_residual,
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "machine": platform.platform(), "cpu_count": os.cpu_count(), "cpu": cpu_model(),
        "torch": torch.__version__, "numpy": np.__version__,
    }
    if run.continuing and run.resume:
        prev = policies / "metadata.json"
        if prev.is_file():  # the earlier segments of this run, so none is forgotten
            old = json.loads(prev.read_text())
            meta["segments"] = [*old.pop("segments", []), old]
    atomic(policies / "metadata.json", lambda p: p.write_text(json.dumps(meta, indent=2)))
    run.venv.close()
    run.eval_env.close()
    if run.segment != run.progress:
        merge_csv(run.progress, run.segment)
    plot_learning_curve(run.results)
    if interrupted:
        cont = (f"python training/train.py --config {args.config} --run-name {run.name} "
                f"--resume {policies}")
        print(f"interrupted at {model.num_timesteps} env steps; saved to {policies}; "
              f"continue with:\n  {cont}", file=sys.stderr)
    return meta


def train(args: argparse.Namespace, interrupt: Interrupt | None = None) -> dict:
    """Build the run, train it, save it; the metadata."""
    interrupt = interrupt or Interrupt()
    run = build(args, interrupt)
    wall = learn(run, args, interrupt)
    return save(run, args, interrupt, wall)


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        with Interrupt() as interrupt:
            meta = train(args, interrupt)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (TypeError, ValueError) as e:  # e.g. a bad env or PPO value
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps({k: v for k, v in meta.items() if k != "segments"}, indent=2))
    return EXIT_INTERRUPTED if meta["interrupted"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
