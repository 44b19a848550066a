"""The native vector env and its SB3 adapter: the batch of N is N single envs, exactly."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import rwd_env  # noqa: F401  (registers the envs)

IDS = ["RemoteWireDrive-v0", "RemoteWireDriveMidair-v0"]
RANDOMISED = {"domain_randomization": True}


def _make_vec(env_id, n, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def _actions(rng, n, dim):
    return rng.uniform(-1.2, 1.2, (n, dim)).astype(np.float32)  # some beyond the box


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec_returns_a_vector_env_with_the_single_spaces(env_id):
    """make_vec(vector_entry_point) gives a VectorEnv whose single spaces are gym.make's."""
    venv = _make_vec(env_id, 3)
    env = gym.make(env_id)
    assert isinstance(venv.unwrapped, gym.vector.VectorEnv)
    assert venv.single_observation_space == env.observation_space
    assert venv.single_action_space == env.action_space
    assert venv.observation_space.shape == (3, *env.observation_space.shape)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP


@pytest.mark.parametrize("env_id", IDS)
def test_sub_env_i_with_seed_s_equals_single_env_with_seed_s_plus_i(env_id):
    """Randomised physics and observation noise on: every sub-env's observations, rewards,
    terminations and info equal the single env's step for step."""
    n, steps, seed = 3, 40, 7
    venv = _make_vec(env_id, n, gait_modulation=env_id == IDS[0], **RANDOMISED)
    dim = venv.single_action_space.shape[0]
    acts = _actions(np.random.default_rng(0), steps * n, dim).reshape(steps, n, dim)
    vobs, vinfo = venv.reset(seed=seed)
    vout = [venv.step(acts[t]) for t in range(steps)]
    for i in range(n):
        env = gym.make(env_id, gait_modulation=env_id == IDS[0], **RANDOMISED)
        obs, info = env.reset(seed=seed + i)
        np.testing.assert_array_equal(vobs[i], obs)
        assert vinfo["x_position"][i] == info["x_position"]
        for t in range(steps):
            obs, r, term, trunc, info = env.step(acts[t, i])
            vo, vr, vterm, vtrunc, vi = vout[t]
            np.testing.assert_array_equal(vo[i], obs)
            assert vr[i] == r and vterm[i] == term and vtrunc[i] == trunc
            for k in ("x_position", "progress", "lateral", "roll", "foot_error"):
                assert vi[k][i] == info[k], k
            np.testing.assert_array_equal(vi["wire_command"][i], info["wire_command"])


def test_randomisation_differs_between_sub_envs():
    """Each sub-env draws its own physics: the wire tensions after a few steps differ."""
    venv = _make_vec(IDS[0], 2, **RANDOMISED)
    venv.reset(seed=0)
    for _ in range(5):
        info = venv.step(np.zeros((2, 4), np.float32))[4]
    assert not np.array_equal(info["wire_tension"][0], info["wire_tension"][1])


def test_zero_action_is_the_open_loop_in_every_sub_env():
    """A zero residual commands exactly the plan's wire_length_at(t) in each sub-env."""
    from rwd_env.gait import plan_gait

    plan = plan_gait()
    venv = _make_vec(IDS[0], 4)
    venv.reset(seed=0)
    for k in range(1, 30):
        info = venv.step(np.zeros((4, 4), np.float32))[4]
        np.testing.assert_array_equal(info["wire_command"],
                                      np.tile(plan.wire_length_at(k * 0.02), (4, 1)))


def test_next_step_autoreset_after_time_limit():
    """At the time limit the sub-env truncates; the next step resets it (reward 0, first obs)
    while the other sub-envs go on."""
    venv = _make_vec(IDS[1], 2, max_episode_steps=5)
    obs0, _ = venv.reset(seed=3)
    a = np.zeros((2, 4), np.float32)
    for _ in range(5):
        _, r, term, trunc, _ = venv.step(a)
    assert trunc.all() and not term.any()
    obs, r, term, trunc, info = venv.step(a)
    np.testing.assert_array_equal(r, 0.0)
    assert not (term | trunc).any()
    assert np.all(venv.unwrapped.core.n_steps == 0)
    assert "reward_tracking" not in info or not info["_reward_tracking"].any()


def test_same_step_autoreset_returns_final_obs():
    """SAME_STEP mode: the ending step returns the new episode's first observation and the
    last one in info['final_obs']."""
    venv = _make_vec(IDS[1], 2, max_episode_steps=3, autoreset_mode=AutoresetMode.SAME_STEP)
    venv.reset(seed=3)
    a = np.zeros((2, 4), np.float32)
    for _ in range(2):
        last, *_ = venv.step(a)
    obs, r, term, trunc, info = venv.step(a)
    assert trunc.all() and info["_final_obs"].all()
    assert not np.array_equal(info["final_obs"][0], obs[0])
    assert np.all(venv.unwrapped.core.n_steps == 0)
    assert info["final_info"]["gait_time"][0] == pytest.approx(0.06)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_staggered_first_episodes_spread_then_run_full_length(mode):
    """stagger_episodes: sub-env i's first episode is truncated after L - i L / N steps,
    every later one after L; without it all end together."""
    L, n = 8, 4
    venv = _make_vec(IDS[1], n, max_episode_steps=L, stagger_episodes=True,
                     autoreset_mode=mode)
    venv.reset(seed=0)
    a = np.zeros((n, 4), np.float32)
    ends: dict[int, list[int]] = {i: [] for i in range(n)}
    for t in range(1, 3 * L + 1):
        _, _, term, trunc, _ = venv.step(a)
        assert not term.any()
        for i in np.flatnonzero(trunc):
            ends[i].append(t)
    skip = 0 if mode == AutoresetMode.SAME_STEP else 1  # NEXT_STEP spends a step resetting
    for i in range(n):
        first = L - i * L // n
        assert ends[i][0] == first
        assert ends[i][1] - ends[i][0] == L + skip  # later episodes are full length
    plain = _make_vec(IDS[1], n, max_episode_steps=L)
    plain.reset(seed=0)
    for _ in range(L):
        trunc = plain.step(a)[3]
    assert trunc.all()


