"""The hardware runner: the open-loop gait or an exported policy as Dynamixel commands.

Each control period: one SYNC_READ of the 8 motors (current, velocity, position) -> the
observation, built by the env's own ``ObservationBuilder`` (N = 1) from the exported
layout -> the policy (ONNX) -> the env's own action mapping (``rwd_env.envs.action``):
residual plus open-loop wire command, clamped to the planned envelope -> motor counts
(drum radius, a sign per motor, both motors of a wire together) -> SYNC_WRITE of Goal
Position. A bus transaction that fails is retried up to ``MotorConfig.bus_retries`` times
in the cycle (each retry logged). Watchdogs on wire tension, tracking error, Hardware
Error Status and, in real time, the cycle's length; torque off on every exit path. Every
cycle's reads and writes go to the JSON-lines log (``rwd_env.deploy.runlog``).
"""

from __future__ import annotations

import json
import logging
import math
import signal
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from rwd_env import names
from rwd_env.corrections import outside_ranges, plan_correction
from rwd_env.deploy import control_table as ct
from rwd_env.deploy.bus import MotorError
from rwd_env.deploy.config import MotorConfig
from rwd_env.deploy.runlog import LOG_FORMAT, LOG_VERSION, RunLogWriter  # noqa: F401
from rwd_env.envs import action as contract_action
from rwd_env.envs.config import N_RESIDUALS, EnvConfig
from rwd_env.envs.observation import ObservationBuilder, observation_layout, robot_features
from rwd_env.gait import PAPER_FINAL_DESIGN, open_loop_command, plan_gait
from rwd_env.params import PhysicsParams

log = logging.getLogger(__name__)
_ROW0 = np.zeros(1, dtype=np.int64)  # the one robot of the contract's batched functions


class SafetyStop(RuntimeError):
    """A watchdog fired; the runner turned torque off."""


class PolicyMismatch(ValueError):
    """A policy that does not fit this robot or runner; refused before torque on."""


@dataclass
class Calibration:
    """Each motor's Present Position (counts) with the wires at their tied length."""

    zeros: dict[int, int]
    drum_radius: float

    @classmethod
    def load(cls, path: Path, cfg: MotorConfig) -> Calibration:
        """Read and check a calibration file against the motor config."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"calibration file {path} does not exist; run `calibrate` first")
        try:
            d = json.loads(path.read_text())
            zeros = {int(k): int(v) for k, v in d["zeros"].items()}
            radius = float(d["drum_radius"])
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as e:
            raise ValueError(f"calibration file {path} is invalid: {e}") from None
        if set(zeros) != set(cfg.ids):
            raise ValueError(f"calibration {path} covers motors {sorted(zeros)}, "
                             f"config has {list(cfg.ids)}")
        if not math.isclose(radius, cfg.drum_radius):
            raise ValueError(f"calibration drum radius {radius} m differs from the config's "
                             f"{cfg.drum_radius} m")
        return cls(zeros, radius)

    def save(self, path: Path) -> None:
        """Write as JSON."""
        Path(path).write_text(json.dumps({"zeros": {str(k): v for k, v in self.zeros.items()},
                                          "drum_radius": self.drum_radius,
                                          "written": time.strftime("%Y-%m-%dT%H:%M:%S")},
                                         indent=2))


def calibrate(bus, cfg: MotorConfig) -> Calibration:
    """Record every motor's zero with torque off (wires held at their tied length)."""
    bus.torque_off_all(cfg.ids)
    state = bus.sync_read_state(cfg.ids)
    return Calibration({i: state[i][2] for i in cfg.ids}, cfg.drum_radius)


