"""The Gymnasium environments."""

import os
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import rwd_env  # noqa: F401  (registers the envs)
from rwd_env.envs import EnvConfig, RemoteWireDriveEnv, observation_layout
from rwd_env.gait import plan_gait

IDS = ["RemoteWireDrive-v0", "RemoteWireDriveMidair-v0"]


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id):
    """Gymnasium's env checker passes without warnings."""
    env = gym.make(env_id).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id):
    """Stable-Baselines3's env checker passes without warnings."""
    from stable_baselines3.common.env_checker import check_env as sb3_check

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check(gym.make(env_id).unwrapped, warn=True)


def test_make_with_module_prefix_in_fresh_interpreter():
    """gymnasium.make('rwd_env:RemoteWireDrive-v0') works in a new process."""
    import subprocess
    import sys

    code = ("import gymnasium as g; e = g.make('rwd_env:RemoteWireDrive-v0'); "
            "print(e.reset(seed=0)[0].shape)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "(22,)"


def _rollout(env_id, seed, n=60, **kw):
    env = gym.make(env_id, **kw)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(n):
        env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
    d = env.unwrapped.sim.data
    return np.concatenate([d.qpos, d.qvel, d.act, [d.time]])


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_rollouts_identical(env_id):
    """Two rollouts with the same seed (and randomised physics) end in the same state."""
    a = _rollout(env_id, 3, domain_randomization=True)
    b = _rollout(env_id, 3, domain_randomization=True)
    np.testing.assert_array_equal(a, b)


def test_different_seeds_differ_under_randomisation():
    """Randomisation actually changes the episode."""
    a = _rollout(IDS[0], 1, domain_randomization=True)
    b = _rollout(IDS[0], 2, domain_randomization=True)
    assert not np.array_equal(a, b)


@pytest.mark.parametrize("env_id", IDS)
def test_pickle_round_trip(env_id):
    """A pickled env continues exactly like the original."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.full(4, 0.3, np.float32))
    clone = pickle.loads(pickle.dumps(env))
    a = env.step(np.full(4, -0.2, np.float32))[0]
    b = clone.step(np.full(4, -0.2, np.float32))[0]
    np.testing.assert_allclose(a[:12], b[:12], atol=1e-5)  # noisy measurements share rng


@pytest.mark.parametrize("env_id", IDS)
def test_zero_action_reproduces_open_loop(env_id):
    """With a zero residual the drum command is exactly the plan's wire_length_at(t)."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    plan = plan_gait()
    for k in range(1, 120):
        info = env.step(np.zeros(4, np.float32))[4]
        np.testing.assert_array_equal(info["wire_command"], plan.wire_length_at(k * 0.02))
        assert not info["clamped"].any()


@pytest.mark.parametrize("env_id", IDS)
def test_reward_is_sum_of_weighted_terms(env_id):
    """reward == sum of info['reward_<name>'] exactly, and every term is present."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(50):
        _, r, _, _, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        terms = {k: v for k, v in info.items() if k.startswith("reward_")}
        assert set(terms) == {f"reward_{t}" for t in env.terms}
        assert r == sum(terms.values())


def test_observation_matches_exported_layout():
    """Each layout slice holds what it names (checked on noise-free observations)."""
    env = RemoteWireDriveEnv(EnvConfig(privileged=True, obs_noise_drum_pos=0,
                                       obs_noise_drum_vel=0, obs_noise_tension=0))
    env.reset(seed=0)
    for _ in range(20):
        obs = env.step(np.full(4, 0.1, np.float32))[0]
    lay = {p["name"]: slice(p["start"], p["stop"]) for p in env.layout}
    assert env.layout[-1]["stop"] == obs.shape[0] == env.observation_space.shape[0]
    np.testing.assert_allclose(obs[lay["wire_tension"]], env.sim.wire_tension(), rtol=1e-6)
    np.testing.assert_allclose(obs[lay["drum_position"]], env.sim.drum_position(), atol=1e-7)
    np.testing.assert_allclose(obs[lay["previous_action"]], 0.1, rtol=1e-6)
    np.testing.assert_allclose(obs[lay["leg_joint_angles"]], env.sim.leg_angles(), atol=1e-6)
    ph = obs[lay["gait_phase"]]
    assert ph[0] ** 2 + ph[1] ** 2 == pytest.approx(1.0, abs=1e-6)
    assert all(p["deployable"] for p in observation_layout(EnvConfig()))


@pytest.mark.parametrize("bad", [np.zeros(3), np.array([0, 0, np.nan, 0]),
                                 np.array([np.inf, 0, 0, 0])])
def test_malformed_action_raises_and_env_recovers(bad):
    """Wrong shape, NaN or inf raise ValueError; the env still works after reset."""
    env = gym.make(IDS[0]).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(bad)
    env.reset(seed=1)
    obs = env.step(np.zeros(4, np.float32))[0]
    assert np.all(np.isfinite(obs))


@pytest.mark.parametrize("bad", [{"residual_scale": -1.0}, {"task": "swim"},
                                 {"control_dt": 0.0}, {"obs_latency_steps": -1},
                                 {"tension_termination": 1.5},
                                 {"tension_termination": True}])
def test_invalid_config_raises(bad):
    """Bad config values raise ValueError naming the field."""
    with pytest.raises(ValueError, match=next(iter(bad)) if "task" not in bad else "task"):
        EnvConfig(**bad)


def test_unknown_env_keyword_raises():
    """A misspelt option is refused by name."""
    with pytest.raises(ValueError, match="residual_scal"):
        RemoteWireDriveEnv(residual_scal=0.01)


def test_control_dt_must_divide_into_sim_steps():
    """control_dt not a multiple of sim_dt is refused when the env is built."""
    with pytest.raises(ValueError, match="multiple"):
        RemoteWireDriveEnv(control_dt=0.003)


def test_gait_modulation_adds_two_dims_and_scales_clock():
    """With modulation, a[4] = 1 advances the gait clock 1.5x."""
    env = RemoteWireDriveEnv(gait_modulation=True)
    assert env.action_space.shape == (6,)
    env.reset(seed=0)
    info = env.step(np.array([0, 0, 0, 0, 1, 0], np.float32))[4]
    assert info["gait_time"] == pytest.approx(0.03)
    assert info["walking_scale"] == pytest.approx(1.5)


def test_full_residual_is_clamped_and_reported():
    """A +1 action beyond the envelope margin is clamped and flagged."""
    env = RemoteWireDriveEnv(residual_scale=0.05)
    env.reset(seed=0)
    info = env.step(np.ones(4, np.float32))[4]
    assert info["clamped"].any()
    assert np.all(info["wire_command"] <= env.wire_high + 1e-12)


def test_config_round_trips_through_dict():
    """EnvConfig.from_dict(to_dict()) rebuilds the same config."""
    c = EnvConfig(domain_randomization=True, residual_scale=0.004)
    assert EnvConfig.from_dict(c.to_dict()) == c


def test_time_limit_is_truncation_not_termination():
    """The registration's max_episode_steps truncates; terminated stays False for it."""
    env = gym.make(IDS[1], max_episode_steps=5)
    env.reset(seed=0)
    for _ in range(5):
        _, _, term, trunc, _ = env.step(np.zeros(4, np.float32))
    assert trunc and not term


def test_rgb_array_render_returns_frame():
    """rgb_array rendering gives an (H, W, 3) uint8 image (skipped without OpenGL)."""
    env = RemoteWireDriveEnv(render_mode="rgb_array")
    env.reset(seed=0)
    try:
        frame = env.render()
    except Exception as e:  # no EGL/OSMesa on this machine
        pytest.skip(f"no offscreen OpenGL: {e}")
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 0  # not a blank image
    env.close()


def _pull_all_wires(env, steps=50):
    """Step ``env`` with every wire residual at -1 (the shortest wires) until it ends."""
    a = np.zeros(env.action_space.shape, np.float32)
    a[:4] = -1.0
    peak = 0.0
    for _ in range(steps):
        _, r, term, trunc, info = env.step(a)
        peak = max(peak, float(info["wire_tension"].max()))
        if term or trunc:
            break
    return r, term, info, peak


@pytest.mark.parametrize("env_id,fraction", [(IDS[0], 0.6), (IDS[1], 0.2)])
def test_tension_termination_ends_the_episode_above_its_fraction(env_id, fraction):
    """The step where a wire passes tension_termination x 200 N terminates, named
    tension_limit (floor: with the fall penalty); midair legs pull less (0.2: 40 N)."""
    env = gym.make(env_id, tension_termination=fraction)
    env.reset(seed=0)
    r, term, info, peak = _pull_all_wires(env)
    assert term and info["termination"] == "tension_limit"
    assert info["wire_tension"].max() > fraction * 200.0
    if env_id == IDS[0]:
        assert info["reward_fall"] == -50.0  # the default fall weight


def test_without_tension_termination_the_same_pull_runs_on_past_the_limit():
    """The same pull with tension_termination 0 (the default) passes 120 N and runs on."""
    env = gym.make(IDS[0])
    env.reset(seed=0)
    r, term, info, peak = _pull_all_wires(env)
    assert not term and peak > 120.0


def test_unstable_physics_terminates_without_nan_and_reset_recovers():
    """A NaN in the state ends the episode (fall penalty, terms still sum); reset works."""
    env = gym.make(IDS[0]).unwrapped
    env.reset(seed=0)
    env.core.sim.fields["qvel"][0, 0] = np.nan  # the state the next step starts from
    obs, r, term, trunc, info = env.step(np.zeros(4, np.float32))
    assert term and not trunc and "sim_error" in info
    assert np.all(np.isfinite(obs))
    assert r == sum(v for k, v in info.items() if k.startswith("reward_")) == -50.0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(4, np.float32))
    env.reset(seed=0)
    assert np.all(np.isfinite(env.step(np.zeros(4, np.float32))[0]))