def test_stagger_without_a_time_limit_is_refused():
    from rwd_env.envs.vector_env import RemoteWireDriveVectorEnv

    with pytest.raises(ValueError, match="stagger_episodes"):
        RemoteWireDriveVectorEnv(2, max_episode_steps=None, stagger_episodes=True)


def test_a_failed_sub_env_terminates_alone_and_is_reset():
    """A NaN in one robot's state ends that sub-env only, with a finite zero observation."""
    venv = _make_vec(IDS[0], 3)
    venv.reset(seed=0)
    venv.unwrapped.core.sim.fields["qvel"][1, 0] = np.nan
    obs, r, term, trunc, info = venv.step(np.zeros((3, 4), np.float32))
    assert term.tolist() == [False, True, False]
    assert info["termination"][1] == "simulation_error" and np.all(np.isfinite(obs))
    assert r[1] == -50.0
    obs, r, term, trunc, info = venv.step(np.zeros((3, 4), np.float32))
    assert not term.any() and np.all(np.isfinite(obs))


def test_malformed_vector_action_raises():
    """Actions of the wrong shape or with NaN are refused by name."""
    venv = _make_vec(IDS[0], 2)
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 4), np.float32))
    with pytest.raises(ValueError, match="finite"):
        venv.step(np.full((2, 4), np.nan, np.float32))


def test_seed_list_and_wrong_length():
    """A seed list gives each sub-env its seed; a list of the wrong length is refused."""
    a = _make_vec(IDS[0], 2, **RANDOMISED)
    b = _make_vec(IDS[0], 2, **RANDOMISED)
    oa, _ = a.reset(seed=[5, 6])
    ob, _ = b.reset(seed=5)
    np.testing.assert_array_equal(oa, ob)
    with pytest.raises(ValueError, match="seeds"):
        a.reset(seed=[1, 2, 3])


def test_single_env_gymnasium_conventions():
    """env.unwrapped has model, data (at the current state), dt and frame_skip."""
    import mujoco

    env = gym.make(IDS[0])
    env.reset(seed=0)
    env.step(np.zeros(4, np.float32))
    u = env.unwrapped
    assert isinstance(u.model, mujoco.MjModel) and isinstance(u.data, mujoco.MjData)
    assert u.dt == 0.02 and u.frame_skip == round(0.02 / u.params.sim_dt)
    assert u.data.time == pytest.approx(0.02)
    np.testing.assert_array_equal(u.data.qpos, u.core.sim.fields["qpos"][0])


def test_sb3_adapter_terminal_observation_and_vecnormalize():
    """RwdVecEnv under VecNormalize: SB3 layout, terminal_observation at a time-limit end."""
    from stable_baselines3.common.vec_env import VecNormalize

    from rwd_env.sb3 import RwdVecEnv

    venv = RwdVecEnv(IDS[1], 2)
    venv.venv.max_episode_steps = 3
    vn = VecNormalize(venv)
    vn.seed(0)
    obs = vn.reset()
    assert obs.shape == (2, venv.observation_space.shape[0])
    for _ in range(3):
        obs, rew, dones, infos = vn.step(np.zeros((2, 4), np.float32))
    assert dones.all() and rew.dtype == np.float32
    assert infos[0]["TimeLimit.truncated"] is True
    assert infos[0]["terminal_observation"].shape == obs[0].shape


def test_sb3_adapter_seeds_like_single_envs():
    """venv.seed(s) then reset(): sub-env i starts like gym.make reset with seed s + i."""
    from rwd_env.sb3 import RwdVecEnv

    venv = RwdVecEnv(IDS[0], 2, RANDOMISED)
    venv.seed(11)
    obs = venv.reset()
    single, _ = gym.make(IDS[0], **RANDOMISED).reset(seed=12)
    np.testing.assert_array_equal(obs[1], single)


@pytest.mark.parametrize("policy", ["floor", "midair"])
def test_committed_policy_acts_the_same_in_vector_and_single_env(policy):
    """A committed policy driven through the vector env sees the same observations and
    takes the same actions as through the single env, seed for seed."""
    from pathlib import Path

    from rwd_env.export import load_policy, sb3_action

    pdir = Path(__file__).resolve().parents[1] / "policies" / policy
    model, vn, cfg = load_policy(pdir)
    env_id = "RemoteWireDriveMidair-v0" if cfg.task == "midair" else IDS[0]
    kw = {"gait_modulation": cfg.gait_modulation, "residual_scale": cfg.residual_scale,
          "privileged": cfg.privileged, "history_steps": cfg.history_steps,
          "mirror_half_cycle": cfg.mirror_half_cycle, **RANDOMISED}
    venv = _make_vec(env_id, 2, **kw)
    vobs, _ = venv.reset(seed=40)
    env = gym.make(env_id, **kw)
    obs, _ = env.reset(seed=41)
    for _ in range(60):
        acts = np.stack([sb3_action(model, vn, vobs[i:i + 1])[0] for i in range(2)])
        np.testing.assert_array_equal(vobs[1], obs)
        a = sb3_action(model, vn, obs[None])[0]
        np.testing.assert_array_equal(acts[1], a)
        vobs, *_ = venv.step(acts)
        obs, *_ = env.step(a)
