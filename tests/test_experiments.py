"""The experiment scripts' own logic: the pipeline's resumable identification cache and the
floor check's verdict."""

import json
from pathlib import Path

import numpy as np
import pytest

from rwd_env.evaluation import Controller
from rwd_env.experiments import pipeline_floor, pipeline_midair
from rwd_env.params import PhysicsParams
from rwd_env.sysid import CALIBRATION_WALKING_SCALE

REPO = Path(__file__).resolve().parents[1]
# a policy trained under a wire speed limit of its own (0.05 m/s, EnvConfig.wire_speed_limit)
GOALW = REPO / "results" / "goal_walk" / "wire_limit" / "policies" / "goalw_s11"


def test_identify_all_resumes_from_its_cache_and_redoes_a_changed_robot(tmp_path,
                                                                       monkeypatch):
    """Robots already in the cache (the same truth) are not identified again; a robot whose
    truth differs from the cached one is; the cache then holds every robot in order."""
    calls = []

    def fake(job):
        calls.append(job[0])
        return {"robot": job[0], "truth": job[1], "wall_s": 0.0,
                "log_walking_scale": CALIBRATION_WALKING_SCALE}

    monkeypatch.setattr(pipeline_midair, "identify_robot", fake)
    truths = pipeline_midair.draw_robots(3, seed=1)
    cache = tmp_path / "identified.json"
    first = pipeline_midair.identify_all(truths, cache, workers=1)
    assert calls == [0, 1, 2] and [e["robot"] for e in first] == [0, 1, 2]
    calls.clear()
    again = pipeline_midair.identify_all(truths, cache, workers=1)
    assert calls == [] and again == first
    truths[1] = PhysicsParams()
    pipeline_midair.identify_all(truths, cache, workers=1)
    assert calls == [1]
    saved = json.loads(cache.read_text())
    assert [e["robot"] for e in saved] == [0, 1, 2]
    assert PhysicsParams.from_dict(saved[1]["truth"]) == PhysicsParams()


def test_floor_check_calls_worse_only_an_interval_wholly_on_the_worse_side():
    """'higher' figures are worse only when the whole interval is below 0, 'lower' ones
    only when it is above 0; context figures never."""
    w = pipeline_floor._worse
    assert w("higher", -0.3, -0.1) and not w("higher", -0.3, 0.1)
    assert w("lower", 0.1, 0.3) and not w("lower", -0.1, 0.3)
    assert not w("closer to 0", 1.0, 2.0) and not w("context: the room", 1.0, 2.0)


# ---- goal walk (issue 28) -------------------------------------------------------------
class _CommandedOpenLoop(Controller):
    """A stand-in for a command-conditioned policy: the env options of one, zero action;
    it records the command slot of every observation it is given."""

    def __init__(self):
        from rwd_env.envs.config import EnvConfig

        super().__init__(None)
        self.name = "commanded_open_loop"
        self.cfg = EnvConfig(commands=True)
        self.seen = []

    def act(self, obs, act_dim):
        self.seen.append(obs[:, -2:].copy())
        return np.zeros((len(obs), act_dim), np.float32)


class _SlowClock(_CommandedOpenLoop):
    """A command policy (gait modulation on) that stops its gait clock: action -1 there."""

    def __init__(self):
        from rwd_env.envs.config import EnvConfig

        super().__init__()
        self.cfg = EnvConfig(commands=True, gait_modulation=True, modulation_scale=0.99)

    def act(self, obs, act_dim):
        a = np.zeros((len(obs), act_dim))
        a[:, 4] = -1.0
        return a


def test_commanded_controller_applies_the_clock_floor_to_robots_asked_forward():
    """walk_to with clock_floor 0.5: the robot asked forward gets the floor's clock action,
    the one asked to stop keeps the policy's -1; without the floor both keep it."""
    from rwd_env.experiments.goal_walk import CommandedController

    class Core:
        alive = np.array([True, True])
        config = _SlowClock().cfg

        def set_command(self, rows, cmd):
            pass

    cmd = np.array([[0.02, 0.0], [0.0, 0.0]])
    for floor, want in ((0.5, [(0.5 - 1.0) / 0.99, -1.0]), (None, [-1.0, -1.0])):
        ctrl = CommandedController(_SlowClock(), clock_floor=floor)
        ctrl.bind(Core())
        obs = np.zeros((2, ctrl.slot.stop))
        assert ctrl.walk_to(obs, cmd, 6)[:, 4] == pytest.approx(want, abs=1e-15)


def test_goal_walk_refuses_a_clock_floor_outside_the_modulations_range(tmp_path, capsys):
    """--clock-floor 3 (the policy's clock reaches 1.99 at most) is refused by name before
    any walk."""
    from rwd_env.experiments import goal_walk as gw

    with pytest.raises(SystemExit):
        gw.main(["--policy", str(REPO / "policies/floor_command_goal"), "--robots", "2",
                 "--clock-floor", "3", "--out", str(tmp_path / "gw")])
    assert "clock_floor must be a walking scale in [0.01, 1.99]" in capsys.readouterr().err
    assert not (tmp_path / "gw").exists()


def test_goal_walk_clock_floor_is_in_its_command_and_json(tmp_path):
    from rwd_env.experiments import goal_walk as gw

    out = tmp_path / "gw"
    assert gw.main(["--policy", str(REPO / "policies/floor_command_goal"), "--robots", "2",
                    "--seconds", "0.5", "--clock-floor", "0.5", "--out", str(out)]) == 0
    d = json.loads((out / "goal_walk.json").read_text())
    assert d["clock_floor"] == 0.5 and " --clock-floor 0.5 --seconds 0.5 " in d["command"]
    assert "walking scale 0.5 or faster" in (out / "goal_walk.md").read_text()


def test_a_policy_carrying_the_clock_floor_walks_as_the_flag_walks_it(tmp_path, monkeypatch):
    """The floor inside the policy's config (EnvConfig.clock_floor, applied by the env's
    action mapping) and the same floor from goal_walk's --clock-floor (applied by the
    controller) walk the same robots to the same ends, the policy stopping its clock (-1)
    throughout, so the floor acts on every forward step."""
    import shutil

    from rwd_env.evaluation import Controller
    from rwd_env.experiments import goal_walk as gw

    real = Controller.act

    def stalled(self, obs, act_dim):
        a = np.array(real(self, obs, act_dim), dtype=np.float64)
        if act_dim > 4:  # the policy's, not the open loop's walked beside it
            a[:, 4] = -1.0
        return a

    monkeypatch.setattr(Controller, "act", stalled)
    carried = tmp_path / "carried"
    shutil.copytree(REPO / "policies/floor_command_goal", carried)
    cfg = json.loads((carried / "env_config.json").read_text())
    (carried / "env_config.json").write_text(json.dumps({**cfg, "clock_floor": 0.5}))
    walks = []
    for policy, flag in ((REPO / "policies/floor_command_goal", ["--clock-floor", "0.5"]),
                         (carried, [])):
        out = tmp_path / policy.name
        assert gw.main(["--policy", str(policy), "--robots", "2", "--seconds", "2",
                        *flag, "--out", str(out)]) == 0
        walks.append(json.loads((out / "goal_walk.json").read_text())["robots"])
    assert [r["end"] for r in walks[0]] == [r["end"] for r in walks[1]]
    assert walks[0][0]["end"] != [0.0, 0.0]


def test_clock_figures_count_stopped_steps_the_longest_stop_and_a_stop_at_the_end():
    """Gait times of 150 running steps (rate 1), 30 stopped (rate 0.01), 20 running, 100
    stopped: 130 stopped steps (2.6 s), the longest 100 (2 s), stopped over the last 2 s;
    the same walk cut before its last stop ends running."""
    from rwd_env.experiments.clock_probe import clock_figures

    dt = 0.02
    rate = np.r_[np.ones(150), np.full(30, 0.01), np.ones(20), np.full(100, 0.01)]
    tau = np.cumsum(rate * dt)
    f = clock_figures(tau, 300, dt)
    assert f["clock_stopped_s"] == pytest.approx(2.6, abs=1e-9)
    assert f["longest_stop_s"] == pytest.approx(2.0, abs=1e-9)
    assert f["stopped_at_end"] is True
    g = clock_figures(tau, 200, dt)
    assert g["longest_stop_s"] == pytest.approx(0.6, abs=1e-9) and g["stopped_at_end"] is False


def test_clock_probe_walks_each_robot_with_and_without_the_floor(tmp_path):
    from rwd_env.experiments import clock_probe

    out = tmp_path / "cp"
    assert clock_probe.main(["--policy", str(REPO / "policies/floor_command_goal"),
                             "--robots", "2", "--seconds", "1", "--out", str(out)]) == 0
    d = json.loads((out / "clock_probe.json").read_text())
    assert [r["seed"] for r in d["own"]] == [r["seed"] for r in d["governed"]] == \
        [900000, 900001]
    assert all(r["clock_stopped_s"] == 0.0 for r in d["governed"])  # floor 0.5 > 0.05
    md = (out / "clock_probe.md").read_text()
    assert md.startswith(f"Regenerate: `{d['command']}`") and "| floor 0.5 |" in md


def test_goal_walk_feeds_the_operators_command_to_the_policy_and_records_each_robot():
    """Two robots for 3 s: goals lie ahead inside the room, the policy's observation
    carries the operator's command (zero before the tracker's first report at 0.1 s, then
    toward the goal: forward > 0), and each robot's row has the issue's keys."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    pol = _CommandedOpenLoop()
    res = gw.run(pol, 2, seed=500000, goal_seed=1, tracker=Tracker(), steps=150)
    rows = res["robots"]
    assert {"seed", "goal", "end", "error_m", "heading_error_rad", "fell",
            "time_s"} <= set(rows[0])
    for r in rows:
        assert gw.GOAL_NEAR * res["room_m"] <= r["goal"][0] <= gw.GOAL_FAR * res["room_m"]
        assert abs(r["goal"][1]) <= gw.GOAL_LATERAL
    seen = np.array(pol.seen)  # (steps, robots, 2)
    assert np.all(seen[:5] == 0.0) and np.all(seen[10:, :, 0] > 0.0)


@pytest.mark.parametrize("linger, ends", [(0.0, 1.0), (0.5, 1.5)])
def test_goal_walk_lingers_after_a_walk_settles(linger, ends):
    """Goals at the start, a 20 cm stop radius and the gait clock stopped: each robot is
    inside the stop radius from its first step, so it settles after SETTLE_S (1 s) and its
    walk ends ``linger`` s later."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    r = gw.run(_SlowClock(), 2, 500000, 2828, Tracker(), steps=200, stop_radius=0.2,
               operator={"slow_radius": 0.5}, goals=np.zeros((2, 2)), open_loop=False,
               linger=linger)
    assert [row["settled_s"] for row in r["robots"]] == pytest.approx([1.0, 1.0])
    assert [row["walk_s"] for row in r["robots"]] == pytest.approx([ends, ends])


def test_goal_walk_refuses_a_negative_linger():
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    with pytest.raises(ValueError, match="linger must be a finite number of seconds >= 0"):
        gw.run(_CommandedOpenLoop(), 2, 500000, 2828, Tracker(), steps=2, linger=-1.0)


def test_goal_walk_stop_hold_sets_the_envs_key_and_is_in_its_command_and_json(tmp_path):
    """--stop-hold walks the env with EnvConfig.stop_hold; the flag and --linger are in the
    report's command and its JSON; a policy without the gait clock is refused."""
    from rwd_env.experiments import goal_walk as gw

    ctrl = gw.CommandedController(_ModulatedCommandedOpenLoop(), stop_hold=True)
    assert ctrl.env_kwargs()["stop_hold"] is True
    with pytest.raises(ValueError, match="no gait modulation: stop_hold"):
        gw.CommandedController(_CommandedOpenLoop(), stop_hold=True)
    pdir = REPO / "policies" / "floor_command_goal"
    gw.main(["--policy", str(pdir), "--robots", "2", "--seconds", "0.1", "--stop-hold",
             "--linger", "2", "--out", str(tmp_path)])
    res = json.loads((tmp_path / "goal_walk.json").read_text())
    assert res["stop_hold"] is True and res["linger_s"] == 2.0
    assert res["command"].endswith(f"--stop-hold --linger 2 --seconds 0.1 --out {tmp_path}")
    assert "(`--stop-hold`)" in (tmp_path / "goal_walk.md").read_text()


def test_goal_walk_back_up_sets_the_envs_key_and_is_in_its_command_and_json(tmp_path):
    """--back-up 0.5 walks the env with EnvConfig.back_up 0.5; the flag is in the report's
    command, its clause in the md and the value in the JSON, which a walk without it leaves
    out; a policy without commands' gait clock is refused by name before any walk."""
    from rwd_env.experiments import goal_walk as gw

    ctrl = gw.CommandedController(_ModulatedCommandedOpenLoop(), back_up=0.5)
    assert ctrl.env_kwargs()["back_up"] == 0.5
    assert gw.CommandedController(_ModulatedCommandedOpenLoop()).env_kwargs().get("back_up") \
        is None
    with pytest.raises(ValueError, match="back_up walks a command policy's gait backward"):
        gw.CommandedController(_CommandedOpenLoop(), back_up=0.5)
    pdir = REPO / "policies" / "floor_command_goal"
    gw.main(["--policy", str(pdir), "--robots", "2", "--seconds", "0.1", "--back-up", "0.5",
             "--out", str(tmp_path)])
    res = json.loads((tmp_path / "goal_walk.json").read_text())
    assert res["back_up"] == 0.5
    assert res["command"].endswith(f"--back-up 0.5 --seconds 0.1 --out {tmp_path}")
    assert "steered by a turn input of 0.5 (`--back-up`)" in \
        (tmp_path / "goal_walk.md").read_text()


@pytest.mark.parametrize("key,value,bad,clause", [
    ("stop_behind", 0.03, "-1",
     "and within 3 cm of a goal more than 90 degrees off its heading (`--stop-behind`"),
    ("switch_band", 0.35, "2",
     "0.35 rad of hysteresis either side of 90 degrees (`--switch-band`)")])
def test_goal_walk_operator_setting_reaches_every_operator_and_its_report(
        tmp_path, monkeypatch, key, value, bad, clause):
    """--stop-behind 0.03 / --switch-band 0.35: each robot's GoalOperator gets the
    setting; the flag is in the report's command, its clause in the md and the value in
    the JSON's operator, which a walk without it leaves out; a bad value is refused."""
    from rwd_env.experiments import goal_walk as gw

    flag = "--" + key.replace("_", "-")
    ops, env_run = [], gw.run

    def spy(*args, **kw):
        res = env_run(*args, **kw)
        ops.append([getattr(op, key) for op in res["steered"].ops])
        return res

    monkeypatch.setattr(gw, "run", spy)
    pdir = REPO / "policies" / "floor_command_goal"
    for extra, out in (([flag, str(value)], tmp_path / "on"), ([], tmp_path / "off")):
        gw.main(["--policy", str(pdir), "--robots", "2", "--seconds", "0.1", *extra,
                 "--out", str(out)])
    assert ops == [[value, value], [0.0, 0.0]]
    res = json.loads((tmp_path / "on" / "goal_walk.json").read_text())
    assert res["operator"][key] == value
    assert f" {flag} {value:g} --seconds 0.1 --out " in res["command"]
    assert clause in (tmp_path / "on" / "goal_walk.md").read_text()
    off = json.loads((tmp_path / "off" / "goal_walk.json").read_text())
    assert key not in off["operator"] and flag not in off["command"]
    with pytest.raises(SystemExit):
        gw.main(["--policy", str(pdir), "--robots", "2", flag, bad, "--out",
                 str(tmp_path / "bad")])


def test_goal_walk_wire_speed_limit_is_on_the_env_and_in_its_command_and_json(tmp_path):
    """--wire-speed-limit walks the policy as WireSpeedLimited (the env's
    wire_speed_limit); the flag is in the report's command, its sentence in the md and the
    limit in the JSON, which a walk without it leaves out."""
    from rwd_env.evaluation import Controller, WireSpeedLimited
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    pdir = REPO / "policies" / "floor_command_goal"
    ctrl = gw.SteeredController(WireSpeedLimited(Controller(pdir), 0.05), np.zeros((2, 2)),
                                Tracker(), 0)
    assert ctrl.env_kwargs()["wire_speed_limit"] == 0.05
    for flags, want in ((["--wire-speed-limit", "0.05"], 0.05), ([], None)):
        out = tmp_path / str(want)
        assert gw.main(["--policy", str(pdir), "--robots", "2", "--seconds", "0.1",
                        *flags, "--out", str(out)]) == 0
        res = json.loads((out / "goal_walk.json").read_text())
        md = (out / "goal_walk.md").read_text()
        assert res.get("wire_speed_limit") == want
        assert ("--wire-speed-limit 0.05 --seconds 0.1 " in res["command"]) == (want is not None)
        assert ("at most 5 cm/s from the last (`wire_speed_limit`)" in md) == (want is not None)


@pytest.mark.parametrize("who, limit, message", [
    (["--steer-open-loop"], "0.05", "--wire-speed-limit limits a policy's or the bound's "
                                    "wire commands, not the open loop's"),
    (["--policy", str(REPO / "policies" / "floor_command_goal")], "-0.05",
     "wire_speed_limit must be None or a finite speed > 0 (m/s), got -0.05"),
])
def test_goal_walk_refuses_a_wire_speed_limit_it_cannot_apply(tmp_path, capsys, who, limit,
                                                              message):
    """The limit on the open loop, and a negative limit, are refused by name before any
    walk."""
    from rwd_env.experiments import goal_walk as gw

    with pytest.raises(SystemExit):
        gw.main([*who, "--robots", "2", "--wire-speed-limit", limit,
                 "--out", str(tmp_path / "gw")])
    assert message in capsys.readouterr().err
    assert not (tmp_path / "gw").exists()


