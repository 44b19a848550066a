"""The floor bound as a teacher: the labelled walks and the fitted student."""

import json
from pathlib import Path

import numpy as np
import pytest

from rwd_env.distill import Distiller, fit_student, load_data
from rwd_env.envs.config import EnvConfig
from rwd_env.evaluation import Controller, rollout
from rwd_env.mpc import PredictiveSampling

REPO = Path(__file__).resolve().parents[1]
BASE = REPO / "policies" / "floor_ppo"  # distill.py's default base
SEEDS = [200000, 200001]


def _base_config() -> EnvConfig:
    return EnvConfig.from_dict(json.loads((BASE / "env_config.json").read_text()))


def _teacher(**kw) -> PredictiveSampling:
    cfg = _base_config()
    return PredictiveSampling(residual_scale=cfg.residual_scale,
                              gait_modulation=cfg.gait_modulation, samples=3, horizon=4,
                              knots=2, replan_every=2, **kw)


def _walk(ctrl, steps=6):
    cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
    return rollout(cfg, steps, seeds=SEEDS, controller=ctrl)


class _Recording(Controller):
    """A controller whose actions are remembered (to compare with what ran)."""

    def __init__(self, inner):
        self.inner, self.name, self.seen = inner, inner.name, []

    def env_kwargs(self):
        return self.inner.env_kwargs()

    def bind(self, core):
        self.inner.bind(core)

    def act(self, obs, act_dim):
        a = np.asarray(self.inner.act(obs, act_dim))
        self.seen.append(a.copy())
        return a


def test_with_beta_one_the_teacher_s_actions_run_and_every_step_is_labelled():
    d = Distiller(_teacher(), _base_config())
    r = _walk(d)
    data = d.data()
    assert len(data["obs"]) == sum(e["steps"] for e in r["episodes"])
    np.testing.assert_array_equal(data["executed"], data["teacher"])


def test_the_teacher_labels_the_student_s_walk_with_beta_zero():
    student = _Recording(Controller(BASE))
    d = Distiller(_teacher(), _base_config(), student=student, beta=0.0)
    _walk(d)
    data = d.data()
    ran = np.concatenate([a[data["robot"][data["step"] == k]]
                          for k, a in enumerate(student.seen)])
    np.testing.assert_array_equal(data["executed"], ran)
    assert not np.allclose(data["executed"], data["teacher"])


def test_dart_noise_moves_the_walk_and_leaves_the_labels_the_teacher_s():
    t = _Recording(_teacher())
    d = Distiller(t, _base_config(), action_noise=0.2)
    _walk(d)
    data = d.data()
    labels = np.concatenate([np.clip(a[data["robot"][data["step"] == k]], -1, 1)
                             for k, a in enumerate(t.seen)])
    np.testing.assert_array_equal(data["teacher"], labels)
    diff = data["executed"] - data["teacher"]
    assert 0.1 < diff.std() < 0.3 and np.all(np.abs(data["executed"]) <= 1.0)


def test_the_distiller_records_the_student_s_observation():
    d = Distiller(_teacher(), _base_config())
    _walk(d, steps=2)
    vn = Controller(BASE).vn
    assert d.data()["obs"].shape[1] == vn.obs_rms.mean.shape[0]


def test_the_distiller_refuses_bad_settings_by_name():
    with pytest.raises(ValueError, match="beta"):
        Distiller(_teacher(), _base_config(), beta=1.5)
    with pytest.raises(ValueError, match="needs a student"):
        Distiller(_teacher(), _base_config(), beta=0.5)
    other = PredictiveSampling(residual_scale=0.005, gait_modulation=True, samples=3,
                               horizon=4, replan_every=2)
    with pytest.raises(ValueError, match="residual_scale"):
        Distiller(other, _base_config())
    from rwd_env.mpc import CommandSampling

    with pytest.raises(ValueError, match="commands"):  # and the modulation's scale
        Distiller(CommandSampling(samples=3, horizon=4, replan_every=2), _base_config())
    with pytest.raises(ValueError, match="action_noise"):
        Distiller(_teacher(), _base_config(), action_noise=-0.1)
    with pytest.raises(RuntimeError, match="recorded nothing"):
        Distiller(_teacher(), _base_config()).data()


