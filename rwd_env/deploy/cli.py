"""Command line of the hardware runner.

    python -m rwd_env.deploy scan --port PORT --baud BAUD
    python -m rwd_env.deploy calibrate --port PORT --baud BAUD --out CALIB.json
    python -m rwd_env.deploy run --port PORT --baud BAUD --calibration CALIB.json \
        (--policy DIR | --open-loop) --duration SECONDS [--walking-scale S] [--log FILE] \
        [--dry-run] [--commands keyboard|udp:PORT|FILE.csv [--goal X Y [--ramp-to-stop]
        [--yaw-gain G] [--slow-radius M] [--stop-behind M] [--switch-band RAD]]
        [--clock-floor SCALE]] [--wire-speed-limit M_S]
    python -m rwd_env.deploy sim (--policy DIR | --open-loop) --duration SECONDS [--log FILE]
        [--commands SOURCE [--goal X Y [--ramp-to-stop] [--yaw-gain G] [--slow-radius M]
        [--stop-behind M] [--switch-band RAD]]
        [--clock-floor SCALE] [--tracker]]
        [--wire-speed-limit M_S]

``sim`` runs the same runner against emulated motors coupled to the MuJoCo model.
Motor IDs 1-8 by default (``--ids``); pairing, signs and limits from ``--motor-config``
(JSON, defaults in ``rwd_env.deploy.config.MotorConfig``). Exit codes: 0 done, 1 stopped by
a watchdog or a motor error (torque off), 2 bad input, 130 interrupted (torque off).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from rwd_env.deploy.config import MotorConfig


def _common(p: argparse.ArgumentParser, port: bool = True) -> None:
    if port:
        p.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0")
        p.add_argument("--baud", type=int, default=1_000_000, help="bus baud rate")
    p.add_argument("--ids", type=int, nargs=8, default=None, metavar="ID",
                   help="the 8 motor IDs, paired in order (default 1-8)")
    p.add_argument("--motor-config", type=Path, default=None,
                   help="JSON with ids, pairs, signs, drum_radius and limits")


def _mode(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--policy", type=Path, help="exported policy directory (policy.onnx)")
    g.add_argument("--open-loop", action="store_true", help="the paper's open-loop gait")
    p.add_argument("--duration", type=float, required=True, help="seconds of gait")
    p.add_argument("--walking-scale", type=float, default=None, help="walking scale command")
    p.add_argument("--turn", type=float, default=None, metavar="TURN",
                   help="with --open-loop: the gait's turn input in [-2, 2] (+ left; +-1 the "
                        "pivot, +-2 a turn on the spot: rwd_env.gait.turn_scales); default 0")
    p.add_argument("--log", type=Path, default=None, help="JSON-lines log of every cycle")
    p.add_argument("--robot", type=Path, default=None,
                   help="the identified robot (robot.json from rwd_env.sysid): run the "
                        "corrected plan for it (its tying errors' drum correction and its "
                        "wires' stretch) under the policy or as the open loop")
    p.add_argument("--commands", default=None, metavar="SOURCE",
                   help="walking commands for a policy trained with them: keyboard, "
                        "udp:PORT (JSON commands or tracker poses) or a CSV file "
                        "(t,forward,yaw_rate); see rwd_env.deploy.commands")
    p.add_argument("--goal", type=float, nargs=2, default=None, metavar=("X", "Y"),
                   help="m: the goal the runner's operator steers to from tracker poses")
    p.add_argument("--ramp-to-stop", action="store_true",
                   help="with --goal: the operator's forward command falls to zero at its "
                        "stop radius (GoalOperator.ramp_to_stop), not at the goal")
    p.add_argument("--yaw-gain", type=float, default=None, metavar="RAD_S_PER_RAD",
                   help="with --goal: the operator's turn per rad of bearing error "
                        "(GoalOperator.yaw_gain; its default without)")
    p.add_argument("--slow-radius", type=float, default=None, metavar="M",
                   help="with --goal: the operator slows the robot inside this distance "
                        "of the goal (GoalOperator.slow_radius; its default without)")
    p.add_argument("--stop-behind", type=float, default=None, metavar="M",
                   help="with --goal: the operator also stops the robot this near a goal "
                        "more than 90 degrees off its heading, one it has passed "
                        "(GoalOperator.stop_behind; off without)")
    p.add_argument("--switch-band", type=float, default=None, metavar="RAD",
                   help="with --goal: hysteresis of the operator's switch between walking "
                        "forward and a turn on the spot, either side of 90 degrees off the "
                        "goal (GoalOperator.switch_band; off without)")
    p.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                   help="with --commands: the policy's gait clock runs at this walking "
                        "scale or faster while the command asks it forward "
                        "(rwd_env.envs.action.clock_floor)")
    p.add_argument("--stop-hold", action="store_true",
                   help="with --commands: while the command is zero, hold the wires where they "
                        "were and the gait clock at its slowest (EnvConfig.stop_hold), instead "
                        "of the policy stepping in place")
    p.add_argument("--back-up", type=float, default=None, metavar="TURN",
                   help="with --commands: a command to turn on the spot (forward 0, a yaw "
                        "rate) walks the gait backward with this turn input toward the yaw "
                        "rate's side (EnvConfig.back_up), instead of the policy stepping on")
    p.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                   help="move each wire command at most this far a second (m/s) from the "
                        "last, plan and residual together (EnvConfig.wire_speed_limit); "
                        "replaces the policy's own")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.deploy", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("scan", help="list the motors that answer")
    _common(s)
    s.add_argument("--max-id", type=int, default=20, help="highest ID to ping")
    c = sub.add_parser("calibrate", help="record motor zeros with the wires at tied length")
    _common(c)
    c.add_argument("--out", type=Path, required=True, help="calibration JSON to write")
    r = sub.add_parser("run", help="walk the robot")
    _common(r)
    r.add_argument("--calibration", type=Path, required=True, help="from `calibrate`")
    _mode(r)
    r.add_argument("--task", choices=("floor", "midair"), default=None,
                   help="the experiment, recorded in the log for rwd_env.sysid")
    r.add_argument("--dry-run", action="store_true",
                   help="read and compute every cycle but never enable torque or send goals")
    m = sub.add_parser("sim", help="the runner against emulated motors on the simulated robot")
    _common(m, port=False)
    _mode(m)
    m.add_argument("--seed", type=int, default=0, help="env seed")
    m.add_argument("--ramp-time", type=float, default=0.0, help="s into the gait")
    m.add_argument("--out", type=Path, default=None, help="write the run summary as JSON")
    m.add_argument("--task", choices=("floor", "midair"), default="floor",
                   help="the experiment: walking on the floor or suspended midair")
    m.add_argument("--physics", type=Path, default=None,
                   help="PhysicsParams JSON for the simulated robot (e.g. from rwd_env.sysid)")
    m.add_argument("--tracker", action="store_true",
                   help="a simulated overhead tracker sends the torso pose to the "
                        "--commands udp:PORT (rwd_env.operator.Tracker: 10 Hz, 100 ms, "
                        "5 mm, 0.02 rad)")
    return ap


def main(argv=None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    a = build_parser().parse_args(argv)
    from rwd_env.deploy.bus import DynamixelBus, MotorError
    from rwd_env.deploy.commands import command_gate
    from rwd_env.deploy.runner import (
        Calibration,
        PolicyController,
        PolicyMismatch,
        Runner,
        SafetyStop,
        calibrate,
    )

    try:
        cfg = MotorConfig.load(a.motor_config)
        if a.ids:
            cfg = cfg.with_ids(a.ids)
        operator = {k: getattr(a, k, None) for k in ("yaw_gain", "slow_radius", "stop_behind",
                                                     "switch_band")}
        if a.cmd == "sim":
            from rwd_env.deploy.simrun import run_over_emulated_bus
            from rwd_env.params import load_physics

            physics = load_physics(a.physics).to_dict() if a.physics else None
            robot = load_physics(a.robot) if a.robot else None
            if a.tracker and not (a.commands or "").startswith("udp:"):
                raise ValueError("--tracker sends poses to --commands udp:PORT")
            s = run_over_emulated_bus(a.policy, a.duration, cfg, a.seed, a.log, a.ramp_time,
                                      a.walking_scale, a.task, physics, robot=robot,
                                      commands=a.commands, goal=a.goal, tracker=a.tracker,
                                      ramp_to_stop=a.ramp_to_stop, operator=operator,
                                      clock_floor=a.clock_floor, stop_hold=a.stop_hold,
                                      wire_speed_limit=a.wire_speed_limit, back_up=a.back_up,
                                      turn=a.turn)
            s.pop("runner"), s.pop("coupling")
            s["command"] = "python -m rwd_env.deploy " + " ".join(argv or sys.argv[1:])
            print(json.dumps(s, indent=2))
            if a.out:
                a.out.parent.mkdir(parents=True, exist_ok=True)
                a.out.write_text(json.dumps(s, indent=2))
            return 0
        policy = robot = gate = None
        if a.cmd == "run":
            from rwd_env.params import load_physics

            cal = Calibration.load(a.calibration, cfg)
            robot = load_physics(a.robot) if a.robot else None  # before torque
            policy = PolicyController(a.policy, cfg) if a.policy else None  # before torque
            gate = command_gate(a.commands, a.goal, policy, a.ramp_to_stop, operator)
            if policy and policy.env_cfg.robot_features and robot is None:  # before the bus
                raise PolicyMismatch("policy reads the identified robot's parameters "
                                     "(robot_features): give --robot robot.json (python -m "
                                     "rwd_env.sysid)")
        with DynamixelBus(a.port, a.baud) as bus:
            if a.cmd == "scan":
                found = bus.scan(range(0, a.max_id + 1))
                for i, model in found:
                    print(f"id {i:3d}  model {model}")
                if not found:
                    print("no motors answered", file=sys.stderr)
                    return 1
                return 0
            if a.cmd == "calibrate":
                c = calibrate(bus, cfg)
                c.save(a.out)
                print(f"wrote {a.out}: zeros {c.zeros}")
                return 0
            runner = Runner(bus, cfg, cal, policy, a.walking_scale, a.log, a.dry_run,
                            task=a.task, robot=robot, commands=gate,
                            clock_floor=a.clock_floor, stop_hold=a.stop_hold,
                            wire_speed_limit=a.wire_speed_limit, back_up=a.back_up,
                            turn=a.turn)
            try:
                s = runner.run(a.duration)
            finally:
                if gate is not None:
                    gate.source.close()  # the terminal back to how it was
            print(json.dumps(s, indent=2))
            return 0
    except (PolicyMismatch, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except (SafetyStop, MotorError) as e:
        print(f"stopped, torque off: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted, torque off", file=sys.stderr)
        return 130
