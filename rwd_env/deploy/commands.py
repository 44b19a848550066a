"""Walking commands for the hardware runner: where they come from and when they count.

``python -m rwd_env.deploy run|sim --policy DIR --commands SOURCE`` steers a policy
trained with commands (``EnvConfig.commands``). SOURCE is

* ``keyboard``: live from the terminal, arrow keys: up/down change the forward speed by a
  tenth of its range, left/right the yaw rate (left turns left: +), space stops (zero
  command, the gait walks on in place of a walk);
* ``udp:PORT``: JSON packets on 127.0.0.1:PORT (``udp:HOST:PORT`` for another address),
  either a command ``{"forward": m/s, "yaw_rate": rad/s}`` from another program, or a
  torso pose ``{"x": m, "y": m, "yaw": rad}`` from a tracker, which the runner's own
  ``rwd_env.operator.GoalOperator`` turns into the command toward ``--goal X Y``;
* a CSV file of timed commands, header ``t,forward,yaw_rate`` (s since the gait starts,
  m/s, rad/s), each row in force from its time on.

``CommandGate`` checks what the source delivers against the policy's ranges: a command
that is not two finite numbers inside them, a packet that is not such JSON, and a pose
without ``--goal`` are rejected (logged; the command falls to stop); a live source that
sent nothing for ``STALE_AFTER_S`` is stale (logged once; stop until the next good
command). The run goes on through all of it; the run's summary counts
``commands_received``, ``commands_rejected`` and ``command_stale_events``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import logging
import math
import os
import select
import socket
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rwd_env.operator import GoalOperator

log = logging.getLogger(__name__)

STALE_AFTER_S = 0.5  # s without a good packet: a live source's command falls to stop
STOP = np.zeros(2)


@dataclass
class Message:
    """One thing a source delivered: a command (forward, yaw rate), a pose (x, y, yaw),
    or what could not be read (``error`` says why)."""

    command: tuple[float, float] | None = None
    pose: tuple[float, float, float] | None = None
    error: str | None = None


def parse_packet(data: bytes) -> Message:
    """A UDP packet's message: JSON with forward and yaw_rate, or with x, y and yaw."""
    try:
        d = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        return Message(error=f"not JSON ({e.__class__.__name__}): {data[:60]!r}")
    if not isinstance(d, dict):
        return Message(error=f"not a JSON object: {data[:60]!r}")
    try:
        if {"forward", "yaw_rate"} <= d.keys():
            return Message(command=(float(d["forward"]), float(d["yaw_rate"])))
        if {"x", "y", "yaw"} <= d.keys():
            return Message(pose=(float(d["x"]), float(d["y"]), float(d["yaw"])))
    except (TypeError, ValueError):
        return Message(error=f"a value is not a number: {data[:60]!r}")
    return Message(error=f"expected keys forward, yaw_rate or x, y, yaw; got {sorted(d)}")