def test_goal_walk_gives_each_robot_its_own_tracker_when_given_a_seed_each():
    """Robots on given physics (home pose, no randomisation) with one tracker seed each:
    robot 1's commands walking beside robot 0 are its commands walking alone with its
    seed, the noise the emulated bus's one-robot PoseFeed draws (goal_bus)."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.model import sample_params
    from rwd_env.operator import Tracker

    rng = np.random.default_rng(3)
    params = [sample_params(rng)[0] for _ in range(2)]
    goals = np.array([[0.2, 0.02], [0.15, -0.03]])
    both, alone = _CommandedOpenLoop(), _CommandedOpenLoop()
    gw.run(both, 2, 0, 1, Tracker(), steps=40, params=params, goals=goals,
           tracker_seed=[10_000, 10_001])
    gw.run(alone, 1, 0, 1, Tracker(), steps=40, params=params[1:], goals=goals[1:],
           tracker_seed=[10_001])
    seen_both, seen_alone = np.array(both.seen), np.array(alone.seen)
    assert np.any(seen_alone[10:] != 0.0)
    np.testing.assert_array_equal(seen_both[:, 1], seen_alone[:, 0])


def test_goal_walk_refuses_goals_of_the_wrong_shape():
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        gw.run(_CommandedOpenLoop(), 2, 0, 1, Tracker(), steps=5, goals=np.zeros((3, 2)))


def test_goal_walk_refuses_a_policy_without_commands():
    from rwd_env.evaluation import Controller
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    with pytest.raises(ValueError, match="takes no command"):
        gw.run(Controller(None), 2, 500000, 1, Tracker(), steps=5)


def test_open_loop_steering_response_is_the_committed_command_range():
    """OpenLoopSteering's response table is results/commands/range.json's means (forward
    at turn 0, yaw rate at walking scale 1), to the table's rounding."""
    from rwd_env.experiments import goal_walk as gw

    rows = json.loads((REPO / "results/commands/range.json").read_text())["rows"]
    speed = {r["walking_scale"]: r["speed_cm_s"] / 100 for r in rows if r["turn"] == 0}
    yaw = {r["turn"]: r["yaw_rate_rad_s"] for r in rows if r["walking_scale"] == 1}
    for s_, v in zip(gw.OL_SCALES[1:], gw.OL_SPEEDS[1:], strict=True):
        assert abs(speed[s_] - v) < 5e-5
    for t, v in zip(gw.OL_TURNS, gw.OL_YAW_RATES, strict=True):
        assert abs(yaw[t] - v) < 5e-5


def test_open_loop_steering_turns_commands_into_the_gaits_inputs():
    """Each response point's command gives its walking scale and turn exactly; a command's
    action carries no residual."""
    from rwd_env.experiments import goal_walk as gw

    ctrl = gw.OpenLoopSteering()
    cmd = np.array([[gw.OL_SPEEDS[2], gw.OL_YAW_RATES[0]], [gw.OL_FORWARD_MAX,
                                                           gw.OL_YAW_RATE_MAX]])
    scale, turn = ctrl.gait_inputs(cmd)
    assert scale.tolist() == [0.75, 1.0] and turn.tolist() == [-1.0, 1.0]
    ctrl.slot = slice(0, 2)
    a = ctrl.act(cmd, 6)
    assert np.all(a[:, :4] == 0) and a[1, 4] == 0.0


def test_goal_walk_steers_the_open_loop_toward_the_goal():
    """Two robots for two gait periods (9 s; within one the torso sways back and forth by
    more than it gains) steered by their gait inputs, under the operator chosen for the
    open loop (results/goal_walk/operator_sweep/open_loop/): each row recorded, the walk
    forward in the start frame (toward goals ahead)."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    sweep = json.loads((REPO / "results/goal_walk/operator_sweep/open_loop/"
                                "operator_sweep.json").read_text())
    chosen = sweep["settings"][sweep["chosen"]]
    res = gw.run(gw.OpenLoopSteering(), 2, seed=500000, goal_seed=1, tracker=Tracker(),
                 steps=450, stop_radius=chosen["stop_radius_m"],
                 operator={"yaw_gain": chosen["yaw_gain"]})
    assert len(res["robots"]) == 2
    assert all(r["end"][0] > 0 for r in res["robots"])


def test_goal_walk_goals_are_relative_to_each_robots_start():
    """The operators steer to the goal in the robot's start frame and arrive facing the
    bearing from the start to it, the start read after the reset (bind comes before
    it)."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    pol = _CommandedOpenLoop()
    ctrl = gw.SteeredController(pol, np.array([[0.2, 0.0], [0.1, 0.05]]), Tracker(), 0)
    from rwd_env.envs.config import EnvConfig
    from rwd_env.evaluation import rollout

    rollout(EnvConfig(commands=True), 2, seeds=[1, 2], controller=ctrl)
    for i, op in enumerate(ctrl.ops):
        h = ctrl.start[i, 2]  # the goal is in the start frame: +x the start heading
        g = ctrl.goals[i]
        np.testing.assert_allclose(op.goal, ctrl.start[i, :2] + [
            np.cos(h) * g[0] - np.sin(h) * g[1], np.sin(h) * g[0] + np.cos(h) * g[1]])
        np.testing.assert_allclose(op.heading, h + np.arctan2(g[1], g[0]))
    np.testing.assert_array_equal(ctrl.start[:, :2], ctrl.core.start_pos[:, :2])


def test_windowed_speeds_of_a_steady_path_are_its_speed_and_yaw_rate():
    from rwd_env.experiments.command_tracking import windowed
    from rwd_env.params import CONTROL_DT

    t = np.arange(400) * CONTROL_DT
    path = np.stack([0.01 * t, np.zeros_like(t), 0.02 * t], axis=1)  # 1 cm/s, 0.02 rad/s
    f, y = windowed(path, 400, 200)
    np.testing.assert_allclose(y, 0.02, atol=1e-12)
    assert np.all(np.abs(f - 0.01) < 0.01 * (1 - np.cos(0.02 * 4.0)) + 1e-12)


def test_command_tracking_walks_each_robot_to_its_bins_command():
    """Nine robots, three bins a side: each robot's row carries its bin's command, and
    the policy's observation shows it from the first step."""
    from rwd_env.experiments import command_tracking as ct

    pol = _CommandedOpenLoop()
    res = ct.run(pol, 9, seed=500000, bins=3, steps=250)
    cmds = {tuple(np.round(r["command"], 6)) for r in res["rows"]}
    assert len(cmds) == 9
    seen = np.array(pol.seen)
    np.testing.assert_allclose(seen[0], [r["command"] for r in res["rows"]])
    assert all(r["forward_rms_error"] is not None for r in res["rows"])


def test_speed_modes_auc_counts_pairs_and_halves_ties():
    from rwd_env.experiments.speed_modes import auc

    assert auc([2.0, 3.0], [1.0, 2.0]) == 0.875
    assert auc([1.0], [1.0]) == 0.5


def test_speed_modes_redraws_each_seeds_physics_and_splits_fast_from_slow(tmp_path):
    """Four episodes of a made-up evaluation: the physics each row reports is the env's
    reset's for that seed, and the split counts the fast ones."""
    import gymnasium as gym

    from rwd_env.experiments.speed_modes import run

    eps = [{"seed": s, "free_speed_cm_s": v, "reached_chain": v > 3}
           for s, v in zip((500000, 500001, 500002, 500003), (1.2, 11.0, 5.0, 1.4),
                           strict=True)]
    ev = {"env_id": "RemoteWireDrive-v0", "command": "made up", "split": "validation",
          "first_seed": 500000, "per_episode": {"floor/randomized": eps}}
    (tmp_path / "eval.json").write_text(json.dumps(ev))
    res = run(tmp_path / "eval.json", "floor", 3.0, tmp_path / "out")
    assert res["fast_robots"] == 2
    env = gym.make("RemoteWireDrive-v0", domain_randomization=True).unwrapped
    env.reset(seed=500002)
    assert res["params"][2]["wire_stiffness"] == env.core.sim.params[0].wire_stiffness
    assert (tmp_path / "out" / "speed_modes.md").exists()


def test_gait_sway_of_a_steady_walk_is_zero_and_of_a_sine_its_amplitude():
    """A straight walk at constant speed and turn rate sways 0 (the centred mean of a
    linear path is the path); a sine of one period on top sways by its value there."""
    from rwd_env.experiments.gait_sway import sway

    t = np.arange(600.0)
    line = np.stack([0.001 * t, 0.0005 * t, 0.0002 * t], axis=1)
    dp, dy = sway(line, 600, 100)  # an even period: a window of 101 centred on each step
    assert len(dp) == 500
    np.testing.assert_allclose(dp, 0.0, atol=1e-12)
    np.testing.assert_allclose(dy, 0.0, atol=1e-12)
    wave = line.copy()
    wave[:, 2] += 0.1 * np.sin(2 * np.pi * t / 101)
    _, dy = sway(wave, 600, 101)
    np.testing.assert_allclose(dy, 0.1 * np.abs(np.sin(2 * np.pi * t[50:550] / 101)),
                               atol=1e-12)


def test_gait_sway_needs_a_whole_period():
    from rwd_env.experiments.gait_sway import sway

    dp, dy = sway(np.zeros((50, 3)), 50, 100)
    assert len(dp) == 0 and len(dy) == 0


def test_gait_sway_crab_is_the_travel_direction_against_the_mean_yaw_per_period():
    """A robot facing 0.1 rad while it walks along +x crabs -0.1 rad (it walks right of
    where it faces) between every two whole periods; one facing +x and walking 45 degrees
    left crabs +pi/4, with a yaw sway of one period about 0.1 rad and a sideways sway of
    one period larger than a period's progress on top (both average out of the periods'
    means); two periods whose means lie less than CRAB_MIN_MOVE apart have no direction
    (NaN); a part period is left out, and one whole period has no pair."""
    from rwd_env.experiments.gait_sway import CRAB_MIN_MOVE, crab

    t = np.arange(450.0)  # 4 whole periods of 100 steps and a part
    straight = np.stack([0.0005 * t, 0.0 * t, 0.1 + 0.0 * t], axis=1)
    np.testing.assert_allclose(crab(straight, 450, 100), [-0.1] * 3, atol=1e-12)
    diag = np.stack([0.0005 * t, 0.0005 * t, 0.0 * t], axis=1)
    diag[:, 2] += 0.1 * np.sin(2 * np.pi * t / 100)
    diag[:, 1] += 0.08 * np.sin(2 * np.pi * t / 100)
    np.testing.assert_allclose(crab(diag, 450, 100), [np.pi / 4] * 3, atol=1e-12)
    slow = straight.copy()
    slow[:, 0] = 0.9 * CRAB_MIN_MOVE / 100 * t
    assert np.isnan(crab(slow, 450, 100)).all()
    assert len(crab(straight, 199, 100)) == 0


def test_gait_sway_walks_a_command_policy_to_a_fixed_forward_command_only():
    """A policy trained with commands walks --forward ahead and no turn (with the clock
    floor given); one without commands, and the open loop, are left as they are; a
    forward command outside the policy's range is refused, naming it."""
    from rwd_env.evaluation import Controller
    from rwd_env.experiments.gait_sway import commanded

    goal = Controller(REPO / "policies" / "floor_command_goal")
    c = commanded(goal, 3, 0.02, 0.5)
    assert c.commands.tolist() == [[0.02, 0.0]] * 3 and c.clock_floor == 0.5
    floor, ol = Controller(REPO / "policies" / "floor"), Controller(None)
    assert commanded(floor, 3, 0.02, 0.5) is floor and commanded(ol, 3, 0.02, None) is ol
    with pytest.raises(ValueError, match="--forward must be in"):
        commanded(goal, 3, 0.5, None)


def test_goal_walk_start_frame_rotates_by_the_start_heading():
    from rwd_env.experiments.goal_walk import to_world

    np.testing.assert_allclose(to_world(np.array([1.0, 0.0]), np.pi / 2), [0.0, 1.0],
                               atol=1e-15)
    np.testing.assert_allclose(to_world(np.array([[1.0, 0.0], [0.0, 1.0]]),
                                        np.array([np.pi / 2, np.pi])),
                               [[0.0, 1.0], [0.0, -1.0]], atol=1e-15)


@pytest.mark.parametrize("policy", ["floor_command", "floor_command_goal"])
def test_goal_bus_walks_the_same_robot_in_the_env_and_over_the_emulated_bus(tmp_path, policy):
    """goal_bus for one robot and 1 s, for both command policies (the README steers the
    camera's goal walk with floor_command_goal): the JSON has both walks' ends and the
    distance between them, the bus run got the tracker's reports as commands (the frames
    of 0-0.8 s arrive within the second, one each 0.1 s), none rejected or stale, and no
    motor is left torqued; the report names its command."""
    from rwd_env.experiments import goal_bus

    out = tmp_path / "gb"
    assert goal_bus.main(["--policy", str(REPO / "policies" / policy), "--robots", "1",
                          "--seconds", "1", "--out", str(out)]) == 0
    d = json.loads((out / "goal_bus.json").read_text())
    row = d["robots"][0]
    assert {"goal", "env", "bus", "env_noisy", "bus_to_env_m", "noisy_to_env_m"} <= set(row)
    end, env_end = np.array(row["bus"]["end"]), np.array(row["env"]["end"])
    assert abs(np.hypot(*(end - env_end)) - row["bus_to_env_m"]) < 1e-4  # ends rounded
    assert row["walk_s"] == 1.0
    assert row["bus"]["commands_received"] == 9
    assert row["bus"]["commands_rejected"] == 0 and row["bus"]["command_stale_events"] == 0
    assert row["bus"]["torque_enabled_after"] == []
    assert "--seconds 1 " in d["command"]
    assert (out / "goal_bus.md").read_text().startswith(f"Regenerate: `{d['command']}`")
    assert (out / "goal_bus.png").is_file()


class _StandingSim:
    """A simulator stand-in whose torso stands at the given (x, y) m."""

    def __init__(self, x, y):
        self.xy = [x, y]

    def torso_pos(self):
        return np.array([*self.xy, 0.1])


def test_settle_at_ends_after_a_second_inside_the_stop_radius():
    """SettleAt, the bus walk's end: None until the torso has stood SETTLE_S (50 control
    steps) within the stop radius, the reason at exactly that step, its time settled_s."""
    from rwd_env.experiments import goal_bus
    from rwd_env.experiments import goal_walk as gw

    rule = goal_bus.SettleAt([1.0, 2.0], 0.02)
    sim = _StandingSim(1.03, 2.0)  # 3 cm off: outside
    assert [rule(sim, k) for k in range(1, 11)] == [None] * 10
    sim.xy = [1.01, 2.0]
    n = round(gw.SETTLE_S / gw.CONTROL_DT)
    got = [rule(sim, 10 + k) for k in range(1, n + 1)]
    assert got == [None] * (n - 1) + [goal_bus.SettleAt.REASON]
    assert rule.settled_s == pytest.approx((10 + n) * gw.CONTROL_DT)


def test_settle_at_starts_its_second_again_when_the_robot_leaves():
    """A step outside the stop radius restarts SettleAt's count."""
    from rwd_env.experiments import goal_bus
    from rwd_env.experiments import goal_walk as gw

    rule = goal_bus.SettleAt([0.0, 0.0], 0.02)
    n = round(gw.SETTLE_S / gw.CONTROL_DT)
    inside, outside = _StandingSim(0.0, 0.01), _StandingSim(0.0, 0.05)
    assert all(rule(inside, k) is None for k in range(1, n))  # one step short
    assert rule(outside, n) is None
    assert all(rule(inside, n + k) is None for k in range(1, n))
    assert rule(inside, 2 * n) == goal_bus.SettleAt.REASON and rule.settled_s is not None


@pytest.mark.parametrize("goal,radius,match", [([0.0], 0.02, "goal must be"),
                                               ([0.0, float("nan")], 0.02, "goal must be"),
                                               ([0.0, 0.0], 0.0, "stop_radius must be")])
def test_settle_at_refuses_bad_settings(goal, radius, match):
    """SettleAt refuses a goal that is not a finite (x, y) or a radius not > 0."""
    from rwd_env.experiments import goal_bus

    with pytest.raises(ValueError, match=match):
        goal_bus.SettleAt(goal, radius)


def test_goal_bus_walk_ends_by_the_envs_rule_not_its_time(tmp_path, monkeypatch):
    """A goal 4 cm ahead of the start: the env's walk and the bus's each end when their
    own robot has stood 1 s inside the stop radius (settled), well inside --seconds 6 and
    each at its own time, the bus's by its robot's true torso (stopped_by SettleAt's
    reason); the report says how many of each settled."""
    from rwd_env.experiments import goal_bus
    from rwd_env.experiments import goal_walk as gw

    monkeypatch.setattr(gw, "draw_goals", lambda n, room, seed: np.tile([0.04, 0.0], (n, 1)))
    out = tmp_path / "gb"
    assert goal_bus.main(["--policy", str(REPO / "policies" / "floor_command_goal"),
                          "--robots", "1", "--seconds", "6", "--clock-floor", "0.5",
                          "--stop-hold", "--out", str(out)]) == 0
    row = json.loads((out / "goal_bus.json").read_text())["robots"][0]
    assert row["bus"]["stopped_by"] == goal_bus.SettleAt.REASON
    assert row["bus_walk_s"] == pytest.approx(row["bus"]["settled_s"])
    assert row["bus_walk_s"] < 6.0 - gw.SETTLE_S
    assert row["walk_s"] == pytest.approx(row["env"]["settled_s"]) and row["walk_s"] < 6.0
    assert "1 of 1 bus walks and 1 env walks did" in (out / "goal_bus.md").read_text()


def _spied_goal_bus(tmp_path, monkeypatch, flag, env_key, bus_key):
    """goal_bus for one robot and 1 s with ``flag``, recording the keyword ``env_key`` of
    each env walk (goal_walk.run; a callable: what it reads from the walk's arguments and
    keywords) and ``bus_key`` of each bus run: (what each saw, the report's JSON, its
    --out). ``flag``: one flag, or a list of them and their values."""
    import rwd_env.deploy.simrun as simrun
    from rwd_env.experiments import goal_bus
    from rwd_env.experiments import goal_walk as gw

    seen = {"env": [], "bus": []}
    env_run, bus_run = gw.run, simrun.run_over_emulated_bus

    def spy_env(*args, **kw):
        seen["env"].append(env_key(args, kw) if callable(env_key) else kw.get(env_key))
        return env_run(*args, **kw)

    def spy_bus(*args, **kw):
        seen["bus"].append(kw.get(bus_key))
        return bus_run(*args, **kw)

    monkeypatch.setattr(gw, "run", spy_env)
    monkeypatch.setattr(simrun, "run_over_emulated_bus", spy_bus)
    out = tmp_path / "gb"
    assert goal_bus.main(["--policy", str(REPO / "policies" / "floor_command_goal"),
                          "--robots", "1", "--seconds", "1",
                          *([flag] if isinstance(flag, str) else flag),
                          "--out", str(out)]) == 0
    return seen, json.loads((out / "goal_bus.json").read_text()), out


def test_goal_bus_stop_hold_reaches_every_walk(tmp_path, monkeypatch):
    """goal_bus --stop-hold: both env walks and the runner hold the stop; the JSON and the
    Regenerate line say so."""
    seen, d, out = _spied_goal_bus(tmp_path, monkeypatch, "--stop-hold", "stop_hold",
                                   "stop_hold")
    assert seen == {"env": [True, True], "bus": [True]}
    assert d["stop_hold"] is True and d["command"].endswith(f"--stop-hold --out {out}")


def test_goal_bus_back_up_reaches_every_walk(tmp_path, monkeypatch):
    """goal_bus --back-up 0.5: both env walks and the runner back up; the JSON and the
    Regenerate line say so."""
    seen, d, out = _spied_goal_bus(tmp_path, monkeypatch, ["--back-up", "0.5"], "back_up",
                                   "back_up")
    assert seen == {"env": [0.5, 0.5], "bus": [0.5]}
    assert d["back_up"] == 0.5 and d["command"].endswith(f"--back-up 0.5 --out {out}")


