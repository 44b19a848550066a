"""Every physical constant of the system, with its unit and its source.

SI units throughout (m, rad, s, N, kg). The paper's millimetres appear only in the
names of the ``*_MM`` constants kept for reference and in figure labels.

Sources:
  [paper]  Hattori, Kawaharazuka, Okada, "Design and Development of a Remotely
           Wire-Driven Walking Robot" (``shared/seed``), Table I and Eqs. 3-5.
  [xm430]  ROBOTIS XM430-W210 e-manual: stall torque 3.0 N m and no-load speed 77 rpm
           at 12 V, 4096 counts/rev, extended position mode +-256 rev.
  [nagai]  pulley efficiency 98-99 % at D/d = 15, as cited by [paper].
  [vectran] Kuraray Vectran HT data: tensile modulus about 75 GPa, elongation at
           break about 3.8 %.
  [est]    our estimate, with the reasoning written beside the number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

# --- The robot's geometry [paper, Table I] ---------------------------------------
LEG_LINK_LENGTH = 0.125  # m, thigh and shank link length [paper, Table I]
GROUND_DEPTH = 0.200  # m, ground plane below the shoulder axis [paper, Sec. II-B]
RWD_LINK_LENGTH = 0.174  # m, one Remote Wire Drive link [paper, Table I]
RWD_LINK_COUNT = 7  # links (and passive joints) in the Remote Wire Drive [paper]
RWD_PULLEY_COUNT = 14  # two pulleys per decoupled joint, 7 joints [paper, Sec. II-A]
WIRE_LENGTH = 1.2  # m, drive wire from drum to leg pulley [paper, Sec. II-B]
WIRE_MAX_TENSION = 200.0  # N, Vectran wire limit [paper, Table I]
N_WIRES = 4  # drive wires [paper, Table I]
N_MOTORS = 8  # XM430-W210-R, linked in pairs on one drum per wire [paper, Table I]

# --- Pulley efficiency [nagai] via [paper] ---------------------------------------
PULLEY_EFFICIENCY_MIN = 0.98  # per pulley, D/d = 15 [nagai]
PULLEY_EFFICIENCY_MAX = 0.99  # per pulley, D/d = 15 [nagai]
RWD_EFFICIENCY_MIN = PULLEY_EFFICIENCY_MIN**RWD_PULLEY_COUNT  # 0.754
RWD_EFFICIENCY_MAX = PULLEY_EFFICIENCY_MAX**RWD_PULLEY_COUNT  # 0.869
TSM_FRICTION_MIN = 0.04  # PTFE sheath friction coefficient, low end [paper]
TSM_FRICTION_MAX = 0.2  # PTFE sheath friction coefficient, high end [paper]

# --- Motors [xm430] -----------------------------------------------------------------
MOTOR_STALL_TORQUE = 3.0  # N m at 12 V [xm430]
MOTOR_NO_LOAD_SPEED = 77.0 * 2.0 * math.pi / 60.0  # rad/s (77 rpm) at 12 V [xm430]
MOTOR_COUNTS_PER_REV = 4096  # encoder counts per revolution [xm430]
MOTOR_EXTENDED_RANGE_COUNTS = 1_048_575  # +- counts in extended position mode [xm430]
MOTORS_PER_WIRE = 2  # two motors share one drum [paper, Table I]
# Drum radius: two motors stalling give 2 * 3.0 N m / r = 200 N at r = 30 mm. The paper
# does not state r; 30 mm is the radius at which the motor pair and the wire limit agree
# [est]. Keep it a parameter.
DRUM_RADIUS = 0.030  # m [est]
# Velocity threshold of the paper's time insertion (not stated in the paper). 1 rad/s at
# the drum is 13 % of the no-load speed, leaving torque headroom on the speed-torque
# line, and gives a gait period of a few seconds like the paper's slow walk [est].
DRUM_SPEED_LIMIT = 1.0  # rad/s at the drum [est]

# --- Control and gait bookkeeping ------------------------------------------------------
# 50 Hz: a whole control cycle of the runner (SYNC_READ of 8 motors, inference,
# SYNC_WRITE) is estimated at about 8 ms on hardware (results/benchmarks/deploy.md); the
# envs, the reproductions and the hardware runner all run at this period [est].
CONTROL_DT = 0.02  # s
# A planned foot more than this above the ground plane counts as swinging (swing-drag
# bookkeeping in the envs, the calibration and the reproductions) [est].
SWING_MARGIN = 0.005  # m

# --- Wire stretch [vectran], [est] -------------------------------------------------
# Vectran HT modulus ~75 GPa; a 1 mm braided line has roughly 0.4 mm^2 of effective
# fibre cross-section once braid angle and packing are counted [est], so
# k = E A / L = 75e9 * 0.4e-6 / 1.2 ~ 2.5e4 N/m. Braided lines are far softer than the
# fibre at low load (constructional stretch), so 2.0e4 N/m is the nominal value and the
# randomisation spans 1e4-4e4 N/m [est].
WIRE_STIFFNESS = 2.0e4  # N/m, whole 1.2 m drive wire in series [vectran], [est]


def check_keys(cls, d: dict) -> dict:
    """``d`` as a dict, after refusing any key that is not a field of dataclass ``cls``."""
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(d) - known)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} key(s) {unknown}; known: {sorted(known)}")
    return dict(d)


@dataclass(frozen=True)
class Interval:
    """A closed range [low, high] for domain randomisation, in the unit of its field."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise ValueError(f"Interval bounds must be finite, got [{self.low}, {self.high}]")
        if self.low > self.high:
            raise ValueError(f"Interval low {self.low} must not exceed high {self.high}")


