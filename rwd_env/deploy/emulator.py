"""Emulated XM430-W210 motors speaking Protocol 2.0 bytes on a pseudo-terminal.

``EmulatedBus`` opens a pty pair and serves PING, READ, WRITE, SYNC_READ and SYNC_WRITE
from a thread, so the unmodified ``dynamixel-sdk`` can open ``bus.port`` like a DXHUB.
Each ``VirtualMotor`` keeps a full control table: EEPROM locked while torque is on,
extended-position range, profile velocity, Hardware Error Status with the alert bit.
Faults can be injected per motor (``silent``, ``corrupt_crc``, ``overload``), and the
bus can drop one status packet in ``drop_every`` (a real bus loses one now and then).

``SimCoupling`` ties the motors to the MuJoCo model: every SYNC_WRITE of Goal Position
advances the simulated robot by one control period with the paired motors' goals as the
wire commands, then writes the drums' positions, velocities and wire tensions back as
Present Position, Velocity and Current (lock-step sim-to-sim).
"""

from __future__ import annotations

import contextlib
import logging
import os
import select
import threading
import time
import tty

import numpy as np

from rwd_env.deploy import control_table as ct
from rwd_env.deploy import protocol as pr

log = logging.getLogger(__name__)
FAULTS = (None, "silent", "corrupt_crc", "overload")


class VirtualMotor:
    """One XM430-W210: control table, motion toward the goal, faults."""

    def __init__(self, dxl_id: int, position: int = 0):
        self.id = dxl_id
        self.table = bytearray(ct.CONTROL_TABLE_SIZE)
        self._set(ct.MODEL_NUMBER, ct.XM430_W210_MODEL)
        self._set(ct.FIRMWARE_VERSION, 46)
        self._set(ct.ID, dxl_id)
        self._set(ct.BAUD_RATE, 3)  # 1 Mbps
        self._set(ct.OPERATING_MODE, 3)  # factory: position mode
        self._set(ct.CURRENT_LIMIT, 1193)
        self._set(ct.VELOCITY_LIMIT, 330)
        self._set(ct.SHUTDOWN, 0x34)  # overload, electrical shock, overheating
        self._set(ct.POSITION_P_GAIN, 800)
        self.position = float(position)
        self._set(ct.PRESENT_POSITION, position)
        self._set(ct.GOAL_POSITION, position)
        self.fault: str | None = None

    # raw table access -------------------------------------------------------------
    def _set(self, reg: ct.Register, value: int) -> None:
        self.table[reg.address:reg.address + reg.size] = ct.to_unsigned(
            int(value), reg.size).to_bytes(reg.size, "little")

    def get(self, reg: ct.Register) -> int:
        """Signed value of a register."""
        raw = int.from_bytes(self.table[reg.address:reg.address + reg.size], "little")
        return ct.to_signed(raw, reg.size) if reg.size > 1 else raw

    @property
    def torque_on(self) -> bool:
        """Torque Enable is 1."""
        return self.table[ct.TORQUE_ENABLE.address] == 1

    def error_byte(self) -> int:
        """Status-packet error byte: the alert bit while a hardware error is latched."""
        return ct.STATUS_ALERT_BIT if self.table[ct.HARDWARE_ERROR_STATUS.address] else 0

    def read(self, address: int, length: int) -> tuple[int, bytes]:
        """(error, data) of a READ."""
        if address < 0 or length < 1 or address + length > ct.CONTROL_TABLE_SIZE:
            return pr.ERR_DATA_RANGE, b""
        return self.error_byte(), bytes(self.table[address:address + length])

    def write(self, address: int, data: bytes) -> int:
        """Error number of a WRITE (0 on success)."""
        end = address + len(data)
        if address < 0 or not data or end > ct.CONTROL_TABLE_SIZE:
            return pr.ERR_DATA_RANGE
        if self.torque_on and address < ct.EEPROM_END:
            return pr.ERR_ACCESS  # EEPROM is locked while torque is on
        if address <= ct.TORQUE_ENABLE.address < end:
            val = data[ct.TORQUE_ENABLE.address - address]
            if val == 1 and self.table[ct.HARDWARE_ERROR_STATUS.address]:
                return pr.ERR_RESULT_FAIL  # cannot enable torque with a latched error
        if address <= ct.GOAL_POSITION.address < end and \
                address + len(data) >= ct.GOAL_POSITION.address + 4:
            off = ct.GOAL_POSITION.address - address
            goal = ct.to_signed(int.from_bytes(data[off:off + 4], "little"), 4)
            if abs(goal) > ct.POSITION_LIMIT_COUNTS:
                return pr.ERR_DATA_LIMIT
        if address <= ct.OPERATING_MODE.address < end:
            # changing the mode resets profile velocity and acceleration (e-manual)
            self._set(ct.PROFILE_VELOCITY, 0)
            self._set(ct.PROFILE_ACCELERATION, 0)
        self.table[address:end] = data  # torque on drives toward the stored goal, as real
        return 0

    def advance(self, dt: float) -> None:
        """Move toward Goal Position at Profile Velocity (0: the no-load speed)."""
        if not self.torque_on or dt <= 0:
            return
        pv = self.get(ct.PROFILE_VELOCITY)
        rpm = pv * ct.VELOCITY_UNIT_RPM if pv > 0 else ct.NO_LOAD_RPM
        rpm = min(rpm, ct.NO_LOAD_RPM)
        step = rpm / 60.0 * ct.COUNTS_PER_REV * dt
        goal = self.get(ct.GOAL_POSITION)
        if self.get(ct.OPERATING_MODE) != ct.EXTENDED_POSITION_MODE:
            goal = int(np.clip(goal, 0, ct.COUNTS_PER_REV - 1))
        delta = float(np.clip(goal - self.position, -step, step))
        self.position += delta
        self._set(ct.PRESENT_POSITION, int(round(self.position)))
        self._set(ct.PRESENT_VELOCITY, int(round(delta / dt * 60 / ct.COUNTS_PER_REV
                                                 / ct.VELOCITY_UNIT_RPM)))

    def trip_overload(self) -> None:
        """Latch an overload error and drop torque, as the Shutdown register asks."""
        self.table[ct.HARDWARE_ERROR_STATUS.address] |= ct.HW_OVERLOAD
        self.table[ct.TORQUE_ENABLE.address] = 0


