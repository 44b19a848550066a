"""The runner's JSON-lines log: its one writer and its one reader.

Line 1 is ``{"header": {...}}`` (format, version, task, control period, motor config, the
calibration zeros, the policy, dry run); then one record a control cycle (``k``, phase,
gait time, every motor's present current/velocity/position, per-wire tension, drum
position and velocity, the action, the open-loop and the sent wire command, the goal
counts, whether they were sent, and the bus retries it took); the last line is
``{"end": summary}``. ``RunLogWriter`` writes it (``rwd_env.deploy.runner``),
``read_log`` reads and checks it (``rwd_env.sysid``).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rwd_env.deploy import control_table as ct
from rwd_env.deploy.config import MotorConfig

LOG_FORMAT = "rwd-env runner log"  # first line of every --log file: {"header": {...}}
LOG_VERSION = 1


class RunLogWriter:
    """Writes one run's log to ``path``: ``header`` first, ``cycle`` each period,
    ``end`` last (then the file is closed)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._f = self.path.open("w")

    def _write(self, entry: dict) -> None:
        self._f.write(json.dumps(entry) + "\n")

    def header(self, task: str | None, control_period_s: float, motor_config: MotorConfig,
               zeros: dict[int, int], policy: str | None, dry_run: bool,
               walking_scale: float | None = None, turn: float | None = None) -> None:
        """What a reader needs to interpret the cycles (``read_log`` checks it); ``turn``
        the gait's turn input the run walked (None: not recorded)."""
        self._write({"header": {
            "format": LOG_FORMAT, "version": LOG_VERSION, "task": task,
            "control_period_s": control_period_s, "motor_config": motor_config.to_dict(),
            "zeros": {str(i): z for i, z in zeros.items()}, "policy": policy,
            "dry_run": dry_run, "walking_scale": walking_scale, "turn": turn,
            "written": time.strftime("%Y-%m-%dT%H:%M:%S")}})

    def cycle(self, k: int, phase: str, tau: float, present: dict, tension, drum, velocity,
              action, open_loop, wire, goals: dict[int, int], sent: bool,
              retries: int = 0, command=None) -> None:
        """One control cycle: what was read, decided and sent (with a command source, the
        walking command in force: forward m/s, yaw rate rad/s)."""
        extra = {} if command is None else {"command": list(map(float, command))}
        self._write({"k": k, "phase": phase, "tau": tau, **extra,
                     "present": {str(i): list(v) for i, v in present.items()},
                     "tension_N": list(map(float, tension)), "drum_m": list(map(float, drum)),
                     "drum_velocity_m_s": list(map(float, velocity)),
                     "action": list(map(float, action)),
                     "open_loop_m": list(map(float, open_loop)),
                     "wire_m": list(map(float, wire)),
                     "goals": {str(i): v for i, v in goals.items()}, "sent": sent,
                     "retries": retries})

    def end(self, summary: dict) -> None:
        """The run's summary; closes the file."""
        self._write({"end": summary})
        self._f.close()


class LogError(ValueError):
    """A log that cannot be used: the message names the file and line."""


@dataclass
class RunLog:
    """The cycles of one logged run, aligned: ``command[k]`` was sent after ``drum[k]`` and
    ``tension[k]`` were read; its effect is in ``drum[k + 1]`` and ``tension[k + 1]``."""

    path: Path
    task: str
    control_dt: float
    motor_config: MotorConfig
    command: np.ndarray  # (K, 4) m, wire commands as the motors received them (from goals)
    drum: np.ndarray  # (K, 4) m, present drum positions
    tension: np.ndarray  # (K, 4) N, tensions from present currents
    walking_scale: float | None = None  # the gait's walking scale (None: not recorded)


def _cfg_mismatch(a: MotorConfig, b: MotorConfig) -> list[str]:
    return [k for k in ("ids", "pairs", "signs", "drum_radius")
            if getattr(a, k) != getattr(b, k)]


