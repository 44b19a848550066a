"""XM430-W210 control table (Protocol 2.0) and pure unit conversions.

Register names, addresses and sizes follow the ROBOTIS XM430-W210 e-manual.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Register:
    """One control-table entry: address, size in bytes, EEPROM (torque-off only)."""

    name: str
    address: int
    size: int
    eeprom: bool = False


MODEL_NUMBER = Register("Model Number", 0, 2, True)
FIRMWARE_VERSION = Register("Firmware Version", 6, 1, True)
ID = Register("ID", 7, 1, True)
BAUD_RATE = Register("Baud Rate", 8, 1, True)
RETURN_DELAY_TIME = Register("Return Delay Time", 9, 1, True)
OPERATING_MODE = Register("Operating Mode", 11, 1, True)
HOMING_OFFSET = Register("Homing Offset", 20, 4, True)
CURRENT_LIMIT = Register("Current Limit", 38, 2, True)
VELOCITY_LIMIT = Register("Velocity Limit", 44, 4, True)
SHUTDOWN = Register("Shutdown", 63, 1, True)
TORQUE_ENABLE = Register("Torque Enable", 64, 1)
HARDWARE_ERROR_STATUS = Register("Hardware Error Status", 70, 1)
POSITION_P_GAIN = Register("Position P Gain", 84, 2)
BUS_WATCHDOG = Register("Bus Watchdog", 98, 1)
PROFILE_ACCELERATION = Register("Profile Acceleration", 108, 4)
PROFILE_VELOCITY = Register("Profile Velocity", 112, 4)
GOAL_POSITION = Register("Goal Position", 116, 4)
PRESENT_CURRENT = Register("Present Current", 126, 2)
PRESENT_VELOCITY = Register("Present Velocity", 128, 4)
PRESENT_POSITION = Register("Present Position", 132, 4)
REGISTERS = (MODEL_NUMBER, FIRMWARE_VERSION, ID, BAUD_RATE, RETURN_DELAY_TIME, OPERATING_MODE,
             HOMING_OFFSET, CURRENT_LIMIT, VELOCITY_LIMIT, SHUTDOWN, TORQUE_ENABLE,
             HARDWARE_ERROR_STATUS, POSITION_P_GAIN, BUS_WATCHDOG, PROFILE_ACCELERATION,
             PROFILE_VELOCITY, GOAL_POSITION, PRESENT_CURRENT, PRESENT_VELOCITY,
             PRESENT_POSITION)
EEPROM_END = 64  # addresses below are writable only with torque off
CONTROL_TABLE_SIZE = 147

# one sync read covers current (126, 2), velocity (128, 4) and position (132, 4)
STATE_BLOCK_ADDRESS = PRESENT_CURRENT.address
STATE_BLOCK_SIZE = PRESENT_POSITION.address + PRESENT_POSITION.size - PRESENT_CURRENT.address

XM430_W210_MODEL = 1030
EXTENDED_POSITION_MODE = 4
COUNTS_PER_REV = 4096
POSITION_LIMIT_COUNTS = 1_048_575  # extended position mode, +-256 rev
VELOCITY_UNIT_RPM = 0.229  # Present Velocity / Profile Velocity unit
CURRENT_UNIT_A = 2.69e-3  # Present Current unit
TORQUE_CONSTANT = 3.0 / 2.3  # N m/A: 3.0 N m stall at 2.3 A stall current, 12 V (linear est)
NO_LOAD_RPM = 77.0

# Hardware Error Status bits
HW_INPUT_VOLTAGE = 1 << 0
HW_OVERHEATING = 1 << 2
HW_ENCODER = 1 << 3
HW_ELECTRICAL_SHOCK = 1 << 4
HW_OVERLOAD = 1 << 5
STATUS_ALERT_BIT = 0x80  # set in a status packet's error byte on a hardware error


def to_signed(value: int, size: int) -> int:
    """Interpret an unsigned ``size``-byte register value as two's complement."""
    bits = 8 * size
    value &= (1 << bits) - 1
    return value - (1 << bits) if value >= 1 << (bits - 1) else value


def to_unsigned(value: int, size: int) -> int:
    """Two's complement encoding of ``value`` in ``size`` bytes."""
    return value & ((1 << (8 * size)) - 1)


def wire_to_counts(wire_m: float, zero_counts: int, sign: int, drum_radius: float) -> int:
    """Goal Position (counts) for a wire displacement (m) from the calibrated zero."""
    if sign not in (1, -1):
        raise ValueError(f"motor sign must be +1 or -1, got {sign!r}")
    if not (math.isfinite(wire_m) and drum_radius > 0):
        raise ValueError(f"wire {wire_m} m and drum radius {drum_radius} m must be finite, r > 0")
    return int(round(zero_counts + sign * wire_m / drum_radius * COUNTS_PER_REV / (2 * math.pi)))


def counts_to_wire(counts: int, zero_counts: int, sign: int, drum_radius: float) -> float:
    """Wire displacement (m) for a Present Position (counts)."""
    return sign * (counts - zero_counts) * 2 * math.pi / COUNTS_PER_REV * drum_radius


def velocity_to_wire(raw: int, sign: int, drum_radius: float) -> float:
    """Wire speed (m/s) for a signed Present Velocity."""
    return sign * raw * VELOCITY_UNIT_RPM * 2 * math.pi / 60.0 * drum_radius


def current_to_torque(raw: int) -> float:
    """Motor torque (N m) for a signed Present Current (linear torque-current estimate)."""
    return raw * CURRENT_UNIT_A * TORQUE_CONSTANT


def torque_to_current(torque: float) -> int:
    """Present Current units for a torque (N m), the inverse of ``current_to_torque``."""
    return int(round(torque / (CURRENT_UNIT_A * TORQUE_CONSTANT)))


def wire_speed_to_profile_velocity(speed_m_s: float, drum_radius: float) -> int:
    """Profile Velocity units (0.229 rpm) for a wire speed (m/s)."""
    rpm = speed_m_s / drum_radius * 60.0 / (2 * math.pi)
    return max(1, int(round(rpm / VELOCITY_UNIT_RPM)))