@pytest.mark.parametrize("bad", [{"forward": "x"}, {"lateral": float("nan")},
                                 {"drag": float("inf")}, {"fall": True}])
def test_reward_weight_must_be_a_finite_number(bad):
    """A reward weight that is not a finite number is refused at construction, by name."""
    name = next(iter(bad))
    with pytest.raises(ValueError, match=f"reward weight {name}"):
        gym.make(IDS[0], rewards=bad)


def test_human_render_opens_the_viewer_under_a_virtual_display(tmp_path):
    """render_mode='human' runs the MuJoCo viewer (under Xvfb here) and closes cleanly."""
    import shutil
    import subprocess
    import sys
    import time

    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb is not installed (.ci/run installs it)")
    display = f":{90 + os.getpid() % 100}"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1920x1080x24"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.5)
        code = ("import numpy as np, gymnasium as gym, rwd_env\n"
                "e = gym.make('RemoteWireDrive-v0', render_mode='human'); e.reset(seed=0)\n"
                "for _ in range(10): e.step(np.zeros(4, np.float32))\n"
                "v = e.unwrapped._viewer\n"
                "print(v is not None and v.is_running()); e.close()\n")
        env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}  # egl here
        env.update(DISPLAY=display, MUJOCO_GL="glfw")
        r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, timeout=120, cwd=tmp_path)
    finally:
        xvfb.terminate()
        xvfb.wait()
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "True"


