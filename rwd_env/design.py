"""The robot as a design: every dimension a researcher may change, as data.

``RobotDesign`` holds the robot's geometry, masses, drum, tether and gait design, each
field with its unit and its source ([paper], [est]: see ``rwd_env.params``); its default
is the paper's robot. ``build(design)`` checks that the design can be built and walked
and gives its MuJoCo models (the scene files edited through ``mujoco.MjSpec``) and its
open-loop plan; ``gym.make("RemoteWireDrive-v0", design=...)`` (a ``RobotDesign``, a
dict of its fields or a JSON path) runs the env on it. ``build(RobotDesign())`` is
today's model and plan bit for bit (``tests/test_design.py``).

What a design owns and what it leaves to ``PhysicsParams``: the design's masses, foot
friction, drum radius and tether joint range are the nominal values of the
``PhysicsParams`` fields of the same meaning (``design.physics(base)``); the env's domain
randomisation scales them as it scales the paper's. Everything else in
``PhysicsParams`` (wire stiffness, efficiency, damping, latency) is the drive's, not
the design's.

A design that cannot be built is a ValueError naming the field and the reason, raised
by ``check`` before anything is simulated: a foot path the leg cannot reach, a swing
foot the coupled wires drag through the ground, a planned joint angle beyond the leg's
joint range, front and back legs that collide, a knee on the ground, a spring stroke the
drum cannot hold within the safe tension, or a chain that leaves the robot no room.

``python -m rwd_env.experiments.design_search`` searches designs on Optuna.
"""

from __future__ import annotations

import functools
import json
import math
import os
from dataclasses import dataclass, fields, replace
from pathlib import Path

import mujoco
import numpy as np

from rwd_env import kinematics as kin
from rwd_env import names
from rwd_env.gait import (
    PAPER_FINAL_DESIGN,
    FootPathParams,
    GaitDesign,
    GaitPlan,
    TimingParams,
    optimise_design,
    plan_gait,
    stance_halves,
    swing_clearance,
    target_joint_sequences,
)
from rwd_env.params import (
    DRUM_RADIUS,
    GROUND_DEPTH,
    LEG_LINK_LENGTH,
    MOTOR_COUNTS_PER_REV,
    MOTOR_EXTENDED_RANGE_COUNTS,
    RWD_LINK_COUNT,
    RWD_LINK_LENGTH,
    PhysicsParams,
    check_keys,
    read_json_file,
)

_P = PhysicsParams()
# The scene files' numbers the design edits (rwd_env/assets): the design's defaults are
# these, and every edit is written as the file's value plus the design's change, so the
# default design compiles to the files' model bit for bit.
SCENE_BODY_LENGTH = 0.24  # m, front to back shoulder axes (thighs at x = +-0.12) [est]
SCENE_BODY_WIDTH = 0.17  # m, left to right shoulders (thighs at y = +-0.085) [est]
SCENE_FOOT_RADIUS = 0.012  # m, the foot sphere [est]
# the legs' capsules (defaults.xml): thigh 8 mm, shank 6 mm radius
THIGH_RADIUS = 0.008
SHANK_RADIUS = 0.006
# the leg joints' ranges (defaults.xml): shoulder [0.8, 3.4] rad, elbow [0.1, 3.0] rad
SHOULDER_RANGE = (0.8, 3.4)
ELBOW_RANGE = (0.1, 3.0)
# a planned wire must hold its antagonist spring within this fraction of the drum's pull
# (EnvConfig.safe_tension_fraction's default: above it the env penalises tension)
SAFE_TENSION_FRACTION = 0.6
# the least walking room (m along the start heading before the chain is straight, at the
# floor task's taut slack) a design's chain must leave: the paper's robot's open loop
# walks 21-24 cm in the floor task's 30 s (the calibration, rwd_env.params), so less
# would end its walk at the chain before the episode's end
MIN_WALKING_ROOM = 0.25
# searched and checked bounds of each numeric field (a design outside them is refused:
# the model's contact and solver settings were validated for the paper's robot only)
BOUNDS: dict[str, tuple[float, float]] = {
    "thigh_length": (0.06, 0.25),
    "shank_length": (0.06, 0.25),
    "ground_depth": (0.08, 0.40),
    "body_length": (0.12, 0.45),
    "body_width": (0.08, 0.35),
    "foot_radius": (0.005, 0.03),
    "foot_friction": (0.2, 1.5),
    "body_mass": (0.1, 3.0),
    "thigh_mass": (0.01, 0.5),
    "shank_mass": (0.01, 0.5),
    "drum_radius": (0.01, 0.08),
    "tether_link_length": (0.08, 0.35),
    "tether_joint_range": (0.8, math.pi / 2),
}


