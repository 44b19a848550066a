"""Training entry point, evaluation, export round trip and bad inputs."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "training"))


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    """A few hundred steps through the real train.py entry point."""
    import train

    tmp = tmp_path_factory.mktemp("train")
    cfg = tmp / "smoke.yaml"
    cfg.write_text((REPO / "training/configs/default.yaml").read_text()
                   .replace("batch_size: 1024", "batch_size: 64"))
    rc = train.main(["--config", str(cfg), "--total-timesteps", "256", "--n-envs", "1",
                     "--run-name", "smoke", "--results-dir", str(tmp / "results"),
                     "--policies-dir", str(tmp / "policies"), "--no-progress"])
    assert rc == 0
    return tmp / "policies" / "smoke", tmp / "results" / "smoke"


def test_smoke_training_writes_a_loadable_policy(smoke_run):
    """model.zip, normalisation stats, env config and metadata exist and load."""
    from rwd_env.export import load_policy

    policy_dir, results = smoke_run
    model, vn, cfg = load_policy(policy_dir)
    assert model.num_timesteps >= 256
    meta = json.loads((policy_dir / "metadata.json").read_text())
    assert meta["env_id"] == "RemoteWireDrive-v0"
    assert (results / "progress.csv").is_file()
    assert (results / "learning_curve.png").is_file()


def test_untrained_policy_is_near_the_open_loop(smoke_run):
    """The residual of the (nearly) untrained policy is small: it starts as the open loop."""
    meta = json.loads((smoke_run[0] / "metadata.json").read_text())
    assert meta["initial_residual_max_abs"] < 0.05


def test_export_round_trip_matches_sb3(smoke_run):
    """ONNX (normalisation and clipping in the graph) equals SB3 to 1e-5 on 3000 obs."""
    from rwd_env.export import export, verify

    meta = export(smoke_run[0])
    assert meta["obs_dim"] == meta["observation_layout"][-1]["stop"]
    assert meta["env_id"] == "RemoteWireDrive-v0"
    assert verify(smoke_run[0], n=3000) <= 1e-5


def test_evaluation_runs_on_a_tiny_episode_count(smoke_run, tmp_path):
    """evaluate.py writes a table and JSON for open loop vs the policy."""
    import evaluate

    rc = evaluate.main(["--policy", str(smoke_run[0]), "--episodes", "1", "--conditions",
                        "nominal", "--out", str(tmp_path)])
    assert rc == 0
    data = json.loads((tmp_path / "eval.json").read_text())
    assert set(data["summary"]) == {"open_loop/nominal", "smoke/nominal"}
    assert data["split"] == "validation" and data["first_seed"] == evaluate.VALIDATION_SEED
    assert "progress along start heading" in (tmp_path / "eval.md").read_text()
    assert (tmp_path / "paths.png").is_file()


def test_paired_difference_is_per_seed_policy_minus_open_loop(smoke_run, tmp_path):
    """The paired difference equals the mean over seeds of policy - open loop."""
    import evaluate

    evaluate.main(["--policy", str(smoke_run[0]), "--episodes", "3", "--conditions",
                   "randomized", "--out", str(tmp_path)])
    data = json.loads((tmp_path / "eval.json").read_text())
    pol, ol = data["per_episode"]["smoke/randomized"], data["per_episode"]["open_loop/randomized"]
    assert [e["seed"] for e in pol] == [e["seed"] for e in ol]
    want = np.mean([p["progress_m"] - o["progress_m"] for p, o in zip(pol, ol, strict=True)])
    got = data["paired"]["smoke/randomized"]["progress_m"]["diff_mean"]
    assert got == pytest.approx(want, abs=1e-12)


def test_seed_ranges_are_disjoint_from_each_other_and_from_training():
    """Validation and test ranges never overlap each other or training's seeds."""
    import evaluate

    assert evaluate.TEST_SEED - evaluate.VALIDATION_SEED >= 100_000
    assert evaluate.VALIDATION_SEED > 10_000 + 100_000  # train: seed + i, eval: + 10000


