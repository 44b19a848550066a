"""The robot as a design (rwd_env.design) and the design search (issue 29)."""

from __future__ import annotations

import json

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from helpers import model_arrays

import rwd_env  # noqa: F401
from rwd_env import kinematics as kin
from rwd_env.design import RobotDesign, build, design_model, load_design
from rwd_env.envs.config import EnvConfig
from rwd_env.gait import plan_gait
from rwd_env.model import load_model
from rwd_env.params import PhysicsParams


def _differing(m0: mujoco.MjModel, m1: mujoco.MjModel) -> list[str]:
    a, b = model_arrays(m0), model_arrays(m1)
    assert a.keys() == b.keys()
    return [k for k in a if a[k].shape != b[k].shape
            or not np.array_equal(a[k], b[k], equal_nan=True)]


@pytest.mark.parametrize("variant", ["floor", "midair", "free"])
def test_paper_design_builds_the_scene_files_model_bit_for_bit(variant):
    assert _differing(load_model(variant), design_model(RobotDesign(), variant)) == []


def test_paper_design_plans_the_paper_gait_bit_for_bit():
    a, b = plan_gait(), build(RobotDesign()).plan
    assert a.period == b.period
    assert np.array_equal(a.wire_lengths, b.wire_lengths)
    t = np.linspace(0, 3 * a.period, 200)
    assert np.array_equal(a.wire_length_at(t), b.wire_length_at(t))


def test_env_on_the_paper_design_is_todays_env_bit_for_bit():
    def walk(**kw):
        env = gym.make("RemoteWireDrive-v0", domain_randomization=True, **kw)
        obs, _ = env.reset(seed=11)
        out, rng = [obs], np.random.default_rng(0)
        for _ in range(60):
            obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
            out.append(np.append(obs, r))
            if term or trunc:
                break
        return np.concatenate(out)

    assert np.array_equal(walk(), walk(design=RobotDesign()))


def test_design_as_a_dict_or_a_json_file_runs_the_env(tmp_path):
    d = {"thigh_length": 0.14, "shank_length": 0.14}
    (tmp_path / "d.json").write_text(json.dumps(d))
    for given in (d, str(tmp_path / "d.json")):
        env = gym.make("RemoteWireDrive-v0", design=given)
        env.reset(seed=0)
        env.step(np.zeros(env.action_space.shape))
        assert env.unwrapped.config.design == RobotDesign(**d)


def test_longer_legs_are_in_the_model_and_the_plan():
    d = RobotDesign(thigh_length=0.15, shank_length=0.14)
    m = design_model(d, "floor")
    shank = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "front_left_shank")
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "front_left_foot")
    assert m.body_pos[shank, 0] == 0.15
    assert m.geom_pos[foot, 0] == 0.14
    plan = d.plan()
    stance = plan.foot_front[plan.front_in_stance]
    # the planned stance foot is on the ground plane by the new leg's kinematics
    assert np.allclose(kin.fk(plan.q_front[plan.front_in_stance], (0.15, 0.14)), stance)
    assert np.allclose(stance[:, 1], -0.2, atol=1e-9)


def test_a_wider_body_moves_the_shoulders_and_the_torso_box():
    m0, m1 = load_model("floor"), design_model(RobotDesign(body_width=0.23), "floor")
    b = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, "front_left_thigh")
    assert m1.body_pos[b, 1] - m0.body_pos[b, 1] == pytest.approx(0.03)
    g = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_GEOM, "torso_box")
    assert m1.geom_size[g, 1] - m0.geom_size[g, 1] == pytest.approx(0.03)


def test_a_deeper_ground_plane_starts_the_torso_higher():
    d = RobotDesign(ground_depth=0.22)
    env = gym.make("RemoteWireDrive-v0", design=d).unwrapped
    env.reset(seed=0)
    torso = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, "torso")
    assert env.data.xpos[torso, 2] == pytest.approx(0.232, abs=1e-6)


def test_design_owns_the_masses_and_drum_of_the_physics():
    cfg = EnvConfig(design=RobotDesign(body_mass=0.7, drum_radius=0.035))
    assert cfg.physics.body_mass == 0.7 and cfg.physics.drum_radius == 0.035


