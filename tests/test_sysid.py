"""System identification from runner logs: known truth recovered, bad input refused."""

import json
from pathlib import Path

import numpy as np
import pytest

from rwd_env import sysid
from rwd_env.deploy import cli
from rwd_env.experiments.sysid_truth import TOLERANCE, draw_truth
from rwd_env.params import PhysicsParams, load_physics


@pytest.fixture(scope="module")
def truth_log(tmp_path_factory):
    """An 8 s open-loop midair log of known physics over the emulated bus."""
    d = tmp_path_factory.mktemp("sysid")
    truth = draw_truth(5)
    (d / "truth.json").write_text(json.dumps(truth.to_dict()))
    rc = cli.main(["sim", "--open-loop", "--duration", "8", "--task", "midair", "--physics",
                   str(d / "truth.json"), "--log", str(d / "log.jsonl")])
    assert rc == 0
    return d, truth


@pytest.fixture(scope="module")
def fitted(truth_log):
    d, truth = truth_log
    assert sysid.main([str(d / "log.jsonl"), "--out", str(d / "params.json")]) == 0
    return load_physics(d / "params.json"), truth, d


def test_known_truth_latency_within_10_ms(fitted):
    """The command latency comes back within 10 ms."""
    fit, truth, _ = fitted
    assert abs(fit.command_latency - truth.command_latency) <= TOLERANCE["command_latency_s"]


def test_known_truth_series_stiffness_within_25_percent(fitted):
    """Servo and wire in series come back within 25 %."""
    fit, truth, _ = fitted
    assert abs(fit.series_stiffness / truth.series_stiffness - 1) <= 0.25


def test_known_truth_efficiency_within_0_05(fitted):
    """The transmission efficiency comes back within 0.05."""
    fit, truth, _ = fitted
    assert abs(fit.efficiency - truth.efficiency) <= 0.05


def test_known_truth_tying_errors_closer_than_half_their_norm(fitted):
    """|fitted - truth| <= 0.5 |truth| for the 8 tying errors."""
    fit, truth, _ = fitted
    t, f = np.array(truth.tying_error), np.array(fit.tying_error)
    assert np.linalg.norm(f - t) <= 0.5 * np.linalg.norm(t)


