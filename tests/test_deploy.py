"""Hardware runner against emulated XM430-W210 motors speaking Protocol 2.0 bytes."""

import json
import os
import re
import signal
from pathlib import Path

import numpy as np
import pytest

from rwd_env.deploy import control_table as ct
from rwd_env.deploy import protocol as pr
from rwd_env.deploy.bus import DynamixelBus, MotorError
from rwd_env.deploy.config import MotorConfig
from rwd_env.deploy.emulator import EmulatedBus
from rwd_env.deploy.runner import (
    Calibration,
    PolicyController,
    PolicyMismatch,
    Runner,
    SafetyStop,
)
from rwd_env.deploy.simrun import (
    EMULATED_PACKET_TIMEOUT_S,
    emulated_robot,
    run_over_emulated_bus,
)

CFG = MotorConfig(ramp_time=0.0)
REPO = Path(__file__).resolve().parents[1]


# ---- protocol and conversions (exact) ------------------------------------------------
def test_crc16_matches_robotis_example():
    """CRC of the e-manual's PING example packet (ID 1) is 0x4E19."""
    pkt = bytes([0xFF, 0xFF, 0xFD, 0x00, 0x01, 0x03, 0x00, 0x01])
    assert pr.crc16(pkt) == 0x4E19


def test_build_ping_packet_bytes():
    """PING to ID 1 is FF FF FD 00 01 03 00 01 19 4E."""
    assert pr.build_packet(1, pr.PING) == bytes.fromhex("fffffd0001030001194e")


def test_byte_stuffing_round_trip():
    """FF FF FD in the body gains an FD and loses it again."""
    body = bytes([0x03, 0xFF, 0xFF, 0xFD, 0x10])
    assert pr.stuff(body) == bytes([0x03, 0xFF, 0xFF, 0xFD, 0xFD, 0x10])
    assert pr.unstuff(pr.stuff(body)) == body
    pkt = pr.build_packet(5, pr.WRITE, bytes([116, 0, 0xFF, 0xFF, 0xFD, 0x00]))
    assert pr.parse_packet(pkt) == (5, pr.WRITE, bytes([116, 0, 0xFF, 0xFF, 0xFD, 0x00]))


def test_parse_rejects_corrupt_crc():
    """A flipped CRC byte raises PacketError."""
    pkt = bytearray(pr.build_packet(1, pr.PING))
    pkt[-1] ^= 1
    with pytest.raises(pr.PacketError, match="CRC"):
        pr.parse_packet(bytes(pkt))


def test_wire_counts_round_trip_and_resolution():
    """1 rev of a 30 mm drum is 2 pi r of wire; counts <-> wire invert exactly."""
    r = 0.03
    assert ct.wire_to_counts(2 * np.pi * r, 100, 1, r) == 100 + 4096
    assert ct.wire_to_counts(2 * np.pi * r, 100, -1, r) == 100 - 4096
    assert ct.counts_to_wire(100 + 4096, 100, 1, r) == pytest.approx(2 * np.pi * r)


def test_signed_register_values():
    """Unsigned SDK values decode as two's complement."""
    assert ct.to_signed(0xFFFFFFFF, 4) == -1
    assert ct.to_signed(0x8000, 2) == -32768
    assert ct.to_unsigned(-1, 4) == 0xFFFFFFFF


def test_motor_config_rejects_bad_pairing():
    """A pairing that skips a motor is refused by name."""
    with pytest.raises(ValueError, match="pairs"):
        MotorConfig(pairs=((1, 2), (3, 4), (5, 6), (7, 7)))


# ---- the unmodified SDK against the emulated bus --------------------------------------
# The emulator answers from a thread of this busy host, so the SDK here (and the runner
# tests' below) waits for a reply as long as the emulated runs do (simrun's floor): with
# the SDK's own few-ms timeout a ping went unanswered under load (3 of 8 motors missed in
# a clean-clone CI run).
@pytest.fixture
def emu():
    with EmulatedBus(range(1, 9), positions={i: 1000 * i for i in range(1, 9)}) as bus:
        yield bus


def _sdk(emu) -> DynamixelBus:
    return DynamixelBus(emu.port, min_packet_timeout_s=EMULATED_PACKET_TIMEOUT_S)


def test_sdk_pings_and_reads_through_the_pty(emu):
    """dynamixel-sdk pings every motor and reads Present Position."""
    with _sdk(emu) as bus:
        assert bus.scan(range(0, 12)) == [(i, ct.XM430_W210_MODEL) for i in range(1, 9)]
        assert bus.read(3, ct.PRESENT_POSITION) == 3000


def test_eeprom_locked_while_torque_on(emu):
    """Writing Operating Mode with torque on is refused (access error)."""
    with _sdk(emu) as bus:
        bus.write(1, ct.TORQUE_ENABLE, 1)
        with pytest.raises(MotorError, match="refused"):
            bus.write(1, ct.OPERATING_MODE, ct.EXTENDED_POSITION_MODE)
        bus.write(1, ct.TORQUE_ENABLE, 0)
        bus.write(1, ct.OPERATING_MODE, ct.EXTENDED_POSITION_MODE)
        assert bus.read(1, ct.OPERATING_MODE) == ct.EXTENDED_POSITION_MODE


def test_mode_change_resets_profile_velocity(emu):
    """Profile Velocity goes to 0 when Operating Mode is written (why it is written after)."""
    with _sdk(emu) as bus:
        bus.write(2, ct.PROFILE_VELOCITY, 50)
        bus.write(2, ct.OPERATING_MODE, ct.EXTENDED_POSITION_MODE)
        assert bus.read(2, ct.PROFILE_VELOCITY) == 0


def test_sync_read_and_write_round_trip(emu):
    """SYNC_WRITE goals reach every motor; SYNC_READ returns signed state for all 8."""
    with _sdk(emu) as bus:
        bus.sync_write(ct.GOAL_POSITION, {i: -500 * i for i in range(1, 9)})
        assert bus.read(4, ct.GOAL_POSITION) == -2000
        state = bus.sync_read_state(range(1, 9))
        assert state[5][2] == 5000


# ---- the runner --------------------------------------------------------------------------
def test_goals_over_bus_equal_env_commands_open_loop():
    """Goals sent over the bus equal the env's open-loop commands (to 1 count)."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    s = run_over_emulated_bus(None, 4.0, CFG, seed=0)
    env = gym.make("RemoteWireDrive-v0").unwrapped
    env.reset(seed=0)
    cmds = np.array([env.step(np.zeros(4, np.float32))[4]["wire_command"] for _ in range(200)])
    np.testing.assert_array_equal(np.array(s["runner"].wire_commands), cmds)
    received = np.array(s["coupling"].wire_commands)
    assert np.abs(received - cmds).max() <= 0.5 * 2 * np.pi * 0.03 / 4096 + 1e-12


def test_open_loop_turn_over_bus_equals_env_commands():
    """deploy sim --open-loop --turn 1: the wire commands are the env's open loop at turn
    1 (the pivot), exactly, and differ from the straight gait's; the run log's header
    records the turn."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    s = run_over_emulated_bus(None, 2.0, CFG, seed=0, turn=1.0)
    env = gym.make("RemoteWireDrive-v0", turn=1.0).unwrapped
    env.reset(seed=0)
    cmds = np.array([env.step(np.zeros(4, np.float32))[4]["wire_command"] for _ in range(100)])
    np.testing.assert_array_equal(np.array(s["runner"].wire_commands), cmds)
    straight = run_over_emulated_bus(None, 2.0, CFG, seed=0)
    assert np.abs(np.array(straight["runner"].wire_commands) - cmds).max() > 1e-3