# links the chain may have (its joint axes: rwd_env.tether.tether_axes, the paper's
# z y y z z y z read from the torso, repeated and cut); the room check refuses a chain
# too short to walk on
LINK_COUNT_BOUNDS = (3, 12)


def _tuple2(v, name: str) -> tuple[float, float]:
    a = np.asarray(v, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 2 finite numbers, got {v!r}")
    return (float(a[0]), float(a[1]))


def _matrix(v, name: str) -> tuple[tuple[float, float], tuple[float, float]]:
    a = np.asarray(v, dtype=float)
    if a.shape != (2, 2) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a 2x2 matrix of finite numbers (m/rad), got {v!r}")
    kin.check_jacobian(a, name)
    return ((float(a[0, 0]), float(a[0, 1])), (float(a[1, 0]), float(a[1, 1])))


@dataclass(frozen=True)
class RobotDesign:
    """One robot: geometry (m), masses (kg), foot friction (-), drum (m), tether and gait.

    Each field: unit, then its source. The default is the paper's robot.
    """

    thigh_length: float = LEG_LINK_LENGTH  # m [paper, Table I]
    shank_length: float = LEG_LINK_LENGTH  # m [paper, Table I]
    ground_depth: float = GROUND_DEPTH  # m, ground plane below the shoulders [paper]
    body_length: float = SCENE_BODY_LENGTH  # m, front to back shoulder axes [est]
    body_width: float = SCENE_BODY_WIDTH  # m, left to right leg planes [est]
    foot_radius: float = SCENE_FOOT_RADIUS  # m [est]
    foot_friction: float = _P.floor_friction  # -, foot on the floor [est]
    body_mass: float = _P.body_mass  # kg [est]
    thigh_mass: float = _P.thigh_mass  # kg [est]
    shank_mass: float = _P.shank_mass  # kg [est]
    drum_radius: float = DRUM_RADIUS  # m [est]
    # links of the Remote Wire Drive [paper]; another count's joint axes: the paper's
    # z y y z z y z read from the torso, repeated and cut (rwd_env.tether.tether_axes) [est]
    tether_link_count: int = RWD_LINK_COUNT
    tether_link_length: float = RWD_LINK_LENGTH  # m [paper, Table I]
    tether_joint_range: float = _P.rwd_joint_range  # rad, +- of each tether joint [est]
    # the gait design: tendon Jacobians (m/rad) and tied-state angles (rad) [paper, Eq. 5]
    G_front: tuple = tuple(map(tuple, PAPER_FINAL_DESIGN.G_front.tolist()))
    G_back: tuple = tuple(map(tuple, PAPER_FINAL_DESIGN.G_back.tolist()))
    q0_front: tuple = tuple(PAPER_FINAL_DESIGN.q0_front.tolist())
    q0_back: tuple = tuple(PAPER_FINAL_DESIGN.q0_back.tolist())
    # re-optimise G and q0 for this geometry by the paper's Eq. 3 (rwd_env.gait
    # .optimise_design) instead of using the ones above
    reoptimise_gait: bool = False

    def __post_init__(self) -> None:
        for name, (lo, hi) in BOUNDS.items():
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"design {name} must be a finite number, got {v!r}")
            if not lo <= v <= hi:
                raise ValueError(f"design {name} = {v} is outside the accepted range "
                                 f"[{lo}, {hi}]")
            object.__setattr__(self, name, float(v))
        n = self.tether_link_count
        if isinstance(n, bool) or not isinstance(n, int | np.integer):
            raise ValueError(f"design tether_link_count must be an int, got {n!r}")
        lo, hi = LINK_COUNT_BOUNDS
        if not lo <= n <= hi:
            raise ValueError(f"design tether_link_count = {n} is outside the accepted range "
                             f"[{lo}, {hi}]")
        object.__setattr__(self, "tether_link_count", int(n))
        for name in ("G_front", "G_back"):
            object.__setattr__(self, name, _matrix(getattr(self, name), f"design {name}"))
        for name in ("q0_front", "q0_back"):
            object.__setattr__(self, name, _tuple2(getattr(self, name), f"design {name}"))
        if not isinstance(self.reoptimise_gait, bool):
            raise ValueError(f"design reoptimise_gait must be true or false, got "
                             f"{self.reoptimise_gait!r}")

    # ---- views -------------------------------------------------------------------
    @property
    def leg_lengths(self) -> tuple[float, float]:
        """(thigh, shank) m."""
        return (self.thigh_length, self.shank_length)

    def foot_path(self) -> FootPathParams:
        """The comb target path for this leg and ground plane."""
        if self.leg_lengths == kin.PAPER_LENGTHS and self.ground_depth == GROUND_DEPTH:
            return FootPathParams()
        return FootPathParams(ground_z=-self.ground_depth, thigh_length=self.thigh_length,
                              shank_length=self.shank_length)

    def timing(self) -> TimingParams:
        """Time insertion for this drum."""
        return TimingParams(drum_radius=self.drum_radius)

    def given_gait(self) -> GaitDesign:
        """The G and q0 given in the fields (before any re-optimisation)."""
        return GaitDesign(np.array(self.G_front), np.array(self.G_back),
                          np.array(self.q0_front), np.array(self.q0_back))

    def gait_design(self) -> GaitDesign:
        """G and q0 the robot is tied with: the fields', or Eq. 3's optimum for this
        geometry with ``reoptimise_gait``."""
        return _gait_design(self)

    def plan(self, walking_scale: float = 1.0, turn: float = 0.0) -> GaitPlan:
        """The open-loop plan of this design (``rwd_env.gait.plan_gait``)."""
        return plan_gait(self.gait_design(), walking_scale, turn, self.foot_path(),
                         self.timing())

    def physics(self, base: PhysicsParams | None = None) -> PhysicsParams:
        """``base`` (default the nominal drive) with the fields this design owns."""
        return replace(base or PhysicsParams(), body_mass=self.body_mass,
                       thigh_mass=self.thigh_mass, shank_mass=self.shank_mass,
                       floor_friction=self.foot_friction, drum_radius=self.drum_radius,
                       rwd_joint_range=self.tether_joint_range)

    # ---- serialisation -----------------------------------------------------------
    def to_dict(self) -> dict:
        """JSON-ready dict of every field (matrices as nested lists)."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = [list(r) for r in v] if f.name.startswith("G_") else (
                list(v) if isinstance(v, tuple) else v)
        return out

    @classmethod
    def from_dict(cls, d: dict) -> RobotDesign:
        """Build from a dict of some or all fields (the rest default); unknown keys are a
        ValueError naming them."""
        if not isinstance(d, dict):
            raise ValueError(f"design must be a dict of RobotDesign fields, got "
                             f"{type(d).__name__}")
        return cls(**check_keys(cls, d))

    def changes(self) -> dict:
        """The fields that differ from the paper's robot, {name: value}."""
        base = RobotDesign().to_dict()
        return {k: v for k, v in self.to_dict().items() if v != base[k]}


