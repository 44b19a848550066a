"""What the drums correct of the tying errors, and the re-tying advice for the rest."""

import numpy as np
import pytest

from rwd_env.corrections import (
    apply_retie,
    drum_correction,
    residual_joint_error,
    retie_advice,
    wire_ends,
)
from rwd_env.envs.config import EnvConfig
from rwd_env.evaluation import Controller, rollout
from rwd_env.gait import PAPER_FINAL_DESIGN as D
from rwd_env.params import PhysicsParams

E = tuple(np.random.default_rng(77).uniform(-0.06, 0.06, 8))  # issue 19's tying errors


def test_a_drum_correctable_error_is_cancelled_exactly():
    """Tying errors that one offset per wire explains (e = -G^-1 delta on both legs of a
    side) give back that delta and leave no joint error."""
    delta = np.array([0.002, -0.001, 0.0015, 0.0005])
    e = np.zeros((4, 2))
    for side, (f, b) in enumerate(((0, 1), (2, 3))):
        d = delta[2 * side:2 * side + 2]
        e[f], e[b] = -np.linalg.solve(D.G_front, d), -np.linalg.solve(D.G_back, d)
    np.testing.assert_allclose(drum_correction(e.ravel()), delta, rtol=0, atol=1e-15)
    np.testing.assert_allclose(residual_joint_error(e.ravel(), delta), 0, atol=1e-15)


def test_drum_correction_is_the_least_squares_over_both_legs():
    """No other offset leaves a smaller joint error (perturbations of each wire)."""
    best = drum_correction(E)
    norm = np.linalg.norm(residual_joint_error(E, best))
    for k in range(4):
        for s in (-1e-5, 1e-5):
            d = best.copy()
            d[k] += s
            assert np.linalg.norm(residual_joint_error(E, d)) > norm


def test_retie_advice_leaves_only_what_the_drums_correct():
    """After re-tying as advised, the drum correction cancels every tying error."""
    advice = retie_advice(E)
    assert list(advice) == wire_ends()
    after = apply_retie(E, advice)
    np.testing.assert_allclose(residual_joint_error(after, drum_correction(after)), 0,
                               atol=1e-15)


def test_apply_retie_rounds_to_the_given_step():
    """Rounded to 0.5 mm, each end is re-tied by a multiple of 0.5 mm."""
    advice = {k: 0.7 for k in wire_ends()}
    a = np.asarray(apply_retie(np.zeros(8), advice, round_mm=0.5))
    b = np.asarray(apply_retie(np.zeros(8), {k: 0.5 for k in wire_ends()}))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="lacks wire end"):
        apply_retie(np.zeros(8), {"left_1@front_left": 1.0})


def test_bad_tying_error_is_refused():
    with pytest.raises(ValueError, match="8 finite angles"):
        drum_correction([0.0] * 7)


class _Constant(Controller):
    def __init__(self, delta):
        super().__init__(None)
        self.delta = np.asarray(delta)

    def act(self, obs, act_dim):
        a = self.delta / EnvConfig().residual_scale
        return np.tile(a, (len(obs), 1)).astype(np.float32)


def _foot_rms(tying, delta=None):
    cfg = EnvConfig(task="midair")
    ctrl = None if delta is None else _Constant(delta)
    p = PhysicsParams(tying_error=tuple(float(x) for x in tying))
    return rollout(cfg, 600, params=[p], controller=ctrl)["episodes"][0]["foot_rms_mm"]


def test_in_simulation_the_correction_and_the_retie_remove_the_tying_errors():
    """Midair, nominal physics with issue 19's tying errors: the drum correction lowers
    the open loop's foot RMS; re-tied as advised and corrected, the robot moves as one
    without tying errors (within 2 %)."""
    clean = _foot_rms(np.zeros(8))
    raw = _foot_rms(E)
    corrected = _foot_rms(E, drum_correction(E))
    after = apply_retie(E, retie_advice(E))
    fixed = _foot_rms(after, drum_correction(after))
    assert corrected < raw
    assert fixed == pytest.approx(clean, rel=0.02)


def test_plan_correction_table_is_periodic_and_linear_between_entries():
    """PlanCorrection.at: the constant plus the table, exact at its entries, linear
    between them, periodic in the gait period."""
    from rwd_env.corrections import PlanCorrection

    table = np.arange(16, dtype=float).reshape(4, 4)
    c = PlanCorrection(np.array([1.0, 2.0, 3.0, 4.0]), 2.0, table)
    np.testing.assert_array_equal(c.at([0.0, 0.5, 2.5]), [table[0] + c.constant,
                                                         table[1] + c.constant,
                                                         table[1] + c.constant])
    np.testing.assert_allclose(c.at([0.25])[0], 0.5 * (table[0] + table[1]) + c.constant)
    np.testing.assert_allclose(c.at([1.75])[0], 0.5 * (table[3] + table[0]) + c.constant)