def test_open_loop_turn_is_written_in_the_run_logs_header(tmp_path):
    """The run log's header names the turn the open loop walked."""
    log = tmp_path / "run.jsonl"
    run_over_emulated_bus(None, 0.2, CFG, seed=0, log_path=log, turn=-0.5)
    header = json.loads(log.read_text().splitlines()[0])["header"]
    assert header["turn"] == -0.5


@pytest.mark.parametrize("turn,policy,match", [(2.5, False, "--turn: turn must be in"),
                                               (0.5, True, "steers the open loop")])
def test_turn_refused_out_of_range_or_with_a_policy(tmp_path, turn, policy, match):
    """--turn outside [-2, 2], or with a policy (which walks its trained turn), is refused
    by name before the run starts."""
    d = _policy_dir(tmp_path, 0.0) if policy else None
    with pytest.raises(PolicyMismatch, match=match):
        run_over_emulated_bus(d, 1.0, CFG, seed=0, turn=turn)


def test_walk_over_bus_matches_env_walk():
    """10 s sim-to-sim: torso position within 2 mm of the env's (quantised commands)."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    s = run_over_emulated_bus(None, 10.0, CFG, seed=0)
    env = gym.make("RemoteWireDrive-v0").unwrapped
    env.reset(seed=0)
    peak = 0.0
    for _ in range(500):
        info = env.step(np.zeros(4, np.float32))[4]
        peak = max(peak, float(info["wire_tension"].max()))
    assert abs(s["distance_m"] - info["x_position"]) < 2e-3
    assert abs(s["lateral_m"] - info["y_position"]) < 2e-3
    assert s["torque_enabled_after"] == []
    assert abs(s["peak_tension_N"] - peak) < 2.0  # the run's peak, as the env measures it


def test_until_ends_the_bus_run_at_the_step_it_names():
    """run_over_emulated_bus(until=...): called after every simulated step with the
    simulator and the steps so far; the reason it first returns ends the run before the
    runner's next write (50 steps, not 4 s), as the summary's stopped_by, every motor's
    torque off, the wire commands those of the run it cut short."""
    seen = []

    def until(sim, steps):
        seen.append(steps)
        assert sim.torso_pos().shape == (3,)
        return "enough" if steps == 50 else None

    s = run_over_emulated_bus(None, 4.0, CFG, seed=0, until=until)
    full = run_over_emulated_bus(None, 1.2, CFG, seed=0)
    assert s["stopped_by"] == "enough" and s["sim_steps"] == 50
    assert seen == list(range(1, 51))
    assert s["torque_enabled_after"] == []
    np.testing.assert_array_equal(np.array(s["runner"].wire_commands),
                                  np.array(full["runner"].wire_commands)[:50])


@pytest.mark.parametrize("until,match", [(3, "until must be callable"),
                                         (lambda: 7, "non-empty str or None"),
                                         (lambda: "", "non-empty str or None")])
def test_runner_refuses_a_bad_until_with_torque_off(until, match):
    """Runner.run refuses an until it cannot call, or one that gives neither a reason nor
    None, naming the value; no motor is left torqued."""
    bus_emu, env, zeros, coupling = emulated_robot(CFG, seed=0)
    with bus_emu:
        dxl = _sdk(bus_emu)
        runner = Runner(dxl, CFG, Calibration(zeros, CFG.drum_radius), pace=False)
        try:
            with pytest.raises(ValueError, match=match):
                runner.run(1.0, until=until)
        finally:
            dxl.close()
        assert not any(m.torque_on for m in bus_emu.motors.values())


def _policy_dir(tmp_path, act_value, obs_dim_override=None, period=None,
                residual_scale=0.05, phase_gain=0.0, robot_gain=0.0, **env_kw):
    """A minimal exported policy whose ONNX graph outputs a constant action (4,) plus
    ``phase_gain`` x the observed sin of the gait phase on the first wire (and, with
    ``robot_features``, ``robot_gain`` x the first observed tying error on the second)."""
    import onnx
    from onnx import TensorProto, helper

    from rwd_env.envs import EnvConfig, observation_layout
    from rwd_env.gait import plan_gait

    cfg = EnvConfig(residual_scale=residual_scale, **env_kw)  # large: +1 hits the clamp
    lay = observation_layout(cfg)
    obs_dim = lay[-1]["stop"]
    x = helper.make_tensor_value_info("observation", TensorProto.FLOAT, [1, obs_dim])
    y = helper.make_tensor_value_info("action", TensorProto.FLOAT, [1, 4])
    weights = np.zeros((obs_dim, 4))
    weights[{p["name"]: p for p in lay}["gait_phase"]["start"] + 1, 0] = phase_gain
    if cfg.robot_features:
        weights[{p["name"]: p for p in lay}["robot_params"]["start"] + 3, 1] = robot_gain
    w = helper.make_tensor("w", TensorProto.FLOAT, [obs_dim, 4], weights.ravel().tolist())
    b = helper.make_tensor("b", TensorProto.FLOAT, [4], np.broadcast_to(
        np.asarray(act_value, dtype=float), 4).tolist())
    g = helper.make_graph([helper.make_node("Gemm", ["observation", "w", "b"], ["action"])],
                          "const", [x], [y], [w, b])
    onnx.save(helper.make_model(g, opset_imports=[helper.make_opsetid("", 17)]),
              tmp_path / "policy.onnx")
    plan = plan_gait()
    meta = {"env_id": "RemoteWireDrive-v0", "obs_dim": obs_dim_override or obs_dim,
            "act_dim": 4, "control_period_s": period or cfg.control_dt, "motor_count": 8,
            "env_config": cfg.to_dict(),
            "wire_clamp_m": dict(zip(("low", "high"), (b.tolist() for b in
                                                       plan.wire_envelope(cfg.wire_margin)),
                                     strict=True))}
    (tmp_path / "metadata.json").write_text(json.dumps(meta))
    return tmp_path


def test_saturated_policy_goals_stay_within_limits(tmp_path):
    """A policy outputting +1 everywhere (here 5, clipped) never leaves the wire clamp."""
    d = _policy_dir(tmp_path, 5.0)
    s = run_over_emulated_bus(d, 2.0, CFG, seed=0)
    r = s["runner"]
    w = np.array(r.wire_commands)
    assert np.all(w <= r.high + 1e-12) and np.all(w >= r.low - 1e-12)
    assert np.any(np.isclose(w, r.high))  # the clamp was actually reached
    goals = np.array([list(g.values()) for g in r.sent])
    assert np.abs(goals).max() <= ct.POSITION_LIMIT_COUNTS


def _env_replay(d, steps, **env_kw):
    """The policy of directory ``d`` run ``steps`` periods in the env (seed 0) with
    ``env_kw``: its wire commands and their residuals over the open loop, (steps, 4) m."""
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.deploy.runner import PolicyController

    ctrl = PolicyController(d, CFG)
    env = gym.make("RemoteWireDrive-v0", **env_kw)
    obs, _ = env.reset(seed=0)
    cmd, res = [], []
    for _ in range(steps):
        obs, *_, info = env.step(ctrl(obs))
        cmd.append(info["wire_command"])
        res.append(info["wire_command"] - info["open_loop_command"])
    return np.array(cmd), np.array(res)


def test_mirrored_policy_sends_the_env_commands_over_the_bus(tmp_path):
    """A ``mirror_half_cycle`` policy whose action reads the observed gait phase: the
    runner mirrors observation and action in the second half of each gait cycle as the env
    does, so over more than one cycle it sends the env's wire commands (float32 rounding),
    and the residual moves from left_1 to right_1 and back."""
    d = _policy_dir(tmp_path, [0.0, 0.3, 0.0, 0.0], residual_scale=0.005, phase_gain=1.0,
                    mirror_half_cycle=True)
    s = run_over_emulated_bus(d, 6.0, CFG, seed=0)
    sent = np.array(s["runner"].wire_commands)
    cmd, res = _env_replay(d, len(sent), mirror_half_cycle=True, residual_scale=0.005)
    np.testing.assert_allclose(sent, cmd, atol=1e-8)
    res = res / 0.005
    first, second = res[10:100], res[121:210]  # inside the first and second half-cycles
    assert np.all(first[:, 0] > 0.05) and np.allclose(first[:, 2], 0, atol=1e-6)
    assert np.all(second[:, 2] > 0.05) and np.allclose(second[:, 0], 0, atol=1e-6)
    np.testing.assert_allclose(first[:, 1], 0.3, atol=1e-6)
    np.testing.assert_allclose(second[:, 3], 0.3, atol=1e-6)


def test_speed_limited_policy_sends_the_env_s_limited_commands_over_the_bus(tmp_path):
    """A constant full action under residual_speed_limit: the runner ramps each residual
    from the last applied one as the env does (the same wire commands, float32 rounding),
    in steps of the limit until the action is reached."""
    d = _policy_dir(tmp_path, [1.0, -1.0, 0.5, 0.0], residual_scale=0.01,
                    residual_speed_limit=0.05)
    s = run_over_emulated_bus(d, 2.0, CFG, seed=0)
    sent = np.array(s["runner"].wire_commands)
    cmd, res = _env_replay(d, len(sent), residual_scale=0.01, residual_speed_limit=0.05)
    np.testing.assert_allclose(sent, cmd, atol=1e-8)
    res = res / 0.01
    step = 0.05 * 0.02 / 0.01
    np.testing.assert_allclose(res[:3, 0], [step, 2 * step, 3 * step], atol=1e-6)
    np.testing.assert_allclose(res[20:, :3], np.tile([1.0, -1.0, 0.5], (len(res) - 20, 1)),
                               atol=1e-6)


def test_wire_speed_limited_policy_sends_the_env_s_limited_commands_over_the_bus(tmp_path):
    """A constant full action under wire_speed_limit 0.02 m/s: the runner moves each wire
    command from the last as the env does (the same commands, float32 rounding), at most
    0.4 mm a cycle, the first from the plan's start."""
    d = _policy_dir(tmp_path, [1.0, -1.0, 0.5, 0.0], residual_scale=0.01,
                    wire_speed_limit=0.02)
    s = run_over_emulated_bus(d, 1.0, CFG, seed=0)
    sent = np.array(s["runner"].wire_commands)
    cmd, _ = _env_replay(d, len(sent), residual_scale=0.01, wire_speed_limit=0.02)
    np.testing.assert_allclose(sent, cmd, atol=1e-8)
    assert np.abs(np.diff(sent, axis=0)).max() <= 0.02 * 0.02 + 1e-9