def test_physics_that_contradicts_the_design_is_refused_by_name():
    with pytest.raises(ValueError, match="body_mass"):
        EnvConfig(design=RobotDesign(body_mass=0.7), physics=PhysicsParams(body_mass=0.5))


def test_design_roundtrips_through_the_env_config():
    cfg = EnvConfig(design=RobotDesign(tether_link_length=0.2))
    back = EnvConfig.from_dict(json.loads(json.dumps(cfg.to_dict())))
    assert back.design == cfg.design and back.physics == cfg.physics


def test_legs_that_collide_are_refused_naming_body_length():
    with pytest.raises(ValueError, match="body_length"):
        build(RobotDesign(body_length=0.16), room=False)


def test_a_ground_plane_out_of_reach_is_refused_naming_ground_depth():
    with pytest.raises(ValueError, match="ground_depth"):
        build(RobotDesign(thigh_length=0.09, shank_length=0.09, ground_depth=0.2), room=False)


def test_a_swing_foot_through_the_ground_is_refused_naming_the_gait():
    # the paper's G, q0 on a shallower plane drag the coupled swing foot under it
    with pytest.raises(ValueError, match="swing foot"):
        build(RobotDesign(ground_depth=0.15), room=False)


def test_a_short_chain_is_refused_naming_tether_link_length():
    with pytest.raises(ValueError, match="tether_link_length"):
        build(RobotDesign(tether_link_length=0.09))


def test_a_drum_too_large_for_the_spring_is_refused_naming_drum_radius(monkeypatch):
    import rwd_env.design as design

    monkeypatch.setattr(design, "SAFE_TENSION_FRACTION", 0.05)
    with pytest.raises(ValueError, match="drum_radius"):
        design.check(RobotDesign(drum_radius=0.06))


def test_a_joint_range_the_chain_cannot_start_in_is_refused_by_name():
    with pytest.raises(ValueError, match="tether_joint_range"):
        build(RobotDesign(tether_joint_range=1.0), room=False)


def test_the_chain_generator_rebuilds_the_scene_files_seven_links():
    """The generator that nests another link count gives, for the paper's 7, the scene
    file's model: every array equal to 1e-7 (the file's motor unit position is written
    to 6 decimals, so its torso sits 5e-8 m off the origin)."""
    a = model_arrays(design_model(RobotDesign()))
    b = model_arrays(design_model(RobotDesign(), generated_chain=True))
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].shape == b[k].shape, k
        assert np.allclose(a[k], b[k], rtol=1e-6, atol=1e-7, equal_nan=True), k


def _tether(model):
    from rwd_env.tether import is_yaw, joint_names

    return joint_names(model), is_yaw(model)


def test_a_nine_link_chain_has_nine_joints_on_the_papers_axes_repeated_from_the_torso():
    m = design_model(RobotDesign(tether_link_count=9))
    joints, yaw = _tether(m)
    assert len(joints) == 9 and joints[-1] == "rwd_joint_9"
    assert "".join("z" if y else "y" for y in yaw) == "yzzyyzzyz"  # the paper's at the torso


def test_a_nine_link_chain_starts_the_torso_where_the_papers_does():
    from rwd_env.tether import chain_length

    paper, nine = load_model("floor"), design_model(RobotDesign(tether_link_count=9))

    def torso_pose(m):
        d = mujoco.MjData(m)
        d.qpos[:] = m.key_qpos[0]
        mujoco.mj_kinematics(m, d)
        t = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        return d.xpos[t].copy(), d.xquat[t].copy()

    (p0, q0), (p1, q1) = torso_pose(paper), torso_pose(nine)
    assert np.allclose(p0, p1, atol=1e-7) and np.allclose(q0, q1, atol=1e-9)
    assert chain_length(nine) == pytest.approx(chain_length(paper) + 2 * 0.174, abs=1e-12)


