"""Build the MuJoCo model from the MJCF assets and ``PhysicsParams``.

``load_model(variant, params, design)`` compiles one of the scenes and writes every
physical number from ``params`` and the gait ``design`` into the model fields, so the XML
holds structure and names while this module holds the numbers. ``sample_params`` draws a
randomised ``PhysicsParams`` (and tether start angles) from ``RandomizationRanges``.

The wire model, per drive wire (tension T >= 0, leg-side displacement l = G (q - q0')):
  drum + wire:  T = k_s (l - l_drum + e0)^+ + damping,  k_s = (1/k_wire + 1/k_servo)^-1,
                capped at min(200 N, 2 x 3.0 N m / r)  (a general actuator on the tendon,
                forcerange [-T_max, 0]: it pulls and never pushes, and can go slack);
  antagonist:   F_a = P0 - k_a l  on the same leg pulleys, opposite side (tendon spring);
  branch unit:  G^f row (q^f - q0^f') = G^b row (q^b - q0^b')  (tendon equality);
  efficiency:   tendon frictionloss (1 - eta) |T|, refreshed each control step by
                ``rwd_env.sim`` (loses force in whichever direction the wire moves).
q0' = design q0 + tying error; the open-loop controller only knows the design q0.
"""

from __future__ import annotations

from dataclasses import replace
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np

from rwd_env import kinematics as kin
from rwd_env import names
from rwd_env.gait import PAPER_FINAL_DESIGN, GaitDesign, plan_gait
from rwd_env.params import PhysicsParams, RandomizationRanges
from rwd_env.tether import DEFAULT_LAYOUT, apply_layout, get_layout, joint_names, link_names

ASSET_DIR = Path(str(resources.files("rwd_env") / "assets"))
RWD_IS_YAW = (True, False, False, True, True, False, True)  # joint axes z y y z z y z
SCENES = {"floor": "scene.xml", "free": "scene_free.xml", "midair": "scene_midair.xml"}


def scene_path(variant: str) -> Path:
    """Path of the scene file for ``variant`` (floor, free, midair)."""
    if variant not in SCENES:
        raise ValueError(f"unknown model variant {variant!r}; expected one of {sorted(SCENES)}")
    return ASSET_DIR / SCENES[variant]


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, obj, name)
    if i < 0:
        raise KeyError(f"model has no {obj.name} named {name!r}")
    return i


def true_q0(design: GaitDesign, params: PhysicsParams) -> dict[str, np.ndarray]:
    """Tied-state joint angles per leg as built: design q0 plus the tying error."""
    err = np.asarray(params.tying_error).reshape(4, 2)
    base = {"front": design.q0_front, "back": design.q0_back}
    return {leg: base[leg.split("_")[0]] + err[i] for i, leg in enumerate(names.LEGS)}


# every MjModel field ``apply_params`` writes, besides opt.timestep, opt.iterations and
# opt.tolerance (which must be one value per batch); a backend that copies models (MuJoCo
# Warp) copies these, and a test checks that two different params differ in no other field
PARAM_FIELDS = ("wrap_prm", "eq_data", "actuator_gainprm", "actuator_biasprm",
                "actuator_forcerange", "actuator_forcelimited", "tendon_stiffness",
                "tendon_lengthspring", "tendon_frictionloss", "dof_damping", "dof_armature",
                "body_mass", "body_inertia", "geom_friction", "dof_frictionloss", "jnt_range")