def test_the_wire_speed_limit_flag_replaces_the_policys_own_and_is_refused_when_bad():
    """--wire-speed-limit 0.03 on a policy trained without a limit: the runner's contract
    carries 0.03; a negative limit is refused by name before torque on."""
    from rwd_env.deploy.runner import PolicyMismatch

    s = run_over_emulated_bus(REPO / "policies" / "floor", 0.2, CFG, seed=0,
                              wire_speed_limit=0.03)
    assert s["runner"].env_cfg.wire_speed_limit == 0.03
    sent = np.array(s["runner"].wire_commands)
    assert np.abs(np.diff(sent, axis=0)).max() <= 0.03 * 0.02 + 1e-9
    with pytest.raises(PolicyMismatch, match="--wire-speed-limit: wire_speed_limit must be"):
        run_over_emulated_bus(REPO / "policies" / "floor", 0.1, CFG, wire_speed_limit=-1.0)


def test_robot_aware_policy_reads_the_robot_file_as_the_env_does(tmp_path, capsys):
    """A ``robot_features`` policy whose action reads the believed robot's first tying
    error: run with a robot file (deploy --robot), the runner sends the wire commands of
    the env given that robot (float32 rounding); without a robot file it is refused before
    the bus is opened."""
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.deploy import cli
    from rwd_env.deploy.runner import PolicyController, Runner
    from rwd_env.params import PhysicsParams

    robot = PhysicsParams(tying_error=(0.04, -0.02, 0.0, 0.01, 0.0, 0.0, -0.03, 0.0))
    d = _policy_dir(tmp_path, [0.0, 0.1, 0.0, 0.0], residual_scale=0.005, robot_gain=1.0,
                    robot_features=True)
    s = run_over_emulated_bus(d, 3.0, CFG, seed=0, task="midair", robot=robot)
    sent = np.array(s["runner"].wire_commands)
    ctrl = PolicyController(d, CFG)
    env = gym.make("RemoteWireDriveMidair-v0", robot=robot, robot_features=True,
                   residual_scale=0.005)
    obs, _ = env.reset(seed=0)
    cmd = []
    for _ in range(len(sent)):
        obs, *_, info = env.step(ctrl(obs))
        cmd.append(info["wire_command"])
        # the residual on left_2 is 0.1 + the tying error over its scale (0.08 rad)
        assert info["wire_command"][1] - info["open_loop_command"][1] == pytest.approx(
            0.005 * (0.1 + 0.04 / 0.08), abs=1e-8)
    np.testing.assert_allclose(sent, np.array(cmd), atol=1e-8)
    with pytest.raises(PolicyMismatch, match="robot_features"):
        Runner(None, CFG, None, ctrl, task="midair")
    cal = tmp_path / "cal.json"
    cal.write_text(json.dumps({"zeros": {str(i): 0 for i in CFG.ids},
                               "drum_radius": CFG.drum_radius}))
    # the port does not exist: refused before opening it, with the reason
    assert cli.main(["run", "--policy", str(d), "--calibration", str(cal), "--port",
                     str(tmp_path / "no_such_port"), "--duration", "1"]) == 2
    assert "--robot robot.json" in capsys.readouterr().err