def test_a_nine_link_chain_is_laid_as_the_papers_s_curve_summing_to_zero():
    """Its yaw joints from the torso end 9, 7, 6, 3, 2 at +a, -a, -a, +a and 0 (an odd
    count: the one nearest the outlet straight), a = 1.1 rad of the default lay; its
    pitch joints at 0."""
    m = design_model(RobotDesign(tether_link_count=9))
    joints, _ = _tether(m)
    qadr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in joints]
    assert m.key_qpos[0, qadr].tolist() == [0, 0, 1.1, 0, 0, -1.1, -1.1, 0, 1.1]


def test_a_nine_link_randomised_walk_perturbs_only_its_yaw_joints():
    env = gym.make("RemoteWireDrive-v0", domain_randomization=True,
                   design={"tether_link_count": 9}).unwrapped
    env.reset(seed=3)
    _, yaw = _tether(env.core.models[0])
    start, home = env.core.sim.rwd_angles()[0], env.core.home[env.core.sim.rwd_qadr]
    assert len(start) == 9
    assert np.all(start[~yaw] == home[~yaw]) and np.all(start[yaw] != home[yaw])
    for _ in range(30):
        obs, r, term, trunc, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(r) and not term


def test_a_chain_too_short_to_walk_on_is_refused_naming_tether_link_count():
    with pytest.raises(ValueError, match="tether_link_count = 5"):
        build(RobotDesign(tether_link_count=5))


@pytest.mark.parametrize("n", [2, 13, 7.0, True])
def test_a_link_count_outside_its_range_or_not_an_int_is_refused_by_name(n):
    with pytest.raises(ValueError, match="tether_link_count"):
        RobotDesign(tether_link_count=n)


@pytest.mark.parametrize("bad", [{"thigh_length": 0.01}, {"body_mass": float("nan")},
                                 {"G_front": [[1.0, 0.0], [0.0, 0.0]]}, {"wheel": 1}])
