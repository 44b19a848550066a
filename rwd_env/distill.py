"""The floor bound as a teacher: its actions imitated by a blind actor (DAgger).

The bound (``rwd_env.mpc.PredictiveSampling``) reads the true robot and state; a policy
that the runner can deploy reads the motor side only. ``Distiller`` walks robots with the
bound planning on every one of them and records, at every step, the student's own
observation (the layout of a policy directory's ``env_config.json``: the deployable slice
first) beside the bound's action; it executes the bound's action with probability
``beta`` and the student's otherwise (DAgger: beta 1 on the first round, the teacher's own
states; beta 0 after, the student's states labelled by the teacher). ``fit_student`` then
trains a policy directory's actor (an SB3 PPO's ``mlp_extractor.policy_net`` and
``action_net``, fresh weights from ``seed``) by least squares on those labels, with the
observation statistics of the data, and writes a complete policy directory (model,
statistics, env config, metadata) that ``training/evaluate.py``, ``rwd_env.export`` and
the hardware runner read as they read a PPO run; ``training/train.py`` ``init_from``
fine-tunes it.

Seeds: the data's robots come from ``DISTILL_SEED`` + i, apart from the validation and
test ranges (``rwd_env.evaluation``) and from PPO's training seeds.
"""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path

import numpy as np

from rwd_env.envs.config import EnvConfig, action_dim, policy_options
from rwd_env.evaluation import Controller, still_walking

DISTILL_SEED = 200_000  # first robot seed of the teacher's data (not validation, not test)
# the policy options that make an action mean the same (and the command the same walk):
# where the teacher names one, the student's must be equal
ACTION_CONTRACT = ("control_dt", "residual_scale", "residual_speed_limit", "gait_modulation",
                   "modulation_scale", "walking_scale", "turn", "commands",
                   "command_forward_max", "command_yaw_rate_max", "design")


class Distiller(Controller):
    """The bound ``teacher`` labels every step; the step runs its action with probability
    ``beta`` per robot and step, else ``student``'s (a ``Controller``; None: beta must
    be 1); ``action_noise`` (action units) is added to what runs, not to the labels (DART:
    the walks stray from the teacher's, so the labels cover the states a student's errors
    lead to, while the teacher plans every step as its own). ``student_config``: the
    student's ``EnvConfig`` (its observation and action contract); the teacher's action
    contract (``ACTION_CONTRACT``, those it names) must be the same. ``data()`` gives the
    recorded (obs, teacher action, executed action, robot index, step) arrays."""

    def __init__(self, teacher: Controller, student_config: EnvConfig,
                 student: Controller | None = None, beta: float = 1.0,
                 action_noise: float = 0.0, seed: int = 0):
        if not (np.isfinite(beta) and 0.0 <= beta <= 1.0):
            raise ValueError(f"beta must be in [0, 1], got {beta!r}")
        if not (np.isfinite(action_noise) and action_noise >= 0.0):
            raise ValueError(f"action_noise must be >= 0 (action units), got {action_noise!r}")
        if student is None and beta != 1.0:
            raise ValueError(f"beta {beta!r} < 1 needs a student to act")
        tk, sk = teacher.env_kwargs(), policy_options(student_config)
        # the action contract (what an action does, and the command it walks to); the
        # observation is the student's own
        bad = {k: (v, sk[k]) for k, v in tk.items() if k in ACTION_CONTRACT and sk[k] != v}
        if bad:
            raise ValueError(f"the teacher's and the student's action contracts differ "
                             f"(teacher, student): {bad}")
        if student is not None:
            st = student.env_kwargs()
            diff = {k: (v, sk[k]) for k, v in st.items() if sk.get(k) != v}
            if diff:
                raise ValueError(f"the student's policy options are not student_config's "
                                 f"(student, config): {diff}")
        super().__init__(None)
        self.name = f"distill_beta{beta:g}"
        self.teacher, self.student = teacher, student
        self.student_config, self.beta = student_config, float(beta)
        self.action_noise = float(action_noise)
        self.rng = np.random.default_rng(seed)
        self._obs, self._teacher, self._exec, self._robot, self._step = [], [], [], [], []

    def env_kwargs(self) -> dict:
        return policy_options(self.student_config)

    def bind(self, core) -> None:
        self.core = core
        self.teacher.bind(core)
        if self.student is not None:
            self.student.bind(core)
        self._last = None

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        core = self.core
        going, self._last = still_walking(core, self._last)
        a_t = np.asarray(self.teacher.act(obs, act_dim), dtype=np.float32)
        a = a_t.copy()
        if self.student is not None and self.beta < 1.0:
            a_s = np.asarray(self.student.act(obs, act_dim), dtype=np.float32)
            use = self.rng.random(len(obs)) >= self.beta
            a[use] = a_s[use]
        if self.action_noise > 0:  # DART: the walk strays, the labels stay the teacher's
            a = np.clip(a + self.action_noise * self.rng.standard_normal(a.shape),
                        -1.0, 1.0).astype(np.float32)
        idx = np.flatnonzero(going)
        self._obs.append(np.asarray(obs[idx], dtype=np.float32))
        self._teacher.append(np.clip(a_t[idx], -1.0, 1.0))
        self._exec.append(a[idx])
        self._robot.append(idx.astype(np.int32))
        self._step.append(core.n_steps[idx].astype(np.int32))
        return a

    def data(self) -> dict:
        """The recorded steps: obs (m, obs_dim), teacher (m, act), executed (m, act),
        robot (m,) index in the batch, step (m,) the robot's step count then."""
        if not self._obs:
            raise RuntimeError("Distiller recorded nothing: run it in a rollout first")
        return {"obs": np.concatenate(self._obs), "teacher": np.concatenate(self._teacher),
                "executed": np.concatenate(self._exec), "robot": np.concatenate(self._robot),
                "step": np.concatenate(self._step)}