class UdpSource:
    """JSON packets on a UDP socket, read without blocking."""

    live = True

    def __init__(self, host: str, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()

    def poll(self, t: float) -> list[Message]:
        out = []
        while True:
            try:
                data, _ = self.sock.recvfrom(4096)
            except (BlockingIOError, InterruptedError):
                return out
            out.append(parse_packet(data))

    def close(self) -> None:
        self.sock.close()


class CsvSource:
    """Timed commands from a CSV file (``t,forward,yaw_rate``); a schedule is never stale."""

    live = False

    def __init__(self, path: Path):
        path = Path(path)
        rows = []
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            if reader.fieldnames is None or not {"t", "forward", "yaw_rate"} <= set(
                    reader.fieldnames):
                raise ValueError(f"{path}: expected the header t,forward,yaw_rate, got "
                                 f"{reader.fieldnames}")
            for k, r in enumerate(reader, start=2):
                try:
                    rows.append((float(r["t"]), float(r["forward"]), float(r["yaw_rate"])))
                except (TypeError, ValueError):
                    raise ValueError(f"{path} line {k}: t, forward and yaw_rate must be "
                                     f"numbers, got {r}") from None
        times = [r[0] for r in rows]
        if not rows or times != sorted(times) or not all(math.isfinite(t) for t in times):
            raise ValueError(f"{path}: need at least one row, times finite and ascending")
        self.rows, self._next = rows, 0

    def poll(self, t: float) -> list[Message]:
        out = []
        while self._next < len(self.rows) and self.rows[self._next][0] <= t + 1e-9:
            _, f, y = self.rows[self._next]
            out.append(Message(command=(f, y)))
            self._next += 1
        return out

    def close(self) -> None:
        pass


class KeyboardSource:
    """Arrow keys from a terminal (``stream``, default stdin) in cbreak mode: up/down step
    the forward speed, left/right the yaw rate, space stops. The command it holds is
    re-sent every poll (a held key state is never stale)."""

    live = False

    def __init__(self, forward_max: float, yaw_rate_max: float, stream=None):
        self.stream = stream if stream is not None else sys.stdin
        self.fd = self.stream.fileno()
        self.df, self.dy = forward_max / 10, yaw_rate_max / 10
        self.forward_max, self.yaw_rate_max = forward_max, yaw_rate_max
        self.cmd = [0.0, 0.0]
        self._buf = b""
        self._saved = None
        if os.isatty(self.fd):
            import termios
            import tty

            self._saved = termios.tcgetattr(self.fd)
            tty.setcbreak(self.fd)
        print("keyboard commands: up/down forward, left/right turn, space stop",
              file=sys.stderr)

    def poll(self, t: float) -> list[Message]:
        while select.select([self.fd], [], [], 0)[0]:
            chunk = os.read(self.fd, 64)
            if not chunk:
                break
            self._buf += chunk
        keys = {b"\x1b[A": (self.df, 0.0), b"\x1b[B": (-self.df, 0.0),
                b"\x1b[D": (0.0, self.dy), b"\x1b[C": (0.0, -self.dy)}
        while self._buf:
            if self._buf[:1] == b" ":
                self.cmd = [0.0, 0.0]
                self._buf = self._buf[1:]
            elif self._buf[:3] in keys:
                d = keys[self._buf[:3]]
                self.cmd = [min(max(self.cmd[0] + d[0], 0.0), self.forward_max),
                            min(max(self.cmd[1] + d[1], -self.yaw_rate_max), self.yaw_rate_max)]
                self._buf = self._buf[3:]
            elif self._buf[:1] == b"\x1b" and len(self._buf) < 3:
                break  # the rest of an arrow key's sequence is still on its way
            else:
                self._buf = self._buf[1:]  # any other key: ignored
        return [Message(command=(round(self.cmd[0], 12), round(self.cmd[1], 12)))]

    def close(self) -> None:
        if self._saved is not None:
            import termios

            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
            self._saved = None


def open_source(spec: str, forward_max: float, yaw_rate_max: float):
    """The source ``spec`` names: keyboard, udp:PORT, udp:HOST:PORT, or a CSV path."""
    if spec == "keyboard":
        return KeyboardSource(forward_max, yaw_rate_max)
    if spec.startswith("udp:"):
        parts = spec.split(":")[1:]
        host, port = ("127.0.0.1", parts[0]) if len(parts) == 1 else (parts[0], parts[1])
        try:
            port = int(port)
        except ValueError:
            raise ValueError(f"--commands {spec}: the port must be an integer") from None
        if not 0 <= port <= 65535:
            raise ValueError(f"--commands {spec}: port {port} outside 0..65535")
        return UdpSource(host, port)
    path = Path(spec)
    if not path.is_file():
        raise ValueError(f"--commands {spec!r}: expected keyboard, udp:PORT or a CSV file")
    return CsvSource(path)


class CommandGate:
    """The command the runner gives its policy each cycle, from ``source``, checked
    against the policy's ranges (forward in [0, forward_max] m/s, |yaw rate| <=
    yaw_rate_max rad/s); poses go through ``operator`` (None: a pose is rejected). An
    operator without a ``heading`` is given one at the first pose: the bearing from that
    pose to its goal, held near the goal (``GoalOperator.heading``)."""

    def __init__(self, source, forward_max: float, yaw_rate_max: float,
                 operator: GoalOperator | None = None, stale_after: float = STALE_AFTER_S):
        self.source, self.operator = source, operator
        self.forward_max, self.yaw_rate_max = forward_max, yaw_rate_max
        self.stale_after = stale_after
        self.command = STOP.copy()
        self.received = self.rejected = self.stale_events = 0
        self._last_good: float | None = None
        self._stale = False

    def _reject(self, why: str) -> None:
        self.rejected += 1
        self.command = STOP.copy()
        log.warning("command rejected (%s): stop", why)

    def update(self, t: float) -> np.ndarray:
        """The command (2,) in force at run time ``t`` s."""
        for m in self.source.poll(t):
            if m.error is not None:
                self._reject(m.error)
                continue
            if m.pose is not None:
                if self.operator is None:
                    self._reject("a pose, but no --goal to steer to")
                    continue
                if not all(math.isfinite(v) for v in m.pose):
                    self._reject(f"pose {m.pose} is not finite")
                    continue
                if self.operator.heading is None:
                    # arrive facing the way the robot was sent: the bearing from the first
                    # pose to the goal (as goal_walk's operators hold the start's bearing)
                    g = self.operator.goal
                    held = math.atan2(g[1] - m.pose[1], g[0] - m.pose[0])
                    self.operator = dataclasses.replace(self.operator, heading=held)
                    log.info("first pose (%.3f, %.3f): holding the bearing %.3f rad to the "
                             "goal near it", m.pose[0], m.pose[1], held)
                cmd = self.operator.command(np.array(m.pose))[0]
            else:
                cmd = np.array(m.command, dtype=float)
            f, y = cmd
            if not (math.isfinite(f) and math.isfinite(y) and 0 <= f <= self.forward_max + 1e-12
                    and abs(y) <= self.yaw_rate_max + 1e-12):
                self._reject(f"command ({f}, {y}) outside forward [0, {self.forward_max}] "
                             f"m/s, |yaw rate| <= {self.yaw_rate_max} rad/s")
                continue
            self.received += 1
            self.command = np.array([f, y])
            self._last_good = t
            if self._stale:
                log.info("commands resumed at %.2f s", t)
            self._stale = False
        if self.source.live and not self._stale and \
                t - (self._last_good if self._last_good is not None else 0.0) > self.stale_after:
            self._stale = True
            self.stale_events += 1
            self.command = STOP.copy()
            log.warning("no command for %.2f s at %.2f s: stop", self.stale_after, t)
        return self.command.copy()

    def counts(self) -> dict:
        return {"commands_received": self.received, "commands_rejected": self.rejected,
                "command_stale_events": self.stale_events}


# the runner's operator flags beside the ramp
OPERATOR_SETTINGS = ("yaw_gain", "slow_radius", "stop_behind", "switch_band")


def command_gate(spec: str | None, goal, policy, ramp_to_stop: bool = False,
                 operator: dict | None = None):
    """The runner's CommandGate for ``--commands spec`` (None without), in the ranges of
    ``policy`` (a PolicyController); ``goal`` (x, y) gives it the operator for poses
    (``GoalOperator``'s defaults; ``ramp_to_stop`` its ``ramp_to_stop``; ``operator``
    its ``yaw_gain``, ``slow_radius``, ``stop_behind`` and ``switch_band`` where given,
    ``--yaw-gain``, ``--slow-radius``, ``--stop-behind``, ``--switch-band``)."""
    operator = {k: v for k, v in (operator or {}).items() if v is not None}
    unknown = set(operator) - set(OPERATOR_SETTINGS)
    if unknown:
        raise ValueError(f"operator settings must be among {OPERATOR_SETTINGS}, got "
                         f"{sorted(unknown)}")
    if ramp_to_stop and goal is None:
        raise ValueError("--ramp-to-stop sets the operator's approach: give --goal X Y")
    if operator and goal is None:
        raise ValueError(f"--{'/--'.join(k.replace('_', '-') for k in sorted(operator))} "
                         f"set the operator's approach: give --goal X Y")
    if spec is None:
        if goal is not None:
            raise ValueError("--goal steers from tracker poses: give --commands udp:PORT")
        return None
    from rwd_env.deploy.runner import PolicyMismatch

    if policy is None or not policy.env_cfg.commands:
        raise PolicyMismatch("--commands steers a policy trained with commands "
                             "(EnvConfig.commands)")
    c = policy.env_cfg
    op = (GoalOperator(tuple(goal), c.command_forward_max, c.command_yaw_rate_max,
                       ramp_to_stop=ramp_to_stop, **operator) if goal is not None else None)
    return CommandGate(open_source(spec, c.command_forward_max, c.command_yaw_rate_max),
                       c.command_forward_max, c.command_yaw_rate_max, operator=op)