def test_offscreen_floor_has_no_shadow_speckles():
    """The floor between horizon and robot carries no near-black shadow-acne specks (with
    the default shadow clip 0.4 % of that band was black dots)."""
    env = gym.make(IDS[0], render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(100):
        env.step(np.zeros(4, np.float32))
    frame = env.render().astype(float)
    env.close()
    band = frame[45:75].mean(axis=2)  # rows of floor above the robot in the tracking view
    assert (band < 60).mean() < 1e-3


def test_observation_shows_the_action_just_taken():
    """previous_action in the observation after a step is that step's (clipped) action."""
    env = gym.make(IDS[0]).unwrapped
    env.reset(seed=0)
    lay = {p["name"]: p for p in env.layout}["previous_action"]
    for a in (np.full(4, 0.3), np.array([1.5, -0.2, 0.0, 0.7])):
        obs = env.step(a.astype(np.float32))[0]
        np.testing.assert_allclose(obs[lay["start"]:lay["stop"]], np.clip(a, -1, 1), rtol=1e-6)


def test_memory_holds_the_past_measurements_and_actions():
    """After measurement j the memory holds measurements j-3..j-1 (the first one repeated
    right after reset) and the actions before the previous one, j-4..j-2 (zeros before
    the first), oldest first, exactly."""
    from rwd_env.envs import ObservationBuilder

    b = ObservationBuilder(EnvConfig(history_steps=3), 1, period=4.0)
    sl = {p["name"]: slice(p["start"], p["stop"]) for p in b.layout}
    row = np.zeros(1, dtype=np.int64)
    b.reset(row)
    motors = [np.full(12, 0.01 * (k + 1)) for k in range(7)]
    actions = [np.full(4, 0.1 * (k + 1)) for k in range(7)]
    for j in range(7):
        obs, bad = b.observe(row, motors[j][None], np.array([0.02 * j]), np.zeros((1, 4)))
        assert not bad[0]
        want_m = np.concatenate([motors[max(i, 0)] for i in (j - 3, j - 2, j - 1)])
        want_a = np.concatenate([actions[i] if i >= 0 else np.zeros(4)
                                 for i in (j - 4, j - 3, j - 2)])
        np.testing.assert_array_equal(obs[0, sl["motor_history"]], want_m.astype(np.float32))
        np.testing.assert_array_equal(obs[0, sl["action_history"]], want_a.astype(np.float32))
        np.testing.assert_array_equal(obs[0, sl["previous_action"]],
                                      (actions[j - 1] if j else np.zeros(4)).astype(np.float32))
        b.act(row, actions[j][None])


def test_privileged_slice_carries_the_start_heading_frame():
    """The critic's slice holds the lateral offset and heading error the rewards penalise,
    equal to the info's lateral and to the yaw term's argument."""
    env = gym.make(IDS[0], privileged=True, domain_randomization=True).unwrapped
    obs, _ = env.reset(seed=4)
    lay = {p["name"]: p for p in env.layout}["start_frame"]
    assert not lay["deployable"]
    np.testing.assert_array_equal(obs[lay["start"]:lay["stop"]], 0.0)  # at the start
    rng = np.random.default_rng(0)
    for _ in range(100):
        obs, _, _, _, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
    lateral, heading_error = obs[lay["start"]:lay["stop"]]
    assert abs(info["lateral"]) > 1e-4 and lateral == pytest.approx(info["lateral"], rel=1e-6)
    assert abs(heading_error) == pytest.approx(-info["reward_yaw"] / env.config.rewards.yaw,
                                               rel=1e-6)


def test_privileged_slice_carries_the_randomised_physics():
    """With privileged=True the critic's slice holds the episode's physics over nominal."""
    env = gym.make(IDS[0], privileged=True, domain_randomization=True).unwrapped
    obs, _ = env.reset(seed=3)
    lay = {p["name"]: p for p in env.layout}["physics_params"]
    assert not lay["deployable"]
    got = obs[lay["start"]:lay["stop"]]
    assert got[0] == pytest.approx(env.params.wire_stiffness / 2.0e4, rel=1e-6)
    np.testing.assert_allclose(got[-8:], np.array(env.params.tying_error) / 0.08, rtol=1e-5)


def test_mirror_observation_is_an_involution_that_moves_half_a_period():
    """Mirroring twice is the identity, exactly; the mirrored gait phase and open-loop
    target at gait time t are those at t + T/2 (the gait's own left/right symmetry)."""
    from rwd_env.envs import ObservationBuilder, mirror_observation
    from rwd_env.gait import open_loop_command

    cfg = EnvConfig(gait_modulation=True, history_steps=3)
    for c in (cfg, EnvConfig(gait_modulation=True, history_steps=3, robot_features=True)):
        lay = observation_layout(c)
        x = np.random.default_rng(0).normal(size=(7, lay[-1]["stop"]))
        np.testing.assert_array_equal(mirror_observation(lay, mirror_observation(lay, x)), x)
    lay = observation_layout(cfg)
    plan = plan_gait()
    rng = np.random.default_rng(1)
    row = np.zeros(1, dtype=np.int64)
    for t in rng.uniform(0, plan.period, 5):
        def obs_at(tau):
            b = ObservationBuilder(cfg, 1, plan.period)  # unmirrored: no mirror_half_cycle
            b.reset(row)
            return b.observe(row, np.zeros((1, 12)), np.array([tau]),
                             open_loop_command(plan, tau, 0.0)[None])[0][0]
        np.testing.assert_allclose(mirror_observation(lay, obs_at(t)),
                                   obs_at(t + plan.period / 2), atol=1e-7)


def test_mirror_action_swaps_sides_and_negates_the_turn():
    from rwd_env.envs import mirror_action

    np.testing.assert_array_equal(mirror_action(np.array([1., 2, 3, 4, 5, 6])),
                                  [3., 4, 1, 2, 5, -6])
    np.testing.assert_array_equal(mirror_action(np.array([1., 2, 3, 4])), [3., 4, 1, 2])


def test_mirrored_env_with_zero_action_is_the_open_loop_exactly():
    """The mirror of a zero action is zero: the same walk, bit for bit."""
    a = gym.make(IDS[0], mirror_half_cycle=True, domain_randomization=True).unwrapped
    b = gym.make(IDS[0], domain_randomization=True).unwrapped
    a.reset(seed=5)
    b.reset(seed=5)
    for _ in range(150):
        ia = a.step(np.zeros(4, np.float32))[4]
        ib = b.step(np.zeros(4, np.float32))[4]
    assert ia["x_position"] == ib["x_position"] and ia["lateral"] == ib["lateral"]
    np.testing.assert_array_equal(ia["wire_tension"], ib["wire_tension"])


def test_mirrored_env_sees_only_the_first_half_cycle_and_acts_mirrored():
    """With mirror_half_cycle the observed phase stays in [0, pi] (sin >= 0) and the
    previous action is shown mirrored in the second half; an action on left_1 there moves
    right_1."""
    env = gym.make(IDS[0], mirror_half_cycle=True).unwrapped
    obs, _ = env.reset(seed=0)
    lay = {p["name"]: p for p in env.layout}
    s_phase = lay["gait_phase"]["start"] + 1
    s_prev = lay["previous_action"]["start"]
    half = env.core.plan.period / 2
    a = np.array([0.5, 0.0, 0.0, 0.0], np.float32)
    for _ in range(300):
        tau = env.core.tau[0]
        obs, *_, info = env.step(a)
        assert obs[s_phase] >= -1e-6
        res = (info["wire_command"] - info["open_loop_command"]) / env.config.residual_scale
        want = 2 if tau % (2 * half) >= half else 0  # the half the action's obs was in
        assert res[want] == pytest.approx(0.5, abs=1e-9) and np.sum(np.abs(res)) == \
            pytest.approx(0.5, abs=1e-9)
        mirrored_now = env.core.tau[0] % (2 * half) >= half
        # the observation shows the physical previous action, mirrored when it is
        shown = obs[s_prev:s_prev + 4]
        physical = np.zeros(4)
        physical[want] = 0.5
        expect = physical[[2, 3, 0, 1]] if mirrored_now else physical
        np.testing.assert_allclose(shown, expect, atol=1e-7)


def test_mirror_leaves_the_privileged_slice_physical():
    """The critic's slice is not mirrored: its lateral offset is the info's in both
    halves of the cycle, while the deployable part is mirrored in the second."""
    env = gym.make(IDS[0], mirror_half_cycle=True, privileged=True).unwrapped
    ref = gym.make(IDS[0], privileged=True).unwrapped
    env.reset(seed=2)
    ref.reset(seed=2)
    lay = {p["name"]: p for p in env.layout}
    lat = lay["start_frame"]["start"]
    ten = slice(lay["wire_tension"]["start"], lay["wire_tension"]["stop"])
    half = env.core.plan.period / 2
    for _ in range(200):
        obs, *_, info = env.step(np.zeros(4, np.float32))
        o_ref = ref.step(np.zeros(4, np.float32))[0]
        assert obs[lat] == pytest.approx(info["lateral"], rel=1e-6, abs=1e-9)
        dep = lay["torso_height"]["start"]
        np.testing.assert_array_equal(obs[dep:], o_ref[dep:])
        if env.core.tau[0] % (2 * half) >= half:
            np.testing.assert_array_equal(obs[ten], o_ref[ten][[2, 3, 0, 1]])
        else:
            np.testing.assert_array_equal(obs[ten], o_ref[ten])


def test_tether_slack_is_the_chain_length_minus_the_span():
    """info['tether_slack'] (floor): the chain's length from joint 1 to the torso frame
    (7 links: 6 x 174 mm + the torso's 334 mm offset) minus the distance between them;
    0.462 m in the default layout's home pose (s_curve_wide; 0.389 m in s_curve)."""
    import mujoco

    env = gym.make(IDS[0]).unwrapped
    _, info = env.reset(seed=0)
    assert env.sim.batch.tether_length == pytest.approx(6 * 0.174 + 0.334, abs=1e-9)
    d = env.data
    first = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, "rwd_link_1")
    span = np.linalg.norm(d.xpos[env.sim.torso_id] - d.xpos[first])
    assert info["tether_slack"] == pytest.approx(env.sim.batch.tether_length - span, abs=1e-9)
    assert info["tether_slack"] == pytest.approx(0.462, abs=1e-3)
    s_curve = gym.make(IDS[0], tether_layout="s_curve").unwrapped
    assert s_curve.reset(seed=0)[1]["tether_slack"] == pytest.approx(0.389, abs=1e-3)
    assert "tether_slack" not in gym.make(IDS[1]).unwrapped.reset(seed=0)[1]


def test_every_config_field_is_the_policys_or_the_evaluations():
    """Each EnvConfig field is either brought by a policy (POLICY_KEYS: what it sees, how
    it acts) or set by the evaluation (EVALUATION_KEYS), never both, never neither."""
    from dataclasses import fields

    from rwd_env.envs.config import EVALUATION_KEYS, POLICY_KEYS

    names = [f.name for f in fields(EnvConfig)]
    assert sorted(POLICY_KEYS + EVALUATION_KEYS) == sorted(names)


def test_mirror_swaps_the_believed_robot_s_left_and_right_tying_errors():
    """robot_params mirrored: the drive values stay, the left legs' four tying errors and
    the right legs' four change places (names.LEG_JOINTS order), exactly."""
    from rwd_env.envs import mirror_observation

    lay = observation_layout(EnvConfig(robot_features=True))
    p = {q["name"]: q for q in lay}["robot_params"]
    x = np.zeros(lay[-1]["stop"])
    x[p["start"]:p["stop"]] = np.arange(11.0)
    m = mirror_observation(lay, x)[p["start"]:p["stop"]]
    np.testing.assert_array_equal(m, [0, 1, 2, 7, 8, 9, 10, 3, 4, 5, 6])


