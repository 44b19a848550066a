"""Motor-unit configuration: IDs, pairing on drums, directions, limits (JSON file)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from rwd_env import names
from rwd_env.params import (
    DRUM_RADIUS,
    MOTOR_NO_LOAD_SPEED,
    WIRE_MAX_TENSION,
    check_keys,
    read_json_file,
)


def _default_signs() -> dict[int, int]:
    # the two motors of a drum face each other across it, so they turn opposite ways
    return {1: 1, 2: -1, 3: 1, 4: -1, 5: 1, 6: -1, 7: 1, 8: -1}


@dataclass(frozen=True)
class MotorConfig:
    """How the 8 motors drive the 4 wires, and the runner's safety limits."""

    ids: tuple[int, ...] = (1, 2, 3, 4, 5, 6, 7, 8)
    pairs: tuple[tuple[int, int], ...] = ((1, 2), (3, 4), (5, 6), (7, 8))  # per wire, in
    # rwd_env.names.WIRES order: left_1, left_2, right_1, right_2
    signs: dict[int, int] = field(default_factory=_default_signs)  # +1: +counts pays wire out
    drum_radius: float = DRUM_RADIUS  # m
    # rad/s at the drum for Profile Velocity: just under the no-load speed, the slew the
    # simulation gives the drums, so that the gait's own speed limit is what binds
    profile_speed: float = 0.95 * MOTOR_NO_LOAD_SPEED
    tension_limit: float = 0.9 * WIRE_MAX_TENSION  # N; above it the runner stops
    tracking_limit: float = 0.02  # m of wire between goal and present beyond what the
    # drum could not yet cover at profile speed; above it, stop
    ramp_time: float = 3.0  # s from the present pose into the gait's start
    error_poll_every: int = 1  # control cycles between Hardware Error Status polls (1 motor)
    # a bus transaction that fails (no status packet, a corrupt one) is tried again this
    # many times within the cycle before the run stops: a real bus drops a packet now and
    # then, and the motors hold their last goal meanwhile
    bus_retries: int = 2
    # s: a paced (real-time) cycle whose bus work, retries included, takes longer than this
    # stops the run; the motors would otherwise hold a stale goal for that long
    cycle_watchdog: float = 0.1

    def __post_init__(self) -> None:
        ids = tuple(int(i) for i in self.ids)
        object.__setattr__(self, "ids", ids)
        pairs = tuple(tuple(int(i) for i in p) for p in self.pairs)
        object.__setattr__(self, "pairs", pairs)
        signs = {int(k): int(v) for k, v in self.signs.items()}
        object.__setattr__(self, "signs", signs)
        if len(set(ids)) != len(ids) or not all(0 <= i <= 252 for i in ids):
            raise ValueError(f"ids must be distinct Dynamixel IDs 0-252, got {ids}")
        if len(pairs) != len(names.WIRES) or sorted(i for p in pairs for i in p) != sorted(ids):
            raise ValueError(f"pairs must assign every id to one of {len(names.WIRES)} wires, "
                             f"got {pairs} for ids {ids}")
        if set(signs) != set(ids) or not all(v in (1, -1) for v in signs.values()):
            raise ValueError(f"signs must give +1 or -1 for every id {ids}, got {signs}")
        for name in ("drum_radius", "profile_speed", "tension_limit", "tracking_limit"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v}")
        if self.tension_limit > WIRE_MAX_TENSION:
            raise ValueError(f"tension_limit {self.tension_limit} N exceeds the wire's "
                             f"{WIRE_MAX_TENSION} N")
        if not (math.isfinite(self.ramp_time) and self.ramp_time >= 0):
            raise ValueError(f"ramp_time must be >= 0 s, got {self.ramp_time}")
        if self.error_poll_every < 1:
            raise ValueError(f"error_poll_every must be >= 1, got {self.error_poll_every}")
        if not (isinstance(self.bus_retries, int) and 0 <= self.bus_retries <= 10):
            raise ValueError(f"bus_retries must be an int in [0, 10], got {self.bus_retries!r}")
        if not (math.isfinite(self.cycle_watchdog) and self.cycle_watchdog > 0):
            raise ValueError(f"cycle_watchdog must be > 0 s, got {self.cycle_watchdog}")

    @classmethod
    def load(cls, path: Path | None) -> MotorConfig:
        """Defaults, overridden by the JSON file at ``path`` (unknown keys refused)."""
        if path is None:
            return cls()
        return cls(**check_keys(cls, read_json_file(path, "motor config")))

    def with_ids(self, ids) -> MotorConfig:
        """The same layout on other IDs, paired in order."""
        ids = tuple(ids)
        if len(ids) != 8:
            raise ValueError(f"--ids needs 8 motor IDs (4 wires x 2), got {len(ids)}")
        return replace(self, ids=ids, pairs=tuple(zip(ids[::2], ids[1::2], strict=True)),
                       signs={i: (1 if k % 2 == 0 else -1) for k, i in enumerate(ids)})

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)