@dataclass(frozen=True)
class PhysicsParams:
    """Physical parameters of the MuJoCo model; defaults are the paper's system.

    Each field: unit, then the reason for the default.
    """

    # time and solver: the fastest setting that met every fidelity tolerance against 2 ms
    # and MuJoCo's default solver on 100 randomised robots (open-loop floor walk and midair
    # foot error, the committed policies' ratios, stability over 1000 short randomised
    # episodes; benchmarks/bench_fidelity.py, results/benchmarks/fidelity.md): 1.13x the
    # vector env's steps/s at N = 32. 4 ms (1.49x) added a fall and slowed the committed
    # floor policy's walk out of its interval; 3 ms does not divide the 20 ms period.
    sim_dt: float = 0.0025  # s; 8 substeps of the 20 ms control period
    # the constraint solver's iteration cap and tolerance; its Newton iterations converge in
    # 1-3 iterations on this model, so a cap of 20 rarely binds (MuJoCo's: 100 and 1e-8)
    solver_iterations: int = 20
    solver_tolerance: float = 1e-6
    # wires and drums
    wire_stiffness: float = WIRE_STIFFNESS  # N/m; Vectran estimate above
    # Servo stiffness seen at the wire: the XM430 position loop saturates its PWM at about
    # 0.2 rad of error (P gain 800/128 on 885 PWM), so two motors give ~2 x 3 N m / 0.2 rad
    # = 30 N m/rad at the drum, i.e. 30 / r^2 = 3.3e4 N/m at r = 30 mm [xm430], [est].
    servo_stiffness: float = 3.0e4  # N/m at the wire; in series with wire_stiffness
    wire_damping: float = 40.0  # N s/m; ~critically damps a 0.3 kg leg on the wire [est]
    wire_max_tension: float = WIRE_MAX_TENSION  # N; paper Table I
    drum_radius: float = DRUM_RADIUS  # m; see DRUM_RADIUS
    drum_speed_limit: float = DRUM_SPEED_LIMIT  # rad/s; time insertion threshold
    efficiency: float = 0.81  # -; mid of 0.98^14..0.99^14, force lost drum -> leg
    # elastic antagonist (Type 2 drive): a spring on each wire's leg pulley
    antagonist_stiffness: float = 400.0  # N/m; keeps ~10-20 N preload over the stroke [est]
    antagonist_preload: float = 15.0  # N; tension at the tied state l = 0 [est]
    # legs
    joint_damping: float = 0.02  # N m s/rad; bearings of a small printed leg [est]
    joint_armature: float = 1e-4  # kg m^2; pulley inertia reflected to the joint [est]
    body_mass: float = 0.60  # kg; printed frame, 8 pulleys, branch unit, no electronics [est]
    thigh_mass: float = 0.06  # kg; 125 mm printed link with pulley [est]
    shank_mass: float = 0.04  # kg; 125 mm printed link with foot [est]
    floor_friction: float = 0.8  # -; rubber foot on a lab floor [est]
    # Remote Wire Drive tether. Calibrated (python -m rwd_env.experiments.calibration sensitivity,
    # results/model/sensitivity.png) so that the open-loop walk reproduces the paper's floor
    # experiment inside CALIBRATION_RANGES below; the old 30 g / 0.05 / 0.02 walked 4 cm in
    # 30 s, on the steep side of the link-mass curve (20 g: +21 cm, 50 g: -9 cm).
    # 174 mm printed link (~10 g) + two small pulleys with bearings (~2 x 3.5 g) [est]
    rwd_link_mass: float = 0.0175  # kg per tether link [est]
    # bearing drag of the two pulleys and the wires bending over them; at the old 0.05 the
    # tether whipped and turned the torso 0.84 rad in 30 s, from 0.08 up the walk is a
    # plateau (21-24 cm, heading held within 0.1 rad) [est]
    rwd_joint_damping: float = 0.12  # N m s/rad [est]
    rwd_joint_frictionloss: float = 0.04  # N m; bearing friction under wire load [est]
    rwd_joint_range: float = 1.2  # rad, +- travel of one decoupled joint [est]
    # tying error: offset of each leg joint's true q0 from the design q0
    tying_error: tuple[float, ...] = (0.0,) * 8  # rad, per leg joint (8) [paper, Sec. IV]
    # command latency from the motor unit to the drum position loop
    command_latency: float = 0.0  # s [est]

    def __post_init__(self) -> None:
        positive = (
            "sim_dt",
            "solver_iterations",
            "solver_tolerance",
            "wire_stiffness",
            "servo_stiffness",
            "wire_max_tension",
            "drum_radius",
            "drum_speed_limit",
            "body_mass",
            "thigh_mass",
            "shank_mass",
            "rwd_link_mass",
            "rwd_joint_range",
        )
        non_negative = (
            "wire_damping",
            "antagonist_stiffness",
            "antagonist_preload",
            "joint_damping",
            "joint_armature",
            "floor_friction",
            "rwd_joint_damping",
            "rwd_joint_frictionloss",
            "command_latency",
        )
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "tying_error":
                if len(v) != 8 or not all(math.isfinite(x) for x in v):
                    raise ValueError(f"tying_error must be 8 finite angles in rad, got {v!r}")
                continue
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{f.name} must be a finite number, got {v!r}")
            if f.name in positive and v <= 0:
                raise ValueError(f"{f.name} must be > 0, got {v}")
            if f.name in non_negative and v < 0:
                raise ValueError(f"{f.name} must be >= 0, got {v}")
        if isinstance(self.solver_iterations, bool) or not isinstance(self.solver_iterations,
                                                                       int):
            raise ValueError(f"solver_iterations must be an int, got {self.solver_iterations!r}")
        if not 0.0 < self.efficiency <= 1.0:
            raise ValueError(f"efficiency must be in (0, 1], got {self.efficiency}")
        if self.wire_max_tension > WIRE_MAX_TENSION:
            raise ValueError(
                f"wire_max_tension {self.wire_max_tension} N exceeds the wire's "
                f"{WIRE_MAX_TENSION} N limit"
            )

    @property
    def series_stiffness(self) -> float:
        """N/m: servo and wire stiffness in series, the drive's total compliance."""
        return 1.0 / (1.0 / self.wire_stiffness + 1.0 / self.servo_stiffness)

    @property
    def drum_force_limit(self) -> float:
        """N: pull available at the drum, the lesser of the motor pair and the wire."""
        motors = MOTORS_PER_WIRE * MOTOR_STALL_TORQUE / self.drum_radius
        return min(motors, self.wire_max_tension)

    def to_dict(self) -> dict:
        """JSON-ready dict of every field."""
        return {f.name: (list(v) if isinstance(v := getattr(self, f.name), tuple) else v)
                for f in fields(self)}

    @classmethod
    def from_dict(cls, d: dict) -> PhysicsParams:
        """Build from a dict, rejecting unknown keys by name. The ``sysid`` and
        ``retie_mm`` entries (the fit report and the re-tying advice that ``rwd_env.sysid``
        writes beside the values) are not parameters and are left out, so its output file
        loads as it is."""
        if not isinstance(d, dict):
            raise ValueError(f"physics must be a dict of PhysicsParams fields, got "
                             f"{type(d).__name__}")
        d = check_keys(cls, {k: v for k, v in d.items() if k not in (SYSID_KEY, RETIE_KEY)})
        if "tying_error" in d:
            te = d["tying_error"]
            if not isinstance(te, list | tuple):
                raise ValueError(f"tying_error must be a list of 8 angles in rad, got {te!r}")
            d["tying_error"] = tuple(float(x) for x in te)
        return cls(**d)


