"""Walking commands: the operator, the tracker model, the runner's command sources."""

from __future__ import annotations

import json
import math
import socket
import time

import numpy as np
import pytest

from rwd_env.deploy.commands import (
    STALE_AFTER_S,
    CommandGate,
    CsvSource,
    KeyboardSource,
    Message,
    UdpSource,
    open_source,
    parse_packet,
)
from rwd_env.operator import GoalOperator, PoseTracker, Tracker

FMAX, YMAX = 0.04, 0.05


class ListSource:
    """A live source delivering given messages at given times."""

    live = True

    def __init__(self, timed):
        self.timed = list(timed)

    def poll(self, t):
        out = [m for s, m in self.timed if s <= t]
        self.timed = [(s, m) for s, m in self.timed if s > t]
        return out

    def close(self):
        pass


# ---- operator --------------------------------------------------------------------------
def test_operator_walks_straight_at_a_goal_ahead():
    """A goal straight ahead, beyond the slow radius: full forward speed, no turn."""
    op = GoalOperator((1.0, 0.0), FMAX, YMAX)
    np.testing.assert_allclose(op.command([0.0, 0.0, 0.0]), [[FMAX, 0.0]], atol=1e-15)


def test_operator_turns_toward_a_goal_to_the_left_without_walking_away():
    """A goal behind on the left: a left (positive) turn at the limit, no forward speed."""
    op = GoalOperator((-1.0, 0.1), FMAX, YMAX)
    f, y = op.command([0.0, 0.0, 0.0])[0]
    assert f == 0.0 and y == YMAX


def test_operator_slows_inside_the_slow_radius_and_stops_at_the_goal():
    """Half the slow radius away: half speed; inside the stop radius: zero command."""
    op = GoalOperator((0.0, 0.0), FMAX, YMAX, slow_radius=0.05, stop_radius=0.01)
    np.testing.assert_allclose(op.command([-0.025, 0.0, 0.0])[0], [FMAX / 2, 0.0], atol=1e-15)
    np.testing.assert_array_equal(op.command([-0.005, 0.0, 1.0])[0], [0.0, 0.0])


def test_operator_ramped_to_stop_reaches_zero_forward_at_the_stop_radius():
    """ramp_to_stop: forward falls linearly from the slow radius to zero at the stop
    radius (halfway between them: half speed; just outside the stop: nearly zero, where
    the default law still asks stop / slow of the top speed); the turn is the default's."""
    kw = dict(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=YMAX, slow_radius=0.05,
              stop_radius=0.02)
    ramp, plain = GoalOperator(ramp_to_stop=True, **kw), GoalOperator(**kw)
    np.testing.assert_allclose(ramp.command([-0.035, 0.0, 0.0])[0], [FMAX / 2, 0.0],
                               atol=1e-15)
    np.testing.assert_allclose(ramp.command([-0.0201, 0.0, 0.0])[0, 0], FMAX * 0.0001 / 0.03,
                               rtol=1e-9)
    np.testing.assert_allclose(plain.command([-0.0201, 0.0, 0.0])[0, 0], FMAX * 0.402,
                               rtol=1e-9)
    np.testing.assert_array_equal(ramp.command([-0.5, 0.0, 0.0]), plain.command([-0.5, 0.0, 0.0]))
    pose = [-0.03, 0.01, 0.3]
    assert ramp.command(pose)[0, 1] == plain.command(pose)[0, 1]


def test_operator_with_a_heading_turns_to_it_near_the_goal_and_to_the_goal_far_away():
    """Beyond the slow radius the heading changes nothing; half the slow radius away the
    turn is half the bearing's error and half the heading's."""
    kw = dict(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=1.0, yaw_gain=0.2,
              slow_radius=0.05)
    with_h, without = GoalOperator(heading=0.3, **kw), GoalOperator(**kw)
    far = [-0.5, -0.1, 0.0]
    np.testing.assert_array_equal(with_h.command(far), without.command(far))
    pose = [-0.025, 0.0, 0.1]  # the goal dead ahead: bearing 0, yaw 0.1
    f, y = with_h.command(pose)[0]
    np.testing.assert_allclose(y, 0.2 * (0.5 * (0.0 - 0.1) + 0.5 * (0.3 - 0.1)), atol=1e-15)
    assert f == without.command(pose)[0, 0]