class PolicyController:
    """An exported policy (policy.onnx + metadata.json) checked against this robot."""

    def __init__(self, run_dir: Path, cfg: MotorConfig):
        import onnxruntime as ort

        run_dir = Path(run_dir)
        self.run_dir = run_dir
        meta_path, onnx_path = run_dir / "metadata.json", run_dir / "policy.onnx"
        if not meta_path.is_file() or not onnx_path.is_file():
            raise PolicyMismatch(f"{run_dir} lacks metadata.json or policy.onnx "
                                 "(run python -m rwd_env.export first)")
        try:
            meta = json.loads(meta_path.read_text())
            env_cfg = EnvConfig.from_dict(meta["env_config"])
        except (json.JSONDecodeError, KeyError, ValueError, TypeError) as e:
            raise PolicyMismatch(f"{meta_path} is invalid: {e}") from None
        full = observation_layout(env_cfg)
        # what the robot can build: the deployable entries, which come first; a policy
        # trained with a privileged critic reads only them (its export says so in obs_dim)
        layout = [p for p in full if p["deployable"]]
        if meta.get("motor_count") != len(cfg.ids):
            raise PolicyMismatch(f"policy is for {meta.get('motor_count')} motors, this robot "
                                 f"has {len(cfg.ids)}")
        if meta.get("obs_dim") != layout[-1]["stop"]:
            if meta.get("obs_dim") == full[-1]["stop"] and len(full) > len(layout):
                raise PolicyMismatch("policy observes simulation-only state (privileged): it "
                                     "cannot run on the robot")
            raise PolicyMismatch(f"policy observation size {meta.get('obs_dim')} does not "
                                 f"match its layout's deployable part ({layout[-1]['stop']})")
        period = meta.get("control_period_s")
        if period is None or not math.isclose(period, env_cfg.control_dt):
            raise PolicyMismatch(f"control period {period} s in metadata differs from the env "
                                 f"config's {env_cfg.control_dt} s")
        try:
            self.session = ort.InferenceSession(str(onnx_path),
                                                providers=["CPUExecutionProvider"])
        except Exception as e:  # onnxruntime raises its own types on corrupt files
            raise PolicyMismatch(f"{onnx_path} is not a loadable ONNX model: {e}") from None
        shape = self.session.get_inputs()[0].shape
        if shape[-1] != meta["obs_dim"]:
            raise PolicyMismatch(f"ONNX input size {shape[-1]} differs from obs_dim "
                                 f"{meta['obs_dim']}")
        self.meta, self.env_cfg, self.layout = meta, env_cfg, layout
        self.act_dim = int(meta["act_dim"])
        self.control_period = float(period)
        self.clamp_low = np.array(meta["wire_clamp_m"]["low"])
        self.clamp_high = np.array(meta["wire_clamp_m"]["high"])

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Action for one observation (obs_dim,) float32."""
        return self.session.run(None, {"observation": obs[None].astype(np.float32)})[0][0]


def _with_key(cfg: EnvConfig, flag: str, **key) -> EnvConfig:
    """``cfg`` with the contract key a runner flag sets; a value the contract refuses is
    a ``PolicyMismatch`` naming ``flag``."""
    try:
        return replace(cfg, **key)
    except ValueError as e:
        raise PolicyMismatch(f"{flag}: {e}") from e


class Runner:
    """One run of the gait (open loop or policy) on a bus; always ends with torque off."""

    def __init__(self, bus, cfg: MotorConfig, calibration: Calibration,
                 policy: PolicyController | None = None, walking_scale: float | None = None,
                 log_path: Path | None = None, dry_run: bool = False, pace: bool = True,
                 task: str | None = None, robot: PhysicsParams | None = None,
                 commands=None, clock_floor: float | None = None, stop_hold: bool = False,
                 wire_speed_limit: float | None = None, back_up: float | None = None,
                 turn: float | None = None):
        if task not in (None, "floor", "midair"):
            raise ValueError(f"task must be 'floor', 'midair' or None, got {task!r}")
        self.bus, self.cfg, self.cal, self.policy = bus, cfg, calibration, policy
        self.task = task
        env_cfg = policy.env_cfg if policy else EnvConfig()  # the open loop: defaults
        if turn is not None:  # the open loop's turn input (rwd_env.gait.turn_scales)
            if policy is not None:
                raise PolicyMismatch(f"--turn {turn!r} steers the open loop; a policy walks "
                                     f"the turn it was trained with (steer one trained "
                                     f"with commands by --commands)")
            env_cfg = _with_key(env_cfg, "--turn", turn=turn)
        self.walking_scale = (env_cfg.walking_scale if walking_scale is None
                              else float(walking_scale))
        if not (math.isfinite(self.walking_scale) and 0 < self.walking_scale <= 2.0):
            raise ValueError(f"walking scale {self.walking_scale} outside the accepted (0, 2]")
        # the env's contract with this run's walking scale: the action mapping reads it
        self.env_cfg = replace(env_cfg, walking_scale=self.walking_scale)
        self.turn = self.env_cfg.turn
        self.dt = self.env_cfg.control_dt
        # the robot's plan: a policy trained on a design (rwd_env.design) runs that design's,
        # and the motor unit must be built with its drum
        design = self.env_cfg.design
        self.plan = design.plan() if design is not None else plan_gait(PAPER_FINAL_DESIGN)
        if design is not None and design.drum_radius != cfg.drum_radius:
            raise PolicyMismatch(f"the policy's robot design has {design.drum_radius} m drums, "
                                 f"the motor config {cfg.drum_radius} m: set drum_radius in "
                                 f"the --motors file to the robot's")
        # the corrected plan for the robot identified (deploy --robot, else the policy's
        # EnvConfig.robot): the env's open loop for it, rwd_env.corrections
        self.robot = robot if robot is not None else self.env_cfg.robot
        # (a policy trained on drawn beliefs, identified_robot, believes this one)
        self.env_cfg = replace(self.env_cfg, robot=self.robot, identified_robot=False)
        if policy and self.env_cfg.robot_features and self.robot is None:
            raise PolicyMismatch("policy reads the identified robot's parameters "
                                 "(robot_features): give the robot file (--robot "
                                 "robot.json, from python -m rwd_env.sysid)")
        self._robot_obs = (robot_features(self.robot)[None] if self.env_cfg.robot_features
                           else None)
        self.correction = (plan_correction(self.robot, task or "floor", self.dt,
                                           tether_layout=self.env_cfg.tether_layout)
                           if self.robot is not None else None)
        if policy and self.robot is not None:  # a robot the policy never met in training
            for line in outside_ranges(self.robot, policy.env_cfg.ranges,
                                       policy.env_cfg.physics):
                log.warning("robot: %s", line)
        if policy:
            self.low, self.high = policy.clamp_low, policy.clamp_high
            # the deployable observation, built as the env builds it, for one robot; the
            # latency the env simulates is the robot's own here
            self.obs = ObservationBuilder(replace(self.env_cfg, privileged=False), 1,
                                          self.plan.period, latency_steps=0)
            if self.obs.dim != policy.meta["obs_dim"]:
                raise PolicyMismatch(f"the runner builds {self.obs.dim} observation entries, "
                                     f"the policy reads {policy.meta['obs_dim']}")
        else:  # the open loop gets the env's default clamp
            self.low, self.high = self.plan.wire_envelope(self.env_cfg.wire_margin)
            self.obs = None
        self.act_dim = policy.act_dim if policy else N_RESIDUALS
        # the walking command (a rwd_env.deploy.commands.CommandGate) of a policy trained
        # with commands; one for a policy without, or none for one with, is refused
        takes = bool(policy and self.env_cfg.commands)
        if commands is not None and not takes:
            raise PolicyMismatch("--commands steers a policy trained with commands "
                                 "(EnvConfig.commands); " + (
                                     f"{policy.run_dir} takes none" if policy else
                                     "the open loop takes none"))
        if takes and commands is None:
            raise PolicyMismatch(f"{policy.run_dir} walks to a command: give --commands "
                                 f"(keyboard, udp:PORT or a CSV file)")
        self.commands = commands
        # the gait clock's least walking scale while the command asks the robot forward
        # (rwd_env.envs.action.clock_floor, as goal_walk --clock-floor applies it): the
        # contract's clock_floor, which the action mapping applies, the larger of the
        # flag's and the policy's own
        if clock_floor is not None:
            if commands is None:
                raise PolicyMismatch("--clock-floor governs a policy walking to --commands")
            contract_action.clock_floor_action(self.env_cfg, clock_floor)  # refused if bad
            own = self.env_cfg.clock_floor
            self.env_cfg = replace(self.env_cfg, clock_floor=clock_floor if own is None
                                   else max(own, clock_floor))
        # while the command is zero, the wires held where they were and the gait clock at
        # its slowest (EnvConfig.stop_hold, as goal_walk --stop-hold): the contract's key,
        # which the action mapping applies
        if stop_hold:
            if commands is None:
                raise PolicyMismatch("--stop-hold holds a policy walking to --commands")
            self.env_cfg = _with_key(self.env_cfg, "--stop-hold", stop_hold=True)
        # a command to turn on the spot walks the gait backward, steered by this turn input
        # (EnvConfig.back_up, as goal_walk --back-up): the contract's key, which the action
        # mapping applies
        if back_up is not None:
            if commands is None:
                raise PolicyMismatch("--back-up backs up a policy walking to --commands")
            self.env_cfg = _with_key(self.env_cfg, "--back-up", back_up=back_up)
        # each wire command moved at most this far a second from the last (m/s), as the env
        # moves it (EnvConfig.wire_speed_limit, rwd_env.envs.action.wire_speed): the
        # contract's key, which the action mapping applies; the flag replaces the policy's
        if wire_speed_limit is not None:
            self.env_cfg = _with_key(self.env_cfg, "--wire-speed-limit",
                                     wire_speed_limit=wire_speed_limit)
        self.command_log: list[list[float]] = []  # the command of each gait cycle
        self.dry_run, self.pace = dry_run, pace
        self.log_path = Path(log_path) if log_path else None
        self._log: RunLogWriter | None = None
        self.sent: list[dict[int, int]] = []
        self.wire_commands: list[np.ndarray] = []
        self.gait_times: list[float | None] = []  # s per cycle, None while ramping
        self.cycle_times: list[float] = []
        self.retries = 0  # bus transactions tried again, over the run
        self._cycle_retries = 0
        self._cycle_start = time.perf_counter()

    # conversions ------------------------------------------------------------------
    def goals_for(self, wire: np.ndarray) -> dict[int, int]:
        """Goal counts for each motor, both motors of a wire together, range-clamped."""
        goals = {}
        for w, pair in enumerate(self.cfg.pairs):
            for i in pair:
                c = ct.wire_to_counts(float(wire[w]), self.cal.zeros[i], self.cfg.signs[i],
                                      self.cfg.drum_radius)
                goals[i] = int(np.clip(c, -ct.POSITION_LIMIT_COUNTS, ct.POSITION_LIMIT_COUNTS))
        return goals

    def wire_state(self, state: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per wire: drum position (m), velocity (m/s), tension (N) from motor readings."""
        r = self.cfg.drum_radius
        pos, vel, ten = np.zeros(4), np.zeros(4), np.zeros(4)
        for w, pair in enumerate(self.cfg.pairs):
            s = [self.cfg.signs[i] for i in pair]
            pos[w] = np.mean([ct.counts_to_wire(state[i][2], self.cal.zeros[i], si, r)
                              for i, si in zip(pair, s, strict=True)])
            vel[w] = np.mean([ct.velocity_to_wire(state[i][1], si, r)
                              for i, si in zip(pair, s, strict=True)])
            ten[w] = -sum(si * ct.current_to_torque(state[i][0])
                          for i, si in zip(pair, s, strict=True)) / r
        return pos, vel, ten

    # the run ----------------------------------------------------------------------
    def _setup(self) -> dict:
        ids, bus = self.cfg.ids, self._bus
        for i in ids:
            model = bus(f"ping of motor {i}", self.bus.ping, i, timed=False)
            if model != ct.XM430_W210_MODEL:
                raise MotorError(f"motor {i} is model {model}, expected XM430-W210 "
                                 f"({ct.XM430_W210_MODEL})")
        self.bus.torque_off_all(ids)
        pv = ct.wire_speed_to_profile_velocity(self.cfg.profile_speed * self.cfg.drum_radius,
                                               self.cfg.drum_radius)
        for i in ids:
            if bus(f"read of motor {i}", self.bus.read, i, ct.HARDWARE_ERROR_STATUS,
                   timed=False):
                raise MotorError(f"motor {i} reports a hardware error before start")
            if self.dry_run:
                continue  # a dry run writes nothing but torque off
            for reg, value in ((ct.OPERATING_MODE, ct.EXTENDED_POSITION_MODE),
                               # after the mode: changing the mode resets both to 0
                               (ct.PROFILE_VELOCITY, pv), (ct.PROFILE_ACCELERATION, 0)):
                bus(f"write to motor {i}", self.bus.write, i, reg, value, timed=False)
        state = bus("sync read", self.bus.sync_read_state, ids, timed=False)
        if not self.dry_run:
            bus("sync write", self.bus.sync_write, ct.GOAL_POSITION,
                {i: state[i][2] for i in ids}, timed=False)  # goal = present
            for i in ids:
                bus(f"write to motor {i}", self.bus.write, i, ct.TORQUE_ENABLE, 1, timed=False)
        return state

    def _bus(self, what: str, fn, *args, timed: bool = True):
        """``fn(*args)``, tried again up to ``bus_retries`` times on a MotorError (a missed
        or corrupt status packet); in real time and ``timed`` (a control cycle), never past
        the cycle watchdog."""
        retries = self.cfg.bus_retries
        for attempt in range(retries + 1):
            try:
                return fn(*args)
            except MotorError as e:
                late = timed and self.pace and time.perf_counter() - self._cycle_start > \
                    self.cfg.cycle_watchdog
                if attempt == retries or late:
                    why = (f"cycle longer than the {self.cfg.cycle_watchdog * 1e3:.0f} ms "
                           f"watchdog" if late else f"{retries} retries spent")
                    raise MotorError(f"{e} ({why})") from None
                self.retries += 1
                self._cycle_retries += 1
                log.warning("%s failed (%s); retry %d of %d", what, e, attempt + 1, retries)
        raise AssertionError("unreachable")

    def _watchdogs(self, k: int, ten: np.ndarray, pos: np.ndarray,
                   expected: np.ndarray | None) -> None:
        if np.any(ten > self.cfg.tension_limit):
            w = int(np.argmax(ten))
            raise SafetyStop(f"wire {names.WIRES[w]} tension {ten[w]:.1f} N above the "
                             f"{self.cfg.tension_limit:.1f} N limit")
        if expected is not None and not self.dry_run:
            err = np.abs(pos - expected)  # against where a drum at profile speed can be
            if np.any(err > self.cfg.tracking_limit):
                w = int(np.argmax(err))
                raise SafetyStop(f"wire {names.WIRES[w]} tracking error {err[w] * 1e3:.1f} mm "
                                 f"above {self.cfg.tracking_limit * 1e3:.1f} mm")
        if k % self.cfg.error_poll_every == 0:
            i = self.cfg.ids[(k // self.cfg.error_poll_every) % len(self.cfg.ids)]
            status = self._bus(f"read of motor {i}'s error status", self.bus.read, i,
                               ct.HARDWARE_ERROR_STATUS)
            if status:
                raise SafetyStop(f"motor {i} Hardware Error Status 0x{status:02x}"
                                 + (" (overload)" if status & ct.HW_OVERLOAD else ""))

    def run(self, duration: float, until=None) -> dict:
        """Ramp into the gait and run it for ``duration`` s; torque off at the end.
        ``until``: called with no arguments at each cycle, after its state read; a reason
        it returns (a non-empty str, not None) ends the run there, before that cycle's
        write, as the summary's ``"stopped_by"`` (what watches the robot from outside:
        ``simrun``'s end at the goal)."""
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be > 0 s, got {duration}")
        if until is not None and not callable(until):
            raise ValueError(f"until must be callable (returning a reason or None), "
                             f"got {until!r}")
        previous = signal.getsignal(signal.SIGTERM)
        signal.signal(signal.SIGTERM, _raise_interrupt)
        if self.log_path:
            self._log = RunLogWriter(self.log_path)
            self._log.header(self.task, self.dt, self.cfg, self.cal.zeros,
                             str(self.policy.run_dir) if self.policy else None, self.dry_run,
                             self.walking_scale, self.turn)
        summary = {"stopped_by": "duration", "cycles": 0}
        try:
            state = self._setup()
            pos0, _, _ = self.wire_state(state)
            start = open_loop_command(self.plan, 0.0, self.turn)
            if self.correction is not None:
                start = start + self.correction.at(0.0)[0]
            n_ramp = int(round(self.cfg.ramp_time / self.dt))
            n_gait = int(round(duration / self.dt))
            if self.obs is not None:
                self.obs.reset(_ROW0)
            tau = np.zeros(1)  # gait time of the last command
            ol = start  # the open-loop command in force
            expected = None  # drum positions a slew-limited drum reaches by the next read
            slew = self.cfg.profile_speed * self.cfg.drum_radius * self.dt
            walked = False  # stop_hold holds a stop, not the start
            last_wire = start  # the env's robot starts with its drums there
            t_next = time.perf_counter()
            for k in range(n_ramp + n_gait):
                t0 = self._cycle_start = time.perf_counter()
                self._cycle_retries = 0
                state = self._bus("sync read", self.bus.sync_read_state, self.cfg.ids)
                pos, vel, ten = self.wire_state(state)
                self._watchdogs(k, ten, pos, expected)
                reason = None if until is None else until()
                if reason is not None:
                    if not (isinstance(reason, str) and reason):
                        raise ValueError(f"until must return a non-empty str or None, "
                                         f"got {reason!r}")
                    summary["stopped_by"] = reason
                    break
                action = np.zeros(self.act_dim)
                if k < n_ramp:
                    u = (k + 1) / n_ramp
                    wire = pos0 + u * (start - pos0)
                else:
                    g = np.array([k - n_ramp + 1])  # gait periods so far, this one included
                    mirrored = np.zeros(1, dtype=bool)
                    command = None
                    if self.commands is not None:  # at the gait's clock, s since it began
                        command = self.commands.update((k - n_ramp) * self.dt)
                        self.command_log.append(command.tolist())
                    if self.policy:  # the env's observation of this robot, then its policy
                        obs, _ = self.obs.observe(_ROW0, np.concatenate([pos, vel, ten])[None],
                                                  tau, ol[None], robot=self._robot_obs,
                                                  command=None if command is None
                                                  else command[None])
                        action = np.asarray(self.policy(obs[0]), dtype=np.float64)
                        if not np.all(np.isfinite(action)):
                            raise SafetyStop(f"policy returned a non-finite action "
                                             f"{action.tolist()}")
                        mirrored = self.obs.mirrored[_ROW0]
                    if command is not None:  # asked to move since the gait began
                        walked |= bool(np.any(command != 0.0))
                    wc = contract_action.command(
                        self.env_cfg, self.plan, action[None], mirrored, tau, g, self.low,
                        self.high, correction=None if self.correction is None
                        else self.correction.at,
                        previous=None if self.obs is None else self.obs.prev_action[_ROW0],
                        walk=None if command is None else command[None],
                        walked=np.array([walked]), last_wire=last_wire[None])
                    action, tau, ol, wire = wc.action[0], wc.tau, wc.open_loop[0], wc.wire[0]
                    if self.obs is not None:
                        self.obs.act(_ROW0, wc.action)
                last_wire = wire  # where the next cycle's wire speed limit moves from
                goals = self.goals_for(wire)
                if not self.dry_run:
                    self._bus("sync write", self.bus.sync_write, ct.GOAL_POSITION, goals)
                base = pos0 if expected is None else expected
                expected = base + np.clip(wire - base, -slew, slew)
                self.sent.append(goals)
                self.wire_commands.append(wire)
                self.gait_times.append(None if k < n_ramp else float(tau[0]))
                if self._log:
                    self._log.cycle(k, "ramp" if k < n_ramp else "gait",
                                    0.0 if k < n_ramp else float(tau[0]), state, ten, pos, vel,
                                    action, start if k < n_ramp else ol, wire, goals,
                                    not self.dry_run, self._cycle_retries,
                                    command=None if k < n_ramp or self.commands is None
                                    else self.command_log[-1])
                self.cycle_times.append(time.perf_counter() - t0)
                summary["cycles"] = k + 1
                if self.pace:
                    t_next += self.dt
                    time.sleep(max(0.0, t_next - time.perf_counter()))
        except KeyboardInterrupt:
            summary["stopped_by"] = "interrupt"
            raise
        except (SafetyStop, MotorError) as e:
            summary["stopped_by"] = f"{type(e).__name__}: {e}"
            raise
        finally:
            off = self.bus.torque_off_all(self.cfg.ids)
            summary["torque_off_confirmed"] = off
            summary["bus_retries"] = self.retries
            if self.commands is not None:
                summary.update(self.commands.counts())
            log.info("torque off on motors %s (%s)", off, summary["stopped_by"])
            if self._log:
                self._log.end(summary)
                self._log = None
            signal.signal(signal.SIGTERM, previous)
        return summary


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")