def test_goal_bus_wire_speed_limit_reaches_every_walk(tmp_path, monkeypatch):
    """goal_bus --wire-speed-limit 0.05: both env walks' policies walk under it
    (WireSpeedLimited) and the runner is given it; the JSON, the Regenerate line and the md
    say so."""
    seen, d, out = _spied_goal_bus(
        tmp_path, monkeypatch, ["--wire-speed-limit", "0.05"],
        lambda args, kw: args[0].env_kwargs().get("wire_speed_limit"), "wire_speed_limit")
    assert seen == {"env": [0.05, 0.05], "bus": [0.05]}
    assert d["wire_speed_limit"] == 0.05
    assert d["command"].endswith(f"--wire-speed-limit 0.05 --out {out}")
    assert "at most 5 cm/s from the last (`wire_speed_limit`)" in \
        (out / "goal_bus.md").read_text()


def test_goal_bus_records_a_policys_own_wire_speed_limit(tmp_path):
    """A policy trained under a limit (goalw_s11's 0.05 m/s) walks under it without the
    flag, on the bus too: the md's sentence and the JSON say so; the command has no flag.
    (A copy, exported: the runner reads policy.onnx, which the committed probe lacks.)"""
    import shutil

    from rwd_env.experiments import goal_bus
    from rwd_env.export import export

    pdir = tmp_path / "goalw_s11"
    shutil.copytree(GOALW, pdir)
    export(pdir)
    out = tmp_path / "gb"
    assert goal_bus.main(["--policy", str(pdir), "--robots", "1", "--seconds", "1",
                          "--out", str(out)]) == 0
    d = json.loads((out / "goal_bus.json").read_text())
    assert d["wire_speed_limit"] == 0.05 and "--wire-speed-limit" not in d["command"]
    assert "at most 5 cm/s from the last (`wire_speed_limit`)" in \
        (out / "goal_bus.md").read_text()


def test_goal_bus_operator_gains_reach_every_walks_operator(tmp_path, monkeypatch):
    """goal_bus --yaw-gain 2 --slow-radius 0.08: both env walks' operators and the
    runner's get them; the JSON, the Regenerate line and the md say so."""
    seen, d, out = _spied_goal_bus(tmp_path, monkeypatch,
                                   ["--yaw-gain", "2", "--slow-radius", "0.08"], "operator",
                                   "operator")
    assert seen == {"env": [{"yaw_gain": 2.0, "slow_radius": 0.08}] * 2,
                    "bus": [{"yaw_gain": 2.0, "slow_radius": 0.08}]}
    assert (d["yaw_gain"], d["slow_radius"]) == (2.0, 0.08)
    assert " --yaw-gain 2 --slow-radius 0.08 --out " in d["command"]
    md = (out / "goal_bus.md").read_text()
    assert "(`--yaw-gain`, `--slow-radius`, as the runner's) turns at 2 rad/s" in md
    assert "slows the robot inside 8 cm" in md


@pytest.mark.parametrize("key,value,clauses", [
    ("stop_behind", 0.03, ["(`--stop-behind`, as the runner's)",
                           "within 3 cm of a goal more than 90 degrees off its heading"]),
    ("switch_band", 0.35, ["(`--switch-band`, as the runner's)"])])
def test_goal_bus_operator_setting_reaches_every_walks_operator(tmp_path, monkeypatch, key,
                                                                 value, clauses):
    """goal_bus --stop-behind 0.03 / --switch-band 0.35: both env walks' operators and the
    runner's get it; the JSON, the Regenerate line and the md say so."""
    flag = "--" + key.replace("_", "-")
    seen, d, out = _spied_goal_bus(tmp_path, monkeypatch, [flag, str(value)],
                                   "operator", "operator")
    assert seen == {"env": [{key: value}] * 2, "bus": [{key: value}]}
    assert d[key] == value and f" {flag} {value:g} --out " in d["command"]
    md = (out / "goal_bus.md").read_text()
    for clause in clauses:
        assert clause in md


def test_goal_bus_ramp_to_stop_reaches_every_walks_operator(tmp_path, monkeypatch):
    """goal_bus --ramp-to-stop: both env walks get the ramped operator and the runner's
    gate is asked for it; the JSON and the Regenerate line say so."""
    seen, d, _ = _spied_goal_bus(tmp_path, monkeypatch, "--ramp-to-stop", "operator",
                                 "ramp_to_stop")
    assert seen == {"env": [{"ramp_to_stop": True}] * 2, "bus": [True]}
    assert d["ramp_to_stop"] is True and " --ramp-to-stop --out " in d["command"]


def test_goal_walk_video_shows_the_walk_with_its_command(tmp_path):
    """The goal walk's video: one frame every 5th step and the last, two views side by
    side under a two-line caption (640 x 480); skipped where offscreen rendering is not
    available."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    path = gw.video(_CommandedOpenLoop(), 500000, (0.2, 0.0), Tracker(), tmp_path, steps=20)
    if path is None:
        pytest.skip("offscreen rendering (EGL/OSMesa) or imageio-ffmpeg is not available")
    import imageio.v2 as imageio

    frames = [f for f in imageio.get_reader(path)]  # (its len() is inf)
    assert len(frames) == 5  # steps 0, 5, 10, 15 and the last, 19
    assert frames[0].shape == (480, 640, 3)
    assert frames[0][:40].mean() < frames[0][40:].mean()  # the caption's black band


class _ModulatedCommandedOpenLoop(_CommandedOpenLoop):
    """The open loop, command-conditioned and with the gait modulation (its clock) of the
    command policy: the zero action walks the plan at walking scale 1."""

    def __init__(self):
        from rwd_env.envs.config import EnvConfig

        super().__init__()
        self.cfg = EnvConfig(commands=True, gait_modulation=True, modulation_scale=0.99)


def _stop(stop, policy=None, **kw):
    from rwd_env.experiments import stop_probe as sp

    return sp.walk_and_stop(policy or _ModulatedCommandedOpenLoop(), 2, 500000, 7, stop,
                            hold_s=kw.pop("hold_s", 0.6), window=(0.4, 0.8), **kw)


def test_stop_probe_stops_the_same_walks_at_the_same_poses():
    """Up to the stop the three stops walk the same bits; each path starts there."""
    r = {s: _stop(s) for s in ("zero", "freeze", "rest")}
    for s in ("freeze", "rest"):
        np.testing.assert_array_equal(r[s]["at_stop"], r["zero"]["at_stop"])
        assert r[s]["t_stop_s"] == r["zero"]["t_stop_s"]
    for p, a in zip(r["rest"]["paths"], r["rest"]["at_stop"], strict=True):
        np.testing.assert_array_equal(p[0], a[:2])


def test_stop_probe_rest_stop_ends_with_the_drums_at_the_rest_pose():
    from rwd_env.gait import plan_gait, rest_pose

    r = _stop("rest", hold_s=1.6)
    np.testing.assert_allclose(r["wires_end"], np.tile(rest_pose(plan_gait()), (2, 1)),
                               atol=1e-12)


def test_stop_probe_freeze_refuses_a_policy_without_the_gait_clock():
    with pytest.raises(ValueError, match="no gait modulation"):
        _stop("freeze", policy=_CommandedOpenLoop())


class _TurningModulatedOpenLoop(_ModulatedCommandedOpenLoop):
    """The modulated open loop turning: the turn action at 0.5 (a turn of about 0.5)."""

    def act(self, obs, act_dim):
        a = super().act(obs, act_dim)
        a[:, -1] = 0.5
        return a


def test_stop_probe_freeze_holds_the_wires_where_they_were_turn_included():
    """Frozen, the drums stay at their targets of the stop, near enough (the clock still
    creeps at 0.01 of its rate), the turn's share of the wires included."""
    r = _stop("freeze", policy=_TurningModulatedOpenLoop())
    np.testing.assert_allclose(r["wires_end"], r["wires_at_stop"], atol=5e-4)


def test_stop_probe_records_the_gait_phase_at_the_stop():
    """The zero action walks the plan at walking scale 1, so the gait clock at the stop is
    the stop time itself; every stop of a robot comes at the same phase."""
    from rwd_env.gait import plan_gait

    r = {s: _stop(s) for s in ("zero", "freeze")}
    expected = np.mod(np.array(r["zero"]["t_stop_s"]) / plan_gait().period, 1.0)
    np.testing.assert_allclose(r["zero"]["phase_at_stop"], expected, atol=1e-9)
    np.testing.assert_array_equal(r["freeze"]["phase_at_stop"], r["zero"]["phase_at_stop"])


def test_stop_probe_clock_floor_governs_the_walk_to_the_stop():
    """A floor of walking scale 1.5 runs the zero action's clock at 1.5 while it walks."""
    from rwd_env.gait import plan_gait

    r = _stop("zero", clock_floor=1.5)
    expected = np.mod(1.5 * np.array(r["t_stop_s"]) / plan_gait().period, 1.0)
    np.testing.assert_allclose(r["phase_at_stop"], expected, atol=1e-9)


def test_stop_probe_by_phase_splits_the_stops_into_equal_bins_of_the_cycle():
    from rwd_env.experiments.stop_probe import by_phase

    rows = by_phase(np.array([0.005, 0.02, 0.04, 0.01]), np.array([0.1, 0.2, 0.3, 0.99]), 4)
    assert [r["phase"] for r in rows] == [[0, 0.25], [0.25, 0.5], [0.5, 0.75], [0.75, 1.0]]
    assert [r["robots"] for r in rows] == [2, 1, 0, 1]
    assert rows[0]["within_3cm"] == 1.0 and rows[0]["within_1cm"] == 0.5
    assert rows[1]["within_3cm"] == 0.0 and rows[1]["median_distance_m"] == 0.04
    assert rows[2]["within_3cm"] is None and rows[3]["within_1cm"] == 1.0


@pytest.mark.parametrize("phase, bins, match", [([0.5, 1.0], 2, r"\[0, 1\)"),
                                               ([0.5], 2, "one phase"),
                                               ([0.5, 0.5], 0, "bins must be")])
def test_stop_probe_by_phase_refuses_a_phase_outside_the_cycle_or_no_bins(phase, bins, match):
    from rwd_env.experiments.stop_probe import by_phase

    with pytest.raises(ValueError, match=match):
        by_phase(np.array([0.01, 0.02]), np.array(phase), bins)


@pytest.mark.parametrize("z, touching", [(0.0099, True), (0.02, False)])
def test_chain_on_floor_sees_a_link_resting_on_the_floor(z, touching):
    """A 1 cm sphere named as a chain link, its centre z above the floor plane: it
    touches the floor where z is below its radius, and a foot-like geom is not a link."""
    import mujoco

    from rwd_env.experiments.stop_probe import chain_on_floor

    xml = f"""<mujoco><worldbody><geom name="floor" type="plane" size="1 1 0.1"/>
      <body name="rwd_link_3" pos="0 0 {z}"><freejoint/>
        <geom name="rwd_link_3" type="sphere" size="0.01"/></body>
      <body name="foot" pos="0.1 0 0.005"><freejoint/>
        <geom name="front_left_foot" type="sphere" size="0.01"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.ncon >= 1  # the foot-like sphere always touches
    assert chain_on_floor(m, d) is touching


def test_stop_probe_measures_the_displacement_in_the_stop_heading_frame():
    """A robot stopped facing +y (yaw pi/2) that ends 1 cm further along +y moved 1 cm
    ahead; one facing +x that ends 2 cm along -y moved 2 cm right."""
    from rwd_env.experiments import stop_probe as sp

    r = {"at_stop": np.array([[0.3, 0.1, np.pi / 2], [0.0, 0.0, 0.0]]),
         "paths": [np.array([[0.3, 0.1], [0.3, 0.11]]), np.array([[0.0, 0.0], [0.0, -0.02]])],
         "roll": np.zeros(2), "pitch": np.zeros(2), "four_feet": np.ones(2, bool),
         "chain_on_floor": np.zeros(2, bool), "ended": np.zeros(2, bool), "taut": np.zeros(2, bool)}
    s = sp.summarise(r)
    np.testing.assert_allclose(s["displacement_m"], [[0.01, 0.0], [0.0, -0.02]], atol=1e-12)
    assert s["within_3cm"] == 1.0 and s["within_1cm"] == 0.5


def test_stop_probe_summary_splits_the_displacements_by_the_phase_at_the_stop():
    """With the walks' phases the summary's phase table counts each robot's own distance."""
    from rwd_env.experiments import stop_probe as sp

    r = {"at_stop": np.zeros((2, 3)),
         "paths": [np.array([[0.0, 0.0], [0.005, 0.0]]), np.array([[0.0, 0.0], [0.04, 0.0]])],
         "roll": np.zeros(2), "pitch": np.zeros(2), "four_feet": np.ones(2, bool),
         "chain_on_floor": np.zeros(2, bool), "ended": np.zeros(2, bool),
         "taut": np.zeros(2, bool), "phase_at_stop": np.array([0.7, 0.1])}
    s = sp.summarise(r, phase_bins=2)
    assert s["phase_at_stop"] == [0.7, 0.1]
    assert [(b["robots"], b["within_3cm"]) for b in s["by_phase"]] == [(1, 0.0), (1, 1.0)]


def test_steered_controller_gives_its_operators_the_settings_it_is_given():
    """``operator`` settings replace GoalOperator's defaults on every robot's operator;
    forward_max defaults to the policy's command range."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.evaluation import rollout
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    goals = np.array([[0.2, 0.0], [0.1, 0.05]])
    ctrl = gw.SteeredController(_CommandedOpenLoop(), goals, Tracker(), 0,
                                operator={"yaw_gain": 0.7, "slow_radius": 0.08})
    rollout(EnvConfig(commands=True), 2, seeds=[1, 2], controller=ctrl)
    assert [(op.yaw_gain, op.slow_radius, op.forward_max) for op in ctrl.ops] == \
        [(0.7, 0.08, EnvConfig().command_forward_max)] * 2
    fast = gw.SteeredController(_CommandedOpenLoop(), goals, Tracker(), 0,
                                operator={"forward_max": 0.02})
    rollout(EnvConfig(commands=True), 2, seeds=[1, 2], controller=fast)
    assert [op.forward_max for op in fast.ops] == [0.02, 0.02]
    ramped = gw.SteeredController(_CommandedOpenLoop(), goals, Tracker(), 0,
                                  operator={"ramp_to_stop": True})
    rollout(EnvConfig(commands=True), 2, seeds=[1, 2], controller=ramped)
    assert [op.ramp_to_stop for op in ramped.ops] == [True, True]
    assert [op.ramp_to_stop for op in ctrl.ops] == [False, False]


def test_steered_controller_refuses_an_unknown_operator_setting():
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    with pytest.raises(ValueError, match=r"\['gain'\]"):
        gw.SteeredController(_CommandedOpenLoop(), np.zeros((1, 2)), Tracker(), 0,
                             operator={"gain": 1.0})


def test_goal_walk_without_the_open_loop_leaves_its_figures_empty():
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    res = gw.run(_CommandedOpenLoop(), 2, seed=500000, goal_seed=1, tracker=Tracker(),
                 steps=5, open_loop=False)
    assert [(r["open_loop_speed_cm_s"], r["open_loop_fell"]) for r in res["robots"]] == \
        [(None, None)] * 2


def test_operator_sweep_chooses_the_most_arrivals_then_the_least_distance():
    from rwd_env.experiments.operator_sweep import best

    rows = [{"ended_within": 0.2, "error_m": 0.01}, {"ended_within": 0.3, "error_m": 0.09},
            {"ended_within": 0.3, "error_m": 0.05}, {"ended_within": 0.1, "error_m": 0.0}]
    assert best(rows) == 2


def test_goal_walk_summarises_a_walks_rows():
    from rwd_env.experiments.goal_walk import summarise

    rows = [{"error_m": 0.01, "time_s": 5.0, "heading_error_rad": 0.1, "path_speed_cm_s": 2.0,
             "fell": False},
            {"error_m": 0.05, "time_s": 9.0, "heading_error_rad": 0.3, "path_speed_cm_s": 1.0,
             "fell": False},
            {"error_m": 0.09, "time_s": None, "heading_error_rad": 0.5,
             "path_speed_cm_s": None, "fell": True}]
    s = summarise(rows)
    assert (s["ended_within"], s["came_within"], s["fell"]) == (1 / 3, 2 / 3, 1 / 3)
    assert s["heading_error_rad"] == 0.1 and s["path_speed_cm_s"] == 1.5
    assert abs(s["error_m"] - 0.05) < 1e-12
    assert s["heading_error_ci_rad"] is None  # one arrival: no interval


def test_goal_walk_summary_has_no_heading_without_arrivals():
    from rwd_env.experiments.goal_walk import summarise

    rows = [{"error_m": e, "time_s": None, "heading_error_rad": 0.2, "path_speed_cm_s": None,
             "fell": False} for e in (0.05, 0.07)]
    s = summarise(rows)
    assert (s["ended_within"], s["heading_error_rad"], s["heading_error_ci_rad"],
            s["path_speed_cm_s"]) == (0.0, None, None, None)


def test_goal_walk_summary_counts_peak_tensions_at_the_safe_tension():
    """Rows with peak_tension_N: mean, largest and the share at or above 120 N (one of
    three exactly at it); rows without it (older walks) give no tension figures."""
    from rwd_env.experiments.goal_walk import summarise

    rows = [{"error_m": 0.01, "time_s": 5.0, "heading_error_rad": 0.1, "path_speed_cm_s": 2.0,
             "fell": False, "peak_tension_N": t} for t in (90.0, 120.0, 60.0)]
    s = summarise(rows)
    assert (s["peak_tension_mean_N"], s["peak_tension_max_N"]) == (90.0, 120.0)
    assert s["at_or_above_safe_tension"] == 1 / 3
    for r in rows:
        del r["peak_tension_N"]
    assert "peak_tension_max_N" not in summarise(rows)


@pytest.mark.parametrize("policy", ["floor_command", "floor_command_goal"])
def test_goal_walk_summary_gives_the_committed_tables_figures(policy):
    """The committed test walks' tables show what summarise makes of their rows."""
    from rwd_env.experiments.goal_walk import summarise

    out = REPO / "results/goal_walk" / policy
    s = summarise(json.loads((out / "goal_walk.json").read_text())["robots"])
    md = (out / "goal_walk.md").read_text()
    assert f"| ended within 3 cm of the goal | {s['ended_within']:.0%} |" in md
    assert f"| {s['error_m']:.3f} ± {s['error_ci_m']:.3f} |" in md
    assert f"| {s['heading_error_rad']:.3f} ± {s['heading_error_ci_rad']:.3f} |" in md
    assert f"robots that arrived [cm/s] | {s['path_speed_cm_s']:.2f} |" in md