SYSID_KEY = "sysid"  # the fit report inside a rwd_env.sysid params file
RETIE_KEY = "retie_mm"  # its re-tying advice (rwd_env.corrections.retie_advice)


def read_json_file(path, what: str):
    """The JSON value in the file at ``path``; ValueError naming ``what`` and the file if it
    is missing or not JSON."""
    import json
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{what} {path} does not exist")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{what} {path} is not valid JSON: {e}") from None


def load_physics(path) -> PhysicsParams:
    """``PhysicsParams`` from a JSON file (all fields or some, the rest default); errors
    name the file and the key."""
    d = read_json_file(path, "physics file")
    try:
        return PhysicsParams.from_dict(d)
    except (TypeError, ValueError) as e:
        raise ValueError(f"physics file {path}: {e}") from None


@dataclass(frozen=True)
class RandomizationRanges:
    """Named ranges for sim-to-real domain randomisation (each in its field's unit)."""

    wire_stiffness: Interval = Interval(1.0e4, 4.0e4)  # N/m; braided Vectran spread [est]
    tying_error: Interval = Interval(-0.08, 0.08)  # rad per leg joint; hand-tied knots [est]
    efficiency: Interval = Interval(RWD_EFFICIENCY_MIN, RWD_EFFICIENCY_MAX)  # [paper]
    floor_friction: Interval = Interval(0.5, 1.1)  # -; floors and foot wear [est]
    body_mass_scale: Interval = Interval(0.85, 1.15)  # x nominal body mass [est]
    link_mass_scale: Interval = Interval(0.85, 1.15)  # x nominal leg link masses [est]
    servo_gain_scale: Interval = Interval(0.7, 1.3)  # x nominal wire+servo stiffness [est]
    command_latency: Interval = Interval(0.0, 0.04)  # s; USB + bus round trip [est]
    rwd_start_angle: Interval = Interval(-0.4, 0.4)  # rad per tether joint at reset [est]
    rwd_damping_scale: Interval = Interval(0.5, 2.0)  # x nominal tether damping [est]
    rwd_mass_scale: Interval = Interval(0.7, 1.3)  # x nominal tether link mass [est]

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, Interval):
                raise ValueError(f"{f.name} must be an Interval, got {v!r}")
        if self.efficiency.low <= 0 or self.efficiency.high > 1:
            raise ValueError(f"efficiency range must lie in (0, 1], got {self.efficiency}")
        for name in ("wire_stiffness", "body_mass_scale", "link_mass_scale", "servo_gain_scale"):
            if getattr(self, name).low <= 0:
                raise ValueError(f"{name} range must be > 0, got {getattr(self, name)}")
        if self.command_latency.low < 0:
            raise ValueError(f"command_latency range must be >= 0, got {self.command_latency}")