def test_output_loads_wherever_physics_does(fitted):
    """The params file (fit report inside) builds an env and reports each value's std."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    fit, _, d = fitted
    raw = json.loads((d / "params.json").read_text())
    env = gym.make("RemoteWireDriveMidair-v0", physics=raw).unwrapped
    assert env.config.physics == fit
    rep = raw["sysid"]["fitted"]
    assert {"command_latency", "servo_stiffness", "wire_stiffness", "efficiency"} <= set(rep)
    assert all(np.isfinite(v["std"]) and isinstance(v["determined"], bool)
               for v in rep.values())
    assert (d / "params_fit.png").is_file()


def _bad(tmp_path: Path, text: str) -> tuple[int, Path]:
    log = tmp_path / "bad.jsonl"
    log.write_text(text)
    out = tmp_path / "out.json"
    return sysid.main([str(log), "--out", str(out)]), out


def test_output_gives_the_retie_advice_of_the_fitted_tying_errors(fitted):
    """robot.json's retie_mm: one entry per wire end, the advice for the fitted tying
    errors (rwd_env.corrections.retie_advice)."""
    from rwd_env.corrections import retie_advice, wire_ends

    fit, _, d = fitted
    raw = json.loads((d / "params.json").read_text())
    assert sorted(raw["retie_mm"]) == sorted(wire_ends())
    assert raw["retie_mm"] == pytest.approx(retie_advice(fit.tying_error), abs=1e-12)
    fitted_te = raw["sysid"]["fitted"]
    assert raw["sysid"]["retie_undetermined_joints"] == [
        i for i in range(8) if not fitted_te[f"tying_error_{i}"]["determined"]]


def test_stage_2_keeps_the_latency_with_the_lowest_posterior_cost(fitted):
    """Stage 2 ran at the latency found and one sim step either side; the fit kept the
    candidate with the lowest objective (before the final latency refinement)."""
    fit, _, d = fitted
    rep = json.loads((d / "params.json").read_text())["sysid"]
    cands = rep["latency_candidates"]
    lats = sorted(c["command_latency"] for c in cands)
    assert len(cands) >= 2
    assert np.allclose(np.diff(lats), fit.sim_dt)
    best = min(cands, key=lambda c: c["objective"])
    assert rep["fitted"]["command_latency"]["value"] == pytest.approx(
        best["command_latency"], abs=3 * fit.sim_dt + 1e-12)


def test_empty_log_refused(tmp_path, capsys):
    """An empty log: exit 2 naming the file, nothing written."""
    rc, out = _bad(tmp_path, "")
    assert rc == 2 and "empty" in capsys.readouterr().err and not out.exists()


def test_truncated_log_refused_naming_the_line(truth_log, tmp_path, capsys):
    """A log cut in the middle of a line: exit 2 naming file:line, nothing written."""
    text = (truth_log[0] / "log.jsonl").read_text()
    rc, out = _bad(tmp_path, text[: len(text) // 2])
    err = capsys.readouterr().err
    assert rc == 2 and "bad.jsonl:" in err and "truncated" in err and not out.exists()


def test_log_without_end_record_refused(truth_log, tmp_path, capsys):
    """A log whose run never ended (no end record): exit 2, nothing written."""
    lines = (truth_log[0] / "log.jsonl").read_text().splitlines()
    rc, out = _bad(tmp_path, "\n".join(lines[:-1]) + "\n")
    assert rc == 2 and "no end record" in capsys.readouterr().err and not out.exists()


def test_foreign_log_refused(tmp_path, capsys):
    """JSON lines that are not a runner log: exit 2 naming line 1."""
    rc, out = _bad(tmp_path, '{"t": 0, "x": 1}\n{"t": 1, "x": 2}\n')
    err = capsys.readouterr().err
    assert rc == 2 and "bad.jsonl:1" in err and "not a rwd-env runner log" in err


def test_log_of_another_motor_configuration_refused(truth_log, tmp_path, capsys):
    """A log from another drum radius: exit 2 naming the differing key."""
    lines = (truth_log[0] / "log.jsonl").read_text().splitlines()
    head = json.loads(lines[0])
    head["header"]["motor_config"]["drum_radius"] = 0.025
    rc, out = _bad(tmp_path, "\n".join([json.dumps(head), *lines[1:]]) + "\n")
    err = capsys.readouterr().err
    assert rc == 2 and "different motor configuration" in err and "drum_radius" in err


@pytest.mark.parametrize("bad, key", [({"no_such_field": 1.0}, "no_such_field"),
                                      ({"efficiency": 1.5}, "efficiency")])
def test_base_params_with_unknown_key_or_out_of_range_refused(truth_log, tmp_path, capsys,
                                                              bad, key):
    """A params file with an unknown key or an out-of-range value: exit 2 naming it."""
    base = tmp_path / "base.json"
    base.write_text(json.dumps(bad))
    out = tmp_path / "out.json"
    rc = sysid.main([str(truth_log[0] / "log.jsonl"), "--out", str(out), "--base", str(base)])
    err = capsys.readouterr().err
    assert rc == 2 and key in err and "base.json" in err and not out.exists()


def test_training_config_physics_file_key(tmp_path):
    """A training config's top-level physics: file reaches the env config."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "training"))
    import train

    p = PhysicsParams(wire_stiffness=3.3e4)
    (tmp_path / "p.json").write_text(json.dumps(p.to_dict()))
    cfg = tmp_path / "c.yaml"
    cfg.write_text("env_id: RemoteWireDriveMidair-v0\ntotal_timesteps: 64\nn_envs: 2\n"
                   "physics: p.json\nppo:\n  n_steps: 32\n  batch_size: 32\n  n_epochs: 1\n"
                   "eval:\n  freq: 1000000\n  episodes: 1\n")
    rc = train.main(["--config", str(cfg), "--run-name", "phys", "--results-dir",
                     str(tmp_path / "r"), "--policies-dir", str(tmp_path / "p"),
                     "--no-progress"])
    assert rc == 0
    env_cfg = json.loads((tmp_path / "p/phys/env_config.json").read_text())
    assert env_cfg["physics"]["wire_stiffness"] == 3.3e4


