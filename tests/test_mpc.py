"""The floor bound: saved states, the cost, the planner and the periodic optimum."""

import json

import numpy as np
import pytest
from gymnasium.utils import seeding

from rwd_env.envs.config import EnvConfig
from rwd_env.envs.core import WireDriveCore
from rwd_env.evaluation import Controller, rollout
from rwd_env.mpc import (
    OPEN_LOOP_REFS,
    CommandCost,
    CommandSampling,
    FloorCost,
    PeriodicResidual,
    PredictiveSampling,
    advance_pose,
    periodic_search,
    repeat_state,
    shift_knots,
    spline_actions,
    walk_cost,
)

SEEDS = [900000, 900001]


def _rngs(seeds):
    return [seeding.np_random(s)[0] for s in seeds]


def _ol_figures(**over):
    """Figures equal to the open loop's references, with ``over`` changed."""
    f = {k: v for k, v in OPEN_LOOP_REFS.items()}
    f.update(fell=0.0, peak_tension_N=60.0)
    f.update(over)
    return f


def test_a_saved_state_continues_bit_for_bit_in_another_core():
    """Robot 1 of a randomised core, saved after 20 steps and restored into two rows of a
    core of another observation config, walks the same next 40 steps to the last bit."""
    a = WireDriveCore(EnvConfig(domain_randomization=True, gait_modulation=True), 3)
    b = WireDriveCore(EnvConfig(gait_modulation=True, history_steps=2), 4)
    ra = _rngs([7, 8, 9])
    a.reset(np.arange(3), ra)
    b.reset(np.arange(4), _rngs(range(4)))
    acts = np.random.default_rng(0).uniform(-1, 1, (60, 6))
    for t in range(20):
        a.step(np.tile(acts[t], (3, 1)), np.arange(3), ra)
    b.set_state([0, 3], repeat_state(a.get_state([1]), [0, 0]))
    for t in range(20, 60):
        _, ra_, _, ia = a.step(np.tile(acts[t], (3, 1)), np.arange(3), ra)
        _, rb_, _, ib = b.step(np.tile(acts[t], (2, 1)), np.array([0, 3]), _rngs([0, 0]))
        for k in ("x_position", "y_position", "roll", "pitch", "wire_tension", "feet",
                  "tether_slack", "progress"):
            assert np.array_equal(ib[k][0], ia[k][1]) and np.array_equal(ib[k][1], ia[k][1]), k
        assert rb_[0] == ra_[1]


def test_a_saved_state_carries_a_held_stop():
    """A stop_hold robot asked forward, then stopped, saved and restored into a fresh core:
    asked zero there it holds its wires as its source does (the core's ``walked`` travels
    with the state), whatever the actions."""
    cfg = EnvConfig(commands=True, gait_modulation=True, modulation_scale=0.99, stop_hold=True)
    a, b = WireDriveCore(cfg, 1), WireDriveCore(cfg, 1)
    a.reset([0], _rngs([0]))
    b.reset([0], _rngs([1]))
    acts = np.random.default_rng(0).uniform(-1, 1, (20, 6))
    a.set_command([0], np.array([[0.03, 0.0]]))
    for t in range(10):
        a.step(acts[t:t + 1], [0], _rngs([0]))
    a.set_command([0], np.zeros((1, 2)))
    a.step(acts[10:11], [0], _rngs([0]))
    b.set_state([0], a.get_state([0]))
    for t in range(11, 20):
        a.step(acts[t:t + 1], [0], _rngs([0]))
        b.step(acts[t:t + 1], [0], _rngs([0]))
        assert np.array_equal(a.sim.drum_target, b.sim.drum_target)


def test_restoring_a_state_clears_a_failed_planning_rollout():
    """A row whose physics failed steps again, exactly as its source, once restored."""
    a = WireDriveCore(EnvConfig(), 1)
    a.reset([0], _rngs([0]))
    saved = a.get_state([0])
    b = WireDriveCore(EnvConfig(), 1)
    b.reset([0], _rngs([0]))
    b.sim.backend.fields["qvel"][0, :] = np.nan  # break it
    b.step(np.zeros((1, 4)), [0], _rngs([0]))
    assert not b.alive[0]
    b.set_state([0], saved)
    _, _, _, ia = a.step(np.zeros((1, 4)), [0], _rngs([0]))
    _, _, term, ib = b.step(np.zeros((1, 4)), [0], _rngs([0]))
    assert not term[0] and not ib["sim_error"][0]
    assert np.array_equal(ia["x_position"], ib["x_position"])