def test_open_loop_episode_in_the_batch_equals_a_single_env_episode():
    """Episode i of the batched evaluation is gym.make's episode with seed start + i."""
    import evaluate
    import gymnasium as gym

    import rwd_env  # noqa: F401

    r = evaluate.run_episodes("RemoteWireDrive-v0", evaluate.Controller(None),
                              np.array([7, 8]), True)
    env = gym.make("RemoteWireDrive-v0", domain_randomization=True)
    env.reset(seed=8)
    bound = None
    for t in range(1500):
        *_, term, trunc, info = env.step(np.zeros(4, np.float32))
        if bound is None and info["tether_slack"] < evaluate.TETHER_END_SLACK:
            bound = (t + 1, info["progress"])
        if term or trunc:
            break
    e = r["episodes"][1]
    assert e["progress_m"] == info["progress"]
    k, p = bound if bound else (t + 1, info["progress"])
    assert e["free_speed_cm_s"] == pytest.approx(100 * p / (k * 0.02), rel=1e-12)
    assert e["tether_end"] == float(info["tether_slack"] < evaluate.TETHER_END_SLACK)


def _cli(*args):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=REPO)


def test_export_missing_directory_fails_clearly(tmp_path):
    """A missing policy directory: exit code 2 and a message naming it."""
    r = _cli("-m", "rwd_env.export", str(tmp_path / "nope"))
    assert r.returncode == 2 and "does not exist" in r.stderr


def test_export_corrupt_zip_fails_clearly(smoke_run, tmp_path):
    """A corrupted model.zip: exit code 2 and a message naming the file."""
    import shutil

    d = tmp_path / "bad"
    shutil.copytree(smoke_run[0], d)
    (d / "model.zip").write_bytes(b"not a zip")
    r = _cli("-m", "rwd_env.export", str(d))
    assert r.returncode == 2 and "model.zip" in r.stderr


def test_corrupt_onnx_refused_by_runner(smoke_run, tmp_path):
    """A corrupted policy.onnx is refused before any motor is touched."""
    import shutil

    from rwd_env.deploy.config import MotorConfig
    from rwd_env.deploy.runner import PolicyController, PolicyMismatch
    from rwd_env.export import export

    d = tmp_path / "badonnx"
    shutil.copytree(smoke_run[0], d)
    export(d)
    (d / "policy.onnx").write_bytes(b"\x00garbage")
    with pytest.raises(PolicyMismatch, match="ONNX"):
        PolicyController(d, MotorConfig())


def test_config_with_unknown_key_fails(tmp_path):
    """A training config with an unknown key: exit code 2 naming the key."""
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("env_id: RemoteWireDrive-v0\nlearnin_rate: 0.1\n")
    r = _cli("training/train.py", "--config", str(cfg), "--no-progress")
    assert r.returncode == 2 and "learnin_rate" in r.stderr


@pytest.mark.parametrize("text,match", [("stagger_episodes: 1\n", "true or false"),
                                        ("stagger_episodes: true\nvec_env: subproc\n",
                                         "native")])
def test_bad_stagger_setting_fails(tmp_path, text, match):
    """stagger_episodes must be a bool and needs the native vector env: exit code 2."""
    cfg = tmp_path / "bad.yaml"
    cfg.write_text("env_id: RemoteWireDrive-v0\ntotal_timesteps: 10\n" + text)
    r = _cli("training/train.py", "--config", str(cfg), "--no-progress", "--results-dir",
             str(tmp_path / "r"), "--policies-dir", str(tmp_path / "p"))
    assert r.returncode == 2 and match in r.stderr
    assert not (tmp_path / "p").exists()


def test_stagger_reaches_the_training_vector_env():
    import train

    venv = train.make_vec_env("RemoteWireDrive-v0", {}, 2, 0, None, "native", 1, stagger=True)
    assert venv.venv.venv.stagger_episodes and venv.venv.venv.max_episode_steps == 1500
    venv.close()


def test_unknown_env_id_fails(tmp_path):
    """A nonexistent env id: exit code 2 with the registered ids."""
    r = _cli("training/train.py", "--env", "RemoteWireDrive-v9", "--total-timesteps", "10",
             "--no-progress", "--results-dir", str(tmp_path), "--policies-dir", str(tmp_path))
    assert r.returncode == 2 and "does not exist" in r.stderr