def test_goal_walk_cli_writes_its_walks_summary(tmp_path):
    """Two validation robots for 1 s: the JSON's summary is its rows' and the command
    names the shortened walk."""
    from rwd_env.experiments import goal_walk as gw

    assert gw.main(["--policy", str(REPO / "policies/floor_command"), "--robots", "2",
                    "--seed", "500000", "--seconds", "1", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "goal_walk.json").read_text())
    assert len(res["robots"]) == 2 and res["summary"] == gw.summarise(res["robots"])
    assert all(r["peak_tension_N"] > 0 for r in res["robots"])
    assert " --seconds 1 --out " in res["command"]
    assert (tmp_path / "goal_walk.png").exists()


def test_goal_walk_cli_refuses_a_walk_shorter_than_a_step(capsys):
    from rwd_env.experiments import goal_walk as gw

    with pytest.raises(SystemExit):
        gw.main(["--policy", str(REPO / "policies/floor_command"), "--seconds", "0"])
    assert "need --seconds >= 0.02" in capsys.readouterr().err


def test_operator_sweep_walks_every_setting_of_its_grid(tmp_path):
    """Two validation robots for 1 s under two yaw gains: a row per setting in the JSON,
    the chosen one among them, and the command to regenerate it."""
    from rwd_env.experiments import operator_sweep

    assert operator_sweep.main(["--policy", str(REPO / "policies/floor_command"),
                                "--robots", "2", "--seconds", "1", "--yaw-gain", "0.2,1",
                                "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "operator_sweep.json").read_text())
    assert [s["yaw_gain"] for s in res["settings"]] == [0.2, 1.0]
    assert res["chosen"] in (0, 1) and "--seconds 1" in res["command"]
    assert all(len(s["errors_m"]) == 2 for s in res["settings"])


def test_operator_sweep_walks_the_stack_s_governors_and_pairs_each_row_with_the_first(
        tmp_path):
    """The goal policy with the clock's floor, the held stop and the wire speed limit, two
    robots for 1 s under two yaw gains: the flags are in the command and the JSON, the
    first row is paired with itself as 0, and each row's pairing is over the two robots."""
    from rwd_env.experiments import operator_sweep

    assert operator_sweep.main(["--policy", str(REPO / "policies/floor_command_goal"),
                                "--robots", "2", "--seconds", "1", "--yaw-gain", "1,2",
                                "--clock-floor", "0.5", "--stop-hold",
                                "--wire-speed-limit", "0.05", "--out", str(tmp_path)]) == 0
    res = json.loads((tmp_path / "operator_sweep.json").read_text())
    assert "--clock-floor 0.5 --stop-hold --wire-speed-limit 0.05" in res["command"]
    assert (res["clock_floor"], res["stop_hold"], res["wire_speed_limit"]) == (0.5, True, 0.05)
    assert res["settings"][0]["paired_points_vs_first"][0] == 0.0
    md = (tmp_path / "operator_sweep.md").read_text()
    assert "`--stop-hold`" in md and "`wire_speed_limit`" in md


def test_operator_sweep_refuses_the_governors_for_the_open_loop(capsys):
    from rwd_env.experiments import operator_sweep

    with pytest.raises(SystemExit):
        operator_sweep.main(["--steer-open-loop", "--robots", "2", "--stop-hold"])
    assert "they need --policy" in capsys.readouterr().err


@pytest.mark.parametrize("args, message", [
    (["--stop-radius", "0.05", "--slow-radius", "0.05"], "must be below --slow-radius"),
    (["--forward-max", "0.1"], "beyond the controller's forward range"),
    (["--yaw-gain", "fast"], "comma-separated numbers"),
])
def test_operator_sweep_refuses_a_grid_it_cannot_walk(args, message, capsys):
    from rwd_env.experiments import operator_sweep

    with pytest.raises(SystemExit):
        operator_sweep.main(["--policy", str(REPO / "policies/floor_command"), "--robots", "2",
                             *args])
    assert message in capsys.readouterr().err


def test_goal_walk_names_only_the_operator_settings_that_are_not_the_defaults():
    from rwd_env.experiments.goal_walk import operator_flags
    from rwd_env.operator import GoalOperator as G

    assert operator_flags(G.yaw_gain, G.slow_radius, G.stop_radius) == ""
    assert operator_flags(0.2, G.slow_radius, 0.01) == " --yaw-gain 0.2 --stop-radius 0.01"
    assert operator_flags(G.yaw_gain, 0.1, G.stop_radius) == " --slow-radius 0.1"
    assert operator_flags(G.yaw_gain, G.slow_radius, G.stop_radius, True) == " --ramp-to-stop"


def test_goal_operators_defaults_are_the_settings_its_sweep_chose():
    """GoalOperator's defaults are the best setting over the command policy's validation
    sweeps (results/goal_walk/operator_sweep/: gain_stop, gain_slow, forward), by the
    sweep's own rule; its forward speed is the policy's whole range."""
    from rwd_env.experiments.operator_sweep import best
    from rwd_env.operator import GoalOperator as G

    rows = []
    for grid in ("gain_stop", "gain_slow", "forward"):
        res = json.loads((REPO / "results/goal_walk/operator_sweep" / grid /
                          "operator_sweep.json").read_text())
        rows += res["settings"]
    b = rows[best(rows)]
    assert (b["yaw_gain"], b["slow_radius_m"], b["stop_radius_m"]) == \
        (G.yaw_gain, G.slow_radius, G.stop_radius)
    from rwd_env.evaluation import Controller

    assert b["forward_max_m_s"] == Controller(REPO / "policies/floor_command").cfg \
        .command_forward_max


def test_the_steered_open_loops_goal_walk_ran_under_the_operator_its_sweep_chose():
    from rwd_env.experiments.goal_walk import operator_flags

    sweep = json.loads((REPO / "results/goal_walk/operator_sweep/open_loop/"
                        "operator_sweep.json").read_text())
    c = sweep["settings"][sweep["chosen"]]
    walk = json.loads((REPO / "results/goal_walk/goal_walk.json").read_text())
    assert operator_flags(c["yaw_gain"], c["slow_radius_m"], c["stop_radius_m"]) + " --out" \
        in walk["command"]


def _walk_file(path: Path, rows: list[dict]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"robots": rows}))
    return path


def _robot(seed, error_m, time_s=None, heading=0.1, goal=(0.2, 0.0)):
    return {"seed": seed, "goal": list(goal), "error_m": error_m, "time_s": time_s,
            "heading_error_rad": heading, "fell": False,
            "path_speed_cm_s": None if time_s is None else 2.0}


def test_goal_pair_differences_are_robot_by_robot():
    """Walk − base per robot: one more arrival in four robots is +0.25, the distance's
    difference is in cm, and the interval is Student t over the robots."""
    from rwd_env.evaluation import mean_ci
    from rwd_env.experiments.goal_pair import pair

    base = [_robot(s, e) for s, e in zip(range(4), (0.05, 0.02, 0.04, 0.10), strict=True)]
    walk = [_robot(s, e, time_s=3.0) for s, e in zip(range(4), (0.01, 0.02, 0.05, 0.06),
                                                    strict=True)]
    p = pair(walk, base)
    assert (p["ended_within"]["walk"], p["ended_within"]["base"]) == (0.5, 0.25)
    assert p["ended_within"]["diff_mean"] == 0.25
    assert (p["came_within"]["walk"], p["came_within"]["base"]) == (1.0, 0.0)
    d, ci = mean_ci(np.array([-4.0, 0.0, 1.0, -4.0]))
    assert p["error_cm"]["diff_mean"] == pytest.approx(d, abs=1e-12)
    assert p["error_cm"]["diff_ci95"] == pytest.approx(ci, abs=1e-12)
    assert p["heading_error_rad"]["diff_mean"] == 0.0


def test_goal_pair_also_within_pairs_the_share_that_ended_nearer():
    """--also-within 1 and 2: the shares that ended within 1 and 2 cm, robot by robot (a
    robot at exactly 2 cm is within 2); the share within 3 cm is not changed; a distance
    that is not > 0 is refused by name."""
    from rwd_env.experiments.goal_pair import pair

    base = [_robot(s, e) for s, e in zip(range(4), (0.005, 0.02, 0.025, 0.10), strict=True)]
    walk = [_robot(s, e) for s, e in zip(range(4), (0.025, 0.028, 0.029, 0.02), strict=True)]
    p = pair(walk, base, (1.0, 2.0))
    assert (p["ended_within_1cm"]["walk"], p["ended_within_1cm"]["base"]) == (0.0, 0.25)
    assert (p["ended_within_2cm"]["walk"], p["ended_within_2cm"]["base"]) == (0.25, 0.5)
    assert p["ended_within_2cm"]["diff_mean"] == -0.25
    assert (p["ended_within"]["walk"], p["ended_within"]["base"]) == (1.0, 0.75)
    with pytest.raises(ValueError, match=r"--also-within must be a distance > 0 in cm, got 0"):
        pair(walk, base, (0,))


def test_goal_pair_refuses_walks_of_other_robots():
    from rwd_env.experiments.goal_pair import pair

    with pytest.raises(ValueError, match=r"robot seeds differ \(1 against 2\)"):
        pair([_robot(0, 0.01), _robot(1, 0.02)], [_robot(0, 0.01), _robot(2, 0.02)])
    with pytest.raises(ValueError, match="hold 1 and 2 robots"):
        pair([_robot(0, 0.01)], [_robot(0, 0.01), _robot(1, 0.02)])


def test_goal_pair_refuses_walks_to_other_goals():
    from rwd_env.experiments.goal_pair import pair

    with pytest.raises(ValueError, match="robot 0's goals differ"):
        pair([_robot(0, 0.01, goal=(0.2, 0.0))], [_robot(0, 0.01, goal=(0.2, 0.01))])


def test_goal_pair_cli_writes_each_pairs_row(tmp_path):
    from rwd_env.experiments import goal_pair

    base = _walk_file(tmp_path / "b/goal_walk.json", [_robot(7, 0.05), _robot(8, 0.01, 2.0)])
    walk = _walk_file(tmp_path / "w/goal_walk.json", [_robot(7, 0.02, 4.0),
                                                      _robot(8, 0.01, 2.0)])
    out = tmp_path / "pair"
    assert goal_pair.main(["--pair", "try", str(walk), str(base), "--out", str(out)]) == 0
    res = json.loads((out / "goal_pair.json").read_text())
    (row,) = res["pairs"]
    assert row["label"] == "try" and row["seeds"] == [7, 8]
    assert row["paired"]["ended_within"]["diff_mean"] == 0.5
    assert "| try | 2 (7..8) | 100 / 50: +50 ± " in (out / "goal_pair.md").read_text()
    assert f"--pair try {walk} {base} --out {out}" in res["command"]


def test_goal_pair_cli_also_within_adds_a_column_and_its_flag(tmp_path):
    from rwd_env.experiments import goal_pair

    base = _walk_file(tmp_path / "b/goal_walk.json", [_robot(7, 0.005), _robot(8, 0.01, 2.0)])
    walk = _walk_file(tmp_path / "w/goal_walk.json", [_robot(7, 0.025), _robot(8, 0.01, 2.0)])
    out = tmp_path / "pair"
    assert goal_pair.main(["--pair", "try", str(walk), str(base), "--also-within", "1",
                           "--out", str(out)]) == 0
    res = json.loads((out / "goal_pair.json").read_text())
    assert res["pairs"][0]["paired"]["ended_within_1cm"]["diff_mean"] == -0.5
    assert res["command"].endswith(" --also-within 1 --out " + str(out))
    md = (out / "goal_pair.md").read_text()
    assert "| ended within 1 cm [points] |" in md and "| 50 / 100: -50 ± " in md


def test_goal_pair_cli_names_a_file_that_is_not_a_goal_walk(tmp_path, capsys):
    from rwd_env.experiments import goal_pair

    bad = tmp_path / "x.json"
    bad.write_text(json.dumps({"episodes": []}))
    with pytest.raises(SystemExit):
        goal_pair.main(["--pair", "a", str(bad), str(bad), "--out", str(tmp_path / "o")])
    assert f"{bad}: expected a goal walk's JSON" in capsys.readouterr().err


def _ended(seed, goal, end, time_s):
    return {**_robot(seed, float(np.hypot(*np.subtract(end, goal))), time_s, goal=goal),
            "end": list(end)}


def test_goal_breakdown_tells_never_arriving_from_not_staying_per_band():
    """Two bands over [0, 2] m ahead: the near band's two robots both came within 3 cm
    and one ended there; the far band's two never came, ending 0.3 and 0.1 m short and
    0.1 and 0.05 m aside (medians 0.2 and 0.075); the last row is every robot."""
    from rwd_env.experiments.goal_breakdown import breakdown

    rows = [_ended(0, (0.5, 0.0), (0.51, 0.0), 2.0), _ended(1, (0.6, 0.0), (0.7, 0.0), 3.0),
            _ended(2, (1.5, 0.0), (1.2, 0.1), None), _ended(3, (1.8, 0.0), (1.7, -0.05), None)]
    near, far, every = breakdown(rows, np.array([0.0, 1.0, 2.0]))
    assert near == {"band": [0.0, 1.0], "robots": 2, "came_within": 1.0,
                    "ended_within": 0.5, "ended_of_came": 0.5, "never_came": 0,
                    "never_came_short_m": None, "never_came_aside_m": None}
    assert far["robots"] == 2 and far["came_within"] == 0.0 and far["ended_of_came"] is None
    assert far["never_came_short_m"] == pytest.approx(0.2, abs=1e-12)
    assert far["never_came_aside_m"] == pytest.approx(0.075, abs=1e-12)
    assert every["band"] is None and every["robots"] == 4 and every["ended_within"] == 0.25


def test_goal_breakdown_shortfall_is_along_the_bearing_to_the_goal():
    """A goal 45 degrees to the left: an end 1 m back along that bearing is 1 m short and
    on the line; one at the goal plus 1 m to the bearing's left is 0 short, 1 left."""
    from rwd_env.experiments.goal_breakdown import shortfall

    g = np.array([1.0, 1.0]) * np.sqrt(2)
    short, left = shortfall(g, g - np.array([1.0, 1.0]) / np.sqrt(2))
    assert (short, left) == pytest.approx((1.0, 0.0), abs=1e-12)
    assert shortfall(g, g + np.array([-1.0, 1.0]) / np.sqrt(2)) == \
        pytest.approx((0.0, 1.0), abs=1e-12)


def test_goal_breakdown_refuses_no_bands_and_names_a_bad_walk(tmp_path, capsys):
    from rwd_env.experiments import goal_breakdown

    with pytest.raises(ValueError, match="bands must be an integer >= 1, got 0"):
        goal_breakdown.band_edges(0.4, 0)
    bad = tmp_path / "x.json"
    bad.write_text(json.dumps({"episodes": []}))
    with pytest.raises(SystemExit):
        goal_breakdown.main(["--walk", "a", str(bad), "--out", str(tmp_path / "o")])
    assert f"{bad}: expected a goal walk's JSON" in capsys.readouterr().err


def test_goal_breakdown_cli_writes_a_table_per_walk_with_its_command(tmp_path):
    from rwd_env.experiments import goal_breakdown

    walk = _walk_file(tmp_path / "w/goal_walk.json",
                      [_ended(0, (0.2, 0.0), (0.21, 0.0), 2.0),
                       _ended(1, (0.3, 0.01), (0.25, 0.0), None)])
    out = tmp_path / "b"
    assert goal_breakdown.main(["--walk", "mine", str(walk), "--out", str(out)]) == 0
    res = json.loads((out / "goal_breakdown.json").read_text())
    assert res["command"].endswith(f"--walk mine {walk} --out {out}")
    assert len(res["edges_m"]) == 4 and [r["robots"] for r in res["walks"]["mine"]][-1] == 2
    md = (out / "goal_breakdown.md").read_text()
    assert md.startswith(f"Regenerate: `{res['command']}`") and "**mine**" in md


def test_goal_trained_command_policy_keeps_the_command_policys_contract():
    """policies/floor_command_goal (floor_command trained on in goal episodes) observes and
    acts as policies/floor_command does: every policy key and the exported observation
    layout are the same, so the runner and the goal walk take either; only the
    evaluation's keys (the goal episodes, the rewards) differ."""
    from rwd_env.envs.config import policy_options
    from rwd_env.evaluation import Controller

    a, b = (Controller(REPO / "policies" / p) for p in ("floor_command", "floor_command_goal"))
    assert policy_options(a.cfg) == policy_options(b.cfg)
    meta = [json.loads((REPO / "policies" / p / "metadata.json").read_text())
            for p in ("floor_command", "floor_command_goal")]
    assert meta[0]["observation_layout"] == meta[1]["observation_layout"]
    assert (a.cfg.command_goal_probability, b.cfg.command_goal_probability) == (0.0, 0.5)


# ---- stop oracle (issue 28) -----------------------------------------------------------
def _oracle(**kw):
    from rwd_env.experiments import stop_oracle as so
    from rwd_env.operator import Tracker

    args = {"steps": 40, "within": 1.0, "tol": 1.0, "horizon": 10, "every": 1, **kw}
    return so.run(_ModulatedCommandedOpenLoop(), 2, 500000, 2828, Tracker(), **args)


def test_stop_oracle_copies_stand_where_their_robots_stand_a_horizon_later():
    """Every look takes (tol 1 m): each robot is stopped at its first look, and its torso
    10 steps on is where its copy's was, to the last bit."""
    r = _oracle()
    assert [row["stopped"] for row in r["robots"]] == [True, True]
    assert [row["checked_m"] for row in r["robots"]] == [0.0, 0.0]
    assert r["copy_steps"] == 2 * 10


def test_stop_oracle_keeps_a_stopped_robot_stopped_and_ends_it_where_its_copy_stood():
    r = _oracle()
    goals = [row["goal"] for row in r["plain"]["robots"]]
    for row, goal in zip(r["robots"], goals, strict=True):
        assert row["error_m"] == row["predicted_m"]
        assert np.hypot(*(np.array(row["end"]) - goal)) == pytest.approx(row["error_m"],
                                                                          abs=1e-4)
        assert 0.0 < row["stop_s"] < 40 * 0.02
    assert r["oracle"]["robots"][0]["walk_s"] == pytest.approx(40 * 0.02)  # held, not settled


def test_stop_oracle_that_takes_no_stop_walks_the_plain_walk_bit_for_bit():
    r = _oracle(tol=1e-9)
    assert not any(row["stopped"] for row in r["robots"])
    assert r["copy_steps"] > 0  # it looked
    np.testing.assert_array_equal(r["oracle"]["paths"], r["plain"]["paths"])
    assert [row["error_m"] for row in r["robots"]] == \
        [row["error_m"] for row in r["plain"]["robots"]]


