"""Export a trained policy to ONNX for the hardware runner.

    python -m rwd_env.export policies/<run>

Writes ``policies/<run>/policy.onnx``: input ``observation`` float32 (1, obs_dim), the raw
observation as the env (or the runner) builds it; output ``action`` float32 (1, act_dim)
in [-1, 1]. Observation normalisation (the VecNormalize statistics, with their clipping)
and the action clipping are inside the graph. Also writes ``metadata.json`` (merged with
the training metadata): observation layout, action meaning and scale, gait design and
walking scale, control period, ``env_id``, the env config, the training-config hash.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import pickle
import re
import sys
import zipfile
from pathlib import Path

import numpy as np

from rwd_env import names
from rwd_env.params import N_MOTORS

ONNX_FILE = "policy.onnx"
META_FILE = "metadata.json"


CHECKPOINT_RE = re.compile(r"^(?P<prefix>.+)_(?P<steps>\d+)_steps\.zip$")


def checkpoint_statistics(path: Path) -> Path | None:
    """The normalisation pickle SB3's CheckpointCallback saves beside checkpoint ``path``
    (``<prefix>_<steps>_steps.zip`` -> ``<prefix>_vecnormalize_<steps>_steps.pkl``), or
    None if ``path`` is not named like a checkpoint."""
    m = CHECKPOINT_RE.match(Path(path).name)
    if m is None:
        return None
    return Path(path).with_name(f"{m['prefix']}_vecnormalize_{m['steps']}_steps.pkl")


class PolicyFileError(RuntimeError):
    """A policy directory or file that is missing or unreadable, named."""


def _check_dir(run_dir: Path) -> None:
    if not run_dir.is_dir():
        raise PolicyFileError(f"policy directory {run_dir} does not exist")
    for f in ("model.zip", "vecnormalize.pkl", "env_config.json"):
        if not (run_dir / f).is_file():
            raise PolicyFileError(f"policy directory {run_dir} lacks {f}")


def load_policy(run_dir: Path):
    """(SB3 PPO model, VecNormalize obs statistics, EnvConfig) of a trained run."""
    from stable_baselines3 import PPO

    from rwd_env.envs import EnvConfig

    run_dir = Path(run_dir)
    _check_dir(run_dir)
    try:
        model = PPO.load(str(run_dir / "model.zip"), device="cpu")
    except (zipfile.BadZipFile, EOFError, KeyError, ValueError, RuntimeError) as e:
        raise PolicyFileError(f"{run_dir / 'model.zip'} is not a readable SB3 model: {e}") from e
    try:
        with open(run_dir / "vecnormalize.pkl", "rb") as f:
            vn = pickle.load(f)
    except (pickle.UnpicklingError, EOFError, AttributeError) as e:
        raise PolicyFileError(f"{run_dir / 'vecnormalize.pkl'} is unreadable: {e}") from e
    try:
        cfg = EnvConfig.from_dict(json.loads((run_dir / "env_config.json").read_text()))
    except (json.JSONDecodeError, ValueError, TypeError) as e:
        raise PolicyFileError(f"{run_dir / 'env_config.json'} is invalid: {e}") from e
    return model, vn, cfg


class _Deployable:
    """torch module: raw obs -> normalise -> clip -> policy mean -> clip to [-1, 1]."""

    @staticmethod
    def build(model, vn):
        """The deployable actor; for an asymmetric policy only its observation slice."""
        import torch

        from rwd_env.policies import actor_dim_of

        dim = actor_dim_of(model.policy) or int(vn.obs_rms.mean.shape[0])

        class Net(torch.nn.Module):
            def __init__(self):
                super().__init__()
                pol = model.policy
                self.features = pol.features_extractor
                self.mlp = pol.mlp_extractor
                self.action_net = pol.action_net
                self.register_buffer("mean", torch.as_tensor(vn.obs_rms.mean[:dim],
                                                             dtype=torch.float32))
                self.register_buffer("std", torch.as_tensor(
                    np.sqrt(vn.obs_rms.var[:dim] + vn.epsilon), dtype=torch.float32))
                self.clip_obs = float(vn.clip_obs)

            def forward(self, obs):
                x = torch.clamp((obs - self.mean) / self.std, -self.clip_obs, self.clip_obs)
                x = self.features(x)
                latent_pi = self.mlp.forward_actor(x)
                return torch.clamp(self.action_net(latent_pi), -1.0, 1.0)

        return Net().eval()


def sb3_action(model, vn, obs: np.ndarray) -> np.ndarray:
    """SB3's deterministic action for raw observations (N, obs_dim), clipped."""
    norm = np.clip((obs - vn.obs_rms.mean) / np.sqrt(vn.obs_rms.var + vn.epsilon),
                   -vn.clip_obs, vn.clip_obs).astype(np.float32)
    a, _ = model.predict(norm, deterministic=True)
    return np.clip(a, -1.0, 1.0)