def _drawn(seed=3):
    from rwd_env.model import sample_params

    return sample_params(np.random.default_rng(seed))[0]


def test_env_robot_option_takes_params_a_dict_or_a_file(tmp_path):
    """EnvConfig(robot=...) accepts PhysicsParams, its dict or a JSON path; anything else
    is refused by name."""
    import json

    p = _drawn()
    path = tmp_path / "robot.json"
    path.write_text(json.dumps({**p.to_dict(), "retie_mm": {}, "sysid": {}}))
    assert EnvConfig(robot=p.to_dict()).robot == p
    assert EnvConfig(robot=str(path)).robot == p
    assert EnvConfig.from_dict(EnvConfig(robot=p).to_dict()).robot == p
    with pytest.raises(ValueError, match="robot must be PhysicsParams"):
        EnvConfig(robot=3)


def test_corrected_plan_for_the_true_robot_lowers_the_midair_foot_rms():
    """Midair, a drawn robot (numpy seed 3): the open loop on the plan corrected for that
    very robot (its tying errors and its stretch) leaves under 0.6x the foot RMS of the
    paper's plan (measured 0.45x)."""
    p = _drawn()
    base = rollout(EnvConfig(task="midair", physics=p), 1500, params=[p])["episodes"][0]
    corr = rollout(EnvConfig(task="midair", physics=p, robot=p), 1500,
                   params=[p])["episodes"][0]
    assert corr["foot_rms_mm"] < 0.6 * base["foot_rms_mm"]


def test_deploy_sim_runs_the_corrected_plan_as_the_env_does(tmp_path):
    """deploy sim --robot: the runner over the emulated bus adds the same correction; its
    foot_rms_m is the env's foot RMS of the same 12 s within 3 %."""
    import json

    from rwd_env.deploy import cli

    p = _drawn()
    (tmp_path / "truth.json").write_text(json.dumps(p.to_dict()))
    out = tmp_path / "s.json"
    assert cli.main(["sim", "--open-loop", "--duration", "12", "--task", "midair",
                     "--physics", str(tmp_path / "truth.json"), "--robot",
                     str(tmp_path / "truth.json"), "--out", str(out)]) == 0
    s = json.loads(out.read_text())
    env = rollout(EnvConfig(task="midair", physics=p, robot=p), 600, params=[p])
    assert s["foot_rms_m"] * 1e3 == pytest.approx(env["episodes"][0]["foot_rms_mm"], rel=0.03)


def test_robot_outside_the_training_ranges_is_named():
    """outside_ranges names each parameter outside the trained ranges with its range."""
    from dataclasses import replace

    from rwd_env.corrections import outside_ranges
    from rwd_env.params import RandomizationRanges

    r = RandomizationRanges()
    assert outside_ranges(_drawn(), r) == []
    bad = replace(_drawn(), wire_stiffness=5e4, tying_error=(0.2,) + (0.0,) * 7)
    lines = outside_ranges(bad, r)
    assert len(lines) == 2
    assert lines[0].startswith("wire_stiffness = 50000 outside the trained range [10000")
    assert lines[1].startswith("tying_error[0] = 0.2 rad outside")


def test_believed_robot_without_error_is_what_the_log_reveals_of_the_truth():
    """With zero identification error the belief is the base with the truth's identified
    values (latency, servo and wire stiffness, efficiency, link masses, tying errors)
    written in, exactly, and the base's everything else."""
    from dataclasses import replace

    from rwd_env.corrections import believed_robot
    from rwd_env.params import IdentificationError

    truth = _drawn()
    base = PhysicsParams()
    b = believed_robot(truth, base, np.random.default_rng(0), IdentificationError(0, 0, 0, 0))
    revealed = ("command_latency", "servo_stiffness", "wire_stiffness", "efficiency",
                "thigh_mass", "shank_mass", "tying_error")
    assert b == replace(base, **{k: getattr(truth, k) for k in revealed})
    assert b.body_mass == base.body_mass != truth.body_mass


def test_believed_robot_errors_have_the_identification_s_size():
    """Over 2000 draws the belief's tying errors miss the truth by the given standard
    deviation (within 5 %), centred (mean within 4 standard errors)."""
    from rwd_env.corrections import believed_robot
    from rwd_env.params import IdentificationError

    truth, err = PhysicsParams(), IdentificationError(tying_error=0.03)
    rng = np.random.default_rng(1)
    d = np.array([believed_robot(truth, truth, rng, err).tying_error for _ in range(2000)])
    assert d.std() == pytest.approx(0.03, rel=0.05)
    assert abs(d.mean()) < 4 * 0.03 / np.sqrt(d.size)


