"""Every MJCF name the code touches, spelled once."""

from __future__ import annotations

WIRES = ("left_1", "left_2", "right_1", "right_2")  # tendon = actuator = motor pair name
SIDES = ("left", "right")
LEGS = ("front_left", "back_left", "front_right", "back_right")
LEG_JOINTS = tuple(f"{leg}_{j}" for leg in LEGS for j in ("shoulder", "elbow"))
RWD_JOINTS = tuple(f"rwd_joint_{i}" for i in range(1, 8))  # the paper's 7-link chain
RWD_LINK_PREFIX = "rwd_link_"  # body and geom name of chain link i: prefix + i
RWD_LINKS = tuple(f"{RWD_LINK_PREFIX}{i}" for i in range(1, 8))
FEET = tuple(f"{leg}_foot" for leg in LEGS)  # geom, site and touch sensor names
TORSO = "torso"
MOTOR_UNIT = "motor_unit"  # body: the outlet, joint 1's parent
TORSO_GEOM = "torso_box"
FLOOR = "floor"
FOOT_FLOOR_SENSORS = tuple(f"{f}_floor" for f in FEET)  # contact sensors, foot vs floor
TORSO_FLOOR_SENSOR = "torso_floor"  # contact sensor, torso box vs floor
TORSO_LINVEL_SENSOR = "torso_linvel"  # framelinvel of the torso's centre of mass
TORSO_ANGVEL_SENSOR = "torso_angvel"  # frameangvel of the torso
CAMERA = "track"
HOME_KEY = "home"


def rwd_joints(n: int) -> tuple[str, ...]:
    """Joint names of an ``n``-link tether (joint i at the start of link i)."""
    return tuple(f"rwd_joint_{i}" for i in range(1, n + 1))


def rwd_links(n: int) -> tuple[str, ...]:
    """Body (and geom) names of an ``n``-link tether, from the motor unit's outlet."""
    return tuple(f"{RWD_LINK_PREFIX}{i}" for i in range(1, n + 1))


def back_tendon(wire: str) -> str:
    """Coupling tendon at the back leg of ``wire``."""
    return f"{wire}_back"


def spring_tendon(wire: str) -> str:
    """Elastic antagonist tendon of ``wire``."""
    return f"{wire}_spring"


def branch_equality(wire: str) -> str:
    """Wire branch unit (tendon equality) of ``wire``."""
    return f"{wire}_branch"


def wire_legs(wire: str) -> tuple[str, str]:
    """(front leg, back leg) that ``wire`` drives."""
    side = wire.split("_")[0]
    return f"front_{side}", f"back_{side}"


def wire_row(wire: str) -> int:
    """Row of G that ``wire`` realises (0 for _1, 1 for _2)."""
    return int(wire.split("_")[1]) - 1