def test_stop_oracle_with_a_heading_tolerance_takes_only_a_stop_that_meets_it():
    """Every stop ends within 1 m, so the heading decides: within pi all are taken, within
    1e-12 rad none; a taken stop's heading error is its copy's."""
    wide, narrow = _oracle(heading_tol=np.pi), _oracle(heading_tol=1e-12)
    assert all(row["stopped"] for row in wide["robots"])
    for row in wide["robots"]:
        assert row["heading_error_rad"] == row["predicted_heading_rad"] <= np.pi
    assert not any(row["stopped"] for row in narrow["robots"])
    assert [row["heading_error_rad"] for row in narrow["robots"]] == \
        [row["heading_error_rad"] for row in narrow["plain"]["robots"]]


def test_stop_oracle_looks_only_within_its_distance_of_the_goal():
    r = _oracle(within=1e-6)  # the goals are 13 cm or more ahead
    assert r["copy_steps"] == 0 and not any(row["stopped"] for row in r["robots"])


@pytest.mark.parametrize("kw, match", [({"stop_hold": False}, "stop_hold must be True"),
                                       ({"within": 0.0}, "within must be a distance > 0"),
                                       ({"tol": float("nan")}, "tol must be a distance > 0"),
                                       ({"horizon": 0}, "horizon must be a whole number"),
                                       ({"every": 1.5}, "every must be a whole number"),
                                       ({"heading_tol": -0.1}, "heading_tol must be None")])
def test_stop_oracle_refuses_bad_settings(kw, match):
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.experiments import stop_oracle as so
    from rwd_env.operator import Tracker

    with pytest.raises(ValueError, match=match):
        so.StopOracle(_ModulatedCommandedOpenLoop(), np.zeros((2, 2)), Tracker(), 0,
                      gw.STOP_RADIUS, None, None, **kw)


def test_stop_oracle_summary_pairs_the_two_walks():
    from rwd_env.experiments.stop_oracle import summarise

    plain = [{"error_m": e, "heading_error_rad": h, "fell": False}
             for e, h in ((0.005, 0.3), (0.025, 0.04), (0.05, 0.01), (0.04, 0.2))]
    oracle = [{"error_m": e, "heading_error_rad": h, "stopped": s, "stop_s": t,
               "checked_m": c}
              for e, h, s, t, c in ((0.008, 0.02, True, 5.0, 0.0), (0.015, 0.3, True, 7.0, None),
                                    (0.02, 0.04, True, 9.0, 0.0), (0.04, 0.2, False, None, None))]
    fig = summarise({"plain": {"robots": plain}, "oracle": {"robots": plain},
                     "robots": oracle})
    assert fig["within_3cm"]["plain"] == 0.5 and fig["within_3cm"]["oracle"] == 0.75
    assert fig["within_3cm"]["difference"] == pytest.approx(0.25)
    assert fig["within_1cm"]["oracle"] == 0.25 and fig["within_2cm"]["oracle"] == 0.75
    assert fig["distance_m"]["difference"] == pytest.approx((0.003 - 0.01 - 0.03) / 4)
    assert fig["heading_error_rad"]["difference"] == pytest.approx((-0.28 + 0.26 + 0.03) / 4)
    assert fig["both_targets"]["plain"] == 0.25 and fig["both_targets"]["oracle"] == 0.5
    assert fig["stopped"] == 0.75 and fig["stop_s_median"] == 7.0
    assert fig["checked_max_m"] == 0.0 and fig["checked_robots"] == 2


def test_stop_oracle_figure_counts_the_share_within_3_cm_as_the_table_does():
    """The titles' shares come from each robot's error_m, not from its drawn (rounded)
    end: a stop whose end is drawn 3.01 cm off but whose error is 2.999 cm counts."""
    from rwd_env.experiments.stop_oracle import within_shares

    res = {"plain": {"robots": [{"error_m": 0.031, "end": [0.2301, 0.0]},
                                {"error_m": 0.01, "end": [0.21, 0.0]}]},
           "robots": [{"error_m": 0.02999, "end": [0.2301, 0.0]},
                      {"error_m": 0.04, "end": [0.24, 0.0]}]}
    assert within_shares(res) == {"plain walk": 0.5, "with the stop oracle": 0.5}


def test_stop_oracle_writes_its_report_with_the_command(tmp_path):
    from rwd_env.experiments import stop_oracle as so

    pdir = REPO / "policies" / "floor_command_goal"
    so.main(["--policy", str(pdir), "--robots", "2", "--seconds", "0.2", "--linger", "1",
             "--clock-floor", "0.5", "--out", str(tmp_path)])
    res = json.loads((tmp_path / "stop_oracle.json").read_text())
    assert res["horizon_s"] == 2.0 and res["linger_s"] == 1.0 and res["stop_hold"] is True
    assert res["command"].endswith("--clock-floor 0.5 --within 0.05 --tol 0.03 --horizon 2 "
                                   f"--every 2 --seconds 0.2 --linger 1 --out {tmp_path}")
    assert len(res["robots"]) == 2 and "ended within 3 cm" in \
        (tmp_path / "stop_oracle.md").read_text()
    assert (tmp_path / "stop_oracle.png").stat().st_size > 0


def test_stop_oracle_back_up_reaches_both_walks_and_its_report(tmp_path, monkeypatch):
    """--back-up 0.5: the plain walk and the oracle's walk are both run with back_up 0.5
    (the oracle's controller sets the env's key); the command and the JSON carry it."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.experiments import stop_oracle as so

    seen, env_run = [], gw.run

    def spy(*args, **kw):
        seen.append(kw.get("back_up"))
        res = env_run(*args, **kw)
        seen.append(res["steered"].env_kwargs().get("back_up"))
        return res

    monkeypatch.setattr(gw, "run", spy)
    so.main(["--policy", str(REPO / "policies" / "floor_command_goal"), "--robots", "2",
             "--seconds", "0.1", "--clock-floor", "0.5", "--back-up", "0.5", "--out",
             str(tmp_path)])
    assert seen == [0.5] * 4
    res = json.loads((tmp_path / "stop_oracle.json").read_text())
    assert res["back_up"] == 0.5 and "--clock-floor 0.5 --back-up 0.5 --within" in \
        res["command"]


@pytest.mark.parametrize("key,value,clauses", [
    ("stop_behind", 0.03, ["both operators also stop a robot within 3 cm of a goal"]),
    ("switch_band", 0.35, [])])
def test_stop_oracle_operator_setting_reaches_both_walks_and_its_report(
        tmp_path, monkeypatch, key, value, clauses):
    """--stop-behind 0.03 / --switch-band 0.35: the plain walk's and the oracle's
    operators both get the setting; the command, the md and the JSON carry it."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.experiments import stop_oracle as so

    flag = "--" + key.replace("_", "-")
    seen, env_run = [], gw.run

    def spy(*args, **kw):
        res = env_run(*args, **kw)
        seen.append([getattr(op, key) for op in res["steered"].ops])
        return res

    monkeypatch.setattr(gw, "run", spy)
    so.main(["--policy", str(REPO / "policies" / "floor_command_goal"), "--robots", "2",
             "--seconds", "0.1", flag, str(value), "--out", str(tmp_path)])
    assert seen == [[value, value]] * 2
    res = json.loads((tmp_path / "stop_oracle.json").read_text())
    assert res[key] == value and f" {flag} {value:g} --within" in res["command"]
    md = (tmp_path / "stop_oracle.md").read_text()
    for clause in clauses:
        assert clause in md


def test_stop_oracle_copies_of_a_wire_limited_policy_carry_its_limit():
    """Under a wire speed limit tight enough to act (1 mm/s), the walks differ from the
    unlimited ones, and each stopped copy still stands where its robot does a horizon
    later, to the last bit: the copies carry the limit and each wire's last command."""
    from rwd_env.evaluation import Controller, WireSpeedLimited
    from rwd_env.experiments import stop_oracle as so
    from rwd_env.operator import Tracker

    policy = Controller(REPO / "policies" / "floor_command_goal")
    args = {"steps": 40, "within": 1.0, "tol": 1.0, "horizon": 10, "every": 1}
    free = so.run(policy, 2, 500000, 2828, Tracker(), **args)
    held = so.run(WireSpeedLimited(policy, 0.001), 2, 500000, 2828, Tracker(), **args)
    assert [row["checked_m"] for row in held["robots"]] == [0.0, 0.0]
    assert [row["stopped"] for row in held["robots"]] == [True, True]
    assert not np.array_equal(held["plain"]["paths"], free["plain"]["paths"])


def test_stop_oracle_wire_speed_limit_is_in_its_command_md_and_json(tmp_path):
    from rwd_env.experiments import stop_oracle as so

    pdir = REPO / "policies" / "floor_command_goal"
    for flags, want in ((["--wire-speed-limit", "0.05"], 0.05), ([], None)):
        out = tmp_path / str(want)
        so.main(["--policy", str(pdir), "--robots", "2", "--seconds", "0.1", *flags,
                 "--out", str(out)])
        res = json.loads((out / "stop_oracle.json").read_text())
        md = (out / "stop_oracle.md").read_text()
        assert res.get("wire_speed_limit") == want
        assert (" --wire-speed-limit 0.05 --within " in res["command"]) == (want is not None)
        assert ("at most 5 cm/s from the last (`wire_speed_limit`)" in md) == \
            (want is not None)


@pytest.mark.parametrize("argv, match", [(["--robots", "1"], "--robots must be >= 2"),
                                         (["--linger", "-1"], "--linger must be"),
                                         (["--horizon", "0"], "--horizon must be at least"),
                                         (["--wire-speed-limit", "-0.05"],
                                          "wire_speed_limit must be None or a finite speed > "
                                          "0 (m/s), got -0.05")])
def test_stop_oracle_cli_refuses_bad_arguments(argv, match, capsys):
    from rwd_env.experiments import stop_oracle as so

    with pytest.raises(SystemExit):
        so.main(argv + ["--out", "/nonexistent"])
    assert match in capsys.readouterr().err


def test_command_tracking_wire_speed_limit_is_in_its_command_md_and_json(tmp_path,
                                                                       monkeypatch):
    """--wire-speed-limit walks the policy as WireSpeedLimited and the bound (--mpc) with
    the limit on its env; the flag is in the report's command, its sentence in the md and
    the limit in the JSON."""
    from rwd_env.experiments import command_tracking as ct

    seen = []
    run = ct.run

    def spy(policy, *args, **kw):
        seen.append(policy.env_kwargs().get("wire_speed_limit"))
        return run(policy, *args, steps=10, **{k: v for k, v in kw.items() if k != "steps"})

    monkeypatch.setattr(ct, "run", spy)
    out = tmp_path / "ct"
    assert ct.main(["--policy", str(REPO / "policies" / "floor_command_goal"), "--robots",
                    "4", "--bins", "2", "--wire-speed-limit", "0.05", "--out", str(out)]) == 0
    d = json.loads((out / "command_tracking.json").read_text())
    assert seen == [0.05] and d["wire_speed_limit"] == 0.05
    assert d["command"].endswith(f"--bins 2 --wire-speed-limit 0.05 --out {out}")
    assert "at most 5 cm/s from the last (`wire_speed_limit`)" in \
        (out / "command_tracking.md").read_text()
    out = tmp_path / "bound"
    assert ct.main(["--mpc", "--samples", "3", "--horizon", "5", "--robots", "4", "--bins",
                    "2", "--wire-speed-limit", "0.05", "--out", str(out)]) == 0
    d = json.loads((out / "command_tracking.json").read_text())
    assert seen == [0.05, 0.05] and d["wire_speed_limit"] == 0.05
    assert d["command"].startswith("python -m rwd_env.experiments.command_tracking --mpc "
                                   "--samples 3 --horizon 5 ")
    assert d["command"].endswith(f"--bins 2 --wire-speed-limit 0.05 --out {out}")


def test_command_tracking_records_a_policys_own_wire_speed_limit(tmp_path, monkeypatch):
    """A policy trained under a limit (goalw_s11's 0.05 m/s) walks under it without the
    flag: the md's sentence and the JSON say so; the command has no flag."""
    from rwd_env.experiments import command_tracking as ct

    run = ct.run
    monkeypatch.setattr(ct, "run", lambda policy, *args, **kw: run(
        policy, *args, steps=10, **{k: v for k, v in kw.items() if k != "steps"}))
    out = tmp_path / "ct"
    assert ct.main(["--policy", str(GOALW), "--robots", "4", "--bins", "2",
                    "--out", str(out)]) == 0
    d = json.loads((out / "command_tracking.json").read_text())
    assert d["wire_speed_limit"] == 0.05 and "--wire-speed-limit" not in d["command"]
    assert "at most 5 cm/s from the last (`wire_speed_limit`)" in \
        (out / "command_tracking.md").read_text()


def test_command_tracking_ranges_of_bins_recover_the_grids_ranges():
    """The bin centres of a 3 x 3 grid over forward [0, 0.04] m/s and yaw [-0.05, 0.05]
    rad/s give back 0.04 m/s and 0.1 rad/s; one yaw bin (centre 0) is refused."""
    from rwd_env.experiments.command_tracking import ranges_of_bins

    f = [(k + 0.5) / 3 * 0.04 for k in range(3)]
    y = [-0.05 + (k + 0.5) / 3 * 0.1 for k in range(3)]
    assert ranges_of_bins(f, y) == pytest.approx((0.04, 0.1), abs=1e-15)
    with pytest.raises(ValueError, match="2 yaw-rate bins"):
        ranges_of_bins(f, [0.0])


def test_command_tracking_bin_errors_are_the_rms_of_the_rows_over_the_range():
    """Two rows in one bin with forward errors 0.003 and 0.004 m/s over a 0.04 range:
    sqrt((9 + 16) / 2) mm/s / 40 mm/s; a row without a full period is left out, and a bin
    with none is not listed."""
    from rwd_env.experiments.command_tracking import bin_errors

    rows = [{"command": [0.02, 0.0], "forward_rms_error": 0.003, "yaw_rms_error": 0.01},
            {"command": [0.02, 0.0], "forward_rms_error": 0.004, "yaw_rms_error": 0.02},
            {"command": [0.02, 0.0], "forward_rms_error": None, "yaw_rms_error": None},
            {"command": [0.01, 0.0], "forward_rms_error": None, "yaw_rms_error": None}]
    (b,) = bin_errors({"rows": rows, "forward_bins": [0.01, 0.02], "yaw_bins": [0.0]},
                      0.04, 0.1)
    assert (b["forward"], b["yaw_rate"], len(b["rows"])) == (0.02, 0.0, 2)
    assert b["forward_error"] == pytest.approx(np.sqrt((0.003 ** 2 + 0.004 ** 2) / 2) / 0.04)
    assert b["yaw_error"] == pytest.approx(np.sqrt((0.01 ** 2 + 0.02 ** 2) / 2) / 0.1)


def _targets_tree(root: Path) -> None:
    """A made-up results tree with every source goal_targets reads, figures known."""
    from rwd_env.experiments.goal_targets import SOURCES

    def put(key, k, d):
        p = root / SOURCES[key][k]
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(d))

    def walk_row(err, head, speed, fell=False):
        return {"error_m": err, "heading_error_rad": head, "path_speed_cm_s": speed,
                "time_s": None if speed is None else 1.0, "open_loop_speed_cm_s": 1.0,
                "fell": fell, "open_loop_fell": False}

    put("walk", 0, {"robots": [walk_row(0.01, 0.2, 4.0), walk_row(0.05, 0.9, 2.0)]})
    put("walk", 1, {"robots": [walk_row(0.02, 0.4, None), walk_row(0.03, 0.3, 6.0, True)]})
    put("perfect_tracker", 0, {"robots": [{"error_m": 0.04}]})
    put("perfect_tracker", 1, {"robots": [{"error_m": 0.02}]})
    put("mocap", 0, {"robots": [{"error_m": 0.01}, {"error_m": 0.05}],
                     "tracker": {"rate_hz": 50.0, "latency_s": 0.01, "position_noise_m": 0.001,
                                 "yaw_noise_rad": 0.005}})
    put("mocap", 1, {"robots": [{"error_m": 0.02}]})
    put("oracle", 0, {"robots": [{"error_m": 0.029}, {"error_m": 0.031}]})
    put("oracle", 1, {"robots": [{"error_m": 0.01}, {"error_m": 0.02}]})
    put("oracle_heading", 0, {"robots": [{"error_m": 0.01, "heading_error_rad": 0.1},
                                         {"error_m": 0.04, "heading_error_rad": 0.0}]})
    put("bound", 0, {"robots": [walk_row(0.0, 0.5, 4.0), walk_row(0.1, 0.0, None)]})
    grid = {"forward_bins": [0.01, 0.03], "yaw_bins": [-0.025, 0.025]}
    put("tracking", 0, {**grid, "rows": [{"command": [0.03, 0.025], "forward_rms_error": 0.02,
                                          "yaw_rms_error": 0.01}]})
    put("bound_tracking", 0, {**grid, "rows": [{"command": [0.01, -0.025],
                                                "forward_rms_error": 0.004,
                                                "yaw_rms_error": 0.03}]})

    def eps(values):
        return [{"seed": 900000 + i, "roll_rms_rad": v, "pitch_rms_rad": v,
                 "drag_fraction": 0.5} for i, v in enumerate(values)]

    put("balance", 0, {"per_episode": {"floor_command_goal_x/randomized": eps([0.1, 0.2, 0.3]),
                                       "floor/randomized": eps([0.2, 0.3, 0.4])}})

    def paired(m, ci):
        return {"diff_mean": m, "diff_ci95": ci, "ratio_of_means": 1.0}

    bound = {"paired": {"roll_rms_rad": paired(-0.02, 0.01), "pitch_rms_rad": paired(0.01, 0.02),
                        "drag_fraction": paired(0.05, 0.01)},
             "forward_error": [0.25, 0.01], "yaw_error": [0.6, 0.02]}
    put("balance_bound", 0, {"reference": "floor", "seeds": [900000, 900001, 900002],
                             "controllers": ["mpc_command_balance16", "floor_command_goal_x",
                                             "floor"],
                             "summary": {"mpc_command_balance16": bound}})
    put("room", 0, {"goals": [{"bound_rad": 0.0}, {"bound_rad": 0.1}, {"bound_rad": 0.05}]})
    put("spin", 0, {"spin_to": [{"robots": [{}, {}], "within_after_hold": 1, "moved_cm": 2.0},
                                {"robots": [{}, {}], "within_after_hold": 2, "moved_cm": 4.0}]})
    put("bus", 0, {"robots": [{"bus_to_env_m": 0.005, "noisy_to_env_m": 0.02,
                               "bus": {"torque_enabled_after": [], "error_m": 0.01},
                               "env": {"error_m": 0.025}},
                              {"bus_to_env_m": 0.03, "noisy_to_env_m": 0.04,
                               "bus": {"torque_enabled_after": [1], "error_m": 0.05},
                               "env": {"error_m": 0.02}}]})