@pytest.mark.parametrize("kw,match", [({"obs_dim_override": 99}, "observation size"),
                                      ({"period": 0.01}, "control period")])
def test_mismatched_policy_refused_before_torque(tmp_path, kw, match):
    """Wrong observation size or control period: refused, no motor ever torqued."""
    d = _policy_dir(tmp_path, 0.0, **kw)
    with pytest.raises(PolicyMismatch, match=match):
        PolicyController(d, CFG)


def test_policy_for_other_motor_count_refused(tmp_path):
    """Metadata for 6 motors is refused."""
    d = _policy_dir(tmp_path, 0.0)
    meta = json.loads((d / "metadata.json").read_text())
    meta["motor_count"] = 6
    (d / "metadata.json").write_text(json.dumps(meta))
    with pytest.raises(PolicyMismatch, match="motors"):
        PolicyController(d, CFG)


def _runner_on_emulated(fault_at=None, fault=None, fault_id=3, sigint_at=None):
    bus_emu, env, zeros, coupling = emulated_robot(CFG, seed=0)
    with bus_emu:
        dxl = _sdk(bus_emu)
        runner = Runner(dxl, CFG, Calibration(zeros, CFG.drum_radius), pace=False)
        if fault_at is not None:
            orig = coupling.on_goals

            def on_goals(motors):
                orig(motors)
                if coupling.steps == fault_at:
                    bus_emu.set_fault(fault_id, fault)
            coupling.on_goals = on_goals
        if sigint_at is not None:
            # Ctrl-C as the terminal sends it: SIGINT to this process, raised from the main
            # thread inside the runner's goal write of cycle `sigint_at` (a timer thread's
            # signal can land after an unpaced run has ended), under Python's default
            # handler (an earlier test in the same process may have replaced it)
            orig_write = dxl.sync_write
            writes = [0]

            def sync_write(*args, **kw):
                writes[0] += 1
                if writes[0] == sigint_at:
                    signal.raise_signal(signal.SIGINT)
                return orig_write(*args, **kw)
            dxl.sync_write = sync_write
            previous_sigint = signal.signal(signal.SIGINT, signal.default_int_handler)
        err = None
        try:
            runner.run(3.0)
        except BaseException as e:  # noqa: BLE001  (KeyboardInterrupt included)
            err = e
        finally:
            if sigint_at is not None:
                signal.signal(signal.SIGINT, previous_sigint)
            for m in bus_emu.motors.values():
                m.fault = None
            torque = {i: m.torque_on for i, m in bus_emu.motors.items()}
            dxl.close()
    return err, torque


@pytest.mark.parametrize("fault,exc,match", [("silent", MotorError, "motor 3"),
                                              ("corrupt_crc", MotorError, "motor|sync read"),
                                              ("overload", SafetyStop, "overload")])
def test_fault_ends_with_torque_off_and_clear_message(fault, exc, match):
    """A dead motor, a CRC-corrupted reply or an overload: stop, all 8 torque off."""
    err, torque = _runner_on_emulated(fault_at=20, fault=fault)
    assert isinstance(err, exc), err
    assert re.search(match, str(err))
    assert not any(torque.values())


def test_sigint_ends_with_torque_off():
    """Ctrl-C during the gait leaves every motor with torque off."""
    err, torque = _runner_on_emulated(sigint_at=30)
    assert isinstance(err, KeyboardInterrupt)
    assert not any(torque.values())


def test_runner_enables_torque_only_after_goal_equals_present():
    """Start-up writes goal = present before torque on (no jump to a stale goal)."""
    bus_emu, env, zeros, coupling = emulated_robot(CFG, seed=0)
    for m in bus_emu.motors.values():
        m._set(ct.GOAL_POSITION, m.get(ct.PRESENT_POSITION) + 50_000)  # stale goal
    with bus_emu:
        dxl = _sdk(bus_emu)
        Runner(dxl, CFG, Calibration(zeros, CFG.drum_radius), pace=False)._setup()
        for m in bus_emu.motors.values():
            assert m.torque_on
            assert m.get(ct.GOAL_POSITION) == m.get(ct.PRESENT_POSITION)
        dxl.torque_off_all(CFG.ids)
        dxl.close()


def test_cli_run_missing_calibration_exits_2(tmp_path, capsys):
    """`run` with a missing calibration file fails with exit code 2 and a message."""
    from rwd_env.deploy.cli import main

    rc = main(["run", "--port", "/dev/null", "--calibration", str(tmp_path / "no.json"),
               "--open-loop", "--duration", "1"])
    assert rc == 2
    assert "calibration file" in capsys.readouterr().err


def test_cli_sim_refuses_a_turn_out_of_range(capsys):
    """`sim --open-loop --turn 3` fails with exit code 2, naming the flag and the range."""
    from rwd_env.deploy.cli import main

    assert main(["sim", "--open-loop", "--duration", "1", "--turn", "3"]) == 2
    err = capsys.readouterr().err
    assert "--turn" in err and "[-2, 2]" in err


def test_cli_calibrate_and_scan_on_emulated_bus(tmp_path, capsys):
    """scan lists 8 motors; calibrate writes every motor's zero."""
    from rwd_env.deploy.cli import main

    with EmulatedBus(range(1, 9), positions={i: 7 * i for i in range(1, 9)}) as emu:
        assert main(["scan", "--port", emu.port, "--max-id", "10"]) == 0
        out = capsys.readouterr().out
        assert out.count("model 1030") == 8
        f = tmp_path / "cal.json"
        assert main(["calibrate", "--port", emu.port, "--out", str(f)]) == 0
    zeros = json.loads(f.read_text())["zeros"]
    assert zeros == {str(i): 7 * i for i in range(1, 9)}


def test_dry_run_never_enables_torque_or_moves_goals():
    """--dry-run reads and computes every cycle but sends no goal and no torque on."""
    bus_emu, env, zeros, coupling = emulated_robot(CFG, seed=0)
    before = {i: m.get(ct.GOAL_POSITION) for i, m in bus_emu.motors.items()}
    with bus_emu:
        dxl = _sdk(bus_emu)
        r = Runner(dxl, CFG, Calibration(zeros, CFG.drum_radius), dry_run=True, pace=False)
        s = r.run(0.5)
        dxl.close()
    assert s["cycles"] == 25 and len(r.sent) == 25
    assert coupling.steps == 0
    assert {i: m.get(ct.GOAL_POSITION) for i, m in bus_emu.motors.items()} == before
    assert not any(m.torque_on for m in bus_emu.motors.values())


POLICIES = Path(__file__).resolve().parents[1] / "policies"