def _synthetic(tmp_path, n_walks=12, steps=40, seed=0):
    """npz files like collect's whose labels are a fixed linear map of the observation."""
    vn = Controller(BASE).vn
    dim = vn.obs_rms.mean.shape[0]
    rng = np.random.default_rng(seed)
    w = rng.standard_normal((dim, 6)) * 0.05
    obs = rng.standard_normal((n_walks * steps, dim)).astype(np.float32)
    act = np.clip(np.tanh(obs @ w), -1, 1).astype(np.float32)
    robot = np.repeat(np.arange(n_walks), steps).astype(np.int32)
    step = np.tile(np.arange(steps), n_walks).astype(np.int32)
    p = tmp_path / "d.npz"
    np.savez(p, obs=obs, teacher=act, executed=act, robot=robot, step=step,
             seeds=np.arange(200000, 200000 + n_walks))
    return p, obs, act


def test_the_fitted_student_is_a_policy_directory_that_follows_its_labels(tmp_path):
    p, obs, act = _synthetic(tmp_path)
    rec = fit_student(BASE, load_data([p]), tmp_path / "s", seed=0, epochs=30)
    assert rec["held_mse"] < 0.5 * rec["held_mse_zero_action"]
    student = Controller(tmp_path / "s")
    err = np.mean((student.act(obs, 6) - act) ** 2)
    assert err < 0.5 * np.mean(act ** 2)
    assert json.loads((tmp_path / "s" / "distill.json").read_text())["best_epoch"] >= 1


def test_fitting_refuses_data_of_another_observation(tmp_path):
    p = tmp_path / "bad.npz"
    np.savez(p, obs=np.zeros((20, 3), np.float32), teacher=np.zeros((20, 6), np.float32),
             robot=np.repeat(np.arange(2), 10).astype(np.int32),
             step=np.tile(np.arange(10), 2).astype(np.int32), seeds=np.arange(2))
    with pytest.raises(ValueError, match="observations have 3 entries"):
        fit_student(BASE, load_data([p]), tmp_path / "s")


def test_collect_refuses_validation_and_test_seeds():
    import subprocess
    import sys

    for seed in (500000, 899990):
        r = subprocess.run([sys.executable, str(REPO / "training" / "distill.py"), "collect",
                            "--robots", "20", "--seed", str(seed), "--out", "/dev/null"],
                           capture_output=True, text=True)
        assert r.returncode == 2 and "overlap" in r.stderr


def test_an_ignored_piece_does_not_move_the_student_s_action(tmp_path):
    from rwd_env.envs import observation_layout

    p, obs, _ = _synthetic(tmp_path)
    fit_student(BASE, load_data([p]), tmp_path / "s", seed=0, epochs=3,
                ignore=("previous_action", "action_history"))
    student = Controller(tmp_path / "s")
    changed = obs.copy()
    for piece in observation_layout(_base_config()):
        if piece["name"] in ("previous_action", "action_history"):
            changed[:, piece["start"]:piece["stop"]] += 5.0
    np.testing.assert_array_equal(student.act(obs, 6), student.act(changed, 6))


def test_fitting_refuses_an_unknown_piece_to_ignore_by_name(tmp_path):
    p, _, _ = _synthetic(tmp_path, n_walks=4, steps=5)
    with pytest.raises(ValueError, match="no observation piece"):
        fit_student(BASE, load_data([p]), tmp_path / "s", ignore=("previus_action",))