# the fields a PhysicsParams must leave at the nominal value (or the design's) when a
# design is given: the design owns them
OWNED_PHYSICS = {"body_mass": "body_mass", "thigh_mass": "thigh_mass",
                 "shank_mass": "shank_mass", "floor_friction": "foot_friction",
                 "drum_radius": "drum_radius", "rwd_joint_range": "tether_joint_range"}


def load_design(design) -> RobotDesign:
    """A ``RobotDesign`` from itself, a dict of its fields or a JSON file's path (errors
    name the file)."""
    if isinstance(design, RobotDesign):
        return design
    if isinstance(design, dict):
        return RobotDesign.from_dict(design)
    if isinstance(design, str | os.PathLike):
        d = read_json_file(design, "design file")
        if isinstance(d, dict) and "design" in d and isinstance(d["design"], dict):
            d = d["design"]  # a report entry or a policy's env config
        try:
            return RobotDesign.from_dict(d)
        except (TypeError, ValueError) as e:
            raise ValueError(f"design file {design}: {e}") from None
    raise ValueError(f"design must be a RobotDesign, a dict of its fields or a JSON path, "
                     f"got {type(design).__name__}")


def merged_physics(design: RobotDesign, physics: PhysicsParams) -> PhysicsParams:
    """``physics`` with ``design``'s owned fields; ValueError naming a field ``physics``
    sets to a third value (neither the nominal one nor the design's)."""
    nominal = PhysicsParams()
    for pf, df in OWNED_PHYSICS.items():
        v, want = getattr(physics, pf), getattr(design, df)
        if v != getattr(nominal, pf) and v != want:
            raise ValueError(f"physics {pf} = {v} conflicts with the design's {df} = "
                             f"{want}: the design owns it (set it in the design)")
    return design.physics(physics)