def read_log(path: Path, task: str | None = None, motor_config: MotorConfig | None = None,
             min_cycles: int = 1) -> RunLog:
    """Parse and check a runner log; ``task`` overrides (or supplies) the header's; fewer
    than ``min_cycles`` cycle records is an error."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"log {path} does not exist")
    lines = path.read_text().splitlines()
    if not lines or not any(ln.strip() for ln in lines):
        raise LogError(f"log {path} is empty")
    records = []
    for n, ln in enumerate(lines, 1):
        if not ln.strip():
            continue
        try:
            records.append((n, json.loads(ln)))
        except json.JSONDecodeError as e:
            raise LogError(f"{path}:{n}: not valid JSON ({e.msg}); the log is truncated or "
                           f"corrupt") from None
    n0, head = records[0]
    if not (isinstance(head, dict) and isinstance(head.get("header"), dict)
            and head["header"].get("format") == LOG_FORMAT):
        raise LogError(f"{path}:{n0}: not a rwd-env runner log (its first line must be the "
                       f'{{"header": {{"format": "{LOG_FORMAT}", ...}}}} that '
                       f"`python -m rwd_env.deploy run/sim --log` writes)")
    h = head["header"]
    if h.get("version") != LOG_VERSION:
        raise LogError(f"{path}:{n0}: log version {h.get('version')!r}, this reader knows "
                       f"{LOG_VERSION}")
    try:
        cfg = MotorConfig(**h["motor_config"])
        zeros = {int(k): int(v) for k, v in h["zeros"].items()}
        dt = float(h["control_period_s"])
    except (KeyError, TypeError, ValueError) as e:
        raise LogError(f"{path}:{n0}: header lacks or mangles {e}") from None
    want = motor_config or MotorConfig()
    bad = _cfg_mismatch(cfg, want)
    if bad:
        diff = ", ".join(f"{k}: log {getattr(cfg, k)} vs {getattr(want, k)}" for k in bad)
        raise LogError(f"{path}:{n0}: logged with a different motor configuration ({diff})")
    if set(zeros) != set(cfg.ids):
        raise LogError(f"{path}:{n0}: zeros for motors {sorted(zeros)}, config has "
                       f"{sorted(cfg.ids)}")
    if h.get("dry_run"):
        raise LogError(f"{path}:{n0}: a dry run sends no goals; nothing to identify")
    task = task or h.get("task")
    if task not in ("floor", "midair"):
        raise LogError(f"{path}: the log does not say which experiment it is; pass "
                       f"--task floor or --task midair")
    if "end" not in records[-1][1]:
        raise LogError(f"{path}:{records[-1][0]}: no end record; the log is truncated")
    cmd, drum, ten = [], [], []
    r = cfg.drum_radius
    for n, rec in records[1:-1]:
        try:
            goals = {int(k): int(v) for k, v in rec["goals"].items()}
            cmd.append([np.mean([ct.counts_to_wire(goals[i], zeros[i], cfg.signs[i], r)
                                 for i in pair]) for pair in cfg.pairs])
            drum.append([float(x) for x in rec["drum_m"]])
            ten.append([float(x) for x in rec["tension_N"]])
        except (KeyError, TypeError, ValueError) as e:
            raise LogError(f"{path}:{n}: cycle record lacks or mangles {e}") from None
    if len(cmd) < min_cycles:
        raise LogError(f"{path}: {len(cmd)} cycles, need at least {min_cycles}")
    arr = [np.asarray(x, dtype=float) for x in (cmd, drum, ten)]
    if any(a.shape != (len(cmd), 4) or not np.all(np.isfinite(a)) for a in arr):
        raise LogError(f"{path}: cycle records must hold 4 finite values per wire")
    ws = h.get("walking_scale")
    if ws is not None and not (isinstance(ws, int | float) and math.isfinite(ws) and ws > 0):
        raise LogError(f"{path}:{n0}: header walking_scale {ws!r} is not a number > 0")
    return RunLog(path, task, dt, cfg, *arr, walking_scale=None if ws is None else float(ws))