def test_the_cost_of_the_open_loop_s_reference_figures_is_the_sum_of_unit_terms():
    """At the open loop's reference figures every balance term is 1 and speed -1."""
    c = FloorCost()
    t = c.terms(_ol_figures())
    for k in ("roll", "pitch", "drag", "lateral", "heading"):
        assert t[k] == pytest.approx(1.0)
    assert t["speed"] == pytest.approx(-1.0)
    assert t["tension"] == 0.0 and t["fall"] == 0.0
    assert c.total(_ol_figures()) == pytest.approx(-0.5 + 1 + 1 + 1 + 0.5 + 0.5)


def test_speed_above_the_cap_earns_nothing():
    """Walking faster than speed_cap x the open loop's speed lowers the cost no further."""
    c = FloorCost()
    v = OPEN_LOOP_REFS["speed_cm_s"]
    assert c.total(_ol_figures(speed_cm_s=4 * v)) == c.total(_ol_figures(speed_cm_s=9 * v))
    assert c.total(_ol_figures(speed_cm_s=3 * v)) > c.total(_ol_figures(speed_cm_s=4 * v))


def test_a_walk_ended_early_costs_what_its_steps_cost():
    """The cost is over the steps a walk had: ending a steady walk at half its length
    (at the chain's end) leaves it where it was; ending it by a fall costs the fall."""
    full = dict(_ol_figures(), steps=1500)
    half = dict(_ol_figures(), steps=750)
    assert walk_cost(full) == walk_cost(half)
    assert walk_cost(dict(half, fell=1.0)) >= walk_cost(full) + 1000


def test_any_step_over_the_safe_tension_costs_more_than_any_balance_gains():
    """Just over 120 N costs more than the whole balance at the open loop."""
    c = FloorCost()
    assert c.total(_ol_figures(peak_tension_N=121.0, roll_rms_rad=0.0, pitch_rms_rad=0.0,
                               drag_fraction=0.0)) > c.total(_ol_figures()) + 90


def test_bad_cost_weights_are_refused_by_name():
    with pytest.raises(ValueError, match="FloorCost.roll"):
        FloorCost(roll=-1.0)


def test_the_spline_passes_through_its_knots_and_shifts_on():
    """Linear spline: the first and last steps are the end knots; a shift by the whole
    horizon holds the last value."""
    v = np.array([[[0.0], [1.0], [-1.0], [0.5]]])
    a = spline_actions(v, 10)
    assert a.shape == (1, 10, 1)
    assert a[0, 0, 0] == 0.0 and a[0, -1, 0] == 0.5 and a[0, 3, 0] == pytest.approx(1.0)
    assert np.array_equal(shift_knots(v, 10, 10), np.full((1, 4, 1), 0.5))


def test_a_zero_periodic_pattern_is_the_open_loop_exactly():
    """All-zero Fourier coefficients walk the open loop's walk to the last bit."""
    cfg = EnvConfig(domain_randomization=True, gait_modulation=True)
    ol = rollout(cfg, 60, seeds=SEEDS)["episodes"]
    pr = rollout(cfg, 60, seeds=SEEDS,
                 controller=PeriodicResidual(np.zeros((2, 6, 5))))["episodes"]
    for a, b in zip(ol, pr, strict=True):
        for k in ("progress_m", "roll_rms_rad", "peak_tension_N", "lateral_m"):
            assert a[k] == b[k]


def test_the_periodic_search_never_ends_above_the_open_loop():
    """Its first round walks the zero pattern, so each robot's best is no costlier."""
    cfg = EnvConfig(domain_randomization=True)
    ps = periodic_search(cfg, SEEDS, 80, samples=4, rounds=2)
    ol = rollout(dataclass_replace(cfg, gait_modulation=True), 80, seeds=SEEDS)["episodes"]
    assert ps["coeffs"].shape == (2, 6, 5)
    for c, e in zip(ps["cost"], ol, strict=True):
        assert c <= walk_cost(e) + 1e-12


def dataclass_replace(cfg, **kw):
    import dataclasses

    return dataclasses.replace(cfg, **kw)