def _bus_against_env(pdir, motors, tmp_path, **env_options):
    """Policy ``pdir`` for 4 s over the emulated bus (seed 0) and the same ONNX graph for
    200 steps in the env (seed 0, no observation noise; ``env_options`` beside its
    contract): (the bus run's summary, its logged actions (n, act_dim), the env's actions,
    the env's last info)."""
    import gymnasium as gym

    import rwd_env  # noqa: F401
    from rwd_env.deploy.runner import PolicyController

    s = run_over_emulated_bus(pdir, 4.0, motors, seed=0, log_path=tmp_path / "l.jsonl")
    ctrl = PolicyController(pdir, motors)
    cfg = ctrl.env_cfg
    env = gym.make("RemoteWireDrive-v0", gait_modulation=cfg.gait_modulation,
                   residual_scale=cfg.residual_scale, wire_margin=cfg.wire_margin,
                   residual_speed_limit=cfg.residual_speed_limit,
                   history_steps=cfg.history_steps, obs_noise_drum_pos=0.0,
                   obs_noise_drum_vel=0.0, obs_noise_tension=0.0, **env_options)
    obs, _ = env.reset(seed=0)
    actions = []
    for _ in range(200):
        actions.append(ctrl(obs))
        obs, *_, info = env.step(actions[-1])
    lines = (tmp_path / "l.jsonl").read_text().splitlines()
    bus = np.array([json.loads(x)["action"] for x in lines if '"k"' in x])
    return s, bus, actions, info


def test_unlimited_floor_policy_over_the_emulated_bus_acts_as_in_the_env(tmp_path):
    """Sim-to-sim for policies/floor_ppo (the PPO-only floor policy, its residual not speed
    limited): over the emulated bus the runner's first
    actions are the env's within 0.01 (the bus quantises drum positions, currents and goal
    positions), after 4 s the torso is within 7 cm of where the env driven by the same
    ONNX graph puts it, and it is 10 cm farther than the open loop gets in the env. (The
    physics amplifies the goals' 0.02 mm rounding: with the same actions the tensions
    differ by up to 2.7 N after 3 steps, and the policy, reading them through its 4-step
    memory, drifts apart: this policy ends 0.7 cm ahead and 2.6 cm aside of the env's
    after 4 s, its first actions 0.002 apart, measured; issue 18's 5 mm policy ended 5.7 cm
    apart. The open loop stays within 2 mm.)"""
    import gymnasium as gym

    s, bus, actions, info = _bus_against_env(POLICIES / "floor_ppo", MotorConfig(), tmp_path)
    assert bus.shape == (200, 6)
    np.testing.assert_allclose(bus[:3], np.array(actions[:3]), atol=0.01)
    assert abs(s["distance_m"] - info["x_position"]) < 0.07
    assert abs(s["lateral_m"] - info["y_position"]) < 0.07
    ol = gym.make("RemoteWireDrive-v0").unwrapped
    ol.reset(seed=0)
    for _ in range(200):
        *_, ol_info = ol.step(np.zeros(ol.act_dim))
    assert s["distance_m"] > ol_info["x_position"] + 0.1  # measured 0.452 against -0.009
    assert s["torque_enabled_after"] == []


def test_committed_floor_policy_over_the_emulated_bus_acts_as_in_the_env(tmp_path):
    """Sim-to-sim for the committed floor policy, policies/floor (issue 27's candidate
    J, its residual's speed limited to 0.04 m/s, gait modulation on): the runner's first
    applied action is the env's policy output limited to one step of 0.04 m/s x 0.02 s /
    10 mm = 0.08 from rest, after 4 s the torso is within 7 cm of the env's (measured:
    0.6 mm ahead, 1.2 cm aside), 10 cm past the open loop (0.313 m against -0.009 m),
    under the safe tension (75 N measured) and no motor is left torqued. (Before this
    test the runner passed the last action with an extra axis, which failed on any
    speed-limited policy with gait modulation.)"""
    import gymnasium as gym

    from rwd_env.mpc import SAFE_TENSION_N

    s, bus, actions, info = _bus_against_env(POLICIES / "floor", MotorConfig(), tmp_path)
    assert bus.shape == (200, 6)
    first = np.array(actions[0])
    first[:4] = np.clip(first[:4], -0.08, 0.08)
    np.testing.assert_allclose(bus[0], first, atol=0.01)
    assert abs(s["distance_m"] - info["x_position"]) < 0.07
    assert abs(s["lateral_m"] - info["y_position"]) < 0.07
    ol = gym.make("RemoteWireDrive-v0").unwrapped
    ol.reset(seed=0)
    for _ in range(200):
        *_, ol_info = ol.step(np.zeros(ol.act_dim))
    assert s["distance_m"] > ol_info["x_position"] + 0.1
    assert s["peak_tension_N"] < SAFE_TENSION_N
    # 4 s do not reach the chain's end: the walk's peak is the run's
    assert s["chain_straight_at_s"] is None
    assert s["peak_tension_walk_N"] == s["peak_tension_N"]
    assert s["torque_enabled_after"] == []


def test_design_policy_over_the_emulated_bus_runs_its_own_robot_as_the_env_does(tmp_path):
    """policies/floor_design (trained on a RobotDesign) over the emulated bus: the runner
    plans the design's gait and the emulator simulates the design's robot, so its first
    actions are the env's on that design within 0.01 and after 4 s the torso is within
    7 cm of the env's; torque is off after the run."""
    from rwd_env.deploy.runner import PolicyController

    pdir = POLICIES / "floor_design"
    design = PolicyController(pdir, MotorConfig()).env_cfg.design
    s, bus, actions, info = _bus_against_env(pdir, MotorConfig(drum_radius=design.drum_radius),
                                             tmp_path, design=design)
    np.testing.assert_allclose(bus[:3], np.array(actions[:3]), atol=0.01)
    assert abs(s["distance_m"] - info["x_position"]) < 0.07
    assert abs(s["lateral_m"] - info["y_position"]) < 0.07
    assert s["torque_enabled_after"] == []


def test_runner_refuses_a_design_policy_on_motors_with_another_drum(tmp_path):
    """The design's drum radius is the motor unit's: a --motors file with the paper's
    30 mm drums is refused naming drum_radius, before any motion."""
    from rwd_env.deploy.runner import PolicyMismatch

    pdir = POLICIES / "floor_design"
    with pytest.raises(PolicyMismatch, match="drum_radius"):
        run_over_emulated_bus(pdir, 0.2, MotorConfig(), seed=0)


# ---- a missed status packet ----------------------------------------------------------
def _floor_policy():
    from pathlib import Path

    return Path(__file__).resolve().parents[1] / "policies" / "floor"


def test_a_failed_transaction_is_retried_then_stops_with_the_reason():
    """A bus call that fails is tried again (and counted); after bus_retries it stops
    naming the retries, and in real time a cycle past its watchdog stops at once."""
    import time

    r = Runner(object(), CFG, Calibration({i: 0 for i in CFG.ids}, CFG.drum_radius),
               pace=False)
    calls = []

    def flaky():
        calls.append(1)
        if len(calls) == 1:
            raise MotorError("sync read failed (no status packet)")
        return "state"

    assert r._bus("sync read", flaky) == "state" and r.retries == 1

    def dead():
        calls.append(1)
        raise MotorError("sync read failed (no status packet)")

    calls.clear()
    with pytest.raises(MotorError, match=f"{CFG.bus_retries} retries spent"):
        r._bus("sync read", dead)
    assert len(calls) == CFG.bus_retries + 1
    r.pace = True
    r._cycle_start = time.perf_counter() - 2 * CFG.cycle_watchdog
    calls.clear()
    with pytest.raises(MotorError, match="watchdog"):
        r._bus("sync read", dead)
    assert len(calls) == 1


