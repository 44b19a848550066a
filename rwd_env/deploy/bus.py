"""The Dynamixel bus through ``dynamixel-sdk`` (Protocol 2.0), with errors that name things.

Every transaction checks the communication result and the status error byte; values come
back unsigned from the SDK and are converted here. ``torque_off_all`` is the one call that
never raises: it clears a stuck ``is_using`` flag (left by an exception inside an SDK
transaction) and tries every motor.
"""

from __future__ import annotations

import logging

from rwd_env.deploy import control_table as ct

log = logging.getLogger(__name__)


class MotorError(RuntimeError):
    """A motor did not answer, answered corrupt, or reported an error."""


class DynamixelBus:
    """One serial port (e.g. a DXHUB) with Protocol 2.0 motors.

    ``min_packet_timeout_s``: wait at least this long for a status packet (the SDK's own
    timeout is a few ms more than the bytes take, right for a real bus); for the emulated
    bus, whose replies are computed by a simulation on the same, possibly busy, host."""

    def __init__(self, port: str, baud: int = 1_000_000,
                 min_packet_timeout_s: float | None = None):
        try:
            import dynamixel_sdk as sdk
        except ImportError as e:  # the deploy extra
            raise MotorError("dynamixel-sdk is not installed: pip install -e '.[deploy]'") from e
        self.sdk = sdk
        self.port_name, self.baud = port, int(baud)
        self.port = sdk.PortHandler(port)
        if min_packet_timeout_s is not None:
            _floor_packet_timeout(self.port, 1e3 * float(min_packet_timeout_s))
        self.ph = sdk.PacketHandler(2.0)
        try:
            opened = self.port.openPort()
        except Exception as e:  # serial.SerialException and OS errors
            raise MotorError(f"cannot open port {port}: {e}") from e
        if not opened:
            raise MotorError(f"cannot open port {port}")
        if not self.port.setBaudRate(self.baud):
            self.port.closePort()
            raise MotorError(f"port {port} refused baud rate {self.baud}")

    def close(self) -> None:
        """Close the port."""
        try:
            self.port.closePort()
        except Exception:  # closing a dead port must not mask the real error
            log.exception("closing %s failed", self.port_name)

    def __enter__(self) -> DynamixelBus:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _check(self, what: str, dxl_id: int, comm: int, err: int) -> None:
        if comm != self.sdk.COMM_SUCCESS:
            raise MotorError(f"motor {dxl_id}: {what} failed: {self.ph.getTxRxResult(comm)}")
        if err & 0x7F:
            raise MotorError(f"motor {dxl_id}: {what} refused: {self.ph.getRxPacketError(err)}")
        if err & ct.STATUS_ALERT_BIT:
            raise MotorError(f"motor {dxl_id}: hardware alert during {what}")

    # single-motor transactions ------------------------------------------------------
    def ping(self, dxl_id: int) -> int:
        """Model number of ``dxl_id``."""
        model, comm, err = self.ph.ping(self.port, dxl_id)
        self._check("ping", dxl_id, comm, err)
        return int(model)

    def scan(self, ids=range(0, 253)) -> list[tuple[int, int]]:
        """(id, model number) of every motor that answers a ping."""
        found = []
        for i in ids:
            model, comm, err = self.ph.ping(self.port, i)
            if comm == self.sdk.COMM_SUCCESS:
                found.append((i, int(model)))
        return found

    def write(self, dxl_id: int, reg: ct.Register, value: int) -> None:
        """Write a register, checking the reply."""
        v = ct.to_unsigned(int(value), reg.size)
        fn = {1: self.ph.write1ByteTxRx, 2: self.ph.write2ByteTxRx,
              4: self.ph.write4ByteTxRx}[reg.size]
        comm, err = fn(self.port, dxl_id, reg.address, v)
        self._check(f"write {reg.name}={value}", dxl_id, comm, err)

    def read(self, dxl_id: int, reg: ct.Register) -> int:
        """Read a register (signed where the register is)."""
        fn = {1: self.ph.read1ByteTxRx, 2: self.ph.read2ByteTxRx,
              4: self.ph.read4ByteTxRx}[reg.size]
        val, comm, err = fn(self.port, dxl_id, reg.address)
        self._check(f"read {reg.name}", dxl_id, comm, err & 0x7F)
        return ct.to_signed(val, reg.size) if reg.size > 1 else int(val)

    # group transactions -------------------------------------------------------------
    def sync_write(self, reg: ct.Register, values: dict[int, int]) -> None:
        """SYNC_WRITE one register on several motors (no reply by protocol)."""
        g = self.sdk.GroupSyncWrite(self.port, self.ph, reg.address, reg.size)
        for i, v in values.items():
            data = ct.to_unsigned(int(v), reg.size).to_bytes(reg.size, "little")
            if not g.addParam(i, list(data)):
                raise MotorError(f"motor {i}: cannot add {reg.name} to the sync write")
        comm = g.txPacket()
        if comm != self.sdk.COMM_SUCCESS:
            raise MotorError(f"sync write of {reg.name} failed: {self.ph.getTxRxResult(comm)}")

    def sync_read_state(self, ids) -> dict[int, tuple[int, int, int]]:
        """(current, velocity, position), signed, of every motor in one SYNC_READ."""
        g = self.sdk.GroupSyncRead(self.port, self.ph, ct.STATE_BLOCK_ADDRESS,
                                   ct.STATE_BLOCK_SIZE)
        for i in ids:
            g.addParam(i)
        comm = g.txRxPacket()
        if comm != self.sdk.COMM_SUCCESS:
            missing = [i for i in ids if not g.isAvailable(i, ct.STATE_BLOCK_ADDRESS,
                                                           ct.STATE_BLOCK_SIZE)]
            silent = [i for i in missing if self.ph.ping(self.port, i)[1]
                      != self.sdk.COMM_SUCCESS]
            who = ", ".join(f"motor {i}" for i in silent) or "none"
            raise MotorError(f"sync read failed ({self.ph.getTxRxResult(comm)}): no state "
                             f"from motors {missing}; not answering a ping: {who}")
        out = {}
        for i in ids:
            if not g.isAvailable(i, ct.STATE_BLOCK_ADDRESS, ct.STATE_BLOCK_SIZE):
                raise MotorError(f"motor {i}: no state in the sync read")
            cur = g.getData(i, ct.PRESENT_CURRENT.address, 2)
            vel = g.getData(i, ct.PRESENT_VELOCITY.address, 4)
            pos = g.getData(i, ct.PRESENT_POSITION.address, 4)
            out[i] = (ct.to_signed(cur, 2), ct.to_signed(vel, 4), ct.to_signed(pos, 4))
        return out

    def torque_off_all(self, ids) -> list[int]:
        """Torque off on every motor; never raises. Returns the IDs that confirmed it."""
        self.port.is_using = False  # an interrupted transaction leaves it set
        done = []
        for i in ids:
            for _ in range(3):
                try:
                    comm, err = self.ph.write1ByteTxRx(self.port, i,
                                                       ct.TORQUE_ENABLE.address, 0)
                except Exception:  # keep going: every motor must be tried
                    self.port.is_using = False
                    continue
                if comm == self.sdk.COMM_SUCCESS:
                    done.append(i)
                    break
        missing = sorted(set(ids) - set(done))
        if missing:
            log.error("torque off NOT confirmed on motors %s: cut motor power", missing)
        return done


def _floor_packet_timeout(port, floor_ms: float) -> None:
    """Make every packet timeout ``port`` sets at least ``floor_ms`` (the SDK computes it
    per transaction in ``setPacketTimeout``/``setPacketTimeoutMillis``, in ms)."""
    if not floor_ms > 0:
        raise ValueError(f"min_packet_timeout_s must be > 0, got {floor_ms / 1e3}")
    by_length, by_millis = port.setPacketTimeout, port.setPacketTimeoutMillis

    def set_by_length(packet_length):
        by_length(packet_length)
        port.packet_timeout = max(port.packet_timeout, floor_ms)

    def set_by_millis(msec):
        by_millis(max(msec, floor_ms))

    port.setPacketTimeout, port.setPacketTimeoutMillis = set_by_length, set_by_millis