def test_mpc_beats_the_open_loop_on_its_own_cost():
    """Over 3 s on two randomised robots the bound's walk costs less than the open loop's
    on each (it plans from the true state with the open loop among its candidates)."""
    mpc = PredictiveSampling(samples=6, horizon=20, replan_every=5)
    cfg = EnvConfig(domain_randomization=True, **mpc.env_kwargs())
    m = rollout(cfg, 150, seeds=SEEDS, controller=mpc)["episodes"]
    ol = rollout(EnvConfig(domain_randomization=True), 150, seeds=SEEDS)["episodes"]
    for a, b in zip(m, ol, strict=True):
        assert walk_cost(a) < walk_cost(b)
    assert mpc.planner_steps > 0


def test_a_robot_s_mpc_walk_does_not_depend_on_its_neighbours():
    """Robot 0 plans from its own sampling stream: alone or beside another robot, the
    same walk to the last bit."""
    kw = dict(samples=4, horizon=10, replan_every=5)
    cfg = EnvConfig(domain_randomization=True, gait_modulation=True)
    two = rollout(cfg, 40, seeds=SEEDS, controller=PredictiveSampling(**kw))["episodes"]
    one = rollout(cfg, 40, seeds=SEEDS[:1], controller=PredictiveSampling(**kw))["episodes"]
    for k in ("progress_m", "roll_rms_rad", "pitch_rms_rad", "peak_tension_N"):
        assert one[0][k] == two[0][k]


def test_mpc_refuses_bad_settings_by_name():
    with pytest.raises(ValueError, match="samples"):
        PredictiveSampling(samples=2)
    with pytest.raises(ValueError, match="replan_every"):
        PredictiveSampling(horizon=5, replan_every=6)


def test_floor_bound_writes_every_controller_s_figures_per_robot(tmp_path):
    """The experiment's JSON has one entry per robot with the open loop, periodic, mpc and
    the policy, each with the issue's figure keys; a rerun with a policy more walks only
    the policy (the others come from its cache)."""
    from rwd_env.experiments.floor_bound import main

    args = ["--robots", "2", "--steps", "40", "--samples", "4", "--horizon", "10",
            "--periodic-rounds", "1", "--periodic-samples", "4", "--no-video",
            "--out", str(tmp_path)]
    assert main(args) == 0
    first = json.loads((tmp_path / "floor_bound.json").read_text())
    assert main([*args, "--policy", "policies/floor"]) == 0  # walks only the policy
    d = json.loads((tmp_path / "floor_bound.json").read_text())
    for nm in ("open_loop", "periodic", "mpc"):
        assert d["seconds"][nm] == first["seconds"][nm]
        assert d["robots"][0][nm] == first["robots"][0][nm]
    assert [r["seed"] for r in d["robots"]] == [900000, 900001]
    keys = {"speed_cm_s", "abs_lateral_m", "heading_error_rad", "roll_rms_rad",
            "pitch_rms_rad", "drag_fraction", "fell", "peak_tension_N"}
    for r in d["robots"]:
        for nm in ("open_loop", "periodic", "mpc", "floor"):
            assert keys <= set(r[nm]), nm
    assert (tmp_path / "floor_bound.md").is_file()
    assert (tmp_path / "floor_bound_paths.png").is_file()


def test_controllers_bring_their_action_contract():
    assert PredictiveSampling(residual_scale=0.01, gait_modulation=False).env_kwargs() == {
        "residual_scale": 0.01, "gait_modulation": False}
    assert Controller(None).env_kwargs() == {}


def test_reward_search_starts_from_the_base_recipe_and_resumes(tmp_path):
    """Trial 0 is the base recipe's weights; a second call with one more trial adds one
    trial to the same stored study and keeps the first ones."""
    import sys

    repo = __import__("pathlib").Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(repo / "training"))
    import reward_search

    base = tmp_path / "tiny.yaml"
    base.write_text((repo / "training/configs/default.yaml").read_text()
                    .replace("n_envs: 16", "n_envs: 4").replace("n_steps: 256", "n_steps: 32")
                    .replace("batch_size: 1024", "batch_size: 64")
                    .replace("freq: 10000", "freq: 1000000"))
    common = ["--config", str(base), "--timesteps", "128", "--episodes", "1",
              "--out", str(tmp_path / "out"), "--runs-dir", str(tmp_path / "runs")]
    assert reward_search.main(["--trials", "1", *common]) == 0
    d = json.loads((tmp_path / "out/reward_search.json").read_text())
    assert [t["number"] for t in d["trials"]] == [0]
    assert d["trials"][0]["params"] == reward_search.base_params(
        reward_search.train_script.load_config(base))
    assert reward_search.main(["--trials", "2", *common]) == 0
    d = json.loads((tmp_path / "out/reward_search.json").read_text())
    assert sorted(t["number"] for t in d["trials"]) == [0, 1]
    assert d["trials"][0]["figures"]["cost"] == pytest.approx(
        next(t for t in d["trials"] if t["number"] == 0)["value"])