@functools.lru_cache(maxsize=64)
def _gait_design(design: RobotDesign) -> GaitDesign:
    if not design.reoptimise_gait:
        return design.given_gait()
    try:
        return optimise_design(design.foot_path()).design
    except (RuntimeError, ValueError) as e:
        raise ValueError(f"design reoptimise_gait: Eq. 3 found no design for this "
                         f"geometry ({e})") from None


# ---------------------------------------------------------------------------------
# Checks: can it be built and walked?
# ---------------------------------------------------------------------------------
def _segment_distance(p1, q1, p2, q2) -> np.ndarray:
    """Least distance (...) between segments p1-q1 and p2-q2 (..., 2), sampled finely."""
    s = np.linspace(0.0, 1.0, 21)[:, None, None]
    a = p1[None] + s * (q1 - p1)[None]  # (21, ..., 2)
    b = p2[None] + s * (q2 - p2)[None]
    d = np.linalg.norm(a[:, None] - b[None], axis=-1)  # (21, 21, ...)
    return d.min(axis=(0, 1))


def check(design: RobotDesign) -> GaitPlan:
    """The design's plan, after every check that needs no simulation; ValueError naming
    the field and the reason otherwise."""
    fp = design.foot_path()
    if design.reoptimise_gait:  # Eq. 3 fits the comb target path: in the leg's reach?
        try:
            target_joint_sequences(fp)
        except ValueError as e:
            raise ValueError(f"design ground_depth / thigh_length / shank_length: the "
                             f"target foot path that Eq. 3 fits is out of the leg's reach "
                             f"({e})") from None
    gait = design.gait_design()
    try:
        samples = stance_halves(gait, fp)
    except ValueError as e:
        raise ValueError(f"design ground_depth / thigh_length / shank_length: the stance "
                         f"foot path is out of the leg's reach ({e})") from None
    front, back = swing_clearance(samples, fp)
    if min(front, back) < 0:
        raise ValueError(
            f"design G_front / G_back / q0 (reoptimise_gait={design.reoptimise_gait}): the "
            f"coupled swing foot goes {-min(front, back) * 1e3:.1f} mm into the ground "
            f"(front {front * 1e3:.1f} mm, back {back * 1e3:.1f} mm clearance); the wires "
            f"cannot carry this foot path")
    try:
        plan = design.plan()
    except (RuntimeError, ValueError) as e:
        raise ValueError(f"design drum_radius / gait: the time insertion failed ({e})") from None
    q = np.concatenate([plan.q_front, plan.q_back])
    for j, (name, (lo, hi)) in enumerate((("shoulder", SHOULDER_RANGE),
                                          ("elbow", ELBOW_RANGE))):
        if q[:, j].min() < lo or q[:, j].max() > hi:
            raise ValueError(
                f"design gait: the plan moves the {name} over [{q[:, j].min():.3f}, "
                f"{q[:, j].max():.3f}] rad, beyond its joint range [{lo}, {hi}] rad")
    L = design.leg_lengths
    knees = np.stack([kin.knee_position(plan.q_front, L), kin.knee_position(plan.q_back, L)])
    feet = np.stack([plan.foot_front, plan.foot_back])
    low_knee = float(knees[..., 1].min() - plan.ground_z)
    if low_knee < THIGH_RADIUS:
        raise ValueError(f"design thigh_length / ground_depth: the knee comes within "
                         f"{low_knee * 1e3:.1f} mm of the ground (needs {THIGH_RADIUS * 1e3:.0f})")
    # front and back legs of one side in one plane: the front leg's shoulder is
    # body_length ahead of the back's
    dx = np.array([design.body_length, 0.0])
    zero = np.zeros_like(knees[0])
    gaps = []
    for a0, a1 in ((zero, knees[0]), (knees[0], feet[0])):  # front thigh, front shank
        for b0, b1 in ((zero, knees[1]), (knees[1], feet[1])):
            gaps.append(_segment_distance(a0 + dx, a1 + dx, b0, b1).min())
    gap = float(min(gaps))
    need = 2 * max(THIGH_RADIUS, design.foot_radius)
    if gap < need:
        raise ValueError(f"design body_length = {design.body_length} m: the front and back "
                         f"legs come within {gap * 1e3:.1f} mm of each other (links need "
                         f"{need * 1e3:.0f} mm)")
    p = design.physics()
    stroke = float(np.abs(plan.wire_lengths).max())
    hold = p.antagonist_preload + p.antagonist_stiffness * stroke
    if hold > SAFE_TENSION_FRACTION * p.drum_force_limit:
        raise ValueError(
            f"design drum_radius = {design.drum_radius} m: holding the antagonist spring at "
            f"the plan's {stroke * 1e3:.0f} mm stroke takes {hold:.0f} N, over "
            f"{SAFE_TENSION_FRACTION} x the drum's {p.drum_force_limit:.0f} N pull")
    turns = stroke / (2 * math.pi * design.drum_radius)
    if turns * MOTOR_COUNTS_PER_REV > MOTOR_EXTENDED_RANGE_COUNTS:
        raise ValueError(f"design drum_radius: the stroke needs {turns:.0f} drum turns, "
                         f"beyond the motors' extended position range")
    return plan