def test_identified_robot_runs_each_episode_s_corrected_plan_and_shows_its_belief():
    """identified_robot: each reset draws a belief, the open loop is the plan corrected
    for it (the env's offsets are plan_correction's for that belief, exactly) and the
    robot_params slice is its features; a given robot beside it is refused."""
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.corrections import plan_correction
    from rwd_env.envs.observation import robot_features

    env = gym.make("RemoteWireDriveMidair-v0", domain_randomization=True,
                   identified_robot=True, robot_features=True)
    core = env.unwrapped.core
    lay = {p["name"]: p for p in env.unwrapped.layout}["robot_params"]
    beliefs = []
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        b = core.believed[0]
        beliefs.append(b)
        assert b != core.params[0] and b.tying_error != core.params[0].tying_error
        np.testing.assert_array_equal(obs[lay["start"]:lay["stop"]],
                                      robot_features(b).astype(np.float32))
        _, _, _, _, info = env.step(np.zeros(4))
        corr = plan_correction(b, "midair", core.config.control_dt)
        tau = info["gait_time"]
        np.testing.assert_array_equal(info["open_loop_command"],
                                      core.plan.wire_length_at(np.atleast_1d(tau))[0]
                                      + corr.at(tau)[0])
    assert beliefs[0] != beliefs[1]
    with pytest.raises(ValueError, match="identified_robot"):
        EnvConfig(identified_robot=True, robot=PhysicsParams())


def test_rollout_with_a_believed_robot_per_robot_is_the_env_given_that_robot():
    """rollout(robots=[...]): two robots side by side, each believing its own robot, walk
    exactly as two envs given EnvConfig.robot each (the same bits)."""
    a, b = _drawn(3), _drawn(4)
    both = rollout(EnvConfig(task="midair"), 200, params=[a, b], robots=[b, a])["episodes"]
    for truth, belief, got in ((a, b, both[0]), (b, a, both[1])):
        one = rollout(EnvConfig(task="midair", robot=belief), 200,
                      params=[truth])["episodes"][0]
        assert got["foot_rms_mm"] == one["foot_rms_mm"]


def test_trajectory_oracle_beats_the_corrected_plan_and_no_small_step_beats_it():
    """On a drawn robot the oracle (true physics, true foot error) leaves no more foot RMS
    than the plan corrected for the true robot, and no constant 0.5 mm step of one wire
    from it lowers the 30 s foot RMS by more than 1 % (a local optimum: measured 0 of 8)."""
    from rwd_env.corrections import PlanCorrection
    from rwd_env.oracle import trajectory_oracle

    p = _drawn(5)
    o = trajectory_oracle([p], iterations=4)
    assert np.all(np.diff(o["history"][:, 0])[:2] < 0)  # the first iterations improve
    c = o["corrections"][0]
    cands = [c] + [PlanCorrection(s * 0.0005 * np.eye(4)[w], c.period, c.stretch)
                   for w in range(4) for s in (-1, 1)]
    r = [e["foot_rms_mm"] for e in rollout(EnvConfig(task="midair"), 1500, params=[p] * 9,
                                           corrections=cands)["episodes"]]
    true_corr = rollout(EnvConfig(task="midair", robot=p), 1500, params=[p])["episodes"][0]
    assert r[0] <= true_corr["foot_rms_mm"]
    assert min(r[1:]) > 0.99 * r[0]


def test_committed_robot_aware_policy_drives_the_emulated_bus_with_its_robot_file(tmp_path):
    """policies/midair_robot (ONNX, robot_params in its layout) runs over the emulated bus
    with a robot file and leaves every motor's torque off; without one it is refused."""
    import json
    from pathlib import Path

    from rwd_env.deploy import cli

    pol = Path(__file__).resolve().parents[1] / "policies" / "midair_robot"
    meta = json.loads((pol / "metadata.json").read_text())
    assert "robot_params" in [p["name"] for p in meta["observation_layout"]]
    p = _drawn()
    (tmp_path / "robot.json").write_text(json.dumps(p.to_dict()))
    out = tmp_path / "s.json"
    assert cli.main(["sim", "--policy", str(pol), "--duration", "3", "--task", "midair",
                     "--physics", str(tmp_path / "robot.json"), "--robot",
                     str(tmp_path / "robot.json"), "--out", str(out)]) == 0
    s = json.loads(out.read_text())
    assert s["torque_enabled_after"] == [] and np.isfinite(s["foot_rms_m"])
    assert cli.main(["sim", "--policy", str(pol), "--duration", "3", "--task",
                     "midair"]) == 2