def test_each_task_s_env_gets_its_own_residual_scale():
    """gym.make of the midair id is the midair task's 5 mm, the floor id the floor's 10 mm
    (the floor's chosen by the bound), the vector env too; an explicit value wins."""
    import gymnasium as gym

    from rwd_env.envs.config import FLOOR_RESIDUAL_SCALE, MIDAIR_RESIDUAL_SCALE

    assert gym.make("RemoteWireDriveMidair-v0").unwrapped.config.residual_scale == \
        MIDAIR_RESIDUAL_SCALE == 0.005
    assert gym.make("RemoteWireDrive-v0").unwrapped.config.residual_scale == \
        FLOOR_RESIDUAL_SCALE == 0.010
    v = gym.make_vec("RemoteWireDriveMidair-v0", num_envs=2,
                     vectorization_mode="vector_entry_point")
    assert v.unwrapped.config.residual_scale == MIDAIR_RESIDUAL_SCALE
    assert gym.make("RemoteWireDriveMidair-v0", residual_scale=0.007).unwrapped.config \
        .residual_scale == 0.007


def test_a_saved_state_of_another_scene_is_refused_by_its_size():
    """A midair robot's state does not restore into a floor core: ValueError, naming the
    row sizes."""
    a = WireDriveCore(EnvConfig(task="midair"), 1)
    a.reset([0], _rngs([0]))
    b = WireDriveCore(EnvConfig(), 1)
    b.reset([0], _rngs([0]))
    with pytest.raises(ValueError, match="same scene"):
        b.set_state([0], a.get_state([0]))


# ---- the steering bound (issue 28) ---------------------------------------------------
def test_a_straight_command_advances_the_pose_along_its_heading():
    p = advance_pose(np.array([[1.0, 2.0, np.pi / 2]]), np.array([[0.03, 0.0]]), 2.0)
    np.testing.assert_allclose(p, [[1.0, 2.06, np.pi / 2]], atol=1e-15)


def test_a_turning_command_advances_the_pose_along_its_arc():
    """A quarter turn at 0.02 m/s and 0.05 rad/s: an arc of radius 0.4 m, from (0, 0)
    facing +x to (0.4, 0.4) facing +y."""
    t = (np.pi / 2) / 0.05
    p = advance_pose(np.zeros((1, 3)), np.array([[0.02, 0.05]]), t)
    np.testing.assert_allclose(p, [[0.4, 0.4, np.pi / 2]], atol=1e-12)


def _horizon_figures(end_pose, **over):
    f = _ol_figures(**over)
    f["end_pose"] = np.atleast_2d(end_pose)
    return {k: np.atleast_1d(v) for k, v in f.items()}


def test_the_command_cost_charges_each_pose_error_over_its_scale():
    c = CommandCost()
    target = np.array([[0.1, 0.0, 0.0]])
    at = c.terms(_horizon_figures([0.1, 0.0, 0.0]), target)
    assert at["position"][0] == 0.0 and at["heading"][0] == 0.0
    off = c.terms(_horizon_figures([0.1 + c.position_scale, 0.0, c.heading_scale]), target)
    np.testing.assert_allclose([off["position"][0], off["heading"][0]], [1.0, 1.0])
    # the heading error is wrapped: a full turn is no error
    assert c.terms(_horizon_figures([0.1, 0.0, 2 * np.pi]), target)["heading"][0] < 1e-20


def test_the_command_cost_s_tension_limit_outweighs_any_pose_error_in_reach():
    """Over the safe tension costs more than 3 cm and 0.15 rad off the reference."""
    c = CommandCost()
    target = np.zeros((1, 3))
    over = c.total(_horizon_figures([0.0, 0.0, 0.0], peak_tension_N=130.0), target)
    off = c.total(_horizon_figures([0.03, 0.0, 0.15]), target)
    assert over[0] > off[0]