def apply_params(
    model: mujoco.MjModel, params: PhysicsParams, design: GaitDesign = PAPER_FINAL_DESIGN
) -> mujoco.MjModel:
    """Write ``params`` and ``design`` into ``model`` in place; returns it."""
    m = model
    m.opt.timestep = params.sim_dt
    m.opt.iterations = params.solver_iterations
    m.opt.tolerance = params.solver_tolerance
    q0 = true_q0(design, params)
    G = {"front": design.G_front, "back": design.G_back}
    k = params.series_stiffness
    e0 = params.antagonist_preload / k  # pre-stretch holding the preload at l = l_drum = 0
    for wire in names.WIRES:
        front, back = names.wire_legs(wire)
        row = names.wire_row(wire)
        for tendon, leg in ((wire, front), (names.back_tendon(wire), back),
                            (names.spring_tendon(wire), front)):
            t = _id(m, mujoco.mjtObj.mjOBJ_TENDON, tendon)
            adr = m.tendon_adr[t]
            coef = G[leg.split("_")[0]][row]
            for j, jn in enumerate(("shoulder", "elbow")):
                jid = _id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{leg}_{jn}")
                if m.wrap_objid[adr + j] != jid:
                    raise RuntimeError(f"tendon {tendon} wrap {j} is not joint {leg}_{jn}")
                m.wrap_prm[adr + j] = coef[j]
        off_f = float(G["front"][row] @ q0[front])  # tendon length at the tied state
        off_b = float(G["back"][row] @ q0[back])
        eq = _id(m, mujoco.mjtObj.mjOBJ_EQUALITY, names.branch_equality(wire))
        m.eq_data[eq, :5] = [off_f - off_b, 1.0, 0.0, 0.0, 0.0]
        a = _id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, wire)
        m.actuator_gainprm[a, 0] = k
        m.actuator_biasprm[a, :3] = [k * (off_f - e0), -k, -params.wire_damping]
        m.actuator_forcerange[a] = [-params.drum_force_limit, 0.0]
        m.actuator_forcelimited[a] = 1
        s = _id(m, mujoco.mjtObj.mjOBJ_TENDON, names.spring_tendon(wire))
        if params.antagonist_stiffness > 0:
            rest = off_f + params.antagonist_preload / params.antagonist_stiffness
            m.tendon_stiffness[s] = params.antagonist_stiffness
            m.tendon_lengthspring[s] = [rest, rest]
        else:
            m.tendon_stiffness[s] = 0.0
        m.tendon_frictionloss[_id(m, mujoco.mjtObj.mjOBJ_TENDON, wire)] = 0.0
    for jn in names.LEG_JOINTS:
        dof = m.jnt_dofadr[_id(m, mujoco.mjtObj.mjOBJ_JOINT, jn)]
        m.dof_damping[dof] = params.joint_damping
        m.dof_armature[dof] = params.joint_armature
    _set_mass(m, names.TORSO, params.body_mass)
    for leg in names.LEGS:
        _set_mass(m, f"{leg}_thigh", params.thigh_mass)
        _set_mass(m, f"{leg}_shank", params.shank_mass)
    floor = _id(m, mujoco.mjtObj.mjOBJ_GEOM, names.FLOOR)
    m.geom_friction[floor, 0] = params.floor_friction
    for foot in names.FEET:
        m.geom_friction[_id(m, mujoco.mjtObj.mjOBJ_GEOM, foot), 0] = params.floor_friction
    for jn in joint_names(m):  # none in the variants without the tether
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn)
        dof = m.jnt_dofadr[j]
        m.dof_damping[dof] = params.rwd_joint_damping
        m.dof_frictionloss[dof] = params.rwd_joint_frictionloss
        m.jnt_range[j] = [-params.rwd_joint_range, params.rwd_joint_range]
    for ln in link_names(m):
        _set_mass(m, ln, params.rwd_link_mass)
    return m


def _set_mass(m: mujoco.MjModel, body: str, mass: float) -> None:
    b = _id(m, mujoco.mjtObj.mjOBJ_BODY, body)
    scale = mass / m.body_mass[b]
    m.body_mass[b] = mass
    m.body_inertia[b] *= scale