# ---- commands (issue 28) ---------------------------------------------------------------
def test_commands_add_a_deployable_command_piece_the_observation_shows():
    """commands=True appends the deployable 2-entry piece "command" holding the robot's
    command (forward m/s, yaw rate rad/s), the one info["command"] reports."""
    from rwd_env.envs import observation_layout

    env = gym.make(IDS[0], commands=True).unwrapped
    piece = {p["name"]: p for p in observation_layout(env.config)}["command"]
    assert piece["deployable"] and piece["stop"] - piece["start"] == 2
    obs, info = env.reset(seed=5)
    np.testing.assert_allclose(obs[piece["start"]:piece["stop"]], info["command"], atol=1e-7)


def test_drawn_commands_lie_in_their_ranges_and_change_on_the_period():
    """Drawn commands have forward in [0, max] and |yaw rate| <= max; the command changes
    only on steps that are multiples of command_period / control_dt."""
    env = gym.make(IDS[0], commands=True, command_period=0.2,
                   command_zero_probability=0.0).unwrapped
    env.reset(seed=1)
    c = env.config
    seen, prev = [], env.core.command[0].copy()
    for t in range(1, 41):
        env.step(np.zeros(4, np.float32))
        now = env.core.command[0].copy()
        if not np.array_equal(now, prev):
            seen.append(t)
        assert 0 <= now[0] <= c.command_forward_max
        assert abs(now[1]) <= c.command_yaw_rate_max
        prev = now
    assert seen == [10, 20, 30, 40]


def test_turn_commands_are_turns_on_the_spot_of_at_least_half_the_yaw_range():
    """With command_turn_probability 1 every draw is forward 0 and a yaw rate of 0.5-1 x
    its range, both ways among the draws."""
    env = gym.make(IDS[0], commands=True, command_period=0.1, command_zero_probability=0.0,
                   command_turn_probability=1.0).unwrapped
    env.reset(seed=3)
    ymax, drawn = env.config.command_yaw_rate_max, []
    for _ in range(60):
        env.step(np.zeros(4, np.float32))
        drawn.append(env.core.command[0].copy())
    drawn = np.array(drawn)
    assert np.all(drawn[:, 0] == 0.0)
    assert np.all((np.abs(drawn[:, 1]) >= 0.5 * ymax) & (np.abs(drawn[:, 1]) <= ymax))
    assert drawn[:, 1].min() < 0 < drawn[:, 1].max()


def test_turn_probability_without_room_beside_the_zero_draw_is_refused():
    with pytest.raises(ValueError, match=r"command_turn_probability must be in \[0, 1 - "
                                         r"command_zero_probability = 0.2\], got 0.5"):
        EnvConfig(commands=True, command_zero_probability=0.8, command_turn_probability=0.5)


def test_a_set_command_holds_and_out_of_range_is_refused():
    """set_command fixes a robot's command over resamplings; one outside the ranges is a
    ValueError naming them; an env without commands refuses any."""
    env = gym.make(IDS[0], commands=True, command_period=0.1).unwrapped
    env.reset(seed=0)
    env.core.set_command([0], np.array([[0.01, -0.02]]))
    for _ in range(12):
        *_, info = env.step(np.zeros(4, np.float32))
    np.testing.assert_array_equal(info["command"], [0.01, -0.02])
    with pytest.raises(ValueError, match="forward in"):
        env.core.set_command([0], np.array([[0.5, 0.0]]))
    plain = gym.make(IDS[0]).unwrapped
    plain.reset(seed=0)
    with pytest.raises(ValueError, match="commands=True"):
        plain.core.set_command([0], np.array([[0.01, 0.0]]))


def test_tracking_terms_pay_for_the_walk_that_the_command_asks():
    """After a gait period, the open loop commanded its own speed earns more track_forward
    than commanded 4 cm/s, and commanded no turn more track_yaw than the 0.05 rad/s it
    does not turn (its own yaw rate over a period wanders by about 0.03 rad/s: measured)."""
    def mean_terms(cmd):
        env = gym.make(IDS[0], commands=True,
                       rewards={"track_forward": 1.0, "track_yaw": 1.0}).unwrapped
        env.reset(seed=0)
        env.core.set_command([0], np.array([cmd]))
        f, y = [], []
        for t in range(900):
            *_, info = env.step(np.zeros(4, np.float32))
            if t >= 225:
                f.append(info["reward_track_forward"])
                y.append(info["reward_track_yaw"])
        return np.mean(f), np.mean(y)

    own, fast, turning = mean_terms([0.0086, 0.0]), mean_terms([0.04, 0.0]), \
        mean_terms([0.0086, 0.05])
    assert own[0] > 0.5 > fast[0]
    assert own[1] > turning[1] + 0.2


def test_sideways_velocity_is_the_walk_across_the_mean_heading():
    """sideways_velocity: 4.4 cm to the left of a robot facing +x over 4.4 s is +1 cm/s; the
    walk along +x by a robot facing +y is -1 cm/s (to its right); a turn from -0.1 to
    +0.1 rad measures across their mean, 0 rad."""
    from rwd_env.envs.core import sideways_velocity

    assert sideways_velocity(np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.044, 0.0]),
                             4.4) == 0.044 / 4.4
    np.testing.assert_allclose(sideways_velocity(np.array([0.0, 0.0, np.pi / 2]),
                                                 np.array([0.044, 0.0, np.pi / 2]), 4.4),
                               -0.01, atol=1e-15)
    assert sideways_velocity(np.array([0.0, 0.0, -0.1]), np.array([0.0, 0.044, 0.1]),
                             4.4) == 0.044 / 4.4


def test_crab_term_is_minus_the_sideways_speed_over_the_last_gait_period():
    """crab is -|sideways_velocity| between the torso's pose one gait period ago and now
    (from the info's path, the yaw unwrapped), once the walk is a period long; the open loop
    walks sideways of where it faces, so the term is below 0 there."""
    from rwd_env.envs.core import sideways_velocity

    env = gym.make(IDS[0], commands=True, rewards={"crab": 1.0}).unwrapped
    env.reset(seed=0)
    env.core.set_command([0], np.array([[0.0086, 0.0]]))
    period = env.core._track_len
    path, crab = [], []
    for _ in range(period + 40):
        *_, info = env.step(np.zeros(4, np.float32))
        path.append([info["x_position"], info["y_position"], info["yaw"]])
        crab.append(info["reward_crab"])
    p = np.array(path)
    p[:, 2] = np.unwrap(p[:, 2])
    want = -np.abs(sideways_velocity(p[:-period], p[period:], period * env.core.config.control_dt))
    np.testing.assert_allclose(np.array(crab)[period:], want, rtol=1e-6, atol=1e-9)
    assert np.all(want < 0)


def test_command_forward_measures_the_low_passed_speed_against_the_command():
    """command_forward is -|v - c| of the low-passed speed: the open loop (about 0.86 cm/s)
    commanded its own speed is about 1.2 cm/s off it on average after the filter settles
    (the trot's sway at the gait period passes a 1 s filter: measured), commanded 4 cm/s
    about 3 cm/s off it."""
    def mean_term(cmd):
        env = gym.make(IDS[0], commands=True, rewards={"command_forward": 1.0}).unwrapped
        env.reset(seed=0)
        env.core.set_command([0], np.array([[cmd, 0.0]]))
        r = [env.step(np.zeros(4, np.float32))[-1]["reward_command_forward"]
             for _ in range(440)]
        return float(np.mean(r[100:]))

    own, fast = mean_term(0.0086), mean_term(0.04)
    assert -0.016 < own < -0.008
    assert fast < own - 0.015


def _command_terms(cmd, steps=300):
    env = gym.make(IDS[0], commands=True,
                   rewards={"command_forward": 1.0, "command_speed": 1.0,
                            "command_overshoot": 1.0}).unwrapped
    env.reset(seed=0)
    env.core.set_command([0], np.array([[cmd, 0.0]]))
    out = {"command_forward": [], "command_speed": [], "command_overshoot": []}
    for _ in range(steps):
        *_, info = env.step(np.zeros(4, np.float32))
        for k in out:
            out[k].append(info[f"reward_{k}"])
    return {k: np.array(v) for k, v in out.items()}