# Physically argued ranges of the parameters the open-loop walk is uncertain in: the
# calibration sweeps each over its range
# (``python -m rwd_env.experiments.calibration sensitivity``),
# and the nominal values above were chosen inside them. Each: what it is, why this range.
CALIBRATION_RANGES: dict[str, Interval] = {
    # one 174 mm printed tether link with its two pulleys, bearings and pins: a PLA link of
    # that length weighs 10-25 g, each pulley with a bearing 3-10 g [est]
    "rwd_link_mass": Interval(0.015, 0.05),
    # rubber or printed feet on a lab floor (vinyl, wood, concrete): mu 0.4-1.2 [est]
    "floor_friction": Interval(0.4, 1.2),
    # braided Vectran line of ~1 mm over 1.2 m, constructional stretch included [vectran]
    "wire_stiffness": Interval(1.0e4, 4.0e4),
    # bearing drag of one tether joint with its pulleys and the wires' bending [est]
    "rwd_joint_damping": Interval(0.01, 0.2),
    # dry friction of one tether joint's bearings under the wires' load [est]
    "rwd_joint_frictionloss": Interval(0.0, 0.06),
    # printed frame with 8 leg pulleys and the branch unit, no electronics [est]
    "body_mass": Interval(0.4, 0.9),
    # 14 pulleys at 98-99 % each [nagai], [paper]
    "efficiency": Interval(RWD_EFFICIENCY_MIN, RWD_EFFICIENCY_MAX),
    # the elastic antagonist of the Type 2 drive: rubber or coil spring [est]
    "antagonist_stiffness": Interval(200.0, 800.0),
    # +- travel of one decoupled tether joint: the paper gives no figure; a printed link
    # pair with its pulleys clears each other over 45-90 deg [est]. Below the layout's
    # start plus START_MARGIN the start lies scaled into the range (rwd_env.tether)
    "rwd_joint_range": Interval(0.8, 1.5707963267948966),
}