def test_goal_targets_reads_each_figure_from_its_source(tmp_path):
    """On a made-up tree: 3 of 4 walks within 3 cm (heading 0.3 over those), 1 of 2 under
    the perfect tracker, 2 of 3 under motion capture, 3 of 4 oracle stops, the room ruling
    out 1 of 3 bearings (more than 0.05 rad outside), a spin ending 3 of 4 within 0.05
    rad, the path speed 4 cm/s against 1, one fall, the worst bins (0.5 over the forward
    range, 0.3 over the yaw range), roll paired -0.1 (met), drag +0 (met), the balance
    bound's paired figures and tracking errors (the command policy beside it left out), 1
    of 2 over the bus within 1 cm, one motor left on."""
    from rwd_env.experiments.goal_targets import figures

    _targets_tree(tmp_path)
    f = figures(tmp_path)
    assert f["within_3cm"] == {"robots": 4, "ended": 3, "oracle_robots": 4, "oracle_ended": 3,
                               "perfect_robots": 2, "perfect_ended": 1, "mocap_robots": 3,
                               "mocap_ended": 2, "mocap_tracker": {
                                   "rate_hz": 50.0, "latency_s": 0.01,
                                   "position_noise_m": 0.001, "yaw_noise_rad": 0.005},
                               "bound_robots": 2, "bound_ended": 1}
    assert f["heading_error_rad"]["walk"] == pytest.approx(0.3)
    assert (f["heading_error_rad"]["oracle"], f["heading_error_rad"]["bound"]) == (0.1, 0.5)
    h = f["heading_error_rad"]
    assert (h["room_goals"], h["room_ruled_out"]) == (3, 1)
    assert (h["spin_robots"], h["spin_within"], h["spin_moved_cm"]) == (4, 3, 3.0)
    assert f["speed_ratio"]["walk"] == pytest.approx(4.0)
    assert f["falls"] == {"walk": 1, "open_loop": 0}
    assert f["tracking_worst_bin"]["policy"] == pytest.approx(0.02 / 0.04)
    assert f["tracking_worst_bin"]["bound"] == pytest.approx(0.03 / 0.1)
    roll = f["balance"]["roll_rms_rad"]
    assert roll["diff"] == pytest.approx(-0.1) and roll["met"]
    assert f["balance"]["drag_fraction"]["diff"] == 0.0 and f["balance"]["drag_fraction"]["met"]
    assert f["balance_bound"] == {"16": {
        "roll_rms_rad": {"diff": -0.02, "ci": 0.01}, "pitch_rms_rad": {"diff": 0.01, "ci": 0.02},
        "drag_fraction": {"diff": 0.05, "ci": 0.01}, "forward_error": 0.25, "yaw_error": 0.6}}
    assert f["bus"] == {"robots": 2, "within_1cm": 1, "mean_to_env_m": pytest.approx(0.0175),
                        "noise_to_env_m": pytest.approx(0.03), "torque_left_on": 1,
                        "bus_ended": 1, "env_ended": 2}


def test_goal_targets_reads_each_sources_wire_speed_limit(tmp_path):
    """The limit is read from a JSON's wire_speed_limit key or, failing it, from its
    command's flag; a source with neither ran without one; the header says which."""
    from rwd_env.experiments import goal_targets as gt

    _targets_tree(tmp_path)
    for k in (0, 1):
        p = tmp_path / gt.SOURCES["walk"][k]
        p.write_text(json.dumps({**json.loads(p.read_text()), "wire_speed_limit": 0.05}))
    _edit_source(tmp_path, "balance", lambda d: d.update(
        command="python training/evaluate.py --stop-hold --wire-speed-limit 0.05"))
    limits = gt.wire_limits(gt.load_sources(tmp_path))
    assert (limits["walk"], limits["balance"], limits["bound"], limits["bus"]) == \
        (0.05, 0.05, None, None)
    assert gt.limits_sentence({"walk": 0.05, "balance": 0.05, "bound": None}) == (
        "Sources run under the wire speed limit of 5 cm/s: `walk`, `balance`; without a "
        "wire speed limit: `bound`.")
    gt.main(["--results", str(tmp_path), "--out", str(tmp_path / "out")])
    assert "under the wire speed limit of 5 cm/s: `walk`, `balance`; without a wire speed " \
        "limit: `oracle`" in (tmp_path / "out" / "targets.md").read_text()


def test_goal_targets_reads_each_sources_back_up_and_marks_the_true_state_walks_without(
        tmp_path):
    """The backing turn is read from a JSON's back_up key or its command's --back-up; a
    source with neither did not back up; the header says which, and the perfect tracker
    and the stop oracle are marked as walked without it where the stack's walk backs up;
    files of one source that differ are refused."""
    from rwd_env.experiments import goal_targets as gt

    _targets_tree(tmp_path)
    for k in (0, 1):
        _edit_source(tmp_path, "walk", lambda d: d.update(back_up=0.5), k)
    _edit_source(tmp_path, "bus", lambda d: d.update(
        command="python -m rwd_env.experiments.goal_bus --back-up 0.5 --out x"))
    backs = gt.back_ups(gt.load_sources(tmp_path))
    assert (backs["walk"], backs["bus"], backs["perfect_tracker"], backs["tracking"]) == \
        (0.5, 0.5, None, None)
    assert gt.back_up_sentence({"walk": 0.5, "bound": None}) == (
        "Sources run backing up at a turn on the spot (`--back-up 0.5`): `walk`; without "
        "it: `bound` (`tracking`'s fixed commands and `balance`'s random ones, with no goal "
        "episodes, never ask for a turn on the spot, so it changes none of their walks).")
    gt.main(["--results", str(tmp_path), "--out", str(tmp_path / "out")])
    md = (tmp_path / "out" / "targets.md").read_text()
    assert "(a perfect tracker, without `--back-up`)" in md
    assert "stop oracle without `--back-up` 3 of 4" in md
    assert "with a motion-capture tracker (50 Hz, 10 ms, 1 mm, 0.005 rad), deployable, 2 of " \
        "3 (66.7%)" in md
    _edit_source(tmp_path, "walk", lambda d: d.update(back_up=None), 1)
    with pytest.raises(ValueError, match="walk: its files backed up differently"):
        gt.figures(tmp_path)


def test_goal_targets_reads_each_sources_stop_behind_and_marks_the_true_state_walks_without(
        tmp_path):
    """The passed-goal stop is read from a goal walk's operator.stop_behind, a bus or oracle
    run's stop_behind or a command's --stop-behind; a source with none did not stop so;
    the header says which, and the perfect tracker is marked as walked without it where
    the stack's walk stops so; files of one source that differ are refused."""
    from rwd_env.experiments import goal_targets as gt

    _targets_tree(tmp_path)
    for k in (0, 1):
        _edit_source(tmp_path, "walk", lambda d: d.update(operator={"stop_behind": 0.03}), k)
        _edit_source(tmp_path, "oracle", lambda d: d.update(stop_behind=0.03), k)
    _edit_source(tmp_path, "bus", lambda d: d.update(
        command="python -m rwd_env.experiments.goal_bus --stop-behind 0.03 --out x"))
    stops = gt.stops_behind(gt.load_sources(tmp_path))
    assert (stops["walk"], stops["oracle"], stops["bus"], stops["perfect_tracker"]) == \
        (0.03, 0.03, 0.03, None)
    assert gt.stop_behind_sentence({"walk": 0.03, "bound": None}) == (
        "Sources run stopping within 3 cm of a goal behind the robot (`--stop-behind "
        "0.03`): `walk`; without it: `bound` (`tracking` walks fixed commands and `balance` "
        "the env's random ones, with no goal episodes: no operator, so it changes none of "
        "their walks).")
    gt.main(["--results", str(tmp_path), "--out", str(tmp_path / "out")])
    md = (tmp_path / "out" / "targets.md").read_text()
    assert "(a perfect tracker, without `--stop-behind`)" in md
    assert "stop oracle 3 of 4" in md
    _edit_source(tmp_path, "walk", lambda d: d.update(operator={}), 1)
    with pytest.raises(ValueError, match="walk: its files stopped at a passed goal "
                                         "differently"):
        gt.figures(tmp_path)


def test_goal_targets_reads_each_sources_switch_band(tmp_path):
    """The switch's hysteresis is read as the passed-goal stop is (a goal walk's operator,
    a bus run's key, a command's --switch-band); the header says which sources ran with
    it and the perfect tracker without it is marked."""
    from rwd_env.experiments import goal_targets as gt

    _targets_tree(tmp_path)
    for k in (0, 1):
        _edit_source(tmp_path, "walk", lambda d: d.update(operator={"switch_band": 0.35}), k)
    _edit_source(tmp_path, "bus", lambda d: d.update(switch_band=0.35))
    _edit_source(tmp_path, "bound", lambda d: d.update(command="goal_walk --switch-band 0.1"))
    bands = gt.switch_bands(gt.load_sources(tmp_path))
    assert (bands["walk"], bands["bus"], bands["bound"], bands["mocap"]) == \
        (0.35, 0.35, 0.1, None)
    assert gt.switch_band_sentence({"walk": 0.35, "bound": None}) == (
        "Sources run switching between walking forward and backing up with 0.35 rad of "
        "hysteresis (`--switch-band 0.35`): `walk`; without it: `bound` (`tracking` walks "
        "fixed commands and `balance` the env's random ones, with no goal episodes: no "
        "operator, so it changes none of their walks).")
    gt.main(["--results", str(tmp_path), "--out", str(tmp_path / "out")])
    assert "(a perfect tracker, without `--switch-band`)" in \
        (tmp_path / "out" / "targets.md").read_text()


def test_goal_targets_refuses_a_source_whose_files_ran_under_different_limits(tmp_path):
    from rwd_env.experiments import goal_targets as gt

    _targets_tree(tmp_path)
    _edit_source(tmp_path, "walk", lambda d: d.update(wire_speed_limit=0.05))
    with pytest.raises(ValueError, match="walk: its files ran under different wire speed "
                                         "limits .*: 0.05, .*: None"):
        gt.figures(tmp_path)


def test_goal_targets_reads_a_balance_bound_walked_under_a_limit_by_its_weight(tmp_path):
    """A bound walked under the wire speed limit is named mpc_command_balance16_wire0.05:
    its row is weight 16's, as the bound's without the limit is."""
    from rwd_env.experiments.goal_targets import figures

    _targets_tree(tmp_path)
    want = figures(tmp_path)["balance_bound"]

    def rename(d):
        d["controllers"][0] = "mpc_command_balance16_wire0.05"
        d["summary"] = {"mpc_command_balance16_wire0.05": d["summary"]["mpc_command_balance16"]}

    _edit_source(tmp_path, "balance_bound", rename)
    assert figures(tmp_path)["balance_bound"] == want and list(want) == ["16"]


def test_goal_targets_names_a_missing_source(tmp_path):
    from rwd_env.experiments.goal_targets import SOURCES, figures

    _targets_tree(tmp_path)
    (tmp_path / SOURCES["bus"][0]).unlink()
    with pytest.raises(FileNotFoundError, match="bus: .*goal_bus.json is missing"):
        figures(tmp_path)


def _edit_source(root: Path, key: str, edit, k: int = 0) -> None:
    """``_targets_tree``'s source ``key`` (its ``k``-th file) rewritten by ``edit(dict)``."""
    from rwd_env.experiments.goal_targets import SOURCES

    p = root / SOURCES[key][k]
    d = json.loads(p.read_text())
    edit(d)
    p.write_text(json.dumps(d))


def test_goal_targets_refuses_balance_on_different_seeds(tmp_path):
    from rwd_env.experiments.goal_targets import figures

    _targets_tree(tmp_path)
    _edit_source(tmp_path, "balance",
                 lambda d: d["per_episode"]["floor/randomized"][0].update(seed=1))
    with pytest.raises(ValueError, match="not on the same seeds"):
        figures(tmp_path)


def test_goal_targets_refuses_a_balance_bound_on_other_seeds(tmp_path):
    """The balance bound must be paired against floor on the balance run's own robots."""
    from rwd_env.experiments.goal_targets import figures

    _targets_tree(tmp_path)
    _edit_source(tmp_path, "balance_bound", lambda d: d.update(seeds=[500000, 500001, 500002]))
    with pytest.raises(ValueError, match=r"balance run's seeds \(900000\+3\), got floor on "
                                         r"500000\+3"):
        figures(tmp_path)


def test_the_committed_targets_table_is_current():
    """results/goal_walk/targets/targets.md holds the table its sources give now: a source
    regenerated without it fails here."""
    from rwd_env.experiments.goal_targets import figures, table

    repo = Path(__file__).resolve().parents[1]
    md = (repo / "results/goal_walk/targets/targets.md").read_text()
    for line in table(figures(repo / "results")):
        assert line in md.splitlines()


def test_the_committed_probes_tradeoff_table_is_current():
    """results/goal_walk/balance_bound/probes/val/tradeoff.md is what its script gives from
    the committed eval.json files now: a walk regenerated without it fails here."""
    t = _probes_script("tradeoff")
    md = (t.HERE / "val" / "tradeoff.md").read_text()
    assert t.report(t.rows(t.BARE), t.rows(t.WRAPPED)) == md


@pytest.mark.parametrize("name, family", [("heavyn_s11", "heavyn"),
                                          ("heavyn3m_s13_hold_clock0.5", "heavyn3m"),
                                          ("b02_f12", "b02_f12"),
                                          ("floor_command_goal_hold_clock0.5",
                                           "floor_command_goal")])
def test_the_probes_tradeoff_groups_every_seed_and_wrapping_of_a_probe(name, family):
    assert _probes_script("tradeoff").family(name) == family