def test_config_hash_is_stable():
    """The training-config hash depends on content, not key order."""
    import train

    assert train.config_hash({"a": 1, "b": [1, 2]}) == train.config_hash({"b": [1, 2], "a": 1})
    assert train.config_hash({"a": 1}) != train.config_hash({"a": 2})


def test_mean_ci_matches_t_interval():
    """95 % CI half-width for [1, 2, 3] is t(0.975, 2) * s / sqrt(3)."""
    import evaluate

    m, h = evaluate.mean_ci([1.0, 2.0, 3.0])
    assert m == 2.0 and h == pytest.approx(4.302652729911275 * 1.0 / np.sqrt(3))


def test_resume_continues_a_run(smoke_run, tmp_path):
    """--resume loads model and statistics and trains further under a new run name."""
    import train

    rc = train.main(["--config", str(REPO / "training/configs/default.yaml"),
                     "--total-timesteps", "128", "--n-envs", "1", "--run-name", "resumed",
                     "--resume", str(smoke_run[0]), "--results-dir", str(tmp_path / "r"),
                     "--policies-dir", str(tmp_path / "p"), "--no-progress"])
    assert rc == 0
    meta = json.loads((tmp_path / "p/resumed/metadata.json").read_text())
    assert meta["total_timesteps"] > 256  # counted on from the smoke run