def test_bad_design_fields_are_refused_by_name(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        load_design(bad)


def test_reoptimised_gait_is_eq3s_optimum_for_the_geometry():
    from rwd_env.gait import optimise_design

    d = RobotDesign(thigh_length=0.14, shank_length=0.14, reoptimise_gait=True)
    g = d.gait_design()
    want = optimise_design(d.foot_path()).design
    assert np.array_equal(g.G_front, want.G_front) and np.array_equal(g.q0_back, want.q0_back)


def test_design_changes_lists_only_what_differs():
    assert RobotDesign().changes() == {}
    assert RobotDesign(foot_radius=0.015).changes() == {"foot_radius": 0.015}


# ---- the search ------------------------------------------------------------------------
def test_design_search_writes_trials_and_front_and_resumes(tmp_path):
    from rwd_env.experiments import design_search as ds

    out = tmp_path / "ds"
    args = ["--robots", "1", "--out", str(out), "--no-video", "--no-progress"]
    assert ds.main(["--trials", "2", *args]) == 0
    first = json.loads((out / "design_search.json").read_text())
    assert len(first["trials"]) == 2
    assert first["trials"][0]["params"] == ds.paper_params()  # the paper's design first
    assert ds.main(["--trials", "3", *args]) == 0  # resumed: one more, none lost
    second = json.loads((out / "design_search.json").read_text())
    assert len(second["trials"]) == 3
    assert second["trials"][:2] == first["trials"]
    done = [t for t in second["trials"] if t["state"] == "COMPLETE"]
    assert set(second["pareto"]) <= {t["number"] for t in done}
    assert all(len(t["values"]) == 3 for t in done)
    assert (out / "pareto.png").is_file() and (out / "design_search.md").is_file()


def test_design_trials_keep_the_walks_a_fresh_walk_of_their_design_gives(tmp_path):
    """The report's path figure reads the walks each trial kept: the paper's trial (the
    first) keeps exactly the thinned paths of its design walked again on the same robot,
    and the report's JSON does not carry them among the trial's figures."""
    import optuna

    from rwd_env.evaluation import VALIDATION_SEED
    from rwd_env.experiments import design_search as ds

    assert ds.main(["--trials", "1", "--robots", "1", "--out", str(tmp_path), "--no-video",
                    "--no-progress"]) == 0
    study = optuna.load_study(study_name=ds.STUDY, storage=ds.storage_of(None, tmp_path))
    kept = study.trials[0].user_attrs[ds.PATHS_ATTR]
    again = ds.thinned(ds.score(RobotDesign(), [VALIDATION_SEED])["paths"])
    assert kept == again and len(kept) == 1
    res = json.loads((tmp_path / "design_search.json").read_text())
    assert ds.PATHS_ATTR not in res["trials"][0]["figures"]


def test_thinned_paths_keep_one_point_in_path_every_and_the_last():
    from rwd_env.experiments.design_search import PATH_EVERY as K
    from rwd_env.experiments.design_search import thinned

    n = 2 * K + 3
    walk = np.stack([np.arange(n), np.zeros(n)], axis=1) / 1e3  # 1 mm a step
    (kept,) = thinned([walk])
    assert [round(p[0] * 1e3) for p in kept] == [0, K, 2 * K, n - 1]


def test_design_test_pairs_the_chosen_design_with_the_papers_and_saves_it(tmp_path):
    from rwd_env.experiments import design_search as ds

    args = ["--robots", "1", "--out", str(tmp_path), "--no-video", "--no-progress"]
    assert ds.main(["--trials", "2", *args]) == 0
    assert ds.main(["--test", "0", "--test-robots", "2", "--out", str(tmp_path)]) == 0
    r = json.loads((tmp_path / "test_0.json").read_text())
    # trial 0 is the paper's design: paired with itself, every difference is exactly 0
    assert r["paired"]["free_speed_cm_s"]["diff_mean"] == 0.0
    assert load_design(tmp_path / "design_0.json") == RobotDesign()


def test_design_search_refuses_another_robot_count_for_a_study(tmp_path):
    from rwd_env.experiments import design_search as ds

    args = ["--out", str(tmp_path), "--no-video", "--no-progress", "--trials", "1"]
    assert ds.main(["--robots", "1", *args]) == 0
    assert ds.main(["--robots", "2", *args]) == 2


def test_compare_policies_pairs_two_evaluations_on_the_same_seeds(tmp_path):
    from rwd_env.experiments import design_search as ds

    def ep(seed, speed):
        return {"seed": seed, **{m: 0.1 for m in ds.COMPARED}, "free_speed_cm_s": speed}

    def write(d, name, speeds, ol):
        d.mkdir()
        (d / "eval.json").write_text(json.dumps({
            "split": "test", "first_seed": 900000, "episodes": 2, "command": f"eval {name}",
            "per_episode": {"open_loop/randomized": [ep(900000, ol), ep(900001, ol)],
                            f"{name}/randomized": [ep(900000, speeds[0]),
                                                   ep(900001, speeds[1])]}}))

    write(tmp_path / "a", "floor_design", (3.0, 5.0), 2.0)
    write(tmp_path / "b", "floor", (1.0, 2.0), 1.0)
    r = ds.compare_policies(tmp_path / "a", tmp_path / "b", tmp_path / "out")
    assert r["paired"]["free_speed_cm_s"]["design_policy"]["diff_mean"] == 2.5
    assert r["paired"]["free_speed_cm_s"]["design_open_loop"]["ratio_of_means"] == 2.0
    assert (tmp_path / "out" / "policy.md").is_file()


def test_chain_links_pairs_each_count_with_the_papers_chain_and_reports_refusals(tmp_path):
    from rwd_env.experiments.chain_links import run

    res = run([5, 8], robots=2, seed0=500000, out=tmp_path)
    by = {r["links"]: r for r in res["counts"]}
    assert sorted(by) == [5, 7, 8]
    assert "tether_link_count = 5" in by[5]["refused"]
    assert by[8]["axes"] == "zzyyzzyz" and "paired" in by[8] and "paired" not in by[7]
    assert len(by[8]["lay"]) == 8 + 1  # each link's start and the torso
    saved = json.loads((tmp_path / "chain_links.json").read_text())
    assert [r["links"] for r in saved["counts"]] == [7, 5, 8]
    assert (tmp_path / "chain_links.md").exists() and (tmp_path / "chain_links.png").exists()