def load_data(paths) -> dict:
    """The concatenated arrays of ``collect`` npz files, with ``episode`` (m,) a unique id
    per walk (file, robot) for splitting by walk."""
    parts = []
    for k, p in enumerate(paths):
        with np.load(p) as z:
            d = {key: z[key] for key in ("obs", "teacher", "robot", "step")}
            seeds = z["seeds"]
        d["episode"] = (np.int64(k) << 32) + seeds[d["robot"]].astype(np.int64)
        parts.append(d)
    if not parts:
        raise ValueError("no data files given")
    dims = {p["obs"].shape[1] for p in parts}
    if len(dims) != 1:
        raise ValueError(f"the data files' observations differ in width: {sorted(dims)}")
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def fit_student(base_dir: Path, data: dict, out_dir: Path, *, seed: int = 0,
                epochs: int = 60, batch_size: int = 512, lr: float = 1e-3,
                holdout: float = 0.1, weight_decay: float = 0.0,
                ignore: tuple[str, ...] = (), meta: dict | None = None) -> dict:
    """Train the actor of ``base_dir``'s policy architecture (its model.zip, with fresh
    actor weights from ``seed``) to the teacher's actions in ``data`` (``load_data``) by
    mean squared error on the normalised observation (the data's own mean and variance,
    SB3's VecNormalize form and clip); ``holdout`` of the walks (whole walks) is held out
    and the epoch with the lowest held-out error is kept. Writes ``out_dir`` as a policy
    directory (model.zip, vecnormalize.pkl, env_config.json and train_config.yaml copied
    from ``base_dir``, distill.json) and returns the fit's record. ``ignore``: observation
    pieces (``observation_layout`` names) the actor does not read: their first-layer
    weights are zero and stay zero (e.g. ``previous_action`` and ``action_history``: the
    teacher's next action is mostly its last one, so an actor that reads its own last
    action learns to repeat it, the copycat problem of behaviour cloning)."""
    import torch
    from stable_baselines3 import PPO

    base_dir, out_dir = Path(base_dir), Path(out_dir)
    if not (0.0 < holdout < 1.0):
        raise ValueError(f"holdout must be in (0, 1), got {holdout!r}")
    for k, v in (("epochs", epochs), ("batch_size", batch_size)):
        if not (isinstance(v, int) and v >= 1):
            raise ValueError(f"{k} must be an int >= 1, got {v!r}")
    cfg = EnvConfig.from_dict(json.loads((base_dir / "env_config.json").read_text()))
    model = PPO.load(str(base_dir / "model.zip"), device="cpu")
    with open(base_dir / "vecnormalize.pkl", "rb") as f:
        vn = pickle.load(f)
    obs, act = np.asarray(data["obs"], np.float64), np.asarray(data["teacher"], np.float32)
    if obs.shape[1] != vn.obs_rms.mean.shape[0]:
        raise ValueError(f"the data's observations have {obs.shape[1]} entries, the "
                         f"policy {base_dir} reads {vn.obs_rms.mean.shape[0]}")
    if act.shape[1] != action_dim(cfg):
        raise ValueError(f"the data's actions have {act.shape[1]} entries, the policy "
                         f"{base_dir} acts with {action_dim(cfg)}")
    if not (np.isfinite(obs).all() and np.isfinite(act).all()):
        raise ValueError("the data hold non-finite observations or actions")
    # the data's statistics, the clip of the base's VecNormalize
    vn.obs_rms.mean, vn.obs_rms.var = obs.mean(axis=0), obs.var(axis=0)
    vn.obs_rms.count = float(len(obs))
    x = np.clip((obs - vn.obs_rms.mean) / np.sqrt(vn.obs_rms.var + vn.epsilon),
                -vn.clip_obs, vn.clip_obs).astype(np.float32)
    from rwd_env.envs import observation_layout

    layout = {p["name"]: p for p in observation_layout(cfg)}
    unknown = sorted(set(ignore) - set(layout))
    if unknown:
        raise ValueError(f"ignore: no observation piece {unknown} in {base_dir}; the "
                         f"pieces are {sorted(layout)}")
    cols = np.zeros(x.shape[1], dtype=bool)
    for name in ignore:
        cols[layout[name]["start"]:layout[name]["stop"]] = True
    x[:, cols] = 0.0
    episodes = np.unique(data["episode"])
    rng = np.random.default_rng(seed)
    held = rng.choice(episodes, max(1, int(round(holdout * len(episodes)))), replace=False)
    is_held = np.isin(data["episode"], held)
    if is_held.all() or not is_held.any():
        raise ValueError(f"need walks on both sides of the hold-out, got {len(episodes)}")
    torch.manual_seed(seed)
    pol = model.policy
    for m in (*pol.mlp_extractor.policy_net.modules(), pol.action_net):
        if isinstance(m, torch.nn.Linear):
            m.reset_parameters()
    first = pol.mlp_extractor.policy_net[0]
    keep = torch.as_tensor(~cols[:first.weight.shape[1]], dtype=first.weight.dtype)

    def mask():
        with torch.no_grad():
            first.weight.mul_(keep)

    mask()
    params = [*pol.mlp_extractor.policy_net.parameters(), *pol.action_net.parameters()]
    opt = torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)
    xt, yt = torch.as_tensor(x), torch.as_tensor(act)
    tr, ho = np.flatnonzero(~is_held), np.flatnonzero(is_held)

    def predict(idx):
        # an asymmetric actor reads its deployable prefix itself
        return pol.action_net(pol.mlp_extractor.forward_actor(pol.features_extractor(xt[idx])))

    def held_mse():
        with torch.no_grad():
            return float(torch.mean((torch.clamp(predict(ho), -1, 1) - yt[ho]) ** 2))

    best = (held_mse(), 0, {k: v.clone() for k, v in pol.state_dict().items()})
    curve = [{"epoch": 0, "train_mse": None, "held_mse": best[0]}]
    for ep in range(1, epochs + 1):
        perm = rng.permutation(tr)
        total = 0.0
        for i in range(0, len(perm), batch_size):
            b = perm[i:i + batch_size]
            loss = torch.mean((predict(b) - yt[b]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            mask()
            total += float(loss.detach()) * len(b)
        h = held_mse()
        curve.append({"epoch": ep, "train_mse": total / len(tr), "held_mse": h})
        if h < best[0]:
            best = (h, ep, {k: v.clone() for k, v in pol.state_dict().items()})
    pol.load_state_dict(best[2])
    out_dir.mkdir(parents=True, exist_ok=True)
    model.save(str(out_dir / "model.zip"))
    for k in ("venv", "class_attributes", "returns"):  # what VecNormalize's pickling drops
        vn.__dict__.setdefault(k, None)
    with open(out_dir / "vecnormalize.pkl", "wb") as f:
        pickle.dump(vn, f)
    for name in ("env_config.json", "train_config.yaml"):
        if (base_dir / name).is_file():
            shutil.copyfile(base_dir / name, out_dir / name)
    # per data file (``load_data``'s order): which walks' labels the actor can follow
    with torch.no_grad():
        err = ((torch.clamp(predict(ho), -1, 1) - yt[ho]) ** 2).mean(dim=1).numpy()
    part = (data["episode"][ho] >> 32).astype(int)
    by_file = [float(err[part == k].mean()) if (part == k).any() else None
               for k in range(int(data["episode"].max() >> 32) + 1)]
    # the zero action's error: what the labels hold beyond the open loop
    zero = float(np.mean(act[ho] ** 2))
    mean_a = float(np.mean((act[ho] - act[tr].mean(axis=0)) ** 2))
    rec = {"base": str(base_dir), "seed": seed, "epochs": epochs, "batch_size": batch_size,
           "lr": lr, "weight_decay": weight_decay, "ignore": list(ignore),
           "steps": int(len(obs)),
           "walks": int(len(episodes)), "held_walks": int(len(held)),
           "best_epoch": best[1], "held_mse": best[0], "held_mse_by_file": by_file,
           "held_mse_zero_action": zero,
           "held_mse_mean_action": mean_a, "curve": curve, **(meta or {})}
    (out_dir / "distill.json").write_text(json.dumps(rec, indent=2))
    return rec
