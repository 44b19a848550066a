"""Decoupled-joint check: the wire length through one RWD stage does not depend on its bend.

``wire_length_change(total_bend)`` bends the stage of ``assets/decoupled_joint.xml`` by
``total_bend`` rad (each synchronised hinge takes half) and the naive one-pulley joint by
the same angle, and returns both wires' length changes from the straight pose, in m.
Analytically the decoupled stage's change is 0 and the naive joint's is r x bend on the
side the wire wraps (the paper's Fig. rwd_nonsuitable).
"""

from __future__ import annotations

import mujoco
import numpy as np

from rwd_env.model import ASSET_DIR

PULLEY_RADIUS = 0.0075  # m, D/d = 15 with a 1 mm wire [paper]
MAX_BEND = 1.2  # rad; beyond it the straight segments of this test geometry fold over


def load_check_model() -> mujoco.MjModel:
    """The two-mechanism check model."""
    return mujoco.MjModel.from_xml_path(str(ASSET_DIR / "decoupled_joint.xml"))


def wire_length_change(total_bend: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(decoupled, naive) wire length changes (m) for each total bend angle (rad)."""
    bend = np.atleast_1d(np.asarray(total_bend, dtype=float))
    if not np.all(np.isfinite(bend)) or np.any(np.abs(bend) > MAX_BEND):
        raise ValueError(f"bend angles must be finite and within +-{MAX_BEND} rad, got {bend}")
    m = load_check_model()
    d = mujoco.MjData(m)
    q = {n: m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]
         for n in ("dj_hinge_1", "dj_hinge_2", "naive_hinge")}
    t_dj = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "dj_wire")
    t_nv = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, "naive_wire")

    def lengths(b):
        d.qpos[:] = 0
        d.qpos[q["dj_hinge_1"]] = d.qpos[q["dj_hinge_2"]] = b / 2
        d.qpos[q["naive_hinge"]] = b
        mujoco.mj_kinematics(m, d)
        mujoco.mj_tendon(m, d)
        return d.ten_length[t_dj], d.ten_length[t_nv]

    l0 = lengths(0.0)
    out = np.array([lengths(b) for b in bend]) - np.array(l0)
    return out[:, 0], out[:, 1]
