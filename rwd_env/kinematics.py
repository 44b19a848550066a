"""Planar leg kinematics and the tendon map of the paper (Eqs. 1-2).

Joint-angle convention (the paper does not state one; see ``results/gait/convention.png``):
the leg lives in the sagittal plane, x forward and z up, origin on the shoulder axis.

* ``q1`` (shoulder) is the thigh's angle below the forward horizontal, measured
  clockwise when the robot is seen from its left side: ``q1 = 0`` thigh forward,
  ``q1 = pi/2`` thigh straight down, ``q1 > pi/2`` thigh pointing backward-down. It is a
  right-handed rotation about the body's +y (left) axis.
* ``q2`` (elbow) is the shank's angle relative to the thigh, positive when the shank
  turns counter-clockwise (seen from the left) from the thigh's extension, i.e. a
  rotation about -y. ``q2 = 0`` is the straight leg.

So ``foot = L1 (cos q1, -sin q1) + L2 (cos(q1 - q2), -sin(q1 - q2))``. Front and back legs
use the same convention. Under it the paper's final design (Eq. 5) keeps the stance foot
on the plane 200 mm below the shoulder and the coupled swing foot above it in both
phases (``tests/test_kinematics.py``, ``python -m rwd_env.experiments.gait_figures``).
"""

from __future__ import annotations

import numpy as np

from rwd_env.params import LEG_LINK_LENGTH

L_THIGH = LEG_LINK_LENGTH
L_SHANK = LEG_LINK_LENGTH
BRANCHES = (1, -1)  # sign of q2: +1 and -1 elbow branches


def _finite(name: str, a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a!r}")
    return a


PAPER_LENGTHS = (L_THIGH, L_SHANK)  # m, (thigh, shank) of the paper's leg


def leg_lengths(lengths) -> tuple[float, float]:
    """(thigh, shank) m as floats; ``None`` is the paper's leg. ValueError unless both are
    finite and > 0."""
    if lengths is None:
        return PAPER_LENGTHS
    try:
        l1, l2 = (float(x) for x in lengths)
    except (TypeError, ValueError):
        raise ValueError(f"leg lengths must be (thigh, shank) in m, got {lengths!r}") from None
    if not (np.isfinite(l1) and np.isfinite(l2) and l1 > 0 and l2 > 0):
        raise ValueError(f"leg lengths must be finite and > 0 m, got {lengths!r}")
    return l1, l2


def fk(q: np.ndarray, lengths=None) -> np.ndarray:
    """Foot (x, z) in m relative to the shoulder axis for joint angles q (..., 2) in rad;
    ``lengths`` (thigh, shank) m, default the paper's."""
    q = _finite("q", q)
    if q.shape[-1] != 2:
        raise ValueError(f"q must have shape (..., 2), got {q.shape}")
    l1, l2 = leg_lengths(lengths)
    q1, q2 = q[..., 0], q[..., 1]
    x = l1 * np.cos(q1) + l2 * np.cos(q1 - q2)
    z = -l1 * np.sin(q1) - l2 * np.sin(q1 - q2)
    return np.stack([x, z], axis=-1)


def knee_position(q: np.ndarray, lengths=None) -> np.ndarray:
    """Knee (x, z) in m for joint angles q (..., 2)."""
    q = _finite("q", q)
    l1 = leg_lengths(lengths)[0]
    return np.stack([l1 * np.cos(q[..., 0]), -l1 * np.sin(q[..., 0])], axis=-1)


def ik(foot: np.ndarray, branch: int = 1, lengths=None) -> np.ndarray:
    """Joint angles (..., 2) placing the foot at (..., 2) = (x, z) m; branch = sign of q2;
    ``lengths`` (thigh, shank) m, default the paper's.

    Raises ValueError if any target is outside the annulus the leg can reach.
    """
    l1, l2 = leg_lengths(lengths)
    p = _finite("foot", foot)
    if p.shape[-1] != 2:
        raise ValueError(f"foot must have shape (..., 2), got {p.shape}")
    if branch not in BRANCHES:
        raise ValueError(f"branch must be +1 or -1, got {branch!r}")
    x, z = p[..., 0], p[..., 1]
    r2 = x * x + z * z
    reach_max = l1 + l2
    reach_min = abs(l1 - l2)
    r = np.sqrt(r2)
    bad = (r > reach_max + 1e-12) | (r < reach_min - 1e-12)
    if np.any(bad):
        worst = p.reshape(-1, 2)[np.argmax(bad.reshape(-1))]
        raise ValueError(
            f"foot target {worst.tolist()} m is unreachable: distance "
            f"{float(np.hypot(*worst)):.4f} m from the shoulder, accepted "
            f"[{reach_min:.3f}, {reach_max:.3f}] m"
        )
    c2 = np.clip((r2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
    q2 = branch * np.arccos(c2)
    beta = np.arctan2(-z, x)  # foot direction below the forward horizontal
    q1 = beta + np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return np.stack([q1, q2], axis=-1)


def check_jacobian(G: np.ndarray, name: str = "G", tol: float = 1e-9) -> np.ndarray:
    """Return G (2x2, m/rad) as an array, raising ValueError if malformed or singular."""
    G = _finite(name, G)
    if G.shape != (2, 2):
        raise ValueError(f"{name} must be 2x2, got shape {G.shape}")
    scale = max(np.abs(G).max(), 1e-300)
    if abs(np.linalg.det(G)) <= tol * scale * scale:
        raise ValueError(f"{name} = {G.tolist()} is singular (det = {np.linalg.det(G):.3g})")
    return G


def wire_displacement(G: np.ndarray, q: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """Eq. 1: l = G (q - q0), m, for q (..., 2) rad."""
    G = _finite("G", G)
    return (_finite("q", q) - _finite("q0", q0)) @ G.T


def joint_angles(G: np.ndarray, l: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """Inverse of Eq. 1: q = q0 + G^-1 l, for l (..., 2) m."""
    G = check_jacobian(G)
    return _finite("q0", q0) + _finite("l", l) @ np.linalg.inv(G).T


def couple(
    q_src: np.ndarray,
    G_src: np.ndarray,
    q0_src: np.ndarray,
    G_dst: np.ndarray,
    q0_dst: np.ndarray,
) -> np.ndarray:
    """Eq. 2: joint angles of the other leg sharing the wire displacement of ``q_src``."""
    return joint_angles(G_dst, wire_displacement(G_src, q_src, q0_src), q0_dst)