def torso_camera(model: mujoco.MjModel, distance: float, azimuth: float,
                 elevation: float) -> mujoco.MjvCamera:
    """A camera that tracks ``model``'s torso from ``distance`` m at ``azimuth`` and
    ``elevation`` deg: the view every rendered walk uses."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = _id(model, mujoco.mjtObj.mjOBJ_BODY, names.TORSO)
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    return cam


def load_model(
    variant: str = "floor",
    params: PhysicsParams | None = None,
    design: GaitDesign = PAPER_FINAL_DESIGN,
    tether_layout: str = DEFAULT_LAYOUT,
) -> mujoco.MjModel:
    """Compile the ``variant`` scene and apply ``params`` and ``design``; the floor scene's
    chain laid as ``tether_layout`` (``rwd_env.tether``; ValueError naming it if unknown,
    outside the joint range or inside the robot)."""
    params = params or PhysicsParams()
    layout = get_layout(tether_layout)
    model = mujoco.MjModel.from_xml_path(str(scene_path(variant)))
    apply_params(model, params, design)
    if variant == "floor":
        apply_layout(model, layout)
    return model


def home_qpos(model: mujoco.MjModel, design: GaitDesign = PAPER_FINAL_DESIGN,
              rwd_angles: np.ndarray | None = None, plan=None) -> np.ndarray:
    """qpos with the legs in the gait's pose at t = 0 and the tether at ``rwd_angles``;
    ``plan`` the gait's plan (default ``plan_gait(design)``: the paper's leg)."""
    plan = plan if plan is not None else plan_gait(design)
    design = plan.design
    qpos = model.qpos0.copy()
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)
    if key >= 0:
        qpos[:] = model.key_qpos[key]
    right = plan.wire_length_at(plan.period / 2)[:2]  # right side at t = 0
    poses = {
        "front_left": plan.q_front[0],
        "back_left": plan.q_back[0],
        "front_right": kin.joint_angles(design.G_front, right, design.q0_front),
        "back_right": kin.joint_angles(design.G_back, right, design.q0_back),
    }
    for leg, q in poses.items():
        for jn, v in zip(("shoulder", "elbow"), q, strict=True):
            qpos[model.jnt_qposadr[_id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{leg}_{jn}")]] = v
    if rwd_angles is not None:
        rwd_angles = np.asarray(rwd_angles, dtype=float)
        joints = joint_names(model)
        if rwd_angles.shape != (len(joints),) or not np.all(np.isfinite(rwd_angles)):
            raise ValueError(f"rwd_angles must be {len(joints)} finite angles (one per tether "
                             f"joint), got {rwd_angles!r}")
        for jn, v in zip(joints, rwd_angles, strict=True):
            qpos[model.jnt_qposadr[_id(model, mujoco.mjtObj.mjOBJ_JOINT, jn)]] = v
    return qpos


_NOMINAL_FLOOR_FRICTION = PhysicsParams().floor_friction


def sample_params(
    rng: np.random.Generator,
    base: PhysicsParams | None = None,
    ranges: RandomizationRanges | None = None,
    is_yaw=RWD_IS_YAW,
) -> tuple[PhysicsParams, np.ndarray]:
    """Randomised params and tether start-angle offsets (n,) rad, drawn only from ``rng``;
    ``is_yaw`` (n,) marks the chain's yaw joints (default the paper's 7-link chain's; a
    design's: ``rwd_env.tether.is_yaw(model)``), the only ones perturbed."""
    base = base or PhysicsParams()
    r = ranges or RandomizationRanges()

    def u(iv, size=None):
        return rng.uniform(iv.low, iv.high, size)

    params = replace(
        base,
        wire_stiffness=float(u(r.wire_stiffness)),
        tying_error=tuple(float(x) for x in u(r.tying_error, 8)),
        efficiency=float(u(r.efficiency)),
        # the range is the paper's foot's; a design's foot (nominal friction other than
        # 0.8) scales it (x 1.0 for the paper's: the same bits)
        floor_friction=float(u(r.floor_friction)) * (base.floor_friction
                                                     / _NOMINAL_FLOOR_FRICTION),
        body_mass=base.body_mass * float(u(r.body_mass_scale)),
        thigh_mass=base.thigh_mass * float(u(r.link_mass_scale)),
        shank_mass=base.shank_mass * float(u(r.link_mass_scale)),
        servo_stiffness=base.servo_stiffness * float(u(r.servo_gain_scale)),
        command_latency=float(u(r.command_latency)),
        rwd_joint_damping=base.rwd_joint_damping * float(u(r.rwd_damping_scale)),
        rwd_link_mass=base.rwd_link_mass * float(u(r.rwd_mass_scale)),
    )
    # tether start: perturb only the yaw joints, so the torso starts level on the floor
    yaw = np.asarray(is_yaw, dtype=float)
    offsets = u(r.rwd_start_angle, len(yaw)) * yaw
    return params, offsets