def export(run_dir: Path) -> dict:
    """Write policy.onnx and metadata.json into ``run_dir``; returns the metadata."""
    import torch

    from rwd_env.envs import action_dim, observation_layout
    from rwd_env.gait import PAPER_FINAL_DESIGN, plan_gait

    run_dir = Path(run_dir)
    model, vn, cfg = load_policy(run_dir)
    from rwd_env.policies import actor_dim_of

    net = _Deployable.build(model, vn)
    full_dim = int(vn.obs_rms.mean.shape[0])
    layout = observation_layout(cfg)
    if layout[-1]["stop"] != full_dim:
        raise PolicyFileError(f"observation size {full_dim} of the statistics does not match "
                              f"the env config's layout ({layout[-1]['stop']})")
    obs_dim = actor_dim_of(model.policy) or full_dim
    if obs_dim != full_dim:  # asymmetric: the actor reads the deployable prefix only
        layout = [p for p in layout if p["deployable"]]
        if layout[-1]["stop"] != obs_dim:
            raise PolicyFileError(f"actor input {obs_dim} is not the deployable part "
                                  f"({layout[-1]['stop']}) of the observation")
    dummy = torch.zeros(1, obs_dim)
    import warnings

    with warnings.catch_warnings():
        # the legacy exporter on purpose: the dynamo one needs onnxscript, and this graph
        # (affine, clamp, MLP) has no control flow for it to gain on
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(net, (dummy,), str(run_dir / ONNX_FILE),
                          input_names=["observation"], output_names=["action"],
                          opset_version=17, dynamo=False)
    prev = {}
    if (run_dir / META_FILE).is_file():
        prev = json.loads((run_dir / META_FILE).read_text())
    plan = (cfg.design.plan(cfg.walking_scale, cfg.turn) if cfg.design is not None else
            plan_gait(PAPER_FINAL_DESIGN, walking_scale=cfg.walking_scale, turn=cfg.turn))
    act_dim = action_dim(cfg)
    action_meaning = [{"index": i, "name": w, "unit": "m", "scale": cfg.residual_scale,
                       "meaning": f"residual on drive wire {w}"}
                      for i, w in enumerate(names.WIRES)]
    if cfg.gait_modulation:
        action_meaning += [
            {"index": 4, "name": "walking_scale", "unit": "1", "scale": cfg.modulation_scale,
             "meaning": "walking scale = base * (1 + scale * a)"},
            {"index": 5, "name": "turn", "unit": "1", "scale": cfg.modulation_scale,
             "meaning": "turn = base + scale * a, clipped to [-1, 1]"},
        ]
    meta = {
        **prev,
        "env_id": prev.get("env_id", "RemoteWireDrive-v0" if cfg.task == "floor"
                           else "RemoteWireDriveMidair-v0"),
        "onnx": ONNX_FILE,
        "onnx_sha256": hashlib.sha256((run_dir / ONNX_FILE).read_bytes()).hexdigest(),
        "obs_dim": obs_dim,
        "act_dim": act_dim,
        "observation_layout": layout,
        "action_meaning": action_meaning,
        "control_period_s": cfg.control_dt,
        "motor_count": N_MOTORS,
        "wire_names": list(names.WIRES),
        "gait_design": PAPER_FINAL_DESIGN.to_dict(),
        "walking_scale": cfg.walking_scale,
        "turn": cfg.turn,
        "gait_period_s": plan.period,
        "wire_clamp_m": dict(zip(("low", "high"), (b.tolist() for b in
                                                   plan.wire_envelope(cfg.wire_margin)),
                                 strict=True)),
        "env_config": cfg.to_dict(),
    }
    (run_dir / META_FILE).write_text(json.dumps(meta, indent=2))
    return meta


def verify(run_dir: Path, n: int = 2000, seed: int = 0) -> float:
    """Max |onnxruntime - SB3| over n observations spread around the statistics."""
    import onnxruntime as ort

    model, vn, _ = load_policy(run_dir)
    rng = np.random.default_rng(seed)
    std = np.sqrt(vn.obs_rms.var)
    obs = (vn.obs_rms.mean + rng.normal(0, 1.5, (n, len(std))) * std).astype(np.float32)
    sess = ort.InferenceSession(str(Path(run_dir) / ONNX_FILE),
                                providers=["CPUExecutionProvider"])
    dim = sess.get_inputs()[0].shape[-1]  # the actor's slice for an asymmetric policy
    onnx = np.concatenate([sess.run(None, {"observation": o[None, :dim]})[0] for o in obs])
    return float(np.abs(onnx - sb3_action(model, vn, obs)).max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.export", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", type=Path, help="policies/<run> with model.zip etc.")
    ap.add_argument("--check", type=int, default=2000,
                    help="observations for the onnxruntime vs SB3 check (0 to skip)")
    a = ap.parse_args(argv)
    try:
        meta = export(a.run_dir)
        err = verify(a.run_dir, a.check) if a.check else None
    except PolicyFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {a.run_dir / ONNX_FILE} (obs_dim {meta['obs_dim']}, act_dim "
          f"{meta['act_dim']})" + (f"; max |onnx - sb3| = {err:.2e}" if err is not None
                                   else ""))
    if err is not None and err > 1e-5:
        print(f"error: ONNX and SB3 actions differ by {err:.2e} > 1e-5", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