# ---------------------------------------------------------------------------------
# Models: the scene files edited through MjSpec
# ---------------------------------------------------------------------------------
def _chain_scene(n: int) -> mujoco.MjSpec:
    """The floor scene with an ``n``-link chain (joint axes ``tether_axes(n)``) between
    the motor unit and the torso, as the scene file nests the paper's seven: each link
    RWD_LINK_LENGTH long, the torso on the last at the scene's offset; the home key lays
    the chain straight (the layout lays it: ``design_model``)."""
    import xml.etree.ElementTree as ET

    from rwd_env.model import ASSET_DIR, scene_path
    from rwd_env.tether import tether_axes

    root = ET.fromstring(scene_path("floor").read_text())
    mu = root.find(f".//body[@name='{names.MOTOR_UNIT}']")
    old = mu.find(f"body[@name='{names.RWD_LINKS[0]}']")
    torso = old.find(f".//body[@name='{names.TORSO}']")
    mu.remove(old)
    parent = mu
    for i, (link, joint, axis) in enumerate(zip(names.rwd_links(n), names.rwd_joints(n),
                                                 tether_axes(n), strict=True)):
        body = ET.SubElement(parent, "body", name=link)
        if i:
            body.set("pos", f"{RWD_LINK_LENGTH!r} 0 0")
        ET.SubElement(body, "joint", {"name": joint,
                                      "class": "rwd_yaw" if axis == "z" else "rwd_pitch"})
        ET.SubElement(body, "geom", {"name": link, "class": "rwd_link"})
        parent = body
    parent.append(torso)
    key = root.find(f".//key[@name='{names.HOME_KEY}']")
    legs = key.get("qpos").split()[RWD_LINK_COUNT:]
    key.set("qpos", " ".join(["0"] * n + legs))
    assets = {p.name: p.read_bytes() for p in Path(ASSET_DIR).glob("*.xml")}
    return mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"), assets)