def test_command_speed_is_the_step_speed_capped_at_the_command():
    """command_speed never pays more than the commanded speed; commanded 4 cm/s, the
    open loop (about 0.86 cm/s) is below the cap and paid about its own mean speed."""
    low, high = _command_terms(0.005), _command_terms(0.04)
    assert low["command_speed"].max() <= 0.005 and high["command_speed"].max() <= 0.04
    assert high["command_speed"].max() > 0.005  # the sway's fast steps, uncapped
    assert 0.003 < high["command_speed"][100:].mean() < 0.012


def test_command_overshoot_is_the_low_passed_speed_past_the_command():
    """Commanded 0: the overshoot is -v_lp where the low-passed speed is forward (there
    exactly command_forward's -|v_lp - 0|) and 0 where it is not; commanded 4 cm/s the
    open loop never overshoots."""
    t = _command_terms(0.0)
    o, f = t["command_overshoot"], t["command_forward"]
    assert np.all(o <= 0) and np.any(o < 0)
    assert np.array_equal(o[o < 0], f[o < 0])
    assert np.all(_command_terms(0.04)["command_overshoot"] == 0.0)


def _term_walk(term, commands):
    """The open loop walked to ``commands`` (one (forward, yaw rate) per step, set before
    it) with the reward ``term`` weighed 1; per step the term, the torso's (x, y) before
    and after it, and its yaw before."""
    env = gym.make(IDS[0], commands=True, rewards={term: 1.0}).unwrapped
    env.reset(seed=0)
    values, before, after, yaw = [], [], [], []
    for cmd in commands:
        env.core.set_command([0], np.array([cmd]))
        before.append(env.core.sim.torso_pos()[0, :2].copy())
        yaw.append(env.core.sim.torso_rpy()[0, 2])
        *_, info = env.step(np.zeros(4, np.float32))
        values.append(info[f"reward_{term}"])
        after.append(np.array([info["x_position"], info["y_position"]]))
    return np.array(values), np.array(before), np.array(after), np.array(yaw)


def test_command_hold_is_the_distance_from_where_the_zero_command_began():
    """Walking (a nonzero command) command_hold is 0; from the first zero-command step on
    it is -(m) the torso's distance from where that step found it, exactly."""
    held, before, after, _ = _term_walk("command_hold",
                                        [[0.02, 0.0]] * 50 + [[0.0, 0.0]] * 100)
    assert np.all(held[:50] == 0.0)
    expected = -np.hypot(*(after[50:] - before[50]).T)
    np.testing.assert_allclose(held[50:], expected, rtol=0, atol=1e-12)
    assert held[50:].min() < -0.005  # the open loop walks on: it moves off the anchor


def test_command_hold_starts_a_new_anchor_at_each_new_stop():
    """A nonzero command between two stops: the second stop is measured from where it
    began, not from the first stop's anchor."""
    held, before, after, _ = _term_walk("command_hold", [[0.0, 0.0]] * 30
                                        + [[0.03, 0.0]] * 60 + [[0.0, 0.0]] * 30)
    assert np.all(held[30:90] == 0.0)
    np.testing.assert_allclose(held[90:], -np.hypot(*(after[90:] - before[90]).T),
                               rtol=0, atol=1e-12)


def test_command_position_is_the_distance_from_a_walker_at_the_command():
    """Commanded 2 cm/s and no turn, command_position is -(m) the torso's distance from a
    point that starts where the command found the torso and runs on at 2 cm/s along the
    heading it faced then, exactly."""
    term, before, after, yaw = _term_walk("command_position", [[0.02, 0.0]] * 200)
    dt = EnvConfig().control_dt
    run = 0.02 * dt * np.arange(1, 201)
    ref = before[0] + run[:, None] * np.array([np.cos(yaw[0]), np.sin(yaw[0])])
    np.testing.assert_allclose(term, -np.hypot(*(after - ref).T), rtol=0, atol=1e-12)


def test_command_position_starts_again_with_each_new_command():
    """A second command is measured from where the torso was when it began, and at a
    zero command the term is command_hold's distance from there."""
    term, before, after, _ = _term_walk("command_position",
                                        [[0.03, 0.0]] * 60 + [[0.0, 0.0]] * 40)
    np.testing.assert_allclose(term[60:], -np.hypot(*(after[60:] - before[60]).T),
                               rtol=0, atol=1e-12)


def test_command_position_falls_behind_a_robot_that_walks_slower_than_asked():
    """The open loop walks about 0.9 cm/s: asked for 4 cm/s for 8 s (32 cm) it ends more
    than 15 cm behind the reference, which the speed terms only stop paying for."""
    fast, *_ = _term_walk("command_position", [[0.04, 0.0]] * 400)
    assert fast[-1] < -0.15


def test_command_heading_measures_the_turn_the_yaw_rate_asks_from_its_start():
    """command_heading is -|heading - reference|, the reference turned at the commanded
    yaw rate: the open loop, which holds its heading, is about 0 off it commanded no turn,
    and about the commanded 0.05 rad/s x 8.8 s = 0.44 rad off it commanded to turn."""
    def last_term(yaw_rate):
        env = gym.make(IDS[0], commands=True, rewards={"command_heading": 1.0}).unwrapped
        env.reset(seed=0)
        env.core.set_command([0], np.array([[0.0086, yaw_rate]]))
        for _ in range(440):
            *_, info = env.step(np.zeros(4, np.float32))
        return info["reward_command_heading"]

    straight, turning = last_term(0.0), last_term(0.05)
    assert straight > -0.1
    assert abs(turning + 0.44) < 0.1


def test_drawn_forward_commands_stay_in_the_curriculums_narrower_range():
    env = gym.make(IDS[0], commands=True, command_forward_min=0.03,
                   command_zero_probability=0.0).unwrapped
    drawn = []
    for seed in range(12):
        env.reset(seed=seed)
        drawn.append(env.core.command[0, 0])
    assert min(drawn) >= 0.03 and max(drawn) <= 0.04


@pytest.mark.parametrize("bad", [-0.01, 0.05, True])
def test_a_forward_command_floor_outside_the_range_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="command_forward_min"):
        EnvConfig(commands=True, command_forward_min=bad)


def test_commands_are_a_floor_option():
    """commands on the midair task is a ValueError naming the task."""
    with pytest.raises(ValueError, match="floor option"):
        EnvConfig(task="midair", commands=True)


def test_without_commands_the_walk_is_unchanged_by_the_tracking_terms():
    """The tracking terms weigh 0 by default: a floor walk's rewards equal the sum of the
    other terms, and the command piece is absent."""
    env = gym.make(IDS[0])
    env.reset(seed=2)
    for _ in range(5):
        obs, r, *_, info = env.step(np.zeros(4, np.float32))
    assert info["reward_track_forward"] == 0.0 and info["reward_track_yaw"] == 0.0
    assert info["reward_command_forward"] == 0.0 and info["reward_command_heading"] == 0.0
    assert info["reward_command_speed"] == 0.0 and info["reward_command_overshoot"] == 0.0
    assert info["reward_command_hold"] == 0.0 and info["reward_command_position"] == 0.0
    assert "command" not in info


def _goal_env(n=3, **kw):
    """A vector floor env whose episodes all walk to goals (command_goal_probability 1)."""
    return gym.make_vec(IDS[0], num_envs=n, vectorization_mode="vector_entry_point",
                        domain_randomization=True, commands=True, gait_modulation=True,
                        command_goal_probability=1.0, **kw)


def _poses(core):
    return np.concatenate([core.sim.torso_pos()[:, :2], core.sim.torso_rpy()[:, 2:3]], axis=1)