def test_runner_rides_out_dropped_status_packets(tmp_path):
    """A bus that loses one status packet in 23: the run finishes, retries logged, and
    the floor policy sends exactly the commands of a run on a perfect bus."""
    quiet = run_over_emulated_bus(_floor_policy(), 1.5, CFG, seed=0)
    lossy = run_over_emulated_bus(_floor_policy(), 1.5, CFG, seed=0, drop_every=23,
                                  log_path=tmp_path / "lossy.jsonl")
    assert lossy["stopped_by"] == "duration" and lossy["status_packets_dropped"] >= 10
    assert lossy["bus_retries"] >= 10  # one each, but for torque off's own tries
    np.testing.assert_array_equal(np.array(lossy["runner"].wire_commands),
                                  np.array(quiet["runner"].wire_commands))
    cycles = [json.loads(x) for x in (tmp_path / "lossy.jsonl").read_text().splitlines()
              if '"k"' in x]
    assert sum(c["retries"] for c in cycles) > 0
    assert lossy["torque_enabled_after"] == []


def test_runner_under_cpu_load_sends_the_quiet_commands():
    """With 4 CPU-bound processes per core beside it, the emulated run still finishes and
    sends exactly the commands of a quiet run (the emulated bus's clock is the sim's)."""
    import subprocess
    import sys

    quiet = run_over_emulated_bus(_floor_policy(), 1.5, CFG, seed=0)
    burn = "import time\nt = time.time()\nwhile time.time() - t < 60: pass\n"
    hogs = [subprocess.Popen([sys.executable, "-c", burn]) for _ in range(4 * os.cpu_count())]
    try:
        busy = run_over_emulated_bus(_floor_policy(), 1.5, CFG, seed=0)
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    assert busy["stopped_by"] == "duration"
    np.testing.assert_array_equal(np.array(busy["runner"].wire_commands),
                                  np.array(quiet["runner"].wire_commands))


# ---- walking commands (issue 28) ------------------------------------------------------
def test_command_policy_over_the_bus_reads_the_csv_command_and_logs_it(tmp_path):
    """A policy trained with commands, steered by a CSV schedule over the emulated bus:
    each gait cycle's log carries the command in force, the observation's command piece
    holds it, and the summary counts what was received."""
    from rwd_env.envs import observation_layout

    pdir = _policy_dir(tmp_path, 0.0, commands=True)
    csv = tmp_path / "cmd.csv"
    csv.write_text("t,forward,yaw_rate\n0,0.01,0\n0.5,0.02,-0.01\n")
    s = run_over_emulated_bus(pdir, 1.0, CFG, seed=0, log_path=tmp_path / "l.jsonl",
                              commands=str(csv))
    assert s["commands_received"] == 2 and s["commands_rejected"] == 0
    recs = [json.loads(x) for x in (tmp_path / "l.jsonl").read_text().splitlines()]
    cmds = [r["command"] for r in recs if r.get("phase") == "gait"]
    assert cmds[0] == [0.01, 0.0] and cmds[-1] == [0.02, -0.01] and len(cmds) == 50
    from rwd_env.envs.config import EnvConfig

    assert "command" in {p["name"] for p in observation_layout(EnvConfig(commands=True))}
    assert s["torque_enabled_after"] == []


def test_commands_refused_for_a_policy_without_them_and_needed_by_one_with(tmp_path):
    """--commands for the open loop or a command-free policy, and a command policy
    without --commands, are refused before torque on, each saying why."""
    from rwd_env.deploy.runner import PolicyMismatch

    csv = tmp_path / "cmd.csv"
    csv.write_text("t,forward,yaw_rate\n0,0.01,0\n")
    with pytest.raises(PolicyMismatch, match="trained with commands"):
        run_over_emulated_bus(None, 0.1, CFG, commands=str(csv))
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    plain = _policy_dir(tmp_path / "a", 0.0)
    with pytest.raises(PolicyMismatch, match="trained with commands"):
        run_over_emulated_bus(plain, 0.1, CFG, commands=str(csv))
    cmd_pol = _policy_dir(tmp_path / "b", 0.0, commands=True)
    with pytest.raises(PolicyMismatch, match="give --commands"):
        run_over_emulated_bus(cmd_pol, 0.1, CFG)


def test_tracker_poses_over_a_real_udp_socket_steer_toward_the_goal(tmp_path):
    """The simulated tracker sends the torso pose at 10 Hz over UDP; the runner's operator
    turns each into a command toward --goal: ~10 poses a second arrive and count as
    received commands, none rejected, none stale, no motor left torqued."""
    pdir = _policy_dir(tmp_path, 0.0, commands=True)
    s = run_over_emulated_bus(pdir, 2.0, CFG, seed=0, commands="udp:0", goal=(0.3, 0.0),
                              tracker=True)
    assert 19 <= s["tracker_poses_sent"] <= 21
    assert s["commands_received"] >= s["tracker_poses_sent"] - 2
    assert s["commands_rejected"] == 0 and s["command_stale_events"] == 0
    assert s["torque_enabled_after"] == []


def test_ramp_to_stop_reaches_the_runners_operator_and_needs_a_goal(tmp_path):
    """--ramp-to-stop sets the gate's GoalOperator.ramp_to_stop; without --goal it is
    refused by name before any source is opened."""
    from rwd_env.deploy.commands import command_gate

    policy = PolicyController(_policy_dir(tmp_path, 0.0, commands=True), CFG)
    gate = command_gate("udp:0", (0.3, 0.0), policy, ramp_to_stop=True)
    try:
        assert gate.operator.ramp_to_stop is True
    finally:
        gate.source.close()
    with pytest.raises(ValueError, match="--ramp-to-stop .* give --goal"):
        command_gate("udp:0", None, policy, ramp_to_stop=True)


def test_operator_gains_reach_the_runners_operator_and_need_a_goal(tmp_path):
    """--yaw-gain and --slow-radius set the gate's GoalOperator (None: its default);
    without --goal they are refused by name, and a bad value by GoalOperator's check."""
    from rwd_env.deploy.commands import command_gate
    from rwd_env.operator import GoalOperator

    policy = PolicyController(_policy_dir(tmp_path, 0.0, commands=True), CFG)
    gate = command_gate("udp:0", (0.3, 0.0), policy,
                        operator={"yaw_gain": 2.0, "slow_radius": None})
    try:
        assert gate.operator.yaw_gain == 2.0
        assert gate.operator.slow_radius == GoalOperator.slow_radius
    finally:
        gate.source.close()
    with pytest.raises(ValueError, match="--slow-radius/--yaw-gain set the operator's "
                                         "approach: give --goal"):
        command_gate("udp:0", None, policy, operator={"yaw_gain": 2.0, "slow_radius": 0.08})
    with pytest.raises(ValueError, match="stop_radius must be in"):
        command_gate("udp:0", (0.3, 0.0), policy, operator={"slow_radius": 0.01})