def design_spec(design: RobotDesign, variant: str,
                generated_chain: bool = False) -> mujoco.MjSpec:
    """The ``variant`` scene's MjSpec with ``design``'s geometry written in; the floor's
    chain nested by ``_chain_scene`` for a link count other than the paper's (or with
    ``generated_chain``: the generator's test against the scene file)."""
    from rwd_env.model import scene_path

    n = design.tether_link_count
    generated = variant == "floor" and (n != RWD_LINK_COUNT or generated_chain)
    spec = _chain_scene(n) if generated else mujoco.MjSpec.from_file(str(scene_path(variant)))
    dl = design.body_length - SCENE_BODY_LENGTH
    dw = design.body_width - SCENE_BODY_WIDTH
    dr = design.foot_radius - SCENE_FOOT_RADIUS
    l1, l2 = design.leg_lengths
    for leg in names.LEGS:
        thigh = spec.body(f"{leg}_thigh")
        thigh.pos = [thigh.pos[0] + np.sign(thigh.pos[0]) * dl / 2,
                     thigh.pos[1] + np.sign(thigh.pos[1]) * dw / 2, thigh.pos[2]]
        for g in thigh.geoms:
            g.fromto = [0.0, 0.0, 0.0, l1, 0.0, 0.0]
        shank = spec.body(f"{leg}_shank")
        shank.pos = [l1, 0.0, 0.0]
        for g in shank.geoms:
            if g.name == f"{leg}_foot":
                g.pos = [l2, 0.0, 0.0]
                g.size = [design.foot_radius, 0.0, 0.0]
            else:
                g.fromto = [0.0, 0.0, 0.0, l2, 0.0, 0.0]
        for s in shank.sites:
            s.pos = [l2, 0.0, 0.0]
            s.size = [s.size[0] + dr, s.size[1], s.size[2]]
    box = spec.geom(names.TORSO_GEOM)
    box.size = [box.size[0] + dl / 2, box.size[1] + dw / 2, box.size[2]]
    lift = (design.ground_depth - GROUND_DEPTH) + dr  # the torso's start height change
    if variant == "floor":
        dt = design.tether_link_length - RWD_LINK_LENGTH
        for i, ln in enumerate(names.rwd_links(n)):
            body = spec.body(ln)
            if i > 0:
                body.pos = [body.pos[0] + dt, body.pos[1], body.pos[2]]
            g = spec.geom(ln)
            g.fromto = [g.fromto[0], g.fromto[1], g.fromto[2], g.fromto[3] + dt,
                        g.fromto[4], g.fromto[5]]
        torso = spec.body(names.TORSO)
        torso.pos = [torso.pos[0] + dt + dl / 2, torso.pos[1], torso.pos[2]]
        mu = spec.body(names.MOTOR_UNIT)
        mu.pos = [mu.pos[0], mu.pos[1], mu.pos[2] + lift]
        if generated:  # the straight chain puts the torso where the scene's
            # lay does (the world origin, facing +x; rwd_env.tether), the layout folds it
            reach = sum(spec.body(ln).pos[0] for ln in names.rwd_links(n)[1:]) + torso.pos[0]
            mu.pos = [-reach, 0.0, mu.pos[2]]
    elif variant == "free":
        torso = spec.body(names.TORSO)
        torso.pos = [torso.pos[0], torso.pos[1], torso.pos[2] + lift]
        key = spec.key(names.HOME_KEY)
        qpos = list(key.qpos)
        qpos[2] += lift
        key.qpos = qpos
    return spec


