"""What the drums can correct of a robot's tying errors, and what must be re-tied.

Each drive wire runs from its drum through the branch unit to a front and a back leg of
one side, and is knotted at each leg (a *wire end*, named ``"<wire>@<leg>"``). A knot tied
off by a length s shifts that leg's tied-state joint angles: per leg,
q0' = q0 + e with G e the two wire ends' length errors (G the leg's 2 x 2 tendon Jacobian,
m/rad; ``rwd_env.model``: the tension is k (G (q - q0) - G e + e0 - l_drum)). A drum moves
both ends of its wire together, so four drums (one constant offset each) cannot cancel
eight joint offsets:

* ``drum_correction``: the constant wire offset per drum (m, added to the plan's wire
  lengths) that least-squares cancels the joint errors of both legs of each side, the
  remaining joint error of a leg being e + G^-1 delta;
* ``retie_advice``: for that remaining error, how many mm to shorten (+) or lengthen (-)
  each wire end; applied, what is left of the tying errors is exactly what the drum
  correction cancels.
"""

from __future__ import annotations

import numpy as np

from rwd_env import names
from rwd_env.gait import PAPER_FINAL_DESIGN, GaitDesign

SIDES = ((0, 1), (2, 3))  # (front, back) leg indices of each side in names.LEGS


def _legs(tying_error) -> np.ndarray:
    e = np.asarray(tying_error, dtype=float)
    if e.shape != (8,) or not np.all(np.isfinite(e)):
        raise ValueError(f"tying_error must be 8 finite angles in rad (names.LEG_JOINTS "
                         f"order), got {tying_error!r}")
    return e.reshape(4, 2)


def _jacobians(design: GaitDesign) -> list[np.ndarray]:
    return [design.G_front if names.LEGS[i].startswith("front") else design.G_back
            for i in range(4)]


def drum_correction(tying_error, design: GaitDesign = PAPER_FINAL_DESIGN) -> np.ndarray:
    """(4,) m per wire (``names.WIRES`` order), to add to the planned wire lengths: the
    least-squares cancellation of the tying errors' joint errors over both legs a drum
    moves."""
    e = _legs(tying_error)
    g = _jacobians(design)
    out = np.zeros(4)
    for side, (front, back) in enumerate(SIDES):
        a = np.vstack([np.linalg.inv(g[front]), np.linalg.inv(g[back])])
        out[2 * side:2 * side + 2] = -np.linalg.lstsq(
            a, np.concatenate([e[front], e[back]]), rcond=None)[0]
    return out


def residual_joint_error(tying_error, delta: np.ndarray,
                         design: GaitDesign = PAPER_FINAL_DESIGN) -> np.ndarray:
    """(8,) rad, the joint errors left with the wire offsets ``delta`` (4,) m applied:
    e + G^-1 delta per leg."""
    e = _legs(tying_error)
    g = _jacobians(design)
    d = np.asarray(delta, dtype=float)
    out = e.copy()
    for side, (front, back) in enumerate(SIDES):
        for leg in (front, back):
            out[leg] = e[leg] + np.linalg.solve(g[leg], d[2 * side:2 * side + 2])
    return out.ravel()


def wire_ends() -> list[str]:
    """The 8 wire-end names, "<wire>@<leg>", in the order ``retie_advice`` gives them."""
    return [f"{w}@{leg}" for w in names.WIRES for leg in names.wire_legs(w)]


def retie_advice(tying_error, design: GaitDesign = PAPER_FINAL_DESIGN) -> dict[str, float]:
    """mm to shorten (+) or lengthen (-) each wire end so that what is left of the tying
    errors is the part ``drum_correction`` cancels: G e_left per leg, e_left the joint
    error the drum correction leaves."""
    left = residual_joint_error(tying_error, drum_correction(tying_error, design),
                                design).reshape(4, 2)
    g = _jacobians(design)
    out = {}
    for w in names.WIRES:
        row = names.wire_row(w)
        for leg in names.wire_legs(w):
            i = names.LEGS.index(leg)
            out[f"{w}@{leg}"] = float(1e3 * g[i][row] @ left[i])
    return out


def apply_retie(tying_error, retie_mm: dict[str, float], round_mm: float = 0.0,
                design: GaitDesign = PAPER_FINAL_DESIGN) -> np.ndarray:
    """(8,) rad, the tying errors after each wire end is shortened by ``retie_mm`` (each
    rounded to ``round_mm`` first, as a hand would: 0 keeps them exact)."""
    e = _legs(tying_error).copy()
    g = _jacobians(design)
    missing = sorted(set(wire_ends()) - set(retie_mm))
    if missing:
        raise ValueError(f"retie_mm lacks wire end(s) {missing}")
    for i, leg in enumerate(names.LEGS):
        side = leg.split("_")[1]
        s = np.array([retie_mm[f"{side}_{k}@{leg}"] for k in (1, 2)], dtype=float)
        if round_mm > 0:
            s = np.round(s / round_mm) * round_mm
        e[i] = e[i] - np.linalg.solve(g[i], s * 1e-3)
    return e.ravel()