@pytest.mark.parametrize("key, value", [("stop_behind", 0.03), ("switch_band", 0.35)])
def test_operator_setting_reaches_the_runners_operator_and_needs_a_goal(tmp_path, capsys, key,
                                                                        value):
    """--stop-behind and --switch-band set the gate's GoalOperator setting of that name;
    without --goal each is refused by name, on the command line too."""
    from rwd_env.deploy.cli import main
    from rwd_env.deploy.commands import command_gate

    flag = "--" + key.replace("_", "-")
    policy = PolicyController(_policy_dir(tmp_path, 0.0, commands=True), CFG)
    gate = command_gate("udp:0", (0.3, 0.0), policy, operator={key: value})
    try:
        assert getattr(gate.operator, key) == value
    finally:
        gate.source.close()
    with pytest.raises(ValueError, match=f"{flag} set the operator's approach: give --goal"):
        command_gate("udp:0", None, policy, operator={key: value})
    assert main(["sim", "--open-loop", "--duration", "1", flag, str(value)]) == 2
    assert f"{flag} set the operator's approach" in capsys.readouterr().err


def test_deploy_sim_refuses_operator_gains_without_a_goal(capsys):
    from rwd_env.deploy.cli import main

    assert main(["sim", "--open-loop", "--duration", "1", "--yaw-gain", "2"]) == 2
    assert "--yaw-gain set the operator's approach: give --goal" in capsys.readouterr().err


def _forced_bus_walk(pdir, tmp_path, monkeypatch, entry, value, schedule, **kw):
    """The policy in ``pdir`` over the emulated bus for 1 s with its action's ``entry``
    forced to ``value`` and the commands of the CSV ``schedule`` (rows t,forward,yaw_rate):
    the log's gait records and the run's summary."""
    real = PolicyController.__call__

    def forced(self, obs):
        a = np.array(real(self, obs), dtype=np.float64)
        a[entry] = value
        return a

    monkeypatch.setattr(PolicyController, "__call__", forced)
    csv = tmp_path / "cmd.csv"
    csv.write_text("t,forward,yaw_rate\n" + schedule)
    s = run_over_emulated_bus(pdir, 1.0, CFG, seed=0, log_path=tmp_path / "l.jsonl",
                              commands=str(csv), **kw)
    recs = [json.loads(x) for x in (tmp_path / "l.jsonl").read_text().splitlines()]
    return [r for r in recs if r.get("phase") == "gait"], s


def _stopped_clock_walk(pdir, tmp_path, monkeypatch, **kw):
    """The policy in ``pdir`` over the emulated bus for 1 s with its clock action forced
    to -1, the CSV asking 2 cm/s for 0.5 s and then zero: the logged clock actions while
    asked forward and while asked zero, and the run's summary."""
    gait, s = _forced_bus_walk(pdir, tmp_path, monkeypatch, 4, -1.0, "0,0.02,0\n0.5,0,0\n",
                               **kw)
    fwd = [r["action"][4] for r in gait if r["command"][0] > 0]
    still = [r["action"][4] for r in gait if r["command"][0] == 0]
    return fwd, still, s


def _goal_policy_with(tmp_path, key, value):
    """A copy of policies/floor_command_goal under ``tmp_path`` whose config (its
    env_config.json and its metadata's) carries ``key`` = ``value``."""
    import shutil

    pdir = tmp_path / "policy"
    shutil.copytree(REPO / "policies" / "floor_command_goal", pdir)
    for name, at in (("env_config.json", None), ("metadata.json", "env_config")):
        d = json.loads((pdir / name).read_text())
        (d if at is None else d[at])[key] = value
        (pdir / name).write_text(json.dumps(d))
    return pdir


def test_clock_floor_governs_the_runners_action_while_the_command_walks_forward(
        tmp_path, monkeypatch):
    """--clock-floor 0.5 over the emulated bus, the policy stopping its clock (action -1
    there): the logged action's clock entry is the floor's while the CSV command asks
    forward (0-0.5 s) and the policy's own once it asks zero; no motor left torqued."""
    fwd, still, s = _stopped_clock_walk(REPO / "policies" / "floor_command_goal", tmp_path,
                                        monkeypatch, clock_floor=0.5)
    assert len(fwd) == 25 and len(still) == 25
    assert fwd == pytest.approx([(0.5 - 1.0) / 0.99] * 25, abs=1e-12)
    assert still == [-1.0] * 25
    assert s["torque_enabled_after"] == []


def test_clock_floor_refused_without_commands_and_out_of_range(tmp_path):
    """--clock-floor for the open loop (no command to govern by) and a scale outside the
    modulation's range are refused, before torque on."""
    from rwd_env.deploy.runner import PolicyMismatch

    with pytest.raises(PolicyMismatch, match="--clock-floor governs a policy walking to"):
        run_over_emulated_bus(None, 0.1, CFG, clock_floor=0.5)
    csv = tmp_path / "cmd.csv"
    csv.write_text("t,forward,yaw_rate\n0,0.01,0\n")
    with pytest.raises(ValueError, match="clock_floor must be a walking scale"):
        run_over_emulated_bus(REPO / "policies" / "floor_command_goal", 0.1, CFG,
                              commands=str(csv), clock_floor=3.0)


def test_stop_hold_holds_the_runners_wires_once_the_command_is_zero(tmp_path):
    """--stop-hold over the emulated bus, the CSV asking zero for 0.2 s, 2 cm/s until
    0.6 s and then zero: the first zero cycles (a start) apply the policy's own action;
    every cycle asked zero after the walk applies the last forward cycle's action with the
    clock's entry at -1, and sends its wires within 0.1 mm; no motor left torqued."""
    csv = tmp_path / "cmd.csv"
    csv.write_text("t,forward,yaw_rate\n0,0,0\n0.2,0.02,0\n0.6,0,0\n")
    s = run_over_emulated_bus(REPO / "policies" / "floor_command_goal", 1.0, CFG, seed=0,
                              log_path=tmp_path / "l.jsonl", commands=str(csv),
                              clock_floor=0.5, stop_hold=True)
    recs = [json.loads(x) for x in (tmp_path / "l.jsonl").read_text().splitlines()]
    gait = [r for r in recs if r.get("phase") == "gait"]
    start, fwd, still = gait[:10], gait[10:30], gait[30:]
    assert [r["command"][0] for r in start + still] == [0.0] * 30
    assert all(r["command"][0] > 0 for r in fwd)
    assert all(r["action"][4] != -1.0 for r in start)  # the goal policy's clock runs
    last = np.array(fwd[-1]["action"])
    for r in still:
        a = np.array(r["action"])
        np.testing.assert_array_equal(a[[0, 1, 2, 3, 5]], last[[0, 1, 2, 3, 5]])
        assert a[4] == -1.0
        np.testing.assert_allclose(r["wire_m"], fwd[-1]["wire_m"], atol=1e-4)
    assert s["torque_enabled_after"] == []


def test_stop_hold_refused_without_commands():
    from rwd_env.deploy.runner import PolicyMismatch

    with pytest.raises(PolicyMismatch, match="--stop-hold holds a policy walking to"):
        run_over_emulated_bus(None, 0.1, CFG, stop_hold=True)


