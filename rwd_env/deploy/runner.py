"""The hardware runner: the open-loop gait or an exported policy as Dynamixel commands.

Each control period: one SYNC_READ of the 8 motors (current, velocity, position) -> the
observation the env builds, from the exported layout -> the policy (ONNX) -> residual plus
open-loop wire command -> clamp to the planned envelope -> motor counts (drum radius, a
sign per motor, both motors of a wire together) -> SYNC_WRITE of Goal Position. Watchdogs
on wire tension, tracking error and Hardware Error Status; torque off on every exit path.
Every cycle's reads and writes go to the JSON-lines log.
"""

from __future__ import annotations

import json
import logging
import math
import signal
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rwd_env import names
from rwd_env.deploy import control_table as ct
from rwd_env.deploy.bus import MotorError
from rwd_env.deploy.config import MotorConfig
from rwd_env.envs.core import in_mirrored_half, mirror_action, mirror_observation
from rwd_env.gait import PAPER_FINAL_DESIGN, open_loop_command, plan_gait

log = logging.getLogger(__name__)
LOG_FORMAT = "rwd-env runner log"  # first line of every --log file: {"header": {...}}
LOG_VERSION = 1
DEFAULT_CONTROL_PERIOD = 0.02  # s, the envs' control period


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

        from rwd_env.envs import (
            EnvConfig,
            ObservationHistory,
            observation_bounds,
            observation_layout,
        )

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
        self.history = (ObservationHistory(env_cfg.history_steps, int(meta["act_dim"]))
                        if env_cfg.history_steps else None)
        self.act_dim = int(meta["act_dim"])
        self.obs_low, self.obs_high = observation_bounds(layout)
        self.control_period = float(period)
        self.clamp_low = np.array(meta["wire_clamp_m"]["low"])
        self.clamp_high = np.array(meta["wire_clamp_m"]["high"])

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """Action for one observation (obs_dim,) float32."""
        return self.session.run(None, {"observation": obs[None].astype(np.float32)})[0][0]