# what rwd_env.sysid can report: the longest command latency it considers (s), the bound
# of each fitted tying error (rad) and of the efficiency (-); a robot believed from a
# drawn identification error (rwd_env.corrections.believed_robot) stays inside them too
SYSID_MAX_LATENCY = 0.06
SYSID_TYING_BOUND = 0.25
SYSID_EFFICIENCY_BOUNDS = (0.5, 1.0)


@dataclass(frozen=True)
class IdentificationError:
    """How far ``rwd_env.sysid`` misses a robot from a 12 s midair log at walking scale 2:
    the standard deviation of each fitted value's error, the RMS over the 21 truths of
    ``python -m rwd_env.experiments.sysid_validation --out results/sysid --truths 20
    --seed 2026`` (``results/sysid/validation.json``). These are simulated truths in the
    model the fit replays (no model error): a lower bound for a real robot's. Training a
    policy that reads the identified robot (``EnvConfig.identified_robot``) draws its belief
    as the truth plus Gaussian errors of these sizes. (Before the log's walking scale 2 and
    the widened latency search: 4.3 ms, 5.2 %, 0.0045 and 0.035 rad, which
    ``training/configs/midair_robot.yaml`` and ``midair_corrected.yaml`` name.)"""

    command_latency: float = 0.0008  # s (RMS 0.77 ms)
    wire_stiffness: float = 0.0011  # log of the series stiffness' ratio (RMS 0.11 %)
    efficiency: float = 0.0003  # - (RMS 0.00023)
    tying_error: float = 0.0075  # rad per joint (RMS over 168 joint fits; max 0.020)

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (
                    math.isfinite(v) and v >= 0):
                raise ValueError(f"identification error {f.name} must be a finite number "
                                 f">= 0, got {v!r}")