def test_operator_stops_near_a_goal_it_has_passed():
    """stop_behind 3 cm: the goal 2.5 cm behind stops the robot (where the plain law asks
    for a turn on the spot, a back-up under back_up); 3.5 cm behind, or 2.5 cm ahead, or
    2.5 cm off at 89 degrees, the plain law's command."""
    kw = dict(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=YMAX)
    sb, plain = GoalOperator(stop_behind=0.03, **kw), GoalOperator(**kw)
    behind = [0.025, 0.0, 0.0]  # facing +x with the goal at -x: 180 degrees off
    np.testing.assert_array_equal(sb.command(behind), [[0.0, 0.0]])
    assert plain.command(behind)[0, 0] == 0.0 and plain.command(behind)[0, 1] != 0.0
    side = [-0.025 * np.cos(np.radians(89)), -0.025 * np.sin(np.radians(89)), 0.0]
    for pose in ([0.035, 0.0, 0.0], [-0.025, 0.0, 0.0], side):
        np.testing.assert_array_equal(sb.command(pose), plain.command(pose))
        assert np.any(sb.command(pose) != 0.0)


def _at_bearing(deg, d=0.1):
    """A pose facing +x with the goal (0, 0) at ``deg`` degrees off its heading, d m away."""
    b = np.radians(deg)
    return [-d * np.cos(b), -d * np.sin(b), 0.0]


def test_operator_switch_band_keeps_each_robot_on_its_side_of_90_degrees():
    """switch_band 20 degrees: the goal at 100 degrees keeps a walking robot walking (a
    creep of SWITCH_CREEP x forward_max, the plain law's turn), 120 degrees sends it to
    a turn on the spot, 100 degrees again keeps it there (forward 0, the turn toward the
    goal), 80 degrees still, and 60 degrees brings it back to the plain law."""
    from rwd_env.operator import SWITCH_CREEP

    kw = dict(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=YMAX)
    op, plain = GoalOperator(switch_band=np.radians(20), **kw), GoalOperator(**kw)
    f, y = op.command(_at_bearing(100))[0]
    assert f == SWITCH_CREEP * FMAX and y == plain.command(_at_bearing(100))[0, 1] > 0
    np.testing.assert_array_equal(op.command(_at_bearing(120)), plain.command(_at_bearing(120)))
    assert op.command(_at_bearing(120))[0, 0] == 0.0
    for deg in (100, 80):
        f, y = op.command(_at_bearing(deg))[0]
        assert f == 0.0 and y == plain.command(_at_bearing(deg))[0, 1] > 0
    np.testing.assert_array_equal(op.command(_at_bearing(60)), plain.command(_at_bearing(60)))
    np.testing.assert_array_equal(op.command(_at_bearing(100))[0],
                                  [SWITCH_CREEP * FMAX, plain.command(_at_bearing(100))[0, 1]])


def test_operator_reset_forgets_the_switch_side():
    kw = dict(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=YMAX)
    op = GoalOperator(switch_band=0.3, **kw)
    op.command(_at_bearing(150))  # now backing
    assert op.command(_at_bearing(95))[0, 0] == 0.0
    op.reset()
    assert op.command(_at_bearing(95))[0, 0] > 0.0


def test_operator_without_switch_band_is_stateless_and_the_plain_law():
    """switch_band 0 (the default): the same pose gives the same command whatever came
    before; goal_commands refuses a band without the switch's state."""
    from rwd_env.operator import goal_commands

    op = GoalOperator(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=YMAX)
    first = op.command(_at_bearing(100))
    op.command(_at_bearing(150))
    np.testing.assert_array_equal(op.command(_at_bearing(100)), first)
    with pytest.raises(ValueError, match="switch_band needs backing"):
        goal_commands(np.zeros((1, 2)), np.array([_at_bearing(100)]), FMAX, YMAX,
                      switch_band=0.3)


def test_operator_without_stop_behind_is_the_plain_law():
    """stop_behind 0 (the default) changes no command, behind the robot or ahead."""
    kw = dict(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=YMAX)
    poses = np.random.default_rng(3).uniform([-0.1, -0.1, -np.pi], [0.1, 0.1, np.pi], (50, 3))
    np.testing.assert_array_equal(GoalOperator(stop_behind=0.0, **kw).command(poses),
                                  GoalOperator(**kw).command(poses))


@pytest.mark.parametrize("bad", [dict(goal=(np.nan, 0.0)), dict(forward_max=0.0),
                                 dict(stop_radius=0.2), dict(heading=np.inf),
                                 dict(ramp_to_stop=1), dict(stop_behind=-0.01),
                                 dict(stop_behind=np.nan), dict(stop_behind=2.0),
                                 dict(switch_band=-0.1), dict(switch_band=np.pi / 2),
                                 dict(switch_band=np.nan)])
def test_operator_refuses_bad_settings_by_name(bad):
    kw = dict(goal=(0.0, 0.0), forward_max=FMAX, yaw_rate_max=YMAX) | bad
    with pytest.raises(ValueError, match=next(iter(bad))):
        GoalOperator(**kw)


