"""The tether's layouts, the walking room, randomised starts and the chain's end."""

from dataclasses import replace

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import rwd_env  # noqa: F401  (registers the envs)
from rwd_env import names
from rwd_env.envs import EnvConfig
from rwd_env.envs.config import RewardWeights
from rwd_env.model import load_model
from rwd_env.params import PhysicsParams
from rwd_env.tether import (
    DEFAULT_LAYOUT,
    START_MARGIN,
    TAUT_SLACK,
    TETHER_LAYOUTS,
    TetherLayout,
    register_layout,
    start_offsets,
    walking_room,
    yaw_room,
)

FLOOR = "RemoteWireDrive-v0"


def _torso_home(layout):
    m = load_model("floor", tether_layout=layout)
    d = mujoco.MjData(m)
    d.qpos[:] = m.key_qpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)]
    mujoco.mj_kinematics(m, d)
    t = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, names.TORSO)
    return m, d.xpos[t].copy(), d.xmat[t].reshape(3, 3).copy()


def test_unknown_layout_is_refused_by_name():
    """EnvConfig(tether_layout=...) with an unknown name: ValueError naming it."""
    with pytest.raises(ValueError, match="'loop_beside'"):
        EnvConfig(tether_layout="loop_beside")


def test_layout_outside_the_joint_range_is_refused_at_construction():
    """A layout whose start needs more than the joint range less the margin: ValueError
    naming it (s_curve_wide starts at 1.1 rad; a 1.1 rad range leaves 1.05)."""
    with pytest.raises(ValueError, match="'s_curve_wide'.*outside the joint range"):
        EnvConfig(tether_layout="s_curve_wide",
                  physics=replace(PhysicsParams(), rwd_joint_range=1.1))
    with pytest.raises(ValueError, match="'s_curve_wide'"):
        load_model("floor", replace(PhysicsParams(), rwd_joint_range=1.1),
                   tether_layout="s_curve_wide")


@pytest.fixture
def folded_layout():
    """A lay that folds the torso back over the chain (joint 7 at 3.05 rad)."""
    lay = register_layout(TetherLayout("test_folded", (1.0, 0, 0, -1.0, -1.0, 0, 3.05),
                                       "test only"))
    yield lay
    TETHER_LAYOUTS.pop(lay.name)


def test_layout_with_a_link_inside_the_robot_is_refused(folded_layout):
    """A start that puts a tether link inside the torso: ValueError naming the layout."""
    wide = replace(PhysicsParams(), rwd_joint_range=3.14)
    with pytest.raises(ValueError, match="'test_folded' puts rwd_link_.* inside the robot"):
        load_model("floor", wide, tether_layout=folded_layout.name)


def test_every_layout_starts_the_torso_at_the_same_pose():
    """The motor unit moves with the layout; the torso starts at the origin, level, facing
    +x, 0.212 m up, on every layout."""
    for name in TETHER_LAYOUTS:
        _, pos, mat = _torso_home(name)
        np.testing.assert_allclose(pos, [0, 0, 0.212], atol=1e-7)
        np.testing.assert_allclose(mat, np.eye(3), atol=1e-9)


def test_the_scenes_own_layout_leaves_the_model_untouched():
    """s_curve is the scene file's lay: its motor unit stays where the XML puts it."""
    m = load_model("floor", tether_layout="s_curve")
    ref = mujoco.MjModel.from_xml_path(str(rwd_env.model.scene_path("floor")))
    mu = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, names.MOTOR_UNIT)
    np.testing.assert_array_equal(m.body_pos[mu], ref.body_pos[mu])
    np.testing.assert_array_equal(m.key_qpos, ref.key_qpos)


def test_start_offsets_scale_only_the_joints_that_need_it():
    """Offsets are scaled by (range - margin - |start|) / bound where that is below 1."""
    a = np.array([1.1, 0, 0, -0.5, -1.1, 0, 0.2])
    d = np.array([0.4, 0, 0, -0.4, 0.2, 0, -0.1])
    got = start_offsets(a, d, 0.4, 1.2)
    scale = (1.2 - START_MARGIN - 1.1) / 0.4
    np.testing.assert_allclose(got, [0.4 * scale, 0, 0, -0.4, 0.2 * scale, 0, -0.1],
                               rtol=0, atol=1e-15)


def test_randomised_starts_stay_inside_the_joint_ranges_over_1000_resets():
    """1000 randomised resets of the default layout: every tether joint starts inside
    +-(range - margin), and the draws still spread (not all at the lay)."""
    from gymnasium.utils import seeding

    from rwd_env.envs.core import WireDriveCore

    core = WireDriveCore(EnvConfig(domain_randomization=True), 100)
    angles = []
    for k in range(10):
        rngs = [seeding.np_random(1000 * k + i)[0] for i in range(100)]
        _, info = core.reset(np.arange(100), rngs)
        angles.append(info["tether_angles"])
    angles = np.concatenate(angles)
    lim = PhysicsParams().rwd_joint_range - START_MARGIN
    assert angles.shape == (1000, 7)
    assert np.abs(angles).max() <= lim + 1e-12
    lay = np.array(TETHER_LAYOUTS[DEFAULT_LAYOUT].start_angles)
    yaw = [0, 3, 4, 6]
    assert (angles[:, yaw] - lay[yaw]).std(axis=0).min() > 0.02