class Runner:
    """One run of the gait (open loop or policy) on a bus; always ends with torque off."""

    def __init__(self, bus, cfg: MotorConfig, calibration: Calibration,
                 policy: PolicyController | None = None, walking_scale: float | None = None,
                 log_path: Path | None = None, dry_run: bool = False, pace: bool = True,
                 task: str | None = None):
        if task not in (None, "floor", "midair"):
            raise ValueError(f"task must be 'floor', 'midair' or None, got {task!r}")
        self.bus, self.cfg, self.cal, self.policy = bus, cfg, calibration, policy
        self.task = task
        env_cfg = policy.env_cfg if policy else None
        base_scale = env_cfg.walking_scale if env_cfg else 1.0
        self.walking_scale = base_scale if walking_scale is None else float(walking_scale)
        if not (math.isfinite(self.walking_scale) and 0 < self.walking_scale <= 2.0):
            raise ValueError(f"walking scale {self.walking_scale} outside the accepted (0, 2]")
        self.turn = env_cfg.turn if env_cfg else 0.0
        self.dt = policy.control_period if policy else DEFAULT_CONTROL_PERIOD
        self.plan = plan_gait(PAPER_FINAL_DESIGN)
        if policy:
            self.low, self.high = policy.clamp_low, policy.clamp_high
        else:  # the open loop gets the env's default clamp
            from rwd_env.envs import EnvConfig

            self.low, self.high = self.plan.wire_envelope(EnvConfig().wire_margin)
        self.act_dim = policy.act_dim if policy else 4
        self.dry_run, self.pace = dry_run, pace
        self.log_path = Path(log_path) if log_path else None
        self._log = None
        self.sent: list[dict[int, int]] = []
        self.wire_commands: list[np.ndarray] = []
        self.cycle_times: list[float] = []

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

    def observation(self, pos, vel, ten, tau, turn, prev_action) -> np.ndarray:
        """The env's observation, built by the env's own functions from the layout."""
        from rwd_env.envs import assemble_observation, motor_pieces

        pieces = motor_pieces(self.plan.period, pos, vel, ten, tau,
                              open_loop_command(self.plan, tau, turn), prev_action)
        if self.policy.history is not None:
            pieces.update(self.policy.history.pieces(np.concatenate([pos, vel, ten])))
        obs = assemble_observation(self.policy.layout, pieces)
        return np.clip(obs, self.policy.obs_low, self.policy.obs_high)

    # the run ----------------------------------------------------------------------
    def _setup(self) -> dict:
        ids = self.cfg.ids
        for i in ids:
            model = self.bus.ping(i)
            if model != ct.XM430_W210_MODEL:
                raise MotorError(f"motor {i} is model {model}, expected XM430-W210 "
                                 f"({ct.XM430_W210_MODEL})")
        self.bus.torque_off_all(ids)
        pv = ct.wire_speed_to_profile_velocity(self.cfg.profile_speed * self.cfg.drum_radius,
                                               self.cfg.drum_radius)
        for i in ids:
            if self.bus.read(i, ct.HARDWARE_ERROR_STATUS):
                raise MotorError(f"motor {i} reports a hardware error before start")
            if self.dry_run:
                continue  # a dry run writes nothing but torque off
            self.bus.write(i, ct.OPERATING_MODE, ct.EXTENDED_POSITION_MODE)
            # written after the mode: changing the mode resets both to 0
            self.bus.write(i, ct.PROFILE_VELOCITY, pv)
            self.bus.write(i, ct.PROFILE_ACCELERATION, 0)
        state = self.bus.sync_read_state(ids)
        if not self.dry_run:
            self.bus.sync_write(ct.GOAL_POSITION, {i: state[i][2] for i in ids})  # goal=present
            for i in ids:
                self.bus.write(i, ct.TORQUE_ENABLE, 1)
        return state

    def _record(self, entry: dict) -> None:
        if self._log:
            self._log.write(json.dumps(entry) + "\n")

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
            status = self.bus.read(i, ct.HARDWARE_ERROR_STATUS)
            if status:
                raise SafetyStop(f"motor {i} Hardware Error Status 0x{status:02x}"
                                 + (" (overload)" if status & ct.HW_OVERLOAD else ""))

    def run(self, duration: float) -> dict:
        """Ramp into the gait and run it for ``duration`` s; torque off at the end."""
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be > 0 s, got {duration}")
        previous = signal.getsignal(signal.SIGTERM)
        signal.signal(signal.SIGTERM, _raise_interrupt)
        if self.log_path:
            self._log = self.log_path.open("w")
            # what a reader needs to interpret the cycles (rwd_env.sysid checks it)
            self._record({"header": {
                "format": LOG_FORMAT, "version": LOG_VERSION, "task": self.task,
                "control_period_s": self.dt, "motor_config": self.cfg.to_dict(),
                "zeros": {str(i): z for i, z in self.cal.zeros.items()},
                "policy": str(self.policy.run_dir) if self.policy else None,
                "dry_run": self.dry_run}})
        summary = {"stopped_by": "duration", "cycles": 0}
        try:
            state = self._setup()
            pos0, _, _ = self.wire_state(state)
            start = open_loop_command(self.plan, 0.0, self.turn)
            n_ramp = int(round(self.cfg.ramp_time / self.dt))
            n_gait = int(round(duration / self.dt))
            prev = np.zeros(self.act_dim)
            clock, prev_turn = 0.0, self.turn  # gait time and turn of the last gait cycle
            expected = None  # drum positions a slew-limited drum reaches by the next read
            slew = self.cfg.profile_speed * self.cfg.drum_radius * self.dt
            t_next = time.perf_counter()
            for k in range(n_ramp + n_gait):
                t0 = time.perf_counter()
                state = self.bus.sync_read_state(self.cfg.ids)
                pos, vel, ten = self.wire_state(state)
                self._watchdogs(k, ten, pos, expected)
                action = np.zeros(self.act_dim)
                if k < n_ramp:
                    u = (k + 1) / n_ramp
                    wire = pos0 + u * (start - pos0)
                    tau, turn, ol = 0.0, self.turn, start
                else:
                    g = k - n_ramp + 1
                    s, turn = self.walking_scale, self.turn
                    if self.policy:
                        obs = self.observation(pos, vel, ten, clock, prev_turn, prev)
                        mirrored = self.policy.env_cfg.mirror_half_cycle and bool(
                            in_mirrored_half(self.plan.period, clock))
                        if mirrored:  # as the env: the policy acts on the mirrored half
                            obs = mirror_observation(self.policy.layout, obs)
                        action = np.clip(self.policy(obs), -1.0, 1.0)
                        if mirrored:
                            action = mirror_action(action)
                        if self.act_dim == 6:
                            e = self.policy.env_cfg
                            s = e.walking_scale * (1 + e.modulation_scale * float(action[4]))
                            turn = float(np.clip(e.turn + e.modulation_scale *
                                                 float(action[5]), -1, 1))
                    # the env's clock: exact product without modulation, a sum with it
                    clock = clock + self.dt * s if self.act_dim == 6 else g * self.dt * s
                    tau, prev_turn = clock, turn
                    ol = open_loop_command(self.plan, tau, turn)
                    res = action[:4] * (self.policy.env_cfg.residual_scale if self.policy else 0)
                    wire = np.clip(ol + res, self.low, self.high)
                    if self.policy and self.policy.history is not None:
                        self.policy.history.on_new_action(prev)
                    prev = action
                goals = self.goals_for(wire)
                if not self.dry_run:
                    self.bus.sync_write(ct.GOAL_POSITION, goals)
                base = pos0 if expected is None else expected
                expected = base + np.clip(wire - base, -slew, slew)
                self.sent.append(goals)
                self.wire_commands.append(wire)
                self._record({"k": k, "phase": "ramp" if k < n_ramp else "gait", "tau": tau,
                              "present": {str(i): list(v) for i, v in state.items()},
                              "tension_N": ten.tolist(), "drum_m": pos.tolist(),
                              "drum_velocity_m_s": vel.tolist(),
                              "action": list(map(float, action)),
                              "open_loop_m": list(map(float, ol)), "wire_m": wire.tolist(),
                              "goals": {str(i): v for i, v in goals.items()},
                              "sent": not self.dry_run})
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
            log.info("torque off on motors %s (%s)", off, summary["stopped_by"])
            if self._log:
                self._record({"end": summary})
                self._log.close()
                self._log = None
            signal.signal(signal.SIGTERM, previous)
        return summary


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")