def test_back_up_runs_the_runners_gait_clock_backward_at_a_turn_on_the_spot(tmp_path):
    """--back-up 0.25 over the emulated bus, the CSV asking 2 cm/s until 0.4 s and then a
    turn on the spot: the forward cycles' gait time rises, every turn-on-the-spot cycle's
    falls by control_dt x the walking scale, applying the clock's entry 0 and the turn
    entry 0.25 / modulation_scale toward the yaw rate's side; no motor left torqued."""
    csv = tmp_path / "cmd.csv"
    csv.write_text("t,forward,yaw_rate\n0,0.02,0\n0.4,0,-0.03\n")
    pdir = REPO / "policies" / "floor_command_goal"
    s = run_over_emulated_bus(pdir, 1.0, CFG, seed=0, log_path=tmp_path / "l.jsonl",
                              commands=str(csv), clock_floor=0.5, stop_hold=True,
                              back_up=0.25)
    recs = [json.loads(x) for x in (tmp_path / "l.jsonl").read_text().splitlines()]
    gait = [r for r in recs if r.get("phase") == "gait"]
    cfg = json.loads((pdir / "env_config.json").read_text())
    tau = np.array([r["tau"] for r in gait])
    fwd, back = slice(1, 20), slice(21, 50)
    assert all(r["command"] == [0.0, -0.03] for r in gait[back])
    assert np.all(np.diff(tau[fwd]) > 0)
    np.testing.assert_allclose(np.diff(tau[back]), -cfg["control_dt"] * cfg["walking_scale"],
                               atol=1e-12)
    for r in gait[back]:
        assert r["action"][4] == 0.0
        assert r["action"][5] == pytest.approx(-0.25 / cfg["modulation_scale"], abs=1e-12)
    assert s["torque_enabled_after"] == []


def test_back_up_refused_without_commands_and_out_of_range(tmp_path):
    from rwd_env.deploy.runner import PolicyMismatch

    with pytest.raises(PolicyMismatch, match="--back-up backs up a policy walking to"):
        run_over_emulated_bus(None, 0.1, CFG, back_up=0.25)
    csv = tmp_path / "cmd.csv"
    csv.write_text("t,forward,yaw_rate\n0,0.01,0\n")
    with pytest.raises(PolicyMismatch, match="--back-up: back_up must be None or the backing"):
        run_over_emulated_bus(REPO / "policies" / "floor_command_goal", 0.1, CFG,
                              commands=str(csv), back_up=1.5)


def test_tracker_takes_its_first_frame_at_the_start_as_the_envs_does(tmp_path):
    """The simulated tracker's first frame is the start pose at 0 s, so its first report
    (100 ms late) is the runner's command from cycle 5 on, the step at which goal_walk's
    operator first commands (tests/test_experiments.py), and the feed sends one report
    every 5 cycles from there."""
    pdir = _policy_dir(tmp_path, 0.0, commands=True)
    s = run_over_emulated_bus(pdir, 0.6, CFG, seed=0, commands="udp:0", goal=(0.3, 0.0),
                              tracker=True, log_path=tmp_path / "l.jsonl")
    recs = [json.loads(x) for x in (tmp_path / "l.jsonl").read_text().splitlines()]
    cmds = np.array([r["command"] for r in recs if r.get("phase") == "gait"])
    assert len(cmds) == 30
    assert np.all(cmds[:5] == 0.0) and np.all(cmds[5:, 0] > 0.0)
    changes = [k for k in range(1, 30) if not np.array_equal(cmds[k], cmds[k - 1])]
    assert changes == [5, 10, 15, 20, 25]
    assert s["tracker_poses_sent"] == 6  # the frames of 0-0.5 s, the last after cycle 30


def test_a_run_can_record_the_torso_path(tmp_path):
    """``path=True``: the summary has the torso's (x, y) after every simulated step, the
    last one where the run ended."""
    s = run_over_emulated_bus(None, 0.4, CFG, seed=0, path=True)
    p = np.array(s["torso_path_m"])
    assert p.shape == (20, 2)
    np.testing.assert_array_equal(p[-1], s["coupling"].sim.torso_pos()[:2])


def test_the_walk_watch_keeps_the_peak_until_the_chain_is_first_straight():
    """The env's floor walk ends where the chain is first straight; the runner goes on.
    The watch keeps the peak tension until then, and when it was."""
    from types import SimpleNamespace

    from rwd_env.deploy.simrun import _WalkWatch

    tension = iter([50.0, 90.0, 80.0, 150.0, 60.0])
    slack = iter([0.2, 0.1, 0.02, 0.0, 0.0])
    batch = SimpleNamespace(rwd_first_id=3, tether_slack=lambda: np.array([next(slack)]))
    sim = SimpleNamespace(batch=batch, wire_tension=lambda: np.array([next(tension), 0.0]))
    w = _WalkWatch(sim, 0.03)
    for k in range(1, 6):
        w(k, 0.02)
    assert w.peak == 90.0 and w.straight_at == 3 * 0.02


def test_a_policy_trained_with_a_clock_floor_keeps_it_on_the_runner(tmp_path, monkeypatch):
    """A policy whose config carries clock_floor 0.5 (EnvConfig.clock_floor, a POLICY
    key) walks its clock at the floor over the emulated bus with no --clock-floor: the
    logged clock action is the floor's while the CSV asks forward and the policy's -1 once
    it asks zero; --clock-floor 0.7 over it holds the larger."""
    pdir = _goal_policy_with(tmp_path, "clock_floor", 0.5)
    fwd, still, s = _stopped_clock_walk(pdir, tmp_path, monkeypatch)
    assert fwd == pytest.approx([(0.5 - 1.0) / 0.99] * 25, abs=1e-12)
    assert still == [-1.0] * 25
    assert s["torque_enabled_after"] == []
    fwd, _, _ = _stopped_clock_walk(pdir, tmp_path, monkeypatch, clock_floor=0.7)
    assert fwd == pytest.approx([(0.7 - 1.0) / 0.99] * 25, abs=1e-12)  # the larger floor


def test_a_policy_trained_with_turn_feedforward_keeps_it_on_the_runner(tmp_path, monkeypatch):
    """A policy whose config carries turn_feedforward 1 (EnvConfig.turn_feedforward, a
    POLICY key) gets the yaw command fed into its turn entry over the emulated bus with no
    flag: its own turn action forced to -0.3, the CSV asking 2 cm/s and +0.025 rad/s (half
    of command_yaw_rate_max) for 0.5 s and then 2 cm/s straight, the logged turn entry is
    -0.3 + 0.5 and then -0.3 again; no motor left torqued."""
    pdir = _goal_policy_with(tmp_path, "turn_feedforward", 1.0)
    gait, s = _forced_bus_walk(pdir, tmp_path, monkeypatch, 5, -0.3,
                               "0,0.02,0.025\n0.5,0.02,0\n")
    turned = [r["action"][5] for r in gait if r["command"][1] > 0]
    straight = [r["action"][5] for r in gait if r["command"][1] == 0]
    assert len(turned) == 25 and len(straight) == 25
    assert turned == pytest.approx([-0.3 + 0.025 / 0.05] * 25, abs=1e-12)
    assert straight == pytest.approx([-0.3] * 25, abs=1e-12)
    assert s["torque_enabled_after"] == []