class EmulatedBus:
    """A pty that answers as a chain of virtual motors; use as a context manager."""

    def __init__(self, ids=range(1, 9), positions: dict[int, int] | None = None,
                 return_delay_s: float = 0.0, drop_every: int | None = None):
        if drop_every is not None and not (isinstance(drop_every, int) and drop_every >= 2):
            raise ValueError(f"drop_every must be an int >= 2 or None, got {drop_every!r}")
        positions = positions or {}
        self.drop_every = drop_every
        self.status_packets = 0  # status packets due, the dropped ones included
        self.dropped = 0
        self.motors = {i: VirtualMotor(i, positions.get(i, 0)) for i in ids}
        self.return_delay_s = return_delay_s
        self.coupling: SimCoupling | None = None
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._last = time.monotonic()
        self.packets_served = 0
        self.lock = threading.RLock()  # faults may be injected from inside a handler

    def __enter__(self) -> EmulatedBus:
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        """Start serving on ``self.port``."""
        self._thread.start()

    def close(self) -> None:
        """Stop the thread and close the pty."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2)
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)

    def set_fault(self, dxl_id: int, fault: str | None) -> None:
        """Inject a fault into one motor: None, 'silent', 'corrupt_crc' or 'overload'."""
        if fault not in FAULTS:
            raise ValueError(f"fault must be one of {FAULTS}, got {fault!r}")
        with self.lock:
            m = self.motors[dxl_id]
            m.fault = fault
            if fault == "overload":
                m.trip_overload()

    # serving ----------------------------------------------------------------------
    def _serve(self) -> None:
        buf = bytearray()
        while not self._stop.is_set():
            try:
                r, _, _ = select.select([self.master], [], [], 0.05)
                if not r:
                    continue
                data = os.read(self.master, 4096)
            except OSError:
                return
            buf.extend(data)
            for pkt in pr.split_stream(buf):
                try:
                    reply = self._handle(pkt)
                except pr.PacketError as e:
                    log.debug("dropped bad packet: %s", e)
                    continue
                if reply:
                    if self.return_delay_s:
                        time.sleep(self.return_delay_s)
                    try:
                        os.write(self.master, reply)
                    except OSError:
                        return

    def _status(self, m: VirtualMotor, error: int, params: bytes = b"") -> bytes:
        if m.fault == "silent":
            return b""
        self.status_packets += 1
        if self.drop_every and self.status_packets % self.drop_every == 0:
            self.dropped += 1
            return b""  # lost on the wire: the host hears nothing
        pkt = bytearray(pr.build_status(m.id, error | m.error_byte(), params))
        if m.fault == "corrupt_crc":
            pkt[-1] ^= 0x5A
        return bytes(pkt)

    def _handle(self, pkt: bytes) -> bytes:
        dxl_id, inst, params = pr.parse_packet(pkt)
        with self.lock:
            self.packets_served += 1
            now = time.monotonic()
            if self.coupling is None:
                for m in self.motors.values():
                    m.advance(now - self._last)
            self._last = now
            if inst == pr.SYNC_WRITE:
                self._sync_write(params)
                return b""  # SYNC_WRITE has no reply
            if inst == pr.SYNC_READ:
                addr = params[0] | params[1] << 8
                n = params[2] | params[3] << 8
                out = b""
                for i in params[4:]:
                    if i in self.motors:
                        err, data = self.motors[i].read(addr, n)
                        out += self._status(self.motors[i], err, data)
                return out
            if dxl_id == pr.BROADCAST_ID and inst == pr.PING:
                return b"".join(self._ping(m) for m in self.motors.values())
            m = self.motors.get(dxl_id)
            if m is None:
                return b""
            if inst == pr.PING:
                return self._ping(m)
            if inst == pr.READ:
                err, data = m.read(params[0] | params[1] << 8, params[2] | params[3] << 8)
                return self._status(m, err, data)
            if inst == pr.WRITE:
                return self._status(m, m.write(params[0] | params[1] << 8, params[2:]))
            return self._status(m, pr.ERR_INSTRUCTION)

    def _ping(self, m: VirtualMotor) -> bytes:
        return self._status(m, 0, ct.XM430_W210_MODEL.to_bytes(2, "little") + bytes([46]))

    def _sync_write(self, params: bytes) -> None:
        addr = params[0] | params[1] << 8
        n = params[2] | params[3] << 8
        body = params[4:]
        wrote_goals = False
        for k in range(0, len(body) - n + 1, n + 1):
            m = self.motors.get(body[k])
            if m is not None and m.fault != "silent":
                m.write(addr, body[k + 1:k + 1 + n])
                wrote_goals |= addr == ct.GOAL_POSITION.address
        if wrote_goals and self.coupling is not None:
            self.coupling.on_goals(self.motors)


class SimCoupling:
    """Lock-step coupling of the virtual motors to the simulated robot."""

    def __init__(self, sim, motor_config, zeros: dict[int, int],
                 tension_trip_N: float = 195.0):
        self.sim = sim
        self.cfg = motor_config
        self.zeros = zeros
        self.tension_trip = tension_trip_N
        self.steps = 0
        self.wire_commands: list[np.ndarray] = []
        self.feet: list[np.ndarray] = []  # (4, 2) m after each step, torso frame
        self.peak_tension = 0.0  # N, the highest simulated wire tension after a step
        self.after_step: list = []  # called (steps so far, control period s) after a step

    def attach(self, bus: EmulatedBus) -> None:
        """Install on ``bus`` and write the drums' start positions into the motors."""
        bus.coupling = self
        self._write_state(bus.motors)

    def on_goals(self, motors: dict[int, VirtualMotor]) -> None:
        """Advance one control period with the paired motors' goals as wire commands."""
        if not any(motors[i].torque_on for i in self.cfg.ids):
            return  # goals written before torque on (goal = present) move nothing
        r = self.cfg.drum_radius
        cmd = np.zeros(4)
        for w, pair in enumerate(self.cfg.pairs):
            vals = [ct.counts_to_wire(motors[i].get(ct.GOAL_POSITION), self.zeros[i],
                                      self.cfg.signs[i], r) for i in pair]
            if not all(motors[i].torque_on for i in pair):
                vals = [self.sim.drum_target[w]] * len(pair)  # a free drum holds nothing new
            cmd[w] = float(np.mean(vals))
        self.sim.step(cmd)
        self.steps += 1
        self.wire_commands.append(cmd)
        self.feet.append(self.sim.feet_in_body())
        self._write_state(motors)
        T = self.sim.wire_tension()
        self.peak_tension = max(self.peak_tension, float(T.max()))
        for f in self.after_step:
            f(self.steps, self.sim.control_dt)
        for w, pair in enumerate(self.cfg.pairs):
            if T[w] >= self.tension_trip:
                for i in pair:
                    motors[i].trip_overload()

    def _write_state(self, motors: dict[int, VirtualMotor]) -> None:
        r = self.cfg.drum_radius
        pos, vel, T = self.sim.drum_position(), self.sim.drum_velocity(), self.sim.wire_tension()
        for w, pair in enumerate(self.cfg.pairs):
            for i in pair:
                s = self.cfg.signs[i]
                m = motors[i]
                m.position = ct.wire_to_counts(pos[w], self.zeros[i], s, r)
                m._set(ct.PRESENT_POSITION, int(round(m.position)))
                rpm = s * vel[w] / r * 60 / (2 * np.pi)
                m._set(ct.PRESENT_VELOCITY, int(round(rpm / ct.VELOCITY_UNIT_RPM)))
                torque = -s * T[w] * r / len(pair)  # the motor resists the wire's pull
                m._set(ct.PRESENT_CURRENT, ct.torque_to_current(torque))