def test_yaml_reward_weights_reach_the_env():
    """Nested reward weights from a config become a RewardWeights in the env."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    env = gym.make("RemoteWireDrive-v0", rewards={"lateral": 20.0}).unwrapped
    assert env.config.rewards.lateral == 20.0 and env.config.rewards.forward == 200.0


@pytest.fixture(scope="module")
def asymmetric_run(tmp_path_factory):
    """A few hundred steps of the asymmetric actor-critic with memory, through train.py."""
    import train

    tmp = tmp_path_factory.mktemp("asym")
    cfg = tmp / "asym.yaml"
    cfg.write_text("env_id: RemoteWireDrive-v0\ntotal_timesteps: 256\nn_envs: 4\nseed: 0\n"
                   "policy: asymmetric\nenv:\n  privileged: true\n  history_steps: 2\n"
                   "  domain_randomization: true\nppo:\n  n_steps: 32\n  batch_size: 64\n"
                   "  n_epochs: 1\n  policy_kwargs:\n    net_arch: [32, 32]\n"
                   "eval:\n  freq: 1000000\n  episodes: 1\n")
    rc = train.main(["--config", str(cfg), "--run-name", "asym", "--results-dir",
                     str(tmp / "r"), "--policies-dir", str(tmp / "p"), "--no-progress"])
    assert rc == 0
    return tmp / "p" / "asym"


def test_asymmetric_actor_reads_only_the_deployable_slice(asymmetric_run):
    """Changing the privileged slice changes the value, never the action."""
    import torch

    from rwd_env.export import load_policy

    model, vn, cfg = load_policy(asymmetric_run)
    from rwd_env.envs import observation_layout

    lay = observation_layout(cfg)
    dep = [p for p in lay if p["deployable"]][-1]["stop"]
    assert model.policy.actor_dim == dep < lay[-1]["stop"]
    obs = torch.zeros(1, lay[-1]["stop"])
    other = obs.clone()
    other[0, dep:] = 3.0
    v0, a0 = model.policy.predict_values(obs), model.policy.get_distribution(obs).mode()
    v1, a1 = model.policy.predict_values(other), model.policy.get_distribution(other).mode()
    assert torch.equal(a0, a1) and not torch.equal(v0, v1)


def test_asymmetric_export_takes_the_deployable_slice_and_matches_sb3(asymmetric_run):
    """The ONNX graph's input is the deployable slice and matches SB3 to 1e-5; the hardware
    runner accepts it."""
    from rwd_env.deploy.config import MotorConfig
    from rwd_env.deploy.runner import Calibration, PolicyController, Runner
    from rwd_env.export import export, verify

    meta = export(asymmetric_run)
    assert all(p["deployable"] for p in meta["observation_layout"])
    assert meta["obs_dim"] == meta["observation_layout"][-1]["stop"]
    assert verify(asymmetric_run, n=500) <= 1e-5
    cfg = MotorConfig()
    ctrl = PolicyController(asymmetric_run, cfg)
    runner = Runner(object(), cfg, Calibration({i: 0 for i in cfg.ids}, cfg.drum_radius), ctrl)
    assert runner.obs.history == 2 and runner.obs.dim == meta["obs_dim"]


def test_asymmetric_policy_walks_over_the_emulated_bus_like_in_the_env(asymmetric_run):
    """Sim-to-sim with memory: the runner over the emulated bus ends within 5 mm of the
    env driven by the same ONNX policy (the bus quantises positions and currents)."""
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.deploy.config import MotorConfig
    from rwd_env.deploy.runner import PolicyController
    from rwd_env.deploy.simrun import run_over_emulated_bus
    from rwd_env.export import export

    export(asymmetric_run)
    s = run_over_emulated_bus(asymmetric_run, 4.0, MotorConfig(), seed=0)
    ctrl = PolicyController(asymmetric_run, MotorConfig())
    cfg = ctrl.env_cfg
    env = gym.make("RemoteWireDrive-v0", history_steps=cfg.history_steps, privileged=True,
                   obs_noise_drum_pos=0.0, obs_noise_drum_vel=0.0, obs_noise_tension=0.0)
    obs, _ = env.reset(seed=0)
    dim = ctrl.layout[-1]["stop"]
    for _ in range(200):
        obs, *_, info = env.step(ctrl(obs[:dim].astype(np.float32)))
    assert abs(s["distance_m"] - info["x_position"]) < 5e-3
    assert s["torque_enabled_after"] == []


def test_evaluation_refuses_two_policies_of_one_name(smoke_run, tmp_path, capsys):
    """Results are keyed by policy name: two of one name are refused, not overwritten."""
    import evaluate

    rc = evaluate.main(["--policy", str(smoke_run[0]), "--policy", str(smoke_run[0]),
                        "--episodes", "1", "--conditions", "nominal", "--out", str(tmp_path)])
    assert rc == 2 and "distinct" in capsys.readouterr().err
    assert not (tmp_path / "eval.json").exists()


@pytest.mark.parametrize("text,match", [("n_envs: 0\n", "n_envs must be an int > 0"),
                                        ("policy: lstm\n", "policy must be one of"),
                                        ("eval: {every: 5}\n", "every"),
                                        ("n_threads: two\n", "n_threads must be")])
def test_training_config_values_are_checked_by_name(tmp_path, text, match):
    """A bad value in a training config is refused naming the key, before anything is
    built or written (TrainConfig)."""
    import train

    cfg = tmp_path / "bad.yaml"
    cfg.write_text("env_id: RemoteWireDrive-v0\ntotal_timesteps: 10\n" + text)
    with pytest.raises(train.ConfigError, match=match):
        train.TrainConfig.from_mapping(train.load_config(cfg))


def test_floor_targets_are_judged_from_the_paired_figures():
    """evaluate.floor_targets: each of issue 18's targets met or not, from the summary and
    the paired differences; a speed ratio of 3 with an interval above 0 meets it, a roll
    ratio of 0.81 does not."""
    import evaluate

    def s(**kw):
        return {k: {"mean": v} for k, v in kw.items()}

    base = s(abs_lateral_m=0.03, heading_error_rad=0.1, fell=0.0)
    pol = s(abs_lateral_m=0.05, heading_error_rad=0.2, fell=0.0)
    pair = {"free_speed_cm_s": {"ratio_of_means": 3.0, "diff_mean": 2.0, "diff_ci95": 0.5},
            "roll_rms_rad": {"ratio_of_means": 0.81}, "pitch_rms_rad": {"ratio_of_means": 0.8},
            "drag_fraction": {"ratio_of_means": 0.5}}
    lines = [x for x in evaluate.floor_targets("p", base, pol, pair) if x.startswith("- ")]
    met = [x.startswith("- met") for x in lines]
    assert met == [True, True, False, False, True, True, True]


def _balance_inputs(ratios: dict, peaks):
    """Summaries and pairs for ``evaluate.balance_targets``: open loop 1.0 on every
    metric, the policy at ``ratios``; one episode per peak tension."""
    metrics = ("free_speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction")
    pair = {m: {"ratio_of_means": ratios[m]} for m in metrics}
    base = {"fell": {"mean": 0.0}}
    pol = {"fell": {"mean": 0.0}}
    return base, pol, pair, [{"peak_tension_N": p} for p in peaks]


def test_balance_targets_use_the_bound_where_it_misses_a_target():
    """Drag's target 0.5x becomes 1.25 x the bound's 0.7x = 0.875x where the bound
    reaches only 0.7x; roll's 0.6x stands where the bound reaches 0.4x."""
    import evaluate

    ratios = {"free_speed_cm_s": 3.5, "roll_rms_rad": 0.65, "pitch_rms_rad": 0.7,
              "drag_fraction": 0.85}
    bound = {"roll_rms_rad": 0.4, "pitch_rms_rad": 0.6, "drag_fraction": 0.7}
    lines = evaluate.balance_targets("p", *_balance_inputs(ratios, [100.0, 110.0]), bound)
    text = "\n".join(lines)
    assert "**not met**: roll RMS <= 0.60x (0.65x; bound 0.40x)" in text
    assert "- met: drag <= 0.88x (0.85x; bound 0.70x, above 0.5x" in text
    assert "- met: peak tension < 120 N on every robot (0 of 2 at or above" in text