def test_walking_room_of_the_s_curve():
    """The room probe: 0.364 m for s_curve (its start slack is 0.389 m), ending with the
    slack at the taut threshold, inside the joint ranges; the wider fold gives more."""
    p = PhysicsParams()
    r = walking_room(load_model("floor", p, tether_layout="s_curve"), 0.03)
    assert r["room_m"] == pytest.approx(0.364, abs=2e-3)
    assert r["start_slack_m"] == pytest.approx(0.389, abs=1e-3)
    assert r["slack_m"] == pytest.approx(0.03, abs=1e-6)
    assert np.abs(r["angles_rad"]).max() <= p.rwd_joint_range + 1e-9
    wide = walking_room(load_model("floor", p, tether_layout="s_curve_wide"), 0.03)
    assert wide["room_m"] > r["room_m"] + 0.05


def _slack_after(steps):
    env = gym.make(FLOOR, tether_taut_slack=0.0).unwrapped
    env.reset(seed=0)
    slack = [env.step(np.zeros(env.act_dim))[4]["tether_slack"] for _ in range(steps)]
    return np.array(slack)


def test_the_chain_end_truncates_the_episode():
    """With the threshold set just above the slack the open loop reaches after 60 steps,
    the episode is truncated (not terminated) on the first step whose slack is below it,
    with info['tether_taut']; every step before has it False."""
    slack = _slack_after(80)
    thr = float(slack[59]) + 1e-9
    first = int(np.flatnonzero(slack < thr)[0])
    env = gym.make(FLOOR, tether_taut_slack=thr).unwrapped
    env.reset(seed=0)
    for t in range(first + 1):
        _, _, term, trunc, info = env.step(np.zeros(env.act_dim))
        assert not term
        assert trunc == (t == first) == bool(info["tether_taut"])
    assert info["tether_slack"] < thr


@pytest.mark.parametrize("bootstrap", [False, True])
def test_sb3_bootstraps_the_chain_end_only_with_chain_end_bootstrap(bootstrap):
    """RwdVecEnv: at the chain's end infos[i] has tether_taut True, and
    TimeLimit.truncated False (the walk's return ends there) unless chain_end_bootstrap
    makes it a truncation the learner bootstraps."""
    from rwd_env.sb3 import RwdVecEnv

    slack = _slack_after(40)
    thr = float(slack[29]) + 1e-9
    first = int(np.flatnonzero(slack < thr)[0])
    venv = RwdVecEnv(FLOOR, 1, {"tether_taut_slack": thr, "chain_end_bootstrap": bootstrap})
    venv.seed(0)
    venv.reset()
    for t in range(first + 1):
        _, _, done, infos = venv.step(np.zeros((1, venv.action_space.shape[0])))
        assert bool(done[0]) == (t == first)
    assert infos[0]["tether_taut"] is True
    assert infos[0]["TimeLimit.truncated"] is bootstrap


def test_discounted_return_over_a_fixed_room_pays_for_speed():
    """An ideal walk over a fixed room: undiscounted, a faster walk that reaches the chain
    inside 30 s earns less (the alive term pays for time); discounted at 0.99 every
    faster walk earns more."""
    from rwd_env.experiments.floor_room import fixed_room_return

    w = RewardWeights()
    speeds = [0.005, 0.01, 0.02, 0.04, 0.08]
    disc = [fixed_room_return(v, 0.44, w, 0.99) for v in speeds]
    flat = [fixed_room_return(v, 0.44, w, 1.0) for v in speeds]
    assert all(b > a for a, b in zip(disc, disc[1:], strict=False))
    assert all(b < a for a, b in zip(flat[2:], flat[3:], strict=False))
    assert flat[2] == pytest.approx(200 * 0.44 / 0.02 + 1100, rel=1e-12)


def test_forward_term_is_capped_at_the_speed_cap():
    """forward_speed_cap: each step's forward reward is weight x min(speed, cap), the
    speed along the start heading over the step."""
    cap = 0.004
    env = gym.make(FLOOR, forward_speed_cap=cap).unwrapped
    _, info = env.reset(seed=0)
    prev, capped = info["progress"], 0
    for _ in range(150):
        _, _, _, _, info = env.step(np.zeros(env.act_dim))
        v = (info["progress"] - prev) / env.dt
        prev = info["progress"]
        assert info["reward_forward"] == pytest.approx(200.0 * min(v, cap), abs=1e-9)
        capped += v > cap
    assert capped > 0


def test_yaw_room_at_home_holds_the_home_heading():
    """At the torso's home point the home lay (yaw 0) is one lay: the room spans 0, and
    the chain lets it turn some way to either side."""
    lo, hi = yaw_room(load_model("floor"), np.zeros((1, 2)), TAUT_SLACK, starts=2)[0]
    assert lo < -0.05 and hi > 0.05


def test_yaw_room_beyond_the_chain_is_nan():
    """A point farther than the chain reaches (2 m ahead; 1.38 m of chain) has no lay."""
    r = yaw_room(load_model("floor"), np.array([[2.0, 0.0]]), TAUT_SLACK, starts=2)
    assert np.isnan(r).all()


@pytest.mark.parametrize("bad", [np.zeros(2), np.zeros((2, 3)), np.array([[np.nan, 0.0]])])
def test_yaw_room_refuses_points_not_finite_n_by_2(bad):
    with pytest.raises(ValueError, match=r"points must be finite \(n, 2\) m"):
        yaw_room(load_model("floor"), bad, TAUT_SLACK)