def test_the_report_gives_each_student_s_data_and_paired_ratios(tmp_path):
    import subprocess
    import sys

    stud = tmp_path / "students" / "s9"
    stud.mkdir(parents=True)
    (stud / "distill.json").write_text(json.dumps({
        "data": ["runs/distill/d0.npz"], "ignore": ["previous_action"], "held_mse": 0.05,
        "held_mse_by_file": [0.05], "held_mse_mean_action": 0.27}))
    (tmp_path / "d0.json").write_text(json.dumps({
        "beta": 1.0, "student": None, "action_noise": 0.3,
        "teacher": {"lateral_weight": 0.0}, "walks": [{}, {}]}))
    eps = [{"peak_tension_N": t} for t in (100.0, 130.0)]
    stats = {k: {"mean": 1.0, "ci95": 0.1} for k in ("fell", "abs_lateral_m", "walk_cost")}
    paired = {k: {"ratio_of_means": v} for k, v in (
        ("free_speed_cm_s", 2.0), ("roll_rms_rad", 0.5), ("pitch_rms_rad", 0.75),
        ("drag_fraction", 1.25))}
    (tmp_path / "eval.json").write_text(json.dumps({
        "command": "evaluate", "split": "validation", "first_seed": 500000, "episodes": 2,
        "machine": "m", "paired": {"s9/randomized": paired},
        "summary": {"s9/randomized": stats}, "per_episode": {"s9/randomized": eps}}))
    out = tmp_path / "r.md"
    r = subprocess.run([sys.executable, str(REPO / "training" / "distill.py"), "report",
                        "--eval", str(tmp_path / "eval.json"), "--students", str(stud),
                        "--data-dir", str(tmp_path), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    row = [x for x in out.read_text().splitlines() if x.startswith("| `s9`")][0]
    assert "d0: teacher, noise 0.3, 2 walks, held-out MSE 0.050" in row
    assert "| 2.00x | 0.50x | 0.75x | 1.25x | 1.00 | 1 | 130 |" in row


def test_the_bound_check_names_a_robot_where_the_bound_is_not_below(tmp_path):
    import sys

    from rwd_env.mpc import OPEN_LOOP_REFS

    sys.path.insert(0, str(REPO / "training"))
    from distill import bound_checks

    fig = dict(OPEN_LOOP_REFS, fell=0.0, peak_tension_N=60.0)
    bound = tmp_path / "b.json"
    bound.write_text(json.dumps({"robots": [
        {"seed": s, "open_loop": dict(fig, cost=3.0), "mpc": dict(fig, cost=0.5),
         "mpc_2x_samples": dict(fig, cost=c)} for s, c in ((1, 0.1), (2, 0.6))]}))
    ev = tmp_path / "e.json"
    ev.write_text(json.dumps({"per_episode": {
        "open_loop/randomized": [{"seed": 1, "walk_cost": 3.0}, {"seed": 2, "walk_cost": 3.0}],
        "p/randomized": [dict(fig, seed=1, walk_cost=0.2, free_speed_cm_s=1.0),
                         dict(fig, seed=2, walk_cost=0.4, free_speed_cm_s=1.0)]}}))
    lines = bound_checks(bound, [ev])
    row = [x for x in lines if "`p`" in x][0]
    assert "below `p`'s on 0 of 2 robots" in row
    assert "on seed 2 through" in row
    assert "the best of the bound's runs on each robot: 1 of 2" in row
    assert not any("`open_loop`" in x for x in lines)


def test_the_steering_bound_teaches_a_student_that_reads_the_command():
    """CommandSampling as the teacher of a commands=True student with its modulation
    scale: every recorded observation's command piece is the command the env drew for
    that robot at that step, the one the teacher walked to."""
    from rwd_env.envs import observation_layout
    from rwd_env.evaluation import still_walking
    from rwd_env.mpc import STEER_MODULATION, CommandSampling

    student = EnvConfig.from_dict({**json.loads((BASE / "env_config.json").read_text()),
                                   "commands": True, "modulation_scale": STEER_MODULATION})
    teacher = CommandSampling(samples=3, horizon=4, knots=2, replan_every=2)
    seen = []

    class _Seen(Distiller):
        def act(self, obs, act_dim):
            seen.append(self.core.command[still_walking(self.core, self._last)[0]].copy())
            return super().act(obs, act_dim)

    d = _Seen(teacher, student)
    _walk(d, steps=6)
    data = d.data()
    c = {p["name"]: p for p in observation_layout(student)}["command"]
    np.testing.assert_allclose(data["obs"][:, c["start"]:c["stop"]], np.concatenate(seen),
                               rtol=0, atol=1e-6)
    assert np.ptp(data["obs"][:, c["start"]], axis=0) > 0  # the robots' commands differ


def test_collect_with_the_command_teacher_refuses_a_base_without_commands(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, str(REPO / "training" / "distill.py"), "collect",
                        "--teacher", "command", "--base", str(BASE), "--robots", "1",
                        "--steps", "2", "--out", str(tmp_path / "d.npz")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "commands=False" in r.stderr


def test_collect_with_the_command_teacher_records_its_balance_weight(tmp_path):
    """--balance-weight 16 reaches the steering bound's CommandCost and the collection's
    JSON; without it the JSON holds CommandCost's own 0.25."""
    import subprocess
    import sys

    from rwd_env.mpc import CommandCost

    for extra, want in ((["--balance-weight", "16"], 16.0), ([], CommandCost().roll)):
        out = tmp_path / f"d{len(extra)}.npz"
        r = subprocess.run([sys.executable, str(REPO / "training" / "distill.py"), "collect",
                            "--teacher", "command", "--base",
                            str(REPO / "policies" / "floor_command_distilled"), "--robots", "1",
                            "--steps", "3", "--samples", "3", "--horizon", "4",
                            "--replan-every", "2", *extra, "--out", str(out)],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        assert json.loads(out.with_suffix(".json").read_text())["teacher"][
            "balance_weight"] == want


def test_collect_refuses_a_balance_weight_for_the_floor_teacher(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, str(REPO / "training" / "distill.py"), "collect",
                        "--base", str(BASE), "--balance-weight", "4", "--robots", "1",
                        "--steps", "2", "--out", str(tmp_path / "d.npz")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "it needs --teacher command" in r.stderr