def _script(rel: str, name: str):
    """The script at ``rel`` (from the repository root) imported as module ``name``."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, REPO / rel)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _probes_script(name):
    return _script(f"results/goal_walk/balance_bound/probes/{name}.py", f"probes_{name}")


def test_the_probes_ground_row_gives_medians_stood_robots_and_the_ratio_of_sums():
    """Moved 1, 2, 10 and NaN (a walk that ended in its first seconds, left out) cm against
    asked 20 cm each: median 2.0, least 1.0, two of three under 3 cm, 13 / 60 = 0.22."""
    g = _probes_script("ground")
    r = {"name": "p", "moved_m": [0.01, 0.02, 0.10, float("nan")],
         "asked_m": [0.2, 0.2, 0.2, float("nan")]}
    assert g.row(r) == "| `p` | 2.0 | 1.0 | 2 of 3 | 20.0 | 0.22 |"


def test_the_probes_ground_refuses_a_policy_without_commands_by_name(tmp_path):
    g = _probes_script("ground")
    with pytest.raises(ValueError, match=r"policies/floor: expected a command policy"):
        g.main(["--policy", str(REPO / "policies/floor"), "--robots", "1",
                "--out", str(tmp_path / "g")])
    assert not (tmp_path / "g").exists()


def test_the_probes_tension_governor_pays_out_by_the_excess_and_takes_it_back():
    """At a 100 N limit: a wire at 140 N gains 40 x RELIEF_GAIN, one at 100 N keeps its
    relief, one at 20 N gives back 80 x RELIEF_GAIN but not below zero, and the relief
    never passes RELIEF_MAX."""
    g = _probes_script("governors")
    k = g.RELIEF_GAIN
    relief = np.array([[0.0, 1e-3, 1e-3, g.RELIEF_MAX]])
    out = g.relief_step(relief, np.array([[140.0, 100.0, 20.0, 190.0]]), 100.0)
    np.testing.assert_allclose(out, [[40 * k, 1e-3, max(1e-3 - 80 * k, 0.0), g.RELIEF_MAX]])


def test_the_probes_clock_ceiling_caps_the_walking_scale_and_leaves_slower_clocks():
    """walking_scale 1, modulation 0.99: a ceiling of 0.8 is a clock action of -0.2/0.99;
    an action above it is cut to it, one below and the other entries are left."""
    from rwd_env.envs.config import EnvConfig

    g = _probes_script("governors")
    cfg = EnvConfig(task="floor", gait_modulation=True, modulation_scale=0.99)
    a = np.array([[0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [0, 0, 0, 0, -0.9, 0]])
    out = g.clock_cap(a, cfg, 0.8)
    assert out[0, 4] == pytest.approx(-0.2 / 0.99)
    assert 1.0 * (1 + 0.99 * out[0, 4]) == pytest.approx(0.8)
    np.testing.assert_array_equal(out[1], a[1])
    np.testing.assert_array_equal(np.delete(out[0], 4), np.delete(a[0], 4))


def test_the_probes_excursions_are_the_runs_down_each_walk():
    """Walk 0 over for periods 1-2 and 4, walk 1 for the last period only: runs 2, 1, 1."""
    g = _probes_script("governors")
    over = np.array([[0, 0], [1, 0], [1, 0], [0, 0], [1, 1]], dtype=bool)
    assert g.excursions(over) == [2, 1, 1]


def test_the_probes_governors_refuse_an_unknown_governor_by_name():
    g = _probes_script("governors")
    with pytest.raises(ValueError, match=r"kind must be None, 'tension', 'ceiling' or "
                                         r"'wire', got 'x'"):
        g.Governed(None, "x", 1.0)


def test_goal_walk_tracker_flags_set_the_tracker_and_are_in_its_command_and_json(tmp_path):
    """--tracker-hz 50 --tracker-latency 0 --tracker-noise 0.001 (--tracker-yaw-noise left
    at its default): the JSON's tracker holds them, the command names the three changed
    flags and only those, the report states them."""
    from rwd_env.experiments import goal_walk as gw

    out = tmp_path / "gw"
    assert gw.main(["--policy", str(REPO / "policies/floor_command_goal"), "--robots", "2",
                    "--seconds", "0.1", "--tracker-hz", "50", "--tracker-latency", "0",
                    "--tracker-noise", "0.001", "--out", str(out)]) == 0
    d = json.loads((out / "goal_walk.json").read_text())
    assert d["tracker"] == {"rate_hz": 50.0, "latency_s": 0.0, "position_noise_m": 0.001,
                            "yaw_noise_rad": 0.02}
    assert " --tracker-hz 50 --tracker-latency 0 --tracker-noise 0.001 --seconds" in d["command"]
    assert "--tracker-yaw-noise" not in d["command"]
    assert "tracker 50 Hz, 0 ms, 1 mm, 0.02 rad" in (out / "goal_walk.md").read_text()


def test_goal_walk_tracker_flags_of_the_default_tracker_add_nothing_to_its_command():
    from rwd_env.experiments.goal_walk import tracker_flags
    from rwd_env.operator import Tracker

    assert tracker_flags(Tracker()) == ""
    assert tracker_flags(Tracker(yaw_noise_rad=0.0)) == " --tracker-yaw-noise 0"


def test_goal_walk_refuses_a_tracker_of_no_rate_by_name(tmp_path, capsys):
    from rwd_env.experiments import goal_walk as gw

    with pytest.raises(SystemExit):
        gw.main(["--policy", str(REPO / "policies/floor_command_goal"), "--robots", "2",
                 "--tracker-hz", "0", "--out", str(tmp_path / "gw")])
    assert "tracker: rate_hz must be > 0, got 0.0" in capsys.readouterr().err
    assert not (tmp_path / "gw").exists()


def test_goal_targets_refuses_a_balance_run_without_the_floor_policy(tmp_path):
    from rwd_env.experiments.goal_targets import figures

    _targets_tree(tmp_path)
    _edit_source(tmp_path, "balance", lambda d: d["per_episode"].pop("floor/randomized"))
    with pytest.raises(ValueError, match="must hold floor_command_goal's and floor/randomized"):
        figures(tmp_path)


# ---- command_balance: the balance bound for commanded walking ---------------------------

def _unicycle(commands: np.ndarray, start=(0.0, 0.0, 0.3)) -> np.ndarray:
    """Poses after each step of a walker that follows ``commands`` (T, 2) exactly."""
    from rwd_env.mpc import advance_pose
    from rwd_env.params import CONTROL_DT

    pose, out = np.array([start], dtype=float), []
    for c in commands:
        pose = advance_pose(pose, c[None], CONTROL_DT)
        out.append(pose[0])
    return np.array(out)


def test_command_balance_tracking_of_an_exact_walker_is_zero_across_a_command_change():
    """A walker that follows two straight commands exactly (one after the other) has no
    error: no window spans the change."""
    from rwd_env.experiments.command_balance import tracking_errors

    cmd = np.array([[0.02, 0.0]] * 300 + [[0.04, 0.0]] * 300)
    f, y = tracking_errors(_unicycle(cmd), cmd, 220, 0.04, 0.1)
    assert f == pytest.approx(0.0, abs=1e-12) and y == pytest.approx(0.0, abs=1e-12)


def test_command_balance_tracking_is_the_speed_error_over_the_range():
    """Walked at 1 cm/s and 0.01 rad/s when asked 3 cm/s and -0.04 rad/s: forward error
    about 0.02 / 0.04 (an arc's chord, a hair less) and yaw rate exactly 0.05 / 0.1."""
    from rwd_env.experiments.command_balance import tracking_errors

    walked = np.array([[0.01, 0.01]] * 500)
    asked = np.array([[0.03, -0.04]] * 500)
    f, y = tracking_errors(_unicycle(walked), asked, 220, 0.04, 0.1)
    assert y == pytest.approx(0.5, abs=1e-9)
    assert f == pytest.approx(0.5, rel=1e-3)


def test_command_balance_tracking_is_nan_where_no_command_lasts_a_period():
    from rwd_env.experiments.command_balance import tracking_errors

    cmd = np.array([[0.02, 0.0]] * 100 + [[0.0, 0.0]] * 100)
    f, y = tracking_errors(_unicycle(cmd), cmd, 220, 0.04, 0.1)
    assert np.isnan(f) and np.isnan(y)


def test_command_balance_tracking_refuses_poses_and_commands_of_other_lengths():
    from rwd_env.experiments.command_balance import tracking_errors

    with pytest.raises(ValueError, match="the same steps, got 10 and 9"):
        tracking_errors(np.zeros((10, 3)), np.zeros((9, 2)), 5, 0.04, 0.1)
    with pytest.raises(ValueError, match="period_steps must be an int >= 1, got 0"):
        tracking_errors(np.zeros((10, 3)), np.zeros((10, 2)), 0, 0.04, 0.1)


def test_command_balance_verdicts_read_the_paired_interval_and_the_tracking_target():
    """Met where the paired interval reaches zero or below (+0.01 ± 0.02 is, +0.03 ±
    0.02 is not) and where a tracking error's mean is <= 0.3."""
    from rwd_env.experiments.command_balance import verdicts

    def pair(m, ci):
        return {"diff_mean": m, "diff_ci95": ci, "ratio_of_means": 1.0}

    summary = {"floor": {},
               "bound": {"paired": {"roll_rms_rad": pair(0.01, 0.02),
                                    "pitch_rms_rad": pair(0.03, 0.02),
                                    "drag_fraction": pair(-0.1, 0.01)},
                         "forward_error": (0.3, 0.1), "yaw_error": (0.31, 0.1)}}
    assert verdicts(summary, "floor") == {"bound": {
        "roll_rms_rad": True, "pitch_rms_rad": False, "drag_fraction": True,
        "forward_error": True, "yaw_error": False}}


def test_command_balance_refuses_a_yardstick_that_takes_commands(capsys):
    from rwd_env.experiments import command_balance

    with pytest.raises(SystemExit):
        command_balance.main(["--reference", str(REPO / "policies/floor_command_goal"),
                              "--robots", "2"])
    assert "takes commands: the yardstick is a policy that walks straight" in \
        capsys.readouterr().err


def test_command_balance_refuses_a_clock_floor_without_a_policy(capsys):
    from rwd_env.experiments import command_balance

    with pytest.raises(SystemExit):
        command_balance.main(["--clock-floor", "0.5", "--robots", "2"])
    assert "--clock-floor and --stop-hold govern --policy: give one" in capsys.readouterr().err


def test_command_balance_walks_the_command_policy_as_the_balance_evaluation_does(tmp_path):
    """Two robots, a tiny bound: the command policy's and the yardstick's figures are
    training/evaluate.py's (``run_episodes``, with the same wrappers) on the same seeds,
    exactly; the bound is paired with the yardstick and walked to the commands the env
    drew (its tracking errors are numbers); the yardstick takes none, so its figures over
    the walking steps are its whole walk's."""
    from rwd_env.evaluation import ClockGoverned, StopHeld, run_episodes
    from rwd_env.experiments import command_balance

    out = tmp_path / "cb"
    pol, ref = REPO / "policies/floor_command_goal", REPO / "policies/floor"
    assert command_balance.main([
        "--robots", "2", "--seed", "500000", "--balance-weight", "1", "--samples", "3",
        "--horizon", "5", "--policy", str(pol), "--clock-floor", "0.5", "--stop-hold",
        "--reference", str(ref), "--out", str(out)]) == 0
    res = json.loads((out / "command_balance.json").read_text())
    name = "floor_command_goal_hold_clock0.5"
    assert res["controllers"] == ["mpc_command_balance1", name, "floor"]
    keys = ("steps", "roll_rms_rad", "pitch_rms_rad", "drag_fraction")
    for who, ctrl in ((name, ClockGoverned(StopHeld(Controller(pol)), 0.5)),
                      ("floor", Controller(ref))):
        ev = run_episodes("RemoteWireDrive-v0", ctrl, [500000, 500001], True)["episodes"]
        assert [{k: e[k] for k in keys} for e in res["per_episode"][who]] == \
            [{k: e[k] for k in keys} for e in ev]
    assert set(res["summary"]["mpc_command_balance1"]["paired"]) == {
        "roll_rms_rad", "pitch_rms_rad", "drag_fraction"}
    assert all(np.isfinite(e["forward_error"])
               for e in res["per_episode"]["mpc_command_balance1"])
    for e in res["per_episode"]["floor"]:  # no commands: every step is a walking step
        assert e["forward_error"] is None and e["stopped_fraction"] == 0.0
        assert e["pitch_walking_rms_rad"] == pytest.approx(e["pitch_rms_rad"], rel=1e-12)
        assert e["drag_walking_fraction"] == pytest.approx(e["drag_fraction"], rel=1e-12)
    assert (out / "command_balance.png").is_file()


def test_command_balance_wire_speed_limit_walks_the_bound_and_policy_not_the_yardstick(
        tmp_path):
    """--wire-speed-limit 0.05: the command policy's figures are training/evaluate.py's
    under the same wrappers and limit, the yardstick's its own unlimited walk, exactly; the
    bound and policy are named for the limit, which is in the command, md and JSON."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.evaluation import ClockGoverned, StopHeld, WireSpeedLimited, rollout
    from rwd_env.experiments import command_balance

    out = tmp_path / "cb"
    pol, ref = REPO / "policies/floor_command_goal", REPO / "policies/floor"
    assert command_balance.main([
        "--robots", "2", "--seed", "500000", "--balance-weight", "1", "--samples", "3",
        "--horizon", "5", "--policy", str(pol), "--clock-floor", "0.5", "--stop-hold",
        "--wire-speed-limit", "0.05", "--reference", str(ref), "--steps", "60",
        "--out", str(out)]) == 0
    res = json.loads((out / "command_balance.json").read_text())
    name = "floor_command_goal_hold_clock0.5_wire0.05"
    assert res["controllers"] == ["mpc_command_balance1_wire0.05", name, "floor"]
    assert res["wire_speed_limit"] == 0.05
    assert " --stop-hold --wire-speed-limit 0.05 --reference " in res["command"]
    assert "at most 5 cm/s from the last (`wire_speed_limit`), `floor` as it is" in \
        (out / "command_balance.md").read_text()
    keys = ("steps", "roll_rms_rad", "pitch_rms_rad", "drag_fraction")
    for who, ctrl in ((name, WireSpeedLimited(ClockGoverned(StopHeld(Controller(pol)), 0.5),
                                              0.05)),
                      ("floor", Controller(ref))):
        cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
        ev = rollout(cfg, 60, seeds=[500000, 500001], controller=ctrl)["episodes"]
        assert [{k: e[k] for k in keys} for e in res["per_episode"][who]] == \
            [{k: e[k] for k in keys} for e in ev]


@pytest.mark.parametrize("n, tall", [(6, False), (15, False), (40, True)])
def test_command_balance_figure_grows_with_its_controllers_past_fifteen(tmp_path, n, tall):
    """Up to 15 controllers the figure is 7 in high (770 px at 110 dpi); at 40 it is taller,
    so that the bars' names do not overlap."""
    from PIL import Image

    from rwd_env.experiments import command_balance as cb

    names = [f"c{i}" for i in range(n)]
    summary = {k: {m: (0.1, 0.01) for m, *_ in cb.BALANCE + cb.TRACKING} for k in names}
    results = {k: {"paths": [[[0.0, 0.0], [0.1, 0.0]]]} for k in names}
    cb._plot(results, summary, names, tmp_path)
    with Image.open(tmp_path / "command_balance.png") as im:
        height = im.size[1]
    assert (height > 800) == tall
    if not tall and n <= 6:
        assert height == 770


def test_command_balance_refuses_a_policy_given_twice(tmp_path, capsys):
    from rwd_env.experiments import command_balance

    pol = str(REPO / "policies/floor_command_goal")
    with pytest.raises(SystemExit):
        command_balance.main(["--policy", pol, "--policy", pol, "--robots", "2",
                              "--out", str(tmp_path / "cb")])
    assert "--policy given twice" in capsys.readouterr().err
    assert not (tmp_path / "cb").exists()


def test_command_balance_names_a_policy_directory_without_its_model(tmp_path, capsys):
    """A run still training (its env config written, no model yet) is refused by name,
    not by a traceback."""
    import shutil

    from rwd_env.experiments import command_balance

    run = tmp_path / "training_still"
    run.mkdir()
    shutil.copyfile(REPO / "policies/floor_command_goal/env_config.json",
                    run / "env_config.json")
    with pytest.raises(SystemExit):
        command_balance.main(["--policy", str(run), "--robots", "2",
                              "--out", str(tmp_path / "cb")])
    assert f"{run} lacks model.zip" in capsys.readouterr().err
    assert not (tmp_path / "cb").exists()


def test_command_balance_refuses_two_policies_of_one_name(tmp_path, capsys):
    """Two directories of the same name would share one row (and one cache entry)."""
    import shutil

    from rwd_env.experiments import command_balance

    copy = tmp_path / "other" / "floor_command_goal"
    shutil.copytree(REPO / "policies/floor_command_goal", copy)
    with pytest.raises(SystemExit):
        command_balance.main(["--policy", str(REPO / "policies/floor_command_goal"),
                              "--policy", str(copy), "--robots", "2",
                              "--out", str(tmp_path / "cb")])
    assert "is named 'floor_command_goal' as another controller is" in capsys.readouterr().err
    assert not (tmp_path / "cb").exists()


def test_command_balance_walks_every_policy_given(tmp_path):
    """--policy is repeatable: each one walks the same robots, in the order given, with
    the same figures as when it walks alone."""
    from rwd_env.experiments import command_balance

    pols = [REPO / "policies/floor_command_goal", REPO / "policies/floor_command"]
    base = ["--robots", "2", "--seed", "500000", "--balance-weight", "1", "--samples", "3",
            "--horizon", "5", "--steps", "60"]
    assert command_balance.main([*base, "--policy", str(pols[0]), "--policy", str(pols[1]),
                                 "--out", str(tmp_path / "both")]) == 0
    assert command_balance.main([*base, "--policy", str(pols[1]),
                                 "--out", str(tmp_path / "one")]) == 0
    both = json.loads((tmp_path / "both" / "command_balance.json").read_text())
    one = json.loads((tmp_path / "one" / "command_balance.json").read_text())
    assert both["controllers"] == ["mpc_command_balance1", "floor_command_goal",
                                   "floor_command", "floor"]
    assert both["per_episode"]["floor_command"] == one["per_episode"]["floor_command"]
    assert both["command"].count(" --policy ") == 2


def test_command_balance_refuses_a_bound_of_too_few_samples_before_any_walk(tmp_path, capsys):
    from rwd_env.experiments import command_balance

    with pytest.raises(SystemExit):
        command_balance.main(["--samples", "2", "--robots", "2", "--out", str(tmp_path / "cb")])
    assert "samples must be an int >= 3, got 2" in capsys.readouterr().err
    assert not (tmp_path / "cb").exists()


def test_the_probes_wire_governor_is_the_envs_wire_speed_limit():
    """``wire V`` adds EnvConfig.wire_speed_limit=V to the controller's env keys; the
    other governors leave them as they are."""
    from rwd_env.envs.config import EnvConfig

    g = _probes_script("governors")

    class Inner:
        name, run_dir, cfg = "inner", None, EnvConfig()

        def env_kwargs(self):
            return {"commands": True}

    assert g.Governed(Inner(), "wire", 0.05).env_kwargs() == {
        "commands": True, "wire_speed_limit": 0.05}
    assert g.Governed(Inner(), "tension", 100.0).env_kwargs() == {"commands": True}


def test_the_probes_governors_refuse_a_wire_speed_that_is_not_positive(tmp_path, capsys):
    g = _probes_script("governors")
    with pytest.raises(SystemExit):
        g.main(["--policy", str(REPO / "policies/floor_command_goal"), "--wire", "0",
                "--out", str(tmp_path / "g")])
    assert "--wire must be a speed > 0 m/s, got 0.0" in capsys.readouterr().err
    assert not (tmp_path / "g").exists()


def test_the_probes_governors_figure_follows_the_robot_longest_over_the_safe_tension(
        tmp_path):
    """Of three robots, the second spends two live periods over 120 N in the bare walk,
    the third one (and two more after its walk ended): the figure is of the second."""
    g = _probes_script("governors")
    ten = np.array([[100.0, 130.0, 90.0], [100.0, 125.0, 121.0], [100.0, 80.0, 150.0],
                    [100.0, 80.0, 150.0]])
    live = np.array([[1, 1, 1], [1, 1, 1], [1, 1, 0], [1, 1, 0]], dtype=bool)
    walks = [{"policy": "p", "name": "p", "governor": gov,
              "trace": {"tension_N": ten * f, "drum_speed": ten / 1e3, "live": live}}
             for gov, f in (("none", 1.0), ("wire 0.05", 0.8))]
    assert g.figure(walks, [7, 8, 9], tmp_path / "f.png", 0.02) == 8
    assert (tmp_path / "f.png").stat().st_size > 0


def test_the_rebuild_comparison_takes_the_largest_figure_difference_by_seed():
    c = _probes_script("rebuild/compare")
    a = {"walks": [{"seed": 1, "roll": 0.5, "fell": 0.0}, {"seed": 2, "roll": 0.25,
                                                          "fell": 1.0}]}
    b = {"walks": [{"seed": 1, "roll": 0.5, "fell": 0.0}, {"seed": 2, "roll": 0.125,
                                                          "fell": 1.0}]}
    assert c.walk_difference(a, b) == 0.125
    with pytest.raises(ValueError, match=r"the collections walk different seeds"):
        c.walk_difference(a, {"walks": b["walks"][::-1]})


# ---- results/goal_walk/stop_drift: how predictable a held stop's end is -----------------

def _stop_drift():
    return _script("results/goal_walk/stop_drift/stop_drift.py", "stop_drift")


def _looks(rows):
    """StopLooks rows from (robot, step, end xy, newest report xy yaw, phase, command)."""
    sd = _stop_drift()
    out = []
    for robot, step, end, rep, phase, cmd in rows:
        reports = np.array([rep] * len(sd.BACK), dtype=float)
        out.append((robot, step, 0.0, 0.0, 0.0, *end, 0.0, *reports.ravel(), phase, *cmd))
    return sd._columns(np.array(out, dtype=float))


def test_stop_drift_replay_takes_each_robot_s_first_look_within_the_radius():
    """Robot 0: looks at steps 4 and 2 (out of order) both predicted within 1 cm; the
    earlier (step 2) is taken, its copy ending 2 cm off. Robot 1: no look predicted within
    1 cm, so it ends as its plain walk did (0.05 m). With the copy as the prediction (the
    oracle) robot 0's first look ending within 3 cm is taken."""
    sd = _stop_drift()
    goals = np.array([[0.0, 0.0], [1.0, 0.0]])
    c = _looks([(0, 4, (0.04, 0.0), (0.0, 0.0, 0.0), 0.0, (0.0, 0.0)),
                (0, 2, (0.02, 0.0), (0.0, 0.0, 0.0), 0.0, (0.0, 0.0)),
                (1, 2, (1.0, 0.0), (1.05, 0.0, 0.0), 0.0, (0.0, 0.0))])
    plain = np.array([0.10, 0.05])
    pred = np.array([[0.005, 0.0], [0.0, 0.0], [1.02, 0.0]])
    np.testing.assert_allclose(sd.replay(c, goals, plain, pred, 0.01), [0.02, 0.05])
    np.testing.assert_allclose(sd.replay(c, goals, plain, None, 0.03), [0.02, 0.0])


def test_stop_drift_is_the_copy_s_end_in_the_newest_report_s_frame():
    """A report at (1, 2) facing +y (pi/2) and a copy ending at (1, 2.03): 3 cm straight
    ahead; to_world turns it back exactly."""
    sd = _stop_drift()
    c = _looks([(0, 2, (1.0, 2.03), (1.0, 2.0, np.pi / 2), 0.25, (0.02, 0.0))])
    _, r0, vel = sd.observables(c)
    d = sd.drift(c, r0)
    np.testing.assert_allclose(d, [[0.03, 0.0]], atol=1e-12)
    np.testing.assert_allclose(sd.to_world(r0, d), [[1.0, 2.03]], atol=1e-12)
    np.testing.assert_allclose(vel, [[0.0, 0.0]], atol=1e-12)  # the reports stood still


def test_stop_drift_collect_refuses_test_seeds(capsys):
    with pytest.raises(SystemExit):
        _stop_drift().main(["collect", "--seed", "900000", "--out", "/nonexistent/x.npz"])
    assert "--seed 900000 is a test seed" in capsys.readouterr().err


def test_stop_drift_live_holds_where_the_report_is_near_and_the_predicted_end_within_r():
    """Goal at the origin, r = 1 cm: report 4 cm off and end 0.5 cm off is held; report 6 cm
    off (beyond the 5 cm gate) is not, whatever the end; report 1 cm off with the end 1.5 cm
    off is not (the plain operator's own stop inside 2 cm still stops it)."""
    sd = _stop_drift()
    goals = np.zeros((3, 2))
    newest = np.array([[0.04, 0.0, 0.0], [0.06, 0.0, 0.0], [0.01, 0.0, 0.0]])
    end = np.array([[0.005, 0.0], [0.0, 0.0], [0.0, 0.015]])
    assert sd.predicted_hold(goals, newest, end, 0.01).tolist() == [True, False, False]


def test_stop_drift_live_predictor_learns_a_constant_drift_ahead(tmp_path):
    """Every look's copy ends 1 cm ahead of its newest report (in that report's frame):
    both fitted predictors put a new report's end 1 cm ahead of it, turned by its yaw (the
    ridge's pull on the constant is 1e-3 of it)."""
    sd = _stop_drift()
    rng = np.random.default_rng(0)
    rows = []
    for k in range(40):
        x, y, yaw = rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-3, 3)
        end = (x + 0.01 * np.cos(yaw), y + 0.01 * np.sin(yaw))
        reports = np.array([(x, y, yaw)] * len(sd.BACK))
        rows.append((k % 4, 2 * k, 0.0, 0.0, 0.0, *end, 0.0, *reports.ravel(),
                     rng.uniform(), 0.0, 0.0, rng.normal(), rng.normal()))
    np.savez(tmp_path / "fit.npz", looks=np.array(rows), seed=500000)
    reports = np.array([[(0.2, -0.1, np.pi / 2)] * len(sd.BACK)])
    for kind in ("report", "motor"):
        p = sd.predictor(sd._load(tmp_path / "fit.npz"), kind)
        end = p(reports, np.array([0.3]), np.zeros((1, 2)), np.array([[0.5, -0.5]]))
        np.testing.assert_allclose(end, [[0.2, -0.09]], atol=2e-5)


