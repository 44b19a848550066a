"""Helpers shared by several test modules (not tests themselves)."""

from __future__ import annotations

import mujoco
import numpy as np


def model_arrays(m: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Copies of every array field of ``m``, by name (for comparing two models field by
    field)."""
    out = {}
    for name in dir(m):
        if name.startswith("_"):
            continue
        try:
            v = getattr(m, name)
        except Exception:  # noqa: BLE001  (properties that need arguments)
            continue
        if isinstance(v, np.ndarray):
            out[name] = v.copy()
    return out