def test_balance_targets_count_every_robot_over_the_safe_tension():
    """One episode at 121 N fails the tension target and is counted."""
    import evaluate

    ratios = {"free_speed_cm_s": 3.5, "roll_rms_rad": 0.5, "pitch_rms_rad": 0.7,
              "drag_fraction": 0.4}
    lines = evaluate.balance_targets("p", *_balance_inputs(ratios, [100.0, 121.0]), None)
    assert any(line.startswith("- **not met**: peak tension < 120 N") and "1 of 2" in line
               for line in lines)


def test_warm_start_from_a_policy_without_commands_acts_as_it_did():
    """init_from: a command-conditioned model started from policies/floor (whose observation
    lacks the command) gives policies/floor's action for any command (the new piece's
    weights start at zero), and its observation statistics are the run's where they
    exist."""
    import train
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import rwd_env  # noqa: F401
    from rwd_env.envs import EnvConfig, observation_layout
    from rwd_env.export import load_policy

    src = REPO / "policies/floor"
    base = json.loads((src / "env_config.json").read_text())
    cfg = EnvConfig.from_dict({**base, "commands": True})
    import gymnasium as gym

    venv = VecNormalize(DummyVecEnv([lambda: gym.make("RemoteWireDrive-v0",
                                                      **{**base, "commands": True})]))
    deploy = [p for p in observation_layout(cfg) if p["deployable"]]
    ppo = train.TrainConfig.from_mapping(train.load_config(
        REPO / "training/configs/floor.yaml"))
    from rwd_env.policies import AsymmetricActorCriticPolicy

    model = PPO(AsymmetricActorCriticPolicy, venv, device="cpu",
                policy_kwargs={**ppo.ppo["policy_kwargs"], "actor_dim": deploy[-1]["stop"]})
    pieces = train.warm_start(model, venv, src, cfg)
    assert pieces["command"] == "new" and pieces["wire_tension"] == "copied"
    old_model, old_vn, old_cfg = load_policy(src)
    lay = {p["name"]: p for p in observation_layout(cfg)}
    rng = np.random.default_rng(0)
    obs_old = rng.normal(size=(5, old_vn.obs_rms.mean.shape[0])).astype(np.float32)
    c = lay["command"]
    obs_new = np.insert(obs_old, [c["start"]] * 2, rng.uniform(-1, 1, (5, 2)), axis=1)
    a_old, _ = old_model.predict(old_vn.normalize_obs(obs_old), deterministic=True)
    a_new, _ = model.predict(venv.normalize_obs(obs_new), deterministic=True)
    assert np.allclose(a_old, a_new, atol=1e-6)