def test_stop_drift_live_refuses_test_seeds_and_a_radius_beyond_the_gate(capsys, tmp_path):
    sd = _stop_drift()
    with pytest.raises(SystemExit):
        sd.main(["live", "--fit", "x.npz", "--radius", "1", "--seed", "900000",
                 "--out", str(tmp_path)])
    assert "--seed 900000 is a test seed" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        sd.main(["live", "--fit", "x.npz", "--radius", "6", "--out", str(tmp_path)])
    assert "--radius must be in (0, 5] cm, got [6.0]" in capsys.readouterr().err


@pytest.mark.parametrize("width, below", [(32, False), (41, True)])
def test_command_balance_paths_legend_goes_below_its_panel_for_names_past_the_width(
        monkeypatch, tmp_path, width, below):
    """Three controllers: with a name of 41 characters (a bound under a wire speed limit)
    the paths' legend lies wholly below its panel, where it covers no path; with names of
    at most 32 it stays inside the panel, as the committed figures have it."""
    import matplotlib.pyplot as plt

    from rwd_env.experiments import command_balance as cb

    names = ["floor", "b" * width, "c"]
    summary = {k: {m: (0.1, 0.01) for m, *_ in cb.BALANCE + cb.TRACKING} for k in names}
    results = {k: {"paths": [[[0.0, 0.0], [0.1, 0.05]]]} for k in names}
    kept, close = {}, plt.close
    monkeypatch.setattr(plt, "close", lambda fig: kept.setdefault("fig", fig))
    cb._plot(results, summary, names, tmp_path)
    fig = kept["fig"]
    fig.canvas.draw()
    ax = fig.axes[-1]
    leg = ax.get_legend().get_window_extent()
    panel = ax.get_window_extent()
    assert (leg.y1 <= panel.y0) == below
    if not below:
        assert panel.y0 <= leg.y0 and leg.y1 <= panel.y1
    close(fig)


def test_command_balance_figure_keeps_names_up_to_its_width_on_one_line():
    """The committed figures' names (up to 32 characters) are drawn as they were; a bound
    or policy walked under a wire speed limit is broken after an underscore."""
    from rwd_env.experiments import command_balance as cb
    from rwd_env.experiments.report import tick_label

    assert tick_label("floor_command_goal_hold_clock0.5", cb.LABEL_WIDTH) == \
        "floor_command_goal_hold_clock0.5"
    assert tick_label("floor_command_goal_hold_clock0.5_wire0.05", cb.LABEL_WIDTH) == \
        "floor_command_goal_hold_clock0.5_\nwire0.05"


# ---- results/goal_walk/wire_limit/bound_pairs.py: two command_balance runs paired -----

def _bound_pairs():
    return _script("results/goal_walk/wire_limit/bound_pairs.py", "bound_pairs")


def _balance_run(tmp_path, name, controller, drags, seeds=(1, 2)):
    keys = [k for k, _, _ in _bound_pairs().FIGURES]
    eps = [{**{k: 0.0 for k in keys}, "seed": s, "drag_fraction": d, "steps": 50}
           for s, d in zip(seeds, drags, strict=True)]
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps({"per_episode": {controller: eps}}))
    return path


def test_bound_pairs_is_walk_minus_base_robot_by_robot(tmp_path):
    """Drags 0.3, 0.5 against 0.2, 0.2: +0.2 on average, the two means beside it; 50
    control steps are 1 s."""
    bp = _bound_pairs()
    walk = bp.episodes(_balance_run(tmp_path, "w", "a", (0.3, 0.5)), "a")
    base = bp.episodes(_balance_run(tmp_path, "b", "b", (0.2, 0.2)), "b")
    rows = {label: (w, b, m) for label, w, b, (m, _) in bp.pairs(walk, base)}
    w, b, m = rows["swing-drag [fraction of the swing]"]
    assert (w, b) == pytest.approx((0.4, 0.2)) and m == pytest.approx(0.2)
    assert rows["walk [s]"][:2] == pytest.approx((1.0, 1.0))


def test_bound_pairs_refuses_other_robots_and_a_missing_controller(tmp_path, capsys):
    bp = _bound_pairs()
    walk = _balance_run(tmp_path, "w", "a", (0.3, 0.5))
    other = _balance_run(tmp_path, "o", "b", (0.2, 0.2), seeds=(1, 3))
    with pytest.raises(ValueError, match="different robots"):
        bp.pairs(bp.episodes(walk, "a"), bp.episodes(other, "b"))
    with pytest.raises(SystemExit):
        bp.main([str(walk), "x", str(other), "b", "--out", str(tmp_path)])
    assert "has no controller 'x' (it has ['a'])" in capsys.readouterr().err


def test_stop_drift_live_figure_puts_far_ends_on_its_edge_along_their_bearing():
    """(3, 4) cm is 5 cm off: on a 2.5 cm edge it is drawn at (1.5, 2); (1, 0) stays."""
    d, far = _stop_drift().on_the_edge(np.array([[3.0, 4.0], [1.0, 0.0]]), 2.5)
    np.testing.assert_allclose(d, [[1.5, 2.0], [1.0, 0.0]])
    assert far.tolist() == [True, False]


# ---- results/goal_walk/approach: what the robots that miss by far do ---------------------

def _approach():
    return _script("results/goal_walk/approach/approach.py", "approach")


def _walk_commands(steered, goals):
    """The commands a stand-in policy is given over 1 s on two robots sent to ``goals``,
    and the steering controller that gave them."""
    from rwd_env.experiments import goal_walk as gw
    from rwd_env.operator import Tracker

    pol = _CommandedOpenLoop()
    res = gw.run(pol, 2, 500000, 2828, Tracker(), steps=50, goals=goals, open_loop=False,
                 steered=steered)
    return np.array(pol.seen), res["steered"]


def test_approach_plain_rule_commands_exactly_as_the_goal_walk_s_operator():
    import functools

    from rwd_env.experiments import goal_walk as gw

    ap = _approach()
    goals = np.array([[0.2, 0.03], [0.15, -0.04]])
    ours, made = _walk_commands(functools.partial(ap.Steered, rule="plain"), goals)
    theirs, _ = _walk_commands(gw.SteeredController, goals)
    assert np.array_equal(ours, theirs) and np.any(ours[10:, :, 0] > 0)
    trace = np.array(made.trace)
    assert trace.shape == (50, 2, 8)
    assert np.array_equal(trace[:, :, 6:].astype(ours.dtype), ours)  # obs are float32


def test_approach_no_spin_holds_where_the_plain_operator_asks_a_turn_on_the_spot():
    """Goals behind the start: the plain operator asks forward 0 and a turn once the first
    report has come; no_spin asks nothing (the held stop)."""
    ap = _approach()
    goals = np.array([[-0.2, 0.05], [-0.2, -0.05]])
    plain, _ = _walk_commands(lambda *a, **k: ap.Steered(*a, rule="plain", **k), goals)
    held, _ = _walk_commands(lambda *a, **k: ap.Steered(*a, rule="no_spin", **k), goals)
    assert np.all(plain[10:, :, 0] == 0) and np.all(plain[10:, :, 1] != 0)
    assert np.all(held == 0)


def test_approach_passed_is_a_goal_behind_and_within_the_radius():
    ap = _approach()
    goals = np.zeros((4, 2))
    pose = np.array([[0.02, 0.0, 0.0],        # the goal 2 cm behind: passed
                     [-0.02, 0.0, 0.0],       # 2 cm ahead: not
                     [0.05, 0.0, 0.0],        # behind but 5 cm off: not
                     [0.0, -0.02, np.pi]])    # 2 cm to its right: abeam, not behind
    assert ap.passed(goals, pose, 0.03).tolist() == [True, False, False, False]


def test_approach_course_offset_is_the_walk_s_direction_against_the_mean_heading():
    ap = _approach()
    t = np.linspace(0, 1, 11)
    reports = np.stack([np.stack([0.1 * t, 0.1 * t, np.full_like(t, 0.5)], axis=1)], axis=1)
    off, moved = ap.course_offset(reports)
    np.testing.assert_allclose(off, [np.pi / 4 - 0.5], atol=1e-12)
    np.testing.assert_allclose(moved, [0.1 * np.sqrt(2)], atol=1e-12)


def test_approach_crab_estimate_moves_its_gain_toward_a_steady_crab_once_a_window_is_in():
    """A robot walking along +x at 1 cm per report facing 0.2 rad: its crab is -0.2 rad.
    Before a whole window (30 reports at 10 Hz, 3 s) the estimate stays 0; each report
    after moves it CRAB_GAIN of the way."""
    ap = _approach()
    reports, crab, seen = [], np.zeros(1), []
    for k in range(40):
        reports.append(np.array([[0.01 * k, 0.0, 0.2]]))
        crab = ap.crab_update(crab, reports, 10.0)
        seen.append(crab[0])
    assert seen[29] == 0.0
    np.testing.assert_allclose(seen[39], -0.2 * (1 - (1 - ap.CRAB_GAIN) ** 10), atol=1e-12)


def test_approach_spin_entry_is_the_distance_at_the_first_turn_on_the_spot_in_the_walk():
    ap = _approach()
    trace = np.zeros((5, 3, 8))
    trace[:, :, 0] = np.arange(5)[:, None] * 0.01  # x: 0, 1, .., 4 cm
    trace[:, :, 6] = 0.01
    trace[2:, 0, 6:] = (0.0, 0.05)   # robot 0 asked to turn from step 2 (x 2 cm)
    trace[4, 1, 6:] = (0.0, -0.05)   # robot 1 only after its walk (3 steps) ended
    trace[1:, 2, 6:] = (0.0, 0.0)    # robot 2 stopped, not turning
    d = ap.spin_entries(trace, np.full((3, 2), (0.05, 0.0)), np.array([5, 3, 5]))
    np.testing.assert_allclose(d[0], 0.03, atol=1e-12)
    assert np.isnan(d[1]) and np.isnan(d[2])


def test_approach_refuses_test_seeds(capsys):
    with pytest.raises(SystemExit):
        _approach().main(["--seed", "900000", "--out", "/nonexistent"])
    assert "--seed 900000 is a test seed" in capsys.readouterr().err


# ---- results/goal_walk/checkpoint_choice: the goal stage's checkpoint chosen on validation -

def _choice():
    return _script("results/goal_walk/checkpoint_choice/choice.py", "checkpoint_choice")


def _walk_json(errors_m):
    return {"robots": [{"seed": 500000 + i, "goal": [0.2, 0.0], "error_m": e}
                       for i, e in enumerate(errors_m)]}


def test_checkpoint_choice_takes_the_most_within_3cm_then_the_nearer_then_the_earlier():
    ch = _choice()
    walks = {100_000: _walk_json([0.01, 0.05]),   # 1 of 2 within, mean 3 cm
             200_000: _walk_json([0.05, 0.01]),   # 1 of 2, mean 3 cm: ties 100k, later
             300_000: _walk_json([0.01, 0.035]),  # 1 of 2, mean 2.25 cm: the nearer
             400_000: _walk_json([0.05, 0.06])}   # 0 of 2
    assert ch.choose(walks) == 300_000
    assert ch.choose({k: walks[k] for k in (100_000, 200_000)}) == 100_000
    assert ch.choose({100_000: walks[400_000], 500_000: _walk_json([0.03, 0.1])}) == 500_000


def test_checkpoint_choice_lists_a_run_s_checkpoints_by_steps(tmp_path):
    ch = _choice()
    (tmp_path / "checkpoints").mkdir()
    for s in (200_000, 100_000, 1_000_000):
        (tmp_path / "checkpoints" / f"ppo_{s}_steps.zip").write_bytes(b"")
        (tmp_path / "checkpoints" / f"ppo_vecnormalize_{s}_steps.pkl").write_bytes(b"")
    assert list(ch.checkpoints(tmp_path)) == [100_000, 200_000, 1_000_000]
    assert ch.walk_name("ck_s11", 1_000_000) == "ck_s11_1000k"
    assert ch.walk_name("ck_s11", 1_103_520) == "ck_s11_1104k"  # a resumed run's
    with pytest.raises(ValueError, match="no checkpoints"):
        ch.checkpoints(tmp_path / "none")
    with pytest.raises(ValueError, match="500 or more"):
        ch.walk_name("ck_s11", 0)


def test_checkpoint_choice_loads_walks_by_set_run_and_steps(tmp_path):
    import json

    ch = _choice()
    for seed, name in ((500000, "ck_s11_100k"), (500000, "ck_s11_1000k"),
                       (500100, "ck_s12_300k")):
        d = tmp_path / str(seed) / name
        d.mkdir(parents=True)
        (d / "goal_walk.json").write_text(json.dumps(_walk_json([0.01, 0.02])))
    (tmp_path / "notes").mkdir()
    got = ch.load(tmp_path)
    assert {s: {r: sorted(v) for r, v in by.items()} for s, by in got.items()} == {
        500000: {"ck_s11": [100_000, 1_000_000]}, 500100: {"ck_s12": [300_000]}}


def test_checkpoint_choice_refuses_test_seeds(capsys):
    with pytest.raises(SystemExit):
        _choice().main(["walk", "--run", "/nonexistent", "--seed", "900000",
                        "--out", "/nonexistent"])
    assert "--seed 900000 is a test seed" in capsys.readouterr().err


def test_checkpoint_choice_report_chooses_on_the_first_set_and_judges_on_the_second(tmp_path):
    """Walks made from the committed stack walks: 100k ends every robot 5 cm further off,
    200k and the recipe's end (1004k) end as the committed policy. The choice among the
    recipe's is 200k (tied with the end, the earlier); judged, it ends as the end does
    and as the committed policy does, exactly."""
    import json

    ch = _choice()
    base = {s: json.loads((ch.COMMITTED[s] / "goal_walk.json").read_text())
            for s in (ch.CHOOSE_SEED, ch.JUDGE_SEED)}
    far = json.loads(json.dumps(base[ch.CHOOSE_SEED]))
    for r in far["robots"]:
        r["error_m"] += 0.05
    for seed, name, walk in ((ch.CHOOSE_SEED, "r_100k", far),
                             (ch.CHOOSE_SEED, "r_200k", base[ch.CHOOSE_SEED]),
                             (ch.CHOOSE_SEED, "r_1004k", base[ch.CHOOSE_SEED]),
                             (ch.JUDGE_SEED, "r_200k", base[ch.JUDGE_SEED]),
                             (ch.JUDGE_SEED, "r_1004k", base[ch.JUDGE_SEED])):
        d = tmp_path / "val" / str(seed) / name
        d.mkdir(parents=True)
        (d / "goal_walk.json").write_text(json.dumps(walk))
    md = ch.report(tmp_path / "val", tmp_path / "out")
    got = json.loads((tmp_path / "out/checkpoint_choice.json").read_text())["runs"]["r"]
    c = got["choices"]["recipe"]
    assert c["steps"] == 200_000 and "all" not in got["choices"]
    assert "judged_minus_recipe_end" in c and c["judged_minus_recipe_end"]["diff_mean"] == 0
    assert c["judged_minus_committed"]["diff_mean"] == 0 == c["judged_minus_committed"]["diff_ci95"]
    assert got["curve"]["100000"]["within_3cm"] == 0.0
    assert got["curve"]["1004000"]["within_3cm"] == c["within_3cm"] > 0.5
    assert "0 (the same ends)" in md and (tmp_path / "out/checkpoint_choice.png").is_file()


def test_cpu_model_reads_the_first_model_name_of_cpuinfo(tmp_path):
    from rwd_env.experiments.report import cpu_model

    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC 9B14\n"
                    "processor\t: 1\nmodel name\t: AMD EPYC 9B14\n")
    assert cpu_model(info) == "AMD EPYC 9B14"


def test_cpu_model_without_cpuinfo_falls_back_to_the_platform(tmp_path, monkeypatch):
    from rwd_env.experiments import report

    monkeypatch.setattr(report.platform, "processor", lambda: "")
    assert report.cpu_model(tmp_path / "none") is None
    monkeypatch.setattr(report.platform, "processor", lambda: "x86_64")
    assert report.cpu_model(tmp_path / "none") == "x86_64"


def test_machine_names_the_platform_the_cpu_and_the_cores(monkeypatch):
    from rwd_env.experiments import report

    monkeypatch.setattr(report.platform, "platform", lambda: "Linux-x")
    monkeypatch.setattr(report, "cpu_model", lambda: "AMD EPYC 9B14")
    monkeypatch.setattr(report.os, "cpu_count", lambda: 2)
    assert report.machine() == "Linux-x, AMD EPYC 9B14, 2 cores"
    monkeypatch.setattr(report, "cpu_model", lambda: None)
    assert report.machine() == "Linux-x, CPU unknown, 2 cores"