def test_bad_command_cost_settings_are_refused_by_name():
    with pytest.raises(ValueError, match="position_scale"):
        CommandCost(position_scale=0.0)
    with pytest.raises(ValueError, match="CommandCost.roll"):
        CommandCost(roll=-1.0)
    with pytest.raises(ValueError, match="leash_m"):
        CommandSampling(leash_m=0.0)


def test_the_steering_bound_needs_an_env_with_commands():
    with pytest.raises(ValueError, match="commands=True"):
        rollout(EnvConfig(gait_modulation=True), 2, seeds=SEEDS[:1],
                controller=CommandSampling(samples=3, horizon=5, replan_every=5))


def test_the_steering_bound_is_a_command_conditioned_controller():
    """It brings commands=True, its action contract and the env's command ranges."""
    kw = CommandSampling().env_kwargs()
    base = EnvConfig()
    assert kw["commands"] is True and kw["gait_modulation"] is True
    assert kw["residual_scale"] == base.residual_scale
    assert kw["modulation_scale"] == 0.99  # the trot can slow to a near standstill
    assert (kw["command_forward_max"], kw["command_yaw_rate_max"]) == \
        (base.command_forward_max, base.command_yaw_rate_max)


def test_the_steering_bound_s_reference_walks_the_command_on_a_leash():
    """Two robots walking to a fixed command for 1 s: each reference stays within the
    leash of the torso, the actions are finite and in [-1, 1], and a command the robots
    cannot walk (4 cm/s from a standstill) leaves the reference ahead of the torso."""
    from rwd_env.experiments.command_tracking import FixedCommand
    from rwd_env.operator import planar_pose

    mpc = CommandSampling(samples=4, horizon=10, replan_every=5)
    ctrl = FixedCommand(mpc, np.array([[0.04, 0.0], [0.0, 0.05]]))
    cfg = EnvConfig(domain_randomization=True, **ctrl.env_kwargs())
    acts = []
    orig = mpc.act

    def act(obs, dim):
        a = orig(obs, dim)
        pose = planar_pose(mpc.core.sim)
        d = np.hypot(*(mpc.ref[:, :2] - pose[:, :2]).T)
        assert np.all(d <= mpc.leash_m + 1e-12)
        assert np.all(np.abs(mpc.ref[:, 2] - pose[:, 2]) <= mpc.leash_rad + 1e-12)
        acts.append(a)
        return a

    mpc.act = act
    rollout(cfg, 50, seeds=SEEDS, controller=ctrl)
    a = np.array(acts)
    assert np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1.0)
    ahead = mpc.ref[0, :2] - planar_pose(mpc.core.sim)[0, :2]
    assert ahead @ [np.cos(mpc.ref[0, 2]), np.sin(mpc.ref[0, 2])] > 0


def test_the_steering_bound_walks_and_plans_under_a_wire_speed_limit():
    """wire_speed_limit=0.05: the env and the planner's copies carry the limit, and the
    walked robots' wire commands move at most 0.05 m/s x control_dt a step."""
    from rwd_env.experiments.command_tracking import FixedCommand

    mpc = CommandSampling(samples=3, horizon=6, replan_every=3, wire_speed_limit=0.05)
    assert mpc.name == "mpc_command_wire0.05" and CommandSampling().name == "mpc_command"
    ctrl = FixedCommand(mpc, np.array([[0.04, 0.0], [0.0, 0.05]]))
    cfg = EnvConfig(domain_randomization=True, **ctrl.env_kwargs())
    assert cfg.wire_speed_limit == 0.05
    wires = []
    orig = mpc.act

    def act(obs, dim):
        wires.append(mpc.core.last_wire.copy())
        return orig(obs, dim)

    mpc.act = act
    rollout(cfg, 20, seeds=SEEDS, controller=ctrl)
    assert mpc.planner.config.wire_speed_limit == 0.05
    step = np.abs(np.diff(np.array(wires[1:]), axis=0))
    assert step.max() <= 0.05 * cfg.control_dt + 1e-12
    assert step.max() > 0.5 * 0.05 * cfg.control_dt  # the wires do move, up to the limit


def test_the_steering_bound_refuses_a_bad_wire_speed_limit_by_name():
    with pytest.raises(ValueError, match="wire_speed_limit must be None or a finite speed"):
        CommandSampling(wire_speed_limit=-0.05)