def test_floor_speed_limit_probe_walks_the_policy_at_each_limit(tmp_path, monkeypatch):
    """One validation robot, unlimited and at 0.03 m/s: a row per limit with the figures
    the table reads, the limit applied (the limited walk is not the unlimited one), and
    the table and JSON written."""
    import probes

    monkeypatch.setattr(probes, "SPEED_LIMITS", (None, 0.03))
    res = probes.floor_speed_limit(tmp_path, episodes=1)
    rows = res["rows"]
    assert [r["limit_m_s"] for r in rows] == [None, 0.03]
    assert rows[0]["free_speed_cm_s"] != rows[1]["free_speed_cm_s"]
    for r in rows:
        assert {"over_safe", "peak_max_N", "roll_rms_rad", "drag_fraction"} <= set(r)
        assert (r["over_safe"] > 0) == (r["longest_over_safe_periods"] > 0)
    assert (tmp_path / "floor_speed_limit.md").read_text().count("\n| ") == 3
    assert json.loads((tmp_path / "floor_speed_limit.json").read_text())["seeds"] == [500000]


def test_stop_held_policy_walks_an_env_that_holds_its_stops():
    """evaluate --stop-hold: a command policy with the gait clock runs as StopHeld, whose
    env options add stop_hold to the policy's own (the env holds the wires at a zero
    drawn command); its name says so, and under the floor too; its action is the
    policy's; a policy without commands or gait modulation is refused."""
    import evaluate
    import gymnasium as gym

    from rwd_env.envs.config import EnvConfig

    class Modulated(evaluate.Controller):
        def __init__(self, cfg):
            super().__init__(None)
            self.name, self.cfg = "modulated", cfg

        def env_kwargs(self):
            return {"commands": True, "gait_modulation": True, "modulation_scale": 0.99}

        def act(self, obs, act_dim):
            return np.full((len(obs), act_dim), 0.25)

    cfg = EnvConfig(commands=True, gait_modulation=True, modulation_scale=0.99)
    h = evaluate.StopHeld(Modulated(cfg))
    assert h.name == "modulated_hold"
    assert h.env_kwargs() == {"commands": True, "gait_modulation": True,
                              "modulation_scale": 0.99, "stop_hold": True}
    assert (h.act(np.zeros((2, 3)), 6) == 0.25).all()
    env = gym.make("RemoteWireDrive-v0", **h.env_kwargs())
    assert env.unwrapped.config.stop_hold is True
    env.close()
    g = evaluate.ClockGoverned(h, 0.5)
    assert g.name == "modulated_hold_clock0.5" and g.env_kwargs()["stop_hold"] is True
    with pytest.raises(ValueError, match="not the open loop or a policy without commands"):
        evaluate.StopHeld(evaluate.Controller(None))
    with pytest.raises(ValueError, match="no gait modulation: --stop-hold"):
        evaluate.StopHeld(Modulated(EnvConfig(commands=True)))


def test_wire_speed_limited_policy_walks_an_env_that_limits_its_wires():
    """evaluate --wire-speed-limit: a policy runs as WireSpeedLimited, whose env options add
    wire_speed_limit to the policy's own (the env moves each wire at most that far a
    second); its name says so; its action is the policy's; the open loop and a bad limit
    are refused."""
    import evaluate
    import gymnasium as gym

    from rwd_env.envs.config import EnvConfig

    class Policy(evaluate.Controller):
        def __init__(self):
            super().__init__(None)
            self.name, self.cfg = "p", EnvConfig(commands=True)

        def env_kwargs(self):
            return {"commands": True}

        def act(self, obs, act_dim):
            return np.full((len(obs), act_dim), 0.25)

    w = evaluate.WireSpeedLimited(Policy(), 0.05)
    assert w.name == "p_wire0.05"
    assert w.env_kwargs() == {"commands": True, "wire_speed_limit": 0.05}
    assert (w.act(np.zeros((2, 3)), 4) == 0.25).all()
    env = gym.make("RemoteWireDrive-v0", **w.env_kwargs())
    assert env.unwrapped.config.wire_speed_limit == 0.05
    env.close()
    with pytest.raises(ValueError, match="not the open loop's"):
        evaluate.WireSpeedLimited(evaluate.Controller(None), 0.05)
    with pytest.raises(ValueError, match="wire_speed_limit must be None or a finite speed"):
        evaluate.WireSpeedLimited(Policy(), -0.05)


