"""The open-loop walk against the paper's report, over many physics at once.

    python -m rwd_env.experiments.calibration sensitivity --out results/model

``open_loop_walks`` replays the paper's open-loop plan on N robots in one batch, robot i
on ``params[i]`` (``rwd_env.evaluation.rollout``: the env with a zero residual, which is
the open loop exactly), and measures each walk as the paper reports its floor experiment:
progress along the start heading in 30 s (paper: about 30 cm), lateral offset, heading
change, swing feet on the floor, how far each tether joint moved, attitude, falls.

``sensitivity`` sweeps each uncertain parameter of ``PhysicsParams`` over its physically
argued range (``CALIBRATION_RANGES`` in ``rwd_env.params``), the others nominal, and draws
the 30 s progress against each (``results/model/sensitivity.{png,json}``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from rwd_env.envs.config import EnvConfig
from rwd_env.evaluation import rollout
from rwd_env.params import CALIBRATION_RANGES, CONTROL_DT, PhysicsParams
from rwd_env.tether import DEFAULT_LAYOUT, fitted_layout, get_layout

PAPER_PROGRESS_M = 0.30  # m in 30 s on the floor [paper, Sec. IV]
ACCEPT_PROGRESS_M = (0.21, 0.39)  # the accepted band around it (issue: calibration)
TETHER_CHANGE_RAD = 0.2  # a tether joint "changed configuration" beyond this


def open_loop_walks(params: list[PhysicsParams], duration: float = 30.0,
                    nthread: int | None = None, tether_layout: str = DEFAULT_LAYOUT) -> dict:
    """The open loop on the floor, robot i on ``params[i]``, measured from the env's info
    by ``rwd_env.evaluation``; (N,)-arrays of measures. A walk ends where it fails (flips,
    the torso on the floor, a wire at its limit)."""
    steps = int(round(duration / CONTROL_DT))
    # robots whose joint range cannot hold the layout's start lie on it scaled into their
    # range (rwd_env.tether.fitted_layout); one batch per lay
    lays = [fitted_layout(get_layout(tether_layout), p.rwd_joint_range).name for p in params]
    eps: list = [None] * len(params)
    for lay in dict.fromkeys(lays):
        idx = [i for i, n in enumerate(lays) if n == lay]
        # the paper's 30 s walk: the episode runs on past the chain's end (no truncation)
        config = EnvConfig(task="floor", physics=params[idx[0]], tether_layout=lay,
                           tether_taut_slack=0.0)
        for i, e in zip(idx, rollout(config, steps, params=[params[i] for i in idx],
                                     num_threads=nthread)["episodes"], strict=True):
            eps[i] = e

    def col(key):
        return np.array([e[key] for e in eps])

    change = col("tether_end_change_rad")
    return {
        "progress_m": col("progress_m"),
        "lateral_m": col("lateral_m"),
        "heading_change_rad": col("heading_change_rad"),
        "swing_drag_fraction": col("drag_fraction"),
        "roll_rms_rad": col("roll_rms_rad"),
        "pitch_rms_rad": col("pitch_rms_rad"),
        "tether_joints_changed": (change > TETHER_CHANGE_RAD).sum(axis=1),
        "tether_max_change_rad": col("tether_max_change_rad"),
        "max_tension_N": col("peak_tension_N"),
        "flipped": col("fell").astype(bool) & ~col("sim_error").astype(bool),
        "failed": col("sim_error").astype(bool),
    }


def sensitivity(out: Path, base: PhysicsParams | None = None, points: int = 9,
                duration: float = 30.0) -> dict:
    """30 s open-loop progress against each parameter in ``CALIBRATION_RANGES``."""
    base = base or PhysicsParams()
    cases, labels = [base], [("nominal", float("nan"))]
    for name, iv in CALIBRATION_RANGES.items():
        for v in np.linspace(iv.low, iv.high, points):
            cases.append(replace(base, **{name: float(v)}))
            labels.append((name, float(v)))
    t0 = time.time()
    r = open_loop_walks(cases, duration)
    wall = time.time() - t0
    res: dict = {"nominal": {k: _jsonable(v[0]) for k, v in r.items()}, "sweeps": {}}
    for name in CALIBRATION_RANGES:
        idx = [i for i, (n, _) in enumerate(labels) if n == name]
        res["sweeps"][name] = {"values": [labels[i][1] for i in idx],
                               "nominal_value": getattr(base, name),
                               **{k: [_jsonable(r[k][i]) for i in idx]
                                  for k in ("progress_m", "lateral_m", "swing_drag_fraction",
                                            "tether_joints_changed", "flipped", "failed")}}
    _plot_sensitivity(out / "sensitivity.png", res, duration)
    info = {"command": f"python -m rwd_env.experiments.calibration sensitivity --out {out}",
            "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "duration_s": duration, "points_per_parameter": points, "wall_time_s": wall,
            "base_params": asdict(base), **res}
    (out / "sensitivity.json").write_text(json.dumps(info, indent=2))
    return info


def _jsonable(v):
    v = np.asarray(v)
    return v.tolist() if v.ndim else v.item()


def _plot_sensitivity(path: Path, res: dict, duration: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweeps = res["sweeps"]
    cols = 3
    rows = -(-len(sweeps) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False)
    for ax, (name, s) in zip(axes.ravel(), sweeps.items(), strict=False):
        x = np.array(s["values"])
        y = np.array(s["progress_m"]) * 100
        bad = np.array(s["flipped"]) | np.array(s["failed"])
        ax.axhspan(ACCEPT_PROGRESS_M[0] * 100, ACCEPT_PROGRESS_M[1] * 100, color="tab:green",
                   alpha=0.15, label="accepted 21-39 cm")
        ax.axhline(PAPER_PROGRESS_M * 100, color="tab:green", lw=1, label="paper 30 cm")
        ax.plot(x, y, "o-", color="tab:blue", label="progress")
        ax.plot(x[bad], y[bad], "x", color="tab:red", ms=10, label="flipped / failed")
        ax.axvline(s["nominal_value"], color="k", ls="--", lw=0.8, label="nominal")
        ax.set_xlabel(name)
        ax.set_ylabel(f"progress in {duration:.0f} s [cm]")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(sweeps):]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Open-loop floor walk: sensitivity to each uncertain parameter "
                 "(others nominal)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m rwd_env.experiments.calibration", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=("sensitivity",))
    ap.add_argument("--out", type=Path, default=Path("results/model"))
    ap.add_argument("--points", type=int, default=9, help="values per parameter")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    info = sensitivity(a.out, points=a.points)
    print(json.dumps(info["nominal"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