def test_goal_episodes_draw_goals_where_the_goal_walk_draws_them():
    """Each goal lies GOAL_NEAR-GOAL_FAR of the room ahead of the robot's start and within
    GOAL_LATERAL of its start line, and the heading to arrive with is the bearing from the
    start; info names the distance to it."""
    from rwd_env.operator import GOAL_FAR, GOAL_LATERAL, GOAL_NEAR, goal_room

    venv = _goal_env(4)
    _, info = venv.reset(seed=7)
    core, room = venv.core, goal_room()
    h = core.heading
    d = core._goal - core.start_pos[:, :2]
    ahead = d[:, 0] * np.cos(h) + d[:, 1] * np.sin(h)
    side = -d[:, 0] * np.sin(h) + d[:, 1] * np.cos(h)
    assert np.all((GOAL_NEAR * room <= ahead) & (ahead <= GOAL_FAR * room))
    assert np.all(np.abs(side) <= GOAL_LATERAL)
    np.testing.assert_allclose(core._goal_heading, h + np.arctan2(side, ahead), atol=1e-12)
    np.testing.assert_allclose(info["goal_distance"], np.hypot(*d.T), atol=1e-12)


def test_goal_episodes_command_the_operators_law_on_the_true_pose_each_step():
    """After the reset and after every step the command (and the observation's command
    piece) is exactly goal_commands of the pose then: what a GoalOperator with its
    defaults would send."""
    from rwd_env.experiments.goal_walk import command_slot
    from rwd_env.operator import GoalOperator

    venv = _goal_env(3)
    obs, _ = venv.reset(seed=1)
    core, c = venv.core, venv.core.config
    slot = command_slot(c)
    for _ in range(30):
        want = np.concatenate([
            GoalOperator(tuple(core._goal[i]), c.command_forward_max, c.command_yaw_rate_max,
                         heading=float(core._goal_heading[i])).command(_poses(core)[i])
            for i in range(3)])
        assert np.array_equal(core.command, want)
        np.testing.assert_array_equal(obs[:, slot], want.astype(np.float32))
        obs, *_ = venv.step(np.zeros((3, 6), np.float32))


def test_goal_episodes_under_the_tracker_command_on_its_late_reports_only():
    """command_goal_tracker: the command is zero until the first report arrives (0.1 s, 5
    steps), then changes only when one arrives (every 5 steps) and is goal_commands of the
    pose 5 steps before (exactly, with the tracker's noise set to zero), held between."""
    from rwd_env.operator import goal_commands, wrap

    venv = _goal_env(3, command_goal_tracker=True)
    venv.reset(seed=2)
    core, c = venv.core, venv.core.config
    assert (core._tracker_every, core._tracker_lag) == (5, 5)
    core._tracker_noise = np.zeros(3)
    poses = [_poses(core)]
    assert not core.command.any()
    for step in range(1, 21):
        before = core.command.copy()
        venv.step(np.zeros((3, 6), np.float32))
        poses.append(_poses(core))
        if step < 5:
            assert not core.command.any()
        elif step % 5 == 0:  # the report's yaw wrapped, as a tracker reports it
            seen = poses[step - 5].copy()
            seen[:, 2] = wrap(seen[:, 2])
            want = goal_commands(core._goal, seen, c.command_forward_max,
                                 c.command_yaw_rate_max, core._goal_heading)
            assert np.array_equal(core.command, want)
        else:
            assert np.array_equal(core.command, before)


def test_goal_episodes_under_the_tracker_see_its_noise():
    """With the tracker's noise (5 mm, 0.02 rad) the first report's command differs from
    the noiseless one for the same poses, and two resets of the same seed draw the same
    noise."""
    from rwd_env.operator import goal_commands

    runs = []
    for _ in range(2):
        venv = _goal_env(2, command_goal_tracker=True)
        venv.reset(seed=5)
        core, c = venv.core, venv.core.config
        start = _poses(core)
        for _ in range(5):
            venv.step(np.zeros((2, 6), np.float32))
        runs.append(core.command.copy())
    clean = goal_commands(core._goal, start, c.command_forward_max, c.command_yaw_rate_max,
                          core._goal_heading)
    assert np.array_equal(runs[0], runs[1])
    assert not np.array_equal(runs[0], clean)


def test_goal_ramp_steers_goal_episodes_with_the_ramped_stop():
    """command_goal_ramp: after the reset and after every step the command is exactly
    goal_commands of the pose then with ramp_to_stop, what GoalOperator(ramp_to_stop=True)
    sends; robots whose goal is moved to just outside the stop radius (2.5 cm ahead) are
    sent a sixth of the default law's forward speed there."""
    from rwd_env.operator import GoalOperator

    venv = _goal_env(2, command_goal_ramp=True)
    venv.reset(seed=1)
    core, c = venv.core, venv.core.config
    for _ in range(10):
        want = np.concatenate([
            GoalOperator(tuple(core._goal[i]), c.command_forward_max, c.command_yaw_rate_max,
                         heading=float(core._goal_heading[i]), ramp_to_stop=True)
            .command(_poses(core)[i]) for i in range(2)])
        assert np.array_equal(core.command, want)
        venv.step(np.zeros((2, 6), np.float32))
    p = _poses(core)
    core._goal[:] = p[:, :2] + 0.025 * np.stack([np.cos(p[:, 2]), np.sin(p[:, 2])], axis=1)
    core._goal_heading[:] = p[:, 2]
    core._steer_to_goals(np.arange(2), None)
    ramped = core.command[:, 0].copy()
    plain = GoalOperator(tuple(core._goal[0]), c.command_forward_max, c.command_yaw_rate_max,
                         heading=float(p[0, 2])).command(p[0])[0, 0]
    np.testing.assert_allclose(ramped, c.command_forward_max * (0.025 - 0.02) / 0.03,
                               rtol=1e-9)
    np.testing.assert_allclose(plain, c.command_forward_max * 0.5, rtol=1e-9)