def test_clock_governed_policy_applies_the_floor_to_the_drawn_command():
    """evaluate --clock-floor: a command policy runs under ClockGoverned, whose action has
    the floor's clock entry where the env's drawn command asks forward and the policy's
    own elsewhere; its name says so; the open loop cannot be governed."""
    import evaluate

    from rwd_env.envs.config import EnvConfig

    class SlowClock(evaluate.Controller):
        def __init__(self):
            super().__init__(None)
            self.name = "slow"
            self.cfg = EnvConfig(commands=True, gait_modulation=True, modulation_scale=0.99)

        def bind(self, core):
            pass

        def act(self, obs, act_dim):
            a = np.zeros((len(obs), act_dim))
            a[:, 4] = -1.0
            return a

    class Core:
        command = np.array([[0.02, 0.0], [0.0, 0.05]])

    g = evaluate.ClockGoverned(SlowClock(), 0.5)
    g.bind(Core())
    assert g.name == "slow_clock0.5"
    assert g.act(np.zeros((2, 3)), 6)[:, 4] == pytest.approx([(0.5 - 1) / 0.99, -1.0],
                                                             abs=1e-15)
    with pytest.raises(ValueError, match="not the open loop"):
        evaluate.ClockGoverned(evaluate.Controller(None), 0.5)


def test_eval_bar_labels_break_long_controller_names_after_underscores():
    """A bar's label puts the condition on its own line and breaks a controller name longer
    than 14 characters after an underscore, keeping every character of the key."""
    import evaluate

    key = "floor_command_goal_hold_clock0.5_wire0.05/randomized"
    label = evaluate.tick_label(key)
    assert label == "floor_command_\ngoal_hold_\nclock0.5_\nwire0.05\nrandomized"
    assert label.replace("_\n", "_").replace("\n", "/") == key
    assert evaluate.tick_label("open_loop/nominal") == "open_loop\nnominal"


def test_eval_bars_past_three_are_numbered_and_named_in_a_legend():
    import evaluate

    few = ["open_loop/nominal", "floor/nominal", "floor_command/nominal"]
    assert evaluate.bar_ticks(few) == ([evaluate.tick_label(k) for k in few], [])
    many = few + ["floor_command_goal_hold_clock0.5_wire0.05/randomized"]
    ticks, legend = evaluate.bar_ticks(many)
    assert ticks == ["1", "2", "3", "4"]
    assert legend == ["1: open_loop/nominal", "2: floor/nominal", "3: floor_command/nominal",
                      "4: floor_command_goal_hold_clock0.5_wire0.05/randomized"]


def test_balance_evaluation_walks_no_goal_episodes_whatever_the_policy_trained(monkeypatch):
    """training/evaluate.py's episodes of policies/floor_command_goal (trained with half its
    episodes walking to goals), walked as the deployable stack walks it: the env keeps the
    evaluation's defaults, no goal episodes and no turn on the spot, so no operator steers
    them and --back-up, --stop-behind and --switch-band could change none of them (the
    claim of results/goal_walk/targets/)."""
    import rwd_env.evaluation as ev

    trained = json.loads((REPO / "policies/floor_command_goal/env_config.json").read_text())
    assert trained["command_goal_probability"] == 0.5
    seen = []

    def rollout(config, steps, **kw):
        seen.append(config)
        return {"episodes": [], "paths": []}
    monkeypatch.setattr(ev, "rollout", rollout)
    ctrl = ev.WireSpeedLimited(ev.ClockGoverned(ev.StopHeld(
        ev.Controller(REPO / "policies/floor_command_goal")), 0.5), 0.05)
    ev.run_episodes("RemoteWireDrive-v0", ctrl, [900000], True)
    (config,) = seen
    assert config.commands and config.stop_hold
    assert config.command_goal_probability == 0.0 and config.command_turn_probability == 0.0