# ---- the validation over robots drawn from the randomisation ranges -------------------
def test_validation_scores_each_tying_error_against_its_own_tolerance():
    """A tying error counts as met within 0.5 |truth| or 0.01 rad, joint by joint."""
    from dataclasses import replace

    from rwd_env.experiments.sysid_validation import errors

    truth = replace(PhysicsParams(), tying_error=(0.1, -0.1, 0.004, 0.0, 0.02, 0.02, 0, 0))
    fit = replace(PhysicsParams(), tying_error=(0.149, -0.16, 0.013, -0.011, 0.031, 0.02, 0, 0))
    report = {"fitted": {k: {"determined": True} for k in
                         ("command_latency", "wire_stiffness", "efficiency",
                          *(f"tying_error_{i}" for i in range(8)))}}
    e = errors(truth, fit, report)["tying_error"]
    assert e["met_per_joint"] == [True, False, True, False, False, True, True, True]


@pytest.fixture(scope="module")
def drawn_fit(tmp_path_factory):
    """The first robot of the validation's draw, identified from its 12 s midair log."""
    from rwd_env.experiments.sysid_validation import draw_truths, errors, identify_truth

    name, truth = draw_truths(1, 2026)[0]
    fit, report = identify_truth(truth, tmp_path_factory.mktemp("validation"))
    return errors(truth, fit, report)


def test_drawn_robot_latency_stiffness_and_efficiency_are_identified(drawn_fit):
    """On a robot drawn from the ranges (masses, friction, damping unknown to the fit) the
    latency, series stiffness and efficiency are within the issue's tolerances."""
    from rwd_env.experiments.sysid_validation import TOLERANCE

    for k, tol in TOLERANCE.items():
        assert drawn_fit[k]["error"] <= tol, (k, drawn_fit[k])


def test_drawn_robot_tying_errors_are_identified(drawn_fit):
    """Every tying error within max(0.5 |truth|, 0.01 rad) of the truth, now that the leg
    masses are fitted beside them (held at nominal, this robot's were all wrong)."""
    assert all(drawn_fit["tying_error"]["met_per_joint"])


def test_a_value_on_its_bound_is_reported_undetermined_with_its_posterior():
    """A tying error the fit left on its +-0.25 rad bound is at_bound and determined:
    false even with a small standard deviation; a value inside is determined; each
    carries its Gaussian posterior."""
    from rwd_env import sysid

    theta = sysid._theta_of(PhysicsParams())
    theta[sysid.STAGE2.index("tying_error_3")] = sysid.BOUNDS["tying_error_3"][1]
    s2 = {"theta": theta, "prior_std": np.array([sysid.PRIOR_STD[n] for n in sysid.STAGE2])}
    values = {"tying_error_2": (0.01, 0.002), "tying_error_3": (0.25, 0.002)}
    r = sysid.report_values(values, s2, PhysicsParams())
    assert r["tying_error_2"]["determined"] and not r["tying_error_2"]["at_bound"]
    assert r["tying_error_3"]["at_bound"] and not r["tying_error_3"]["determined"]
    assert r["tying_error_3"]["posterior"] == {"kind": "gaussian", "mean": 0.25, "std": 0.002}


def test_the_log_records_its_walking_scale_and_the_fit_reports_it(fitted):
    """The runner log's header carries the gait's walking scale (here the default 1.0) and
    the identification reports it beside the fit (below CALIBRATION_WALKING_SCALE the CLI
    warns that the tying errors trade against the leg masses)."""
    _, _, d = fitted
    assert sysid.read_log(d / "log.jsonl").walking_scale == 1.0
    report = json.loads((d / "params.json").read_text())["sysid"]
    assert report["log_walking_scale"] == 1.0 < sysid.CALIBRATION_WALKING_SCALE