def test_tracker_reports_late_at_its_rate():
    """10 Hz, 100 ms late: the first report arrives at 0.1 s and shows the pose at 0 s;
    one report a tenth of a second after that."""
    pt = PoseTracker(Tracker(position_noise_m=0.0, yaw_noise_rad=0.0), 1,
                     np.random.default_rng(0))
    arrivals = []
    for k in range(31):
        t = k * 0.02
        seen, new = pt.observe(t, np.array([[t, 0.0, 0.0]]))
        if new:
            arrivals.append((round(t, 3), round(float(seen[0, 0]), 3)))
    assert arrivals[:3] == [(0.1, 0.0), (0.2, 0.1), (0.3, 0.2)]
    assert len(arrivals) == 6


# ---- packets and sources ---------------------------------------------------------------
def test_packets_parse_as_commands_poses_or_errors():
    assert parse_packet(b'{"forward": 0.01, "yaw_rate": -0.02}').command == (0.01, -0.02)
    assert parse_packet(b'{"x": 1, "y": 2, "yaw": 0.5}').pose == (1.0, 2.0, 0.5)
    for bad in (b"not json", b"[1, 2]", b'{"forward": 0.01}', b'{"forward": "a", "yaw_rate": 0}'):
        assert parse_packet(bad).error


def test_csv_source_holds_each_row_from_its_time(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("t,forward,yaw_rate\n0,0.01,0\n1.0,0.02,0.01\n")
    gate = CommandGate(CsvSource(p), FMAX, YMAX)
    assert gate.update(0.0).tolist() == [0.01, 0.0]
    assert gate.update(0.98).tolist() == [0.01, 0.0]
    assert gate.update(5.0).tolist() == [0.02, 0.01]  # a schedule is never stale
    assert gate.counts() == {"commands_received": 2, "commands_rejected": 0,
                             "command_stale_events": 0}


def test_csv_source_refuses_a_bad_file_by_line(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("t,forward,yaw_rate\n0,0.01,x\n")
    with pytest.raises(ValueError, match="line 2"):
        CsvSource(p)
    p.write_text("time,v\n0,1\n")
    with pytest.raises(ValueError, match="header"):
        CsvSource(p)


def test_open_source_refuses_an_unknown_spec():
    with pytest.raises(ValueError, match="keyboard, udp:PORT or a CSV"):
        open_source("gamepad", FMAX, YMAX)
    with pytest.raises(ValueError, match="port"):
        open_source("udp:x", FMAX, YMAX)


def test_keyboard_arrows_step_the_command_and_space_stops():
    """Through a pipe: up twice, left once -> (2/10 of forward max, 1/10 of yaw max); a
    space -> stop; keys are clamped to the ranges."""
    import os

    r, w = os.pipe()
    with os.fdopen(r, "rb", buffering=0) as rf:
        src = KeyboardSource(FMAX, YMAX, stream=rf)
        os.write(w, b"\x1b[A\x1b[A\x1b[D")
        assert src.poll(0.0)[0].command == pytest.approx((0.2 * FMAX, 0.1 * YMAX))
        os.write(w, b" ")
        assert src.poll(0.0)[0].command == (0.0, 0.0)
        os.write(w, b"\x1b[B" * 3 + b"\x1b[C" * 30)
        assert src.poll(0.0)[0].command == pytest.approx((0.0, -YMAX))
        os.close(w)


# ---- the gate ---------------------------------------------------------------------------
def test_gate_rejects_out_of_range_and_malformed_then_stops():
    src = ListSource([(0.0, Message(command=(0.02, 0.0))), (0.1, Message(command=(0.5, 0.0))),
                      (0.2, Message(command=(0.02, 0.01))), (0.3, Message(error="not JSON"))])
    g = CommandGate(src, FMAX, YMAX)
    assert g.update(0.0).tolist() == [0.02, 0.0]
    assert g.update(0.1).tolist() == [0.0, 0.0]  # out of range: stop
    assert g.update(0.2).tolist() == [0.02, 0.01]
    assert g.update(0.3).tolist() == [0.0, 0.0]  # malformed: stop
    assert g.counts() == {"commands_received": 2, "commands_rejected": 2,
                          "command_stale_events": 0}


def test_gate_falls_to_stop_once_per_silence_of_a_live_source():
    """A live source silent for more than 0.5 s: a stale event and stop, until it speaks
    (at 2 s); silent again after it, a second event."""
    src = ListSource([(0.0, Message(command=(0.02, 0.0))), (2.0, Message(command=(0.03, 0.0)))])
    g = CommandGate(src, FMAX, YMAX)
    out = [g.update(k * 0.02).tolist() for k in range(150)]
    assert out[int(STALE_AFTER_S / 0.02)] == [0.02, 0.0]
    assert out[int(STALE_AFTER_S / 0.02) + 2] == [0.0, 0.0]
    assert out[100] == [0.03, 0.0]
    assert out[149] == [0.0, 0.0]
    assert g.counts()["command_stale_events"] == 2


def test_gate_turns_poses_into_commands_with_a_goal_and_rejects_them_without():
    pose = Message(pose=(0.0, 0.0, 0.0))
    with_goal = CommandGate(ListSource([(0.0, pose)]), FMAX, YMAX,
                            operator=GoalOperator((1.0, 0.0), FMAX, YMAX))
    assert with_goal.update(0.0).tolist() == [FMAX, 0.0]
    without = CommandGate(ListSource([(0.0, pose)]), FMAX, YMAX)
    assert without.update(0.0).tolist() == [0.0, 0.0]
    assert without.counts()["commands_rejected"] == 1


def test_udp_source_reads_packets_from_a_real_socket():
    src = UdpSource("127.0.0.1", 0)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        tx.sendto(json.dumps({"forward": 0.01, "yaw_rate": 0.0}).encode(), src.address)
        tx.sendto(b"garbage", src.address)
        msgs = []
        for _ in range(50):
            msgs += src.poll(0.0)
            if len(msgs) == 2:
                break
            time.sleep(0.01)
        assert msgs[0].command == (0.01, 0.0) and msgs[1].error
    finally:
        tx.close()
        src.close()


def test_gate_s_operator_holds_the_bearing_from_its_first_pose_to_the_goal():
    first, later = Message(pose=(0.1, 0.0, 0.0)), Message(pose=(0.25, 0.09, 0.3))
    g = CommandGate(ListSource([(0.0, first), (0.1, later)]), FMAX, YMAX,
                    operator=GoalOperator((0.4, 0.1), FMAX, YMAX))
    g.update(0.0)
    assert g.operator.heading == math.atan2(0.1 - 0.0, 0.4 - 0.1)
    g.update(0.1)
    assert g.operator.heading == math.atan2(0.1 - 0.0, 0.4 - 0.1)
    # near the goal the turn is toward the held heading, not the bearing from here
    near = GoalOperator((0.4, 0.1), FMAX, YMAX, heading=math.atan2(0.1 - 0.0, 0.4 - 0.1))
    np.testing.assert_allclose(g.operator.command(np.array(later.pose)),
                               near.command(np.array(later.pose)))


# ---- the gait clock's floor (rwd_env.envs.action.clock_floor) ---------------------------
def _clock_cfg(**kw):
    from rwd_env.envs.config import EnvConfig

    return EnvConfig(commands=True, gait_modulation=True, modulation_scale=0.99, **kw)


def test_clock_floor_raises_only_the_clock_of_robots_asked_forward():
    """Floor 0.5: a robot asked forward whose policy slows its clock below it gets the
    floor's action (the walking scale 0.5 exactly, up to rounding); one whose clock already
    runs faster, and one asked for zero forward (a stop, or a turn on the spot), keep
    theirs; no other action entry changes."""
    from rwd_env.envs.action import clock_floor, modulation

    cfg = _clock_cfg()
    a = np.array([[0.1, -0.2, 0.3, -0.4, -1.0, 0.5],
                  [0.0, 0.0, 0.0, 0.0, 0.2, 0.0],
                  [0.0, 0.0, 0.0, 0.0, -1.0, -0.5]])
    cmd = np.array([[0.02, 0.0], [0.03, 0.01], [0.0, 0.05]])
    out = clock_floor(cfg, a, cmd, 0.5)
    scale, _ = modulation(cfg, out)
    assert scale == pytest.approx([0.5, 1.0 + 0.99 * 0.2, 1.0 - 0.99], abs=1e-12)
    np.testing.assert_array_equal(np.delete(out, 4, axis=1), np.delete(a, 4, axis=1))
    np.testing.assert_array_equal(out[1:], a[1:])
    assert a[0, 4] == -1.0  # the input is not changed in place


def test_clock_floor_keeps_a_non_finite_action_non_finite():
    """A NaN from the policy is not hidden by the floor: the env and the runner refuse it
    after."""
    from rwd_env.envs.action import clock_floor

    a = np.full((1, 6), np.nan)
    assert np.isnan(clock_floor(_clock_cfg(), a, np.array([[0.02, 0.0]]), 0.5)).all()


@pytest.mark.parametrize("floor", [0.0, 2.5, float("nan"), True, "0.5"])
def test_clock_floor_refuses_a_scale_outside_the_modulations_range(floor):
    from rwd_env.envs.action import clock_floor

    with pytest.raises(ValueError, match=r"clock_floor must be a walking scale in \[0.01, "
                                         r"1.99\]"):
        clock_floor(_clock_cfg(), np.zeros((1, 6)), np.zeros((1, 2)), floor)


def test_clock_floor_needs_a_command_policy_with_gait_modulation():
    from rwd_env.envs.action import clock_floor
    from rwd_env.envs.config import EnvConfig

    for cfg in (EnvConfig(commands=True), EnvConfig(gait_modulation=True)):
        with pytest.raises(ValueError, match="needs commands=True and gait_modulation=True"):
            clock_floor(cfg, np.zeros((1, 6)), np.zeros((1, 2)), 0.5)


# ---- the floor as a policy's own (EnvConfig.clock_floor) ---------------------------------
def test_env_config_clock_floor_is_a_policy_key_refused_by_name():
    """clock_floor travels with a policy (POLICY_KEYS); a floor without a command policy's
    modulated clock, or outside the modulation's range, is refused when the config is made."""
    from rwd_env.envs.config import POLICY_KEYS, EnvConfig

    assert "clock_floor" in POLICY_KEYS and EnvConfig().clock_floor is None
    assert _clock_cfg(clock_floor=0.5).clock_floor == 0.5
    with pytest.raises(ValueError, match="needs commands=True and gait_modulation=True"):
        EnvConfig(commands=True, clock_floor=0.5)
    with pytest.raises(ValueError, match=r"clock_floor must be a walking scale in \[0.01, "
                                         r"1.99\] \(the modulation's range\), got 2.5"):
        _clock_cfg(clock_floor=2.5)


def test_command_holds_the_configs_clock_floor_by_the_walking_command():
    """With clock_floor 0.5 in the config, command() raises the clock action of the robot
    asked forward to the floor's and leaves the one asked for zero its own: the gait time
    moves 0.5 and 0.01 control periods; the applied action is the governed one. Without
    the walking commands it is refused."""
    from rwd_env.envs.action import command
    from rwd_env.gait import plan_gait

    cfg = _clock_cfg(clock_floor=0.5)
    a = np.array([[0.0, 0.0, 0.0, 0.0, -1.0, 0.0]] * 2)
    lo, hi = np.full(4, -1.0), np.full(4, 2.0)
    args = (cfg, plan_gait(), a, np.zeros(2, bool), np.zeros(2), np.ones(2, np.int64), lo, hi)
    wc = command(*args, walk=np.array([[0.02, 0.0], [0.0, 0.03]]))
    assert wc.tau == pytest.approx([0.5 * cfg.control_dt, 0.01 * cfg.control_dt], abs=1e-15)
    assert wc.action[:, 4] == pytest.approx([(0.5 - 1.0) / 0.99, -1.0], abs=1e-12)
    assert not wc.action_clipped.any()
    with pytest.raises(ValueError, match=r"clock_floor=0.5 governs the clock by the walking "
                                         r"command: give walk, \(N, 2\) = \(2, 2\)"):
        command(*args)


def test_the_env_walks_a_stopped_clock_at_its_configs_floor():
    """An env made with clock_floor 0.5 and a forward command moves its gait clock half a
    period a step under a policy asking it to stop; asked for zero, the clock stops."""
    import gymnasium as gym

    env = gym.make("RemoteWireDrive-v0", commands=True, gait_modulation=True,
                   modulation_scale=0.99, clock_floor=0.5).unwrapped
    env.reset(seed=0)
    a = np.zeros(6, np.float32)
    a[4] = -1.0
    dt = env.config.control_dt
    for cmd, rate in (([0.02, 0.0], 0.5), ([0.0, 0.0], 0.01)):
        env.core.set_command([0], np.array([cmd]))
        before = float(env.core.tau[0])
        env.step(a)
        assert float(env.core.tau[0]) - before == pytest.approx(rate * dt, abs=1e-12)


def test_a_flag_floor_over_a_configs_floor_holds_the_larger():
    """The runner's --clock-floor (clock_floor before command) over a policy's own floor
    (EnvConfig.clock_floor, inside command): the clock runs at the larger of the two."""
    from rwd_env.envs.action import clock_floor, command, modulation
    from rwd_env.gait import plan_gait

    cfg = _clock_cfg(clock_floor=0.5)
    walk = np.array([[0.02, 0.0]])
    lo, hi = np.full(4, -1.0), np.full(4, 2.0)
    for flag, want in ((0.7, 0.7), (0.3, 0.5)):
        a = clock_floor(cfg, np.array([[0.0, 0.0, 0.0, 0.0, -1.0, 0.0]]), walk, flag)
        wc = command(cfg, plan_gait(), a, np.zeros(1, bool), np.zeros(1),
                     np.ones(1, np.int64), lo, hi, walk=walk)
        assert modulation(cfg, wc.action)[0] == pytest.approx([want], abs=1e-12)


# ---- the stop that holds the wires (EnvConfig.stop_hold) --------------------------------
def test_stop_hold_gives_a_stopped_robot_its_last_action_with_the_slowest_clock():
    """Of two robots, the one whose command is zero applies the previous action with the
    clock's entry at -1; the one asked to move (here only to turn) its own."""
    from rwd_env.envs.action import stop_hold

    a = np.array([[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]] * 2)
    prev = np.array([[-0.1, -0.2, -0.3, -0.4, 0.9, -0.6], [0.7, 0.7, 0.7, 0.7, 0.7, 0.7]])
    out = stop_hold(a, np.array([[0.0, 0.0], [0.0, 0.1]]), prev)
    np.testing.assert_array_equal(out[0], [-0.1, -0.2, -0.3, -0.4, -1.0, -0.6])
    np.testing.assert_array_equal(out[1], a[1])
    np.testing.assert_array_equal(stop_hold(a, np.zeros((2, 2)), None)[:, :4], 0.0)


def test_stop_hold_leaves_a_robot_not_yet_asked_to_move_to_its_policy():
    """``walked``: of two robots at a zero command only the one that has been asked to move
    since its reset is held (a stop); the other (a start) keeps its own action."""
    from rwd_env.envs.action import stop_hold

    a = np.full((2, 6), 0.3)
    out = stop_hold(a, np.zeros((2, 2)), np.zeros((2, 6)), np.array([True, False]))
    np.testing.assert_array_equal(out[0], [0, 0, 0, 0, -1.0, 0])
    np.testing.assert_array_equal(out[1], a[1])


def test_env_config_stop_hold_is_a_policy_key_refused_by_name():
    from rwd_env.envs.config import POLICY_KEYS, EnvConfig

    assert "stop_hold" in POLICY_KEYS and EnvConfig().stop_hold is False
    assert _clock_cfg(stop_hold=True).stop_hold is True
    with pytest.raises(ValueError, match="stop_hold holds a command policy's wires .* needs "
                                         "commands=True and gait_modulation=True"):
        EnvConfig(commands=True, stop_hold=True)
    with pytest.raises(ValueError, match="stop_hold must be True or False, got 1"):
        _clock_cfg(stop_hold=1)


def test_command_with_stop_hold_keeps_a_stopped_robots_wires_and_refuses_no_walk():
    """With stop_hold, a robot whose command is zero gets the same wires as the period
    before, near enough (the clock creeps at 0.01 of its rate), its turn and residual
    included, whatever the policy asks; without the walking commands it is refused."""
    from rwd_env.envs.action import command
    from rwd_env.gait import plan_gait

    cfg, plan = _clock_cfg(stop_hold=True), plan_gait()
    lo, hi = np.full(4, -1.0), np.full(4, 2.0)
    walk = np.array([[0.02, 0.0]])
    a0 = np.array([[0.5, -0.5, 0.2, 0.1, 0.3, 0.6]])
    first = command(cfg, plan, a0, np.zeros(1, bool), np.array([1.0]), np.ones(1, np.int64),
                    lo, hi, walk=walk)
    stopped = command(cfg, plan, -a0, np.zeros(1, bool), first.tau, np.ones(1, np.int64),
                      lo, hi, previous=first.action, walk=np.zeros((1, 2)))
    np.testing.assert_array_equal(stopped.action[0, [0, 1, 2, 3, 5]], a0[0, [0, 1, 2, 3, 5]])
    assert stopped.tau[0] - first.tau[0] == pytest.approx(0.01 * cfg.control_dt, abs=1e-15)
    np.testing.assert_allclose(stopped.wire, first.wire, atol=1e-4)
    with pytest.raises(ValueError, match=r"stop_hold holds the wires by the walking "
                                         r"command: give walk"):
        command(cfg, plan, a0, np.zeros(1, bool), np.array([1.0]), np.ones(1, np.int64),
                lo, hi)


def test_turn_feedforward_adds_the_yaw_command_to_the_turn_entry_only():
    """Gain 1: a yaw-rate command of half the range adds 0.5 to the turn entry (5), a full
    left command on a turn of 0.8 clips at 1, a right one subtracts; the other entries and
    the input are left as they were."""
    from rwd_env.envs.action import turn_feedforward

    cfg = _clock_cfg(turn_feedforward=1.0)
    y = cfg.command_yaw_rate_max
    a = np.array([[0.1, 0.2, 0.3, 0.4, 0.5, 0.0], [0.1, 0.2, 0.3, 0.4, 0.5, 0.8],
                  [0.1, 0.2, 0.3, 0.4, 0.5, 0.8]])
    out = turn_feedforward(cfg, a, np.array([[0.02, 0.5 * y], [0.0, y], [0.02, -y]]))
    np.testing.assert_array_equal(out[:, 5], [0.5, 1.0, 0.8 - 1.0])
    np.testing.assert_array_equal(out[:, :5], a[:, :5])
    assert a[0, 5] == 0.0


def test_env_config_turn_feedforward_is_a_policy_key_refused_by_name():
    from rwd_env.envs.config import POLICY_KEYS, EnvConfig

    assert "turn_feedforward" in POLICY_KEYS and EnvConfig().turn_feedforward == 0.0
    with pytest.raises(ValueError, match="turn_feedforward feeds the yaw-rate command .* needs "
                                         "commands=True and gait_modulation=True"):
        EnvConfig(commands=True, turn_feedforward=1.0)
    for bad in (-0.1, 3.0, True, float("nan")):
        with pytest.raises(ValueError, match="turn_feedforward must be a gain in"):
            _clock_cfg(turn_feedforward=bad)


def test_command_with_turn_feedforward_turns_the_gait_as_asked_and_refuses_no_walk():
    """The applied action (and so the gait's turn) carries the feedforward: a zero action
    under a left command at the range's top turns the gait by modulation_scale x 1; without
    the walking commands it is refused by name."""
    from rwd_env.envs.action import command
    from rwd_env.gait import plan_gait

    cfg, plan = _clock_cfg(turn_feedforward=1.0), plan_gait()
    lo, hi = np.full(4, -1.0), np.full(4, 2.0)
    wc = command(cfg, plan, np.zeros((1, 6)), np.zeros(1, bool), np.array([1.0]),
                 np.ones(1, np.int64), lo, hi,
                 walk=np.array([[0.02, cfg.command_yaw_rate_max]]))
    assert wc.action[0, 5] == 1.0 and wc.turn[0] == cfg.turn + cfg.modulation_scale
    with pytest.raises(ValueError, match="turn_feedforward turns the gait by the walking "
                                         "command: give walk"):
        command(cfg, plan, np.zeros((1, 6)), np.zeros(1, bool), np.array([1.0]),
                np.ones(1, np.int64), lo, hi)


def test_the_env_holds_a_stopped_robots_wires_with_stop_hold():
    """An env made with stop_hold and a zero command from its reset runs the policy's own
    clock (a start is not held); it walks a forward command under a random policy, then a
    zero command: once the drums have reached the held wires (they slew to a command with
    the motors' latency), they stay within 0.1 mm of them."""
    import gymnasium as gym

    env = gym.make("RemoteWireDrive-v0", commands=True, gait_modulation=True,
                   modulation_scale=0.99, stop_hold=True).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    env.core.set_command([0], np.zeros((1, 2)))  # before any command to move: the policy's
    a = np.zeros(6, np.float32)
    a[4] = 1.0
    before = float(env.core.tau[0])
    env.step(a)
    assert float(env.core.tau[0]) - before == pytest.approx(1.99 * env.config.control_dt)
    env.core.set_command([0], np.array([[0.03, 0.0]]))
    for _ in range(10):
        env.step(rng.uniform(-1, 1, 6).astype(np.float32))
    env.core.set_command([0], np.zeros((1, 2)))
    for _ in range(10):
        env.step(rng.uniform(-1, 1, 6).astype(np.float32))
    held = env.core.sim.drum_target[0].copy()
    for _ in range(10):
        env.step(rng.uniform(-1, 1, 6).astype(np.float32))
        np.testing.assert_allclose(env.core.sim.drum_target[0], held, atol=1e-4)


# ---- backing up at a turn on the spot (EnvConfig.back_up) -------------------------------
def test_backing_picks_only_a_turn_on_the_spot():
    """Forward 0 with a yaw rate either way backs up; a zero command (a stop), a forward
    command with or without a yaw rate do not."""
    from rwd_env.envs.action import backing

    c = np.array([[0.0, 0.01], [0.0, -0.05], [0.0, 0.0], [0.02, 0.01], [0.02, 0.0]])
    np.testing.assert_array_equal(backing(c), [True, True, False, False, False])


def test_back_up_sets_the_plain_clock_and_the_signed_turn_and_keeps_the_residual():
    """At back_up 0.25 (modulation 0.99) a robot asked to turn left gets the clock's entry
    at 0 and the turn entry at 0.25 / 0.99, one asked right the negative; its residual and
    the other robots' actions are as given, and the input is left as it was."""
    from rwd_env.envs.action import back_up

    cfg = _clock_cfg(back_up=0.25)
    a = np.array([[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]] * 3)
    out = back_up(cfg, a, np.array([[0.0, 0.03], [0.0, -0.01], [0.02, 0.03]]))
    np.testing.assert_array_equal(out[:, :4], a[:, :4])
    np.testing.assert_array_equal(out[:2, 4], 0.0)
    np.testing.assert_array_equal(out[:2, 5], [0.25 / 0.99, -0.25 / 0.99])
    np.testing.assert_array_equal(out[2], a[2])
    assert a[0, 4] == 0.5


def test_env_config_back_up_is_a_policy_key_refused_by_name():
    from rwd_env.envs.config import POLICY_KEYS, EnvConfig

    assert "back_up" in POLICY_KEYS and EnvConfig().back_up is None
    assert _clock_cfg(back_up=0.0).back_up == 0.0
    with pytest.raises(ValueError, match="back_up walks a command policy's gait backward .* "
                                         "needs commands=True and gait_modulation=True"):
        EnvConfig(commands=True, back_up=0.25)
    for bad in (-0.1, 1.0, True, float("nan"), "0.25"):
        with pytest.raises(ValueError, match=r"back_up must be None or the backing turn "
                                             r"input in \[0, modulation_scale = 0.99\]"):
            _clock_cfg(back_up=bad)


def test_command_with_back_up_runs_the_clock_backward_at_the_walking_scale():
    """A turn on the spot under back_up moves the gait time back by control_dt x the
    walking scale whatever the policy's clock entry, turns the gait by back_up toward the
    yaw rate's side, and adds the policy's residual to the plan at the earlier time; a
    forward command walks the policy's own clock as without back_up. Without the walking
    commands it is refused by name."""
    from rwd_env.envs.action import command
    from rwd_env.gait import open_loop_commands, plan_gait

    cfg, plan = _clock_cfg(back_up=0.25), plan_gait()
    plain = _clock_cfg()
    lo, hi = np.full(4, -1.0), np.full(4, 2.0)
    a = np.array([[0.3, -0.2, 0.1, 0.4, 0.7, -0.9]] * 2)
    tau = np.array([1.0, 1.0])
    walk = np.array([[0.0, -0.02], [0.03, 0.01]])
    wc = command(cfg, plan, a, np.zeros(2, bool), tau, np.ones(2, np.int64), lo, hi,
                 walk=walk)
    assert wc.tau[0] == pytest.approx(1.0 - cfg.control_dt * cfg.walking_scale, abs=1e-15)
    assert wc.walking_scale[0] == -cfg.walking_scale and wc.turn[0] == pytest.approx(-0.25)
    want = open_loop_commands(plan, wc.tau[:1], wc.turn[:1]) + cfg.residual_scale * a[0, :4]
    np.testing.assert_allclose(wc.wire[0], want[0], atol=1e-15)
    ref = command(plain, plan, a, np.zeros(2, bool), tau, np.ones(2, np.int64), lo, hi)
    assert wc.tau[1] == ref.tau[1] and wc.turn[1] == ref.turn[1]
    np.testing.assert_array_equal(wc.wire[1], ref.wire[1])
    with pytest.raises(ValueError, match="back_up=0.25 backs the gait up by the walking "
                                         "command: give walk"):
        command(cfg, plan, a, np.zeros(2, bool), tau, np.ones(2, np.int64), lo, hi)


def test_the_open_loop_backs_up_at_a_turn_on_the_spot_with_back_up():
    """An env made with back_up, its zero action (the open loop) under a turn on the spot
    for 10 s, ends behind its start in its heading frame; the same env asked forward ends
    ahead of it."""
    import gymnasium as gym

    ends = {}
    for name, cmd in (("back", [0.0, 0.01]), ("forward", [0.02, 0.0])):
        env = gym.make("RemoteWireDrive-v0", commands=True, gait_modulation=True,
                       back_up=0.25).unwrapped
        env.reset(seed=0)
        core = env.core
        p0, h = core.start_pos[0, :2].copy(), float(core.heading[0])
        core.set_command([0], np.array([cmd]))
        for _ in range(500):
            env.step(np.zeros(6, np.float32))
        d = core.sim.torso_pos()[0, :2] - p0
        ends[name] = float(np.cos(h) * d[0] + np.sin(h) * d[1])
        env.close()
    assert ends["back"] < -0.02 and ends["forward"] > 0.02