def design_model(design: RobotDesign, variant: str = "floor",
                 params: PhysicsParams | None = None, tether_layout: str | None = None,
                 generated_chain: bool = False) -> mujoco.MjModel:
    """The compiled ``variant`` model of ``design`` with ``params`` (default the design's
    nominal physics) written in, the floor's chain laid as ``tether_layout``: what
    ``rwd_env.model.load_model`` gives for the paper's robot. ``generated_chain``: see
    ``design_spec``."""
    from rwd_env.model import apply_params
    from rwd_env.tether import (
        DEFAULT_LAYOUT,
        apply_layout,
        check_range,
        get_layout,
        layout_for,
        tether_axes,
    )

    params = params or design.physics()
    layout = layout_for(get_layout(tether_layout or DEFAULT_LAYOUT),
                        tether_axes(design.tether_link_count))
    if variant == "floor":
        try:
            check_range(layout, design.tether_joint_range)
        except ValueError as e:
            raise ValueError(f"design tether_joint_range = {design.tether_joint_range} rad: "
                             f"{e}") from None
    model = design_spec(design, variant, generated_chain).compile()
    apply_params(model, params, design.gait_design())
    if variant == "floor":
        try:
            apply_layout(model, layout)
        except ValueError as e:
            raise ValueError(f"design tether_link_length / body_length: {e}") from None
    return model


@dataclass(frozen=True)
class BuiltDesign:
    """What ``build`` gives: the floor and midair models and the open-loop plan."""

    design: RobotDesign
    floor: mujoco.MjModel
    midair: mujoco.MjModel
    plan: GaitPlan
    walking_room: float  # m along the start heading before the chain is straight


def chain_room(model: mujoco.MjModel) -> float:
    """m, the floor model's walking room at the floor task's taut slack (the room probe of
    ``rwd_env.tether.walking_room`` from the home lay only)."""
    from rwd_env.tether import TAUT_SLACK, walking_room

    return float(walking_room(model, TAUT_SLACK, starts=1)["room_m"])


def build(design: RobotDesign | dict | str | Path | None = None,
          tether_layout: str | None = None, room: bool = True) -> BuiltDesign:
    """Check ``design`` (default the paper's) and build it: its floor and midair models
    with its nominal physics, and its plan. ``room``: also measure the chain's walking
    room and refuse a chain that leaves less than ``MIN_WALKING_ROOM``."""
    design = load_design(design if design is not None else RobotDesign())
    plan = check(design)
    floor = design_model(design, "floor", tether_layout=tether_layout)
    midair = design_model(design, "midair")
    r = math.nan
    if room:
        r = chain_room(floor)
        if r < MIN_WALKING_ROOM:
            raise ValueError(f"design tether_link_length = {design.tether_link_length} m, "
                             f"tether_link_count = {design.tether_link_count}: the chain "
                             f"leaves {r:.3f} m of walking room, less than "
                             f"{MIN_WALKING_ROOM} m")
    return BuiltDesign(design, floor, midair, plan, r)


def save_design(design: RobotDesign, path) -> Path:
    """Write ``design`` as JSON at ``path``; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(design.to_dict(), indent=1) + "\n")
    return path