def test_goal_lateral_widens_the_side_of_the_goal_draws():
    """command_goal_lateral 0.15 m: over 16 robots' goals, every one within 0.15 m of the
    start line and some beyond the default GOAL_LATERAL (0.05 m, None's), the arrival
    heading still the bearing from the start; a value outside [0, 0.2] m or a bool is
    refused by name."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.operator import GOAL_LATERAL

    venv = _goal_env(16, command_goal_lateral=0.15)
    venv.reset(seed=7)
    core, h = venv.core, venv.core.heading
    d = core._goal - core.start_pos[:, :2]
    ahead = d[:, 0] * np.cos(h) + d[:, 1] * np.sin(h)
    side = -d[:, 0] * np.sin(h) + d[:, 1] * np.cos(h)
    assert np.all(np.abs(side) <= 0.15) and np.any(np.abs(side) > GOAL_LATERAL)
    assert EnvConfig().command_goal_lateral is None
    np.testing.assert_allclose(core._goal_heading, h + np.arctan2(side, ahead), atol=1e-12)
    for bad in (-0.01, 0.3, True, float("nan")):
        with pytest.raises(ValueError, match="command_goal_lateral must be None or a number"):
            EnvConfig(commands=True, command_goal_probability=0.5, command_goal_lateral=bad)


def test_goal_ramp_needs_goal_episodes_and_a_bool():
    from rwd_env.envs.config import EnvConfig

    with pytest.raises(ValueError, match="command_goal_ramp needs goal episodes"):
        EnvConfig(commands=True, command_goal_ramp=True)
    with pytest.raises(ValueError, match="command_goal_ramp must be True or False"):
        EnvConfig(commands=True, command_goal_probability=0.5, command_goal_ramp=1)


def test_goal_terms_pay_the_approach_and_the_steps_within_3_cm():
    """goal_progress is the distance to the goal before the step minus after, over
    control_dt (exactly, from the info's distances); goal_inside is 1 on a step ending
    within 3 cm. A goal moved onto the robot is inside and approached by its distance."""
    venv = _goal_env(2, rewards={"goal_progress": 1.0, "goal_inside": 1.0})
    _, info = venv.reset(seed=4)
    dt = venv.core.config.control_dt
    before = info["goal_distance"]
    for _ in range(20):
        *_, info = venv.step(np.zeros((2, 6), np.float32))
        after = info["goal_distance"]
        np.testing.assert_array_equal(info["reward_goal_progress"], (before - after) / dt)
        np.testing.assert_array_equal(info["reward_goal_inside"], (after <= 0.03) * 1.0)
        before = after
    venv.core._goal[0] = venv.core.sim.torso_pos()[0, :2]  # the goal under robot 0
    *_, info = venv.step(np.zeros((2, 6), np.float32))
    assert info["reward_goal_inside"][0] == 1.0 and info["goal_distance"][0] < 0.03


def test_goal_heading_pays_the_kernel_of_the_arrival_heading_only_within_3_cm():
    """goal_heading is exp(-(e / GOAL_HEADING_SIGMA)^2) of the torso's yaw against the
    episode's arrival heading on a step ending within 3 cm of the goal, and 0 outside:
    with the goal moved onto robot 0 and its arrival heading set 0.1 rad off its yaw, the
    term is exp(-0.25) there (to rounding of the yaw's wrap); robot 1, far off, earns 0."""
    from rwd_env.envs.config import GOAL_HEADING_SIGMA
    from rwd_env.operator import wrap

    venv = _goal_env(2, rewards={"goal_heading": 1.0})
    venv.reset(seed=4)
    for _ in range(5):
        *_, info = venv.step(np.zeros((2, 6), np.float32))
        far = info["goal_distance"] > 0.03
        assert np.all(info["reward_goal_heading"][far] == 0.0)
    core = venv.core
    core._goal[0] = core.sim.torso_pos()[0, :2]
    core._goal_heading[0] = core.sim.torso_rpy()[0, 2] + 0.1
    *_, info = venv.step(np.zeros((2, 6), np.float32))
    assert info["goal_distance"][0] < 0.03 and info["goal_distance"][1] > 0.03
    e = wrap(core.sim.torso_rpy()[0, 2] - core._goal_heading[0])
    assert info["reward_goal_heading"][0] == np.exp(-(e / GOAL_HEADING_SIGMA) ** 2)
    assert abs(e + 0.1) < 0.02  # one step turns the torso far less than 0.02 rad
    assert info["reward_goal_heading"][1] == 0.0


def test_goal_settle_truncates_once_the_robot_has_stood_its_time_at_the_goal():
    """command_goal_settle 0.1 s (5 steps): with the goal moved onto robot 0 each step
    (it stands within the stop radius), goal_settled is paid and the episode truncated
    (bootstrapped, not terminated) on its 5th step there and on no other; robot 1, far
    from its goal, runs on."""
    venv = _goal_env(2, command_goal_settle=0.1, rewards={"goal_settled": 1.0})
    venv.reset(seed=4)
    paid = []
    for _ in range(5):
        venv.unwrapped.core._goal[0] = venv.unwrapped.core.sim.torso_pos()[0, :2]
        _, _, term, trunc, info = venv.step(np.zeros((2, 6), np.float32))
        paid.append(info["reward_goal_settled"].copy())
        assert not term.any()
    paid = np.array(paid)
    np.testing.assert_array_equal(paid[:, 0], [0, 0, 0, 0, 1.0])
    assert np.all(paid[:, 1] == 0.0)
    assert trunc.tolist() == [True, False]
    assert info["goal_settled"].tolist() == [True, False]


def test_goal_settle_counts_only_unbroken_stands_inside_the_stop_radius():
    """A step outside the stop radius restarts the count: 4 steps in, one out, 4 in
    settle nothing at 5 steps."""
    venv = _goal_env(1, command_goal_settle=0.1, rewards={"goal_settled": 1.0})
    venv.reset(seed=4)
    core = venv.unwrapped.core
    for k in range(9):
        here = core.sim.torso_pos()[0, :2]
        core._goal[0] = here + (np.array([0.05, 0.0]) if k == 4 else 0.0)
        _, _, term, trunc, info = venv.step(np.zeros((1, 6), np.float32))
        assert not trunc.any() and info["reward_goal_settled"][0] == 0.0


def test_goal_settle_truncates_the_single_env_too():
    """gym.make's env: the settling step is a truncation, not a termination."""
    env = gym.make(IDS[0], commands=True, gait_modulation=True, command_goal_probability=1.0,
                   command_goal_settle=0.1).unwrapped
    env.reset(seed=4)
    for t in range(5):
        env.core._goal[0] = env.core.sim.torso_pos()[0, :2]
        _, _, term, trunc, info = env.step(np.zeros(6, np.float32))
        assert not term and trunc == (t == 4) == bool(info["goal_settled"])


def test_sb3_bootstraps_the_goal_settle():
    """RwdVecEnv: the settling step ends the episode as a time limit does
    (TimeLimit.truncated True: the learner bootstraps the value beyond it)."""
    from rwd_env.sb3 import RwdVecEnv

    venv = RwdVecEnv(IDS[0], 1, {"commands": True, "gait_modulation": True,
                                 "command_goal_probability": 1.0, "command_goal_settle": 0.1})
    venv.seed(4)
    venv.reset()
    for t in range(5):
        venv.venv.core._goal[0] = venv.venv.core.sim.torso_pos()[0, :2]
        _, _, done, infos = venv.step(np.zeros((1, venv.action_space.shape[0])))
        assert bool(done[0]) == (t == 4)
    assert infos[0]["TimeLimit.truncated"] is True and infos[0]["tether_taut"] is False


def test_goal_settle_needs_goal_episodes_and_a_time_in_seconds():
    from rwd_env.envs.config import EnvConfig

    with pytest.raises(ValueError, match="command_goal_settle 1.0 needs goal episodes"):
        EnvConfig(commands=True, command_goal_settle=1.0)
    with pytest.raises(ValueError, match="command_goal_settle must be a finite number"):
        EnvConfig(commands=True, command_goal_probability=0.5, command_goal_settle=-1.0)


def test_goal_probability_draws_goal_episodes_and_leaves_the_others_their_draws():
    """At 0.5 some episodes walk to a goal (NaN distance and zero goal terms in the
    others, which keep the env's own command draws); at 0 nothing is drawn for goals: the
    walk is the default env's exactly."""
    venv = gym.make_vec(IDS[0], num_envs=16, vectorization_mode="vector_entry_point",
                        commands=True, command_goal_probability=0.5,
                        rewards={"goal_progress": 1.0})
    _, info = venv.reset(seed=0)
    on = venv.core._goal_on.copy()
    assert 0 < on.sum() < 16
    assert np.all(np.isnan(info["goal_distance"][~on]))
    *_, info = venv.step(np.zeros((16, 4), np.float32))
    assert np.all(info["reward_goal_progress"][~on] == 0.0)

    def walk(**kw):
        env = gym.make(IDS[0], commands=True, domain_randomization=True, **kw)
        obs, _ = env.reset(seed=3)
        out = [obs]
        for _ in range(50):
            obs, r, *_ = env.step(np.zeros(4, np.float32))
            out += [obs, np.atleast_1d(r)]
        return np.concatenate([np.ravel(x) for x in out])

    assert np.array_equal(walk(), walk(command_goal_probability=0.0))


def test_a_set_command_takes_a_goal_episode_over():
    """set_command on a robot walking to a goal: the outside command holds from then on
    and the goal's operator no longer writes it."""
    venv = _goal_env(2)
    venv.reset(seed=2)
    venv.core.set_command([1], np.array([[0.01, 0.0]]))
    for _ in range(5):
        venv.step(np.zeros((2, 6), np.float32))
    assert np.array_equal(venv.core.command[1], [0.01, 0.0])
    assert not venv.core._goal_on[1] and venv.core._goal_on[0]


@pytest.mark.parametrize("kw,match", [
    ({"commands": True, "command_goal_probability": 1.5}, r"command_goal_probability must "
                                                          r"be a number in \[0, 1\], got 1.5"),
    ({"commands": True, "command_goal_probability": True}, "command_goal_probability"),
    ({"command_goal_probability": 0.5}, r"needs commands=True on the floor task"),
    ({"commands": True, "command_goal_tracker": True}, r"command_goal_tracker needs goal "
                                                         r"episodes"),
    ({"commands": True, "command_goal_probability": 0.5, "command_goal_tracker": 1},
     r"command_goal_tracker must be True or False, got 1"),
])
def test_a_goal_probability_out_of_range_or_without_commands_is_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        EnvConfig(**kw)


def test_airborne_counts_the_steps_with_every_foot_off_the_floor():
    """The open loop keeps a foot on the floor at every step (airborne 0 throughout);
    strong random residuals lift all four at times (airborne -1 on those steps)."""
    def airborne(act):
        env = gym.make(IDS[0], rewards={"airborne": 1.0}, domain_randomization=True)
        env.reset(seed=0)
        env.action_space.seed(0)
        return [env.step(act(env))[-1]["reward_airborne"] for _ in range(300)]

    assert set(airborne(lambda e: np.zeros(4, np.float32))) == {0.0}
    assert -1.0 in airborne(lambda e: e.action_space.sample())


def test_the_residual_speed_limit_moves_each_residual_at_most_its_step():
    """At 0.04 m/s and 10 mm a unit, a period (20 ms) moves a residual at most 0.08 units
    from the last applied one; smaller changes and the modulation entries pass as they
    are, and the wire command is the plan plus the limited residual."""
    from rwd_env.envs.action import command

    cfg = EnvConfig(residual_scale=0.01, residual_speed_limit=0.04, gait_modulation=True)
    plan = plan_gait()
    prev = np.array([[0.5, -0.5, 0.0, 0.0, 0.0, 0.0]])
    a = np.array([[1.0, -0.55, -1.0, 0.02, 0.7, -0.3]])
    lo, hi = np.full(4, -1.0), np.full(4, 2.0)
    wc = command(cfg, plan, a, np.zeros(1, bool), np.zeros(1), np.ones(1, np.int64), lo, hi,
                 previous=prev)
    np.testing.assert_allclose(wc.action[0], [0.58, -0.55, -0.08, 0.02, 0.7, -0.3])
    np.testing.assert_allclose(wc.wire[0], wc.open_loop[0] + 0.01 * wc.action[0, :4])
    free = command(EnvConfig(residual_scale=0.01, gait_modulation=True), plan, a,
                   np.zeros(1, bool), np.zeros(1), np.ones(1, np.int64), lo, hi, previous=prev)
    np.testing.assert_array_equal(free.action, a)


def test_the_env_applies_the_residual_speed_limit_from_rest():
    """From reset a full action reaches its residual in steps of the limit."""
    env = RemoteWireDriveEnv(residual_speed_limit=0.05)
    env.reset(seed=0)
    step = 0.05 * env.config.control_dt / env.config.residual_scale
    seen = []
    for _ in range(3):
        env.step(np.ones(4, np.float32))
        seen.append(env.core.prev_action[0].copy())
    np.testing.assert_allclose(np.array(seen)[:, 0], [step, 2 * step, 3 * step])


def test_the_wire_speed_limit_moves_each_wire_at_most_its_step_from_the_last():
    """At 0.05 m/s a period (20 ms) moves a wire command at most 1 mm from the last one,
    plan and residual together: a wire asked 5 mm on goes 1 mm, one asked 3 mm back goes
    1 mm back, one asked 0.4 mm on gets there; ``slowed`` says which; the clamp and the
    action are as without the limit."""
    from rwd_env.envs.action import command

    plan = plan_gait()
    lo, hi = np.full(4, -1.0), np.full(4, 2.0)
    a = np.array([[0.5, -0.3, 0.04, 0.0]])
    args = (plan, a, np.zeros(1, bool), np.zeros(1), np.ones(1, np.int64), lo, hi)
    free = command(EnvConfig(residual_scale=0.01), *args)
    last = free.wire - np.array([[0.005, -0.003, 0.0004, 0.0]])
    wc = command(EnvConfig(residual_scale=0.01, wire_speed_limit=0.05), *args,
                 last_wire=last)
    np.testing.assert_allclose(wc.wire - last, [[0.001, -0.001, 0.0004, 0.0]], atol=1e-15)
    assert wc.slowed.tolist() == [[True, True, False, False]]
    assert not free.slowed.any()
    np.testing.assert_array_equal(wc.action, free.action)


def test_the_wire_speed_limit_needs_the_last_commands_and_says_so():
    from rwd_env.envs.action import command

    with pytest.raises(ValueError, match=r"wire_speed_limit=0.05 m/s moves each wire from "
                                         r"its last command: give last_wire"):
        command(EnvConfig(wire_speed_limit=0.05), plan_gait(), np.zeros((1, 4)),
                np.zeros(1, bool), np.zeros(1), np.ones(1, np.int64), np.full(4, -1.0),
                np.full(4, 2.0))


def test_the_env_moves_its_wire_commands_within_the_limit_from_the_reset():
    """Random full actions for 100 periods from reset: no wire command moves more than
    0.04 m/s x 20 ms = 0.8 mm from the last (the first from the reset's open loop), and
    some move that much."""
    env = RemoteWireDriveEnv(task="floor", wire_speed_limit=0.04)
    _, info = env.reset(seed=0)
    last, steps = env.core.last_wire[0].copy(), []
    rng = np.random.default_rng(0)
    for _ in range(100):
        *_, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        steps.append(np.abs(info["wire_command"] - last).max())
        last = info["wire_command"].copy()
    assert max(steps) <= 0.04 * 0.02 + 1e-15
    assert max(steps) == pytest.approx(0.04 * 0.02)


@pytest.mark.parametrize("bad", [0.0, -0.1, float("nan"), True])
def test_a_bad_wire_speed_limit_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="wire_speed_limit must be None or a finite speed"):
        EnvConfig(wire_speed_limit=bad)


@pytest.mark.parametrize("bad", [0.0, -0.1, float("nan"), True])
def test_a_bad_residual_speed_limit_is_refused_by_name(bad):
    with pytest.raises(ValueError, match="residual_speed_limit"):
        EnvConfig(residual_speed_limit=bad)


@pytest.mark.parametrize("bad", [2.01, -2.5])
def test_a_base_turn_past_two_is_refused_naming_the_range(bad):
    with pytest.raises(ValueError, match=r"turn must be in \[-2, 2\]"):
        EnvConfig(turn=bad)


def test_a_modulated_gait_refuses_a_base_turn_past_one():
    """A policy's turn is clipped to [-1, 1]; a base turn past it is the open loop's."""
    with pytest.raises(ValueError, match=r"gait_modulation's turn stays in \[-1, 1\]"):
        EnvConfig(turn=1.5, gait_modulation=True)


def test_the_env_commands_the_turn_on_the_spot_of_its_base_turn():
    """With turn = 2 the open loop's commands are the gait's turn of 2 at the env's clock."""
    env = gym.make("RemoteWireDrive-v0", turn=2.0).unwrapped
    env.reset(seed=3)
    plan = plan_gait(turn=2.0)
    for _ in range(5):
        info = env.step(np.zeros(env.action_space.shape, np.float32))[-1]
        np.testing.assert_allclose(np.ravel(info["open_loop_command"]),
                                   plan.wire_length_at(env.core.tau[0]), atol=1e-12)
    env.close()
