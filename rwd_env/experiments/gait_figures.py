"""Figures and numbers of the gait pipeline.

    python -m rwd_env.experiments.gait_figures --plot results/gait
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rwd_env import kinematics as kin  # noqa: E402
from rwd_env.gait import (  # noqa: E402
    MM,
    PAPER_FINAL_DESIGN,
    PAPER_OPTIMISED_DESIGN,
    FootPathParams,
    TimingParams,
    eq3_cost,
    insert_time,
    optimise_design,
    plan_gait,
    stance_halves,
    swing_clearance,
    target_foot_paths,
    target_joint_sequences,
)
from rwd_env.params import (  # noqa: E402
    RWD_EFFICIENCY_MAX,
    RWD_EFFICIENCY_MIN,
    TSM_FRICTION_MAX,
    TSM_FRICTION_MIN,
)


def _leg(ax, q, color, alpha=1.0, lw=2.0):
    knee, foot = kin.knee_position(q), kin.fk(q)
    ax.plot([0, knee[0], foot[0]], [0, knee[1], foot[1]], "-o", color=color, alpha=alpha, lw=lw,
            ms=3)


def fig_convention(out: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.5))
    for ax, (name, q) in zip(axes, (("front leg at q0^f", PAPER_FINAL_DESIGN.q0_front),
                                    ("back leg at q0^b", PAPER_FINAL_DESIGN.q0_back)),
                             strict=True):
        _leg(ax, q, "k")
        ax.axhline(-0.2, color="brown", lw=1)
        ax.annotate("", xy=(0.06, 0), xytext=(0, 0), arrowprops={"arrowstyle": "->"})
        ax.text(0.062, 0.003, "x (forward)")
        a = np.linspace(0, q[0], 30)
        ax.plot(0.04 * np.cos(a), -0.04 * np.sin(a), "b")
        ax.text(0.03 * np.cos(q[0] / 2), -0.05 * np.sin(q[0] / 2), f"q1={q[0]:.2f}", color="b")
        knee = kin.knee_position(q)
        ext = np.linspace(q[0], q[0] - q[1], 30)
        ax.plot(knee[0] + 0.03 * np.cos(ext), knee[1] - 0.03 * np.sin(ext), "r")
        ax.text(knee[0] + 0.01, knee[1] + 0.01, f"q2={q[1]:.2f}", color="r")
        ax.set_title(name)
        ax.set_aspect("equal")
        ax.set_xlim(-0.26, 0.2)
        ax.set_ylim(-0.23, 0.08)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
    fig.suptitle("Convention (seen from the left): q1 = thigh angle below forward, clockwise;\n"
                 "q2 = shank relative to thigh, counter-clockwise; ground 200 mm below")
    fig.tight_layout()
    fig.savefig(out / "convention.png", dpi=110)
    plt.close(fig)


def fig_target_joint_seq(p: FootPathParams, out: Path) -> None:
    Qf, Qb = target_joint_sequences(p)
    ff, fb = target_foot_paths(p)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    axes[0].plot(ff[:, 0], ff[:, 1], ".-", label="front (stance, swing)")
    axes[0].plot(fb[:, 0], fb[:, 1], ".--", label="back (swing, stance)")
    axes[0].axhline(p.ground_z, color="brown")
    axes[0].set_aspect("equal")
    axes[0].set_title("target comb foot path")
    axes[0].legend(fontsize=8)
    i = np.arange(len(Qf))
    for j, name in enumerate(("shoulder q1", "elbow q2")):
        axes[1].plot(i, Qf[:, j], label=f"Q^f {name}")
        axes[1].plot(i, Qb[:, j], "--", label=f"Q^b {name}")
    axes[1].axvline(p.n_samples, color="gray", lw=0.8)
    axes[1].set_xlabel("sample i (N swing + N stance, complementary)")
    axes[1].set_ylabel("rad")
    axes[1].set_title("target joint sequences")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "target_joint_seq.png", dpi=110)
    plt.close(fig)


def fig_traj_optimize(p: FootPathParams, opt, out: Path) -> None:
    ff, fb = target_foot_paths(p)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, design, title in ((axes[0], opt.design, "our Eq. 3 optimum"),
                              (axes[1], PAPER_FINAL_DESIGN, "paper's final design (Eq. 5)")):
        s = stance_halves(design, p)
        ax.plot(ff[:, 0], ff[:, 1], "k:", label="target")
        ax.plot(s.foot_front[:, 0], s.foot_front[:, 1], label="front")
        ax.plot(s.foot_back[:, 0], s.foot_back[:, 1], label="back")
        ax.axhline(p.ground_z, color="brown")
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xlabel("x [m]")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "traj_optimize.png", dpi=110)
    plt.close(fig)


def fig_links_and_trajectory(p: FootPathParams, out: Path) -> None:
    s = stance_halves(PAPER_FINAL_DESIGN, p)
    n = p.n_samples
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5))
    for ax, sl, title in ((axes[0], slice(0, n), "front leg in stance"),
                          (axes[1], slice(n, 2 * n), "back leg in stance")):
        for k in range(sl.start, sl.stop, max(1, n // 5)):
            _leg(ax, s.q_front[k], "tab:blue", 0.35, 1.2)
            _leg(ax, s.q_back[k], "tab:orange", 0.35, 1.2)
        ax.plot(s.foot_front[sl, 0], s.foot_front[sl, 1], "tab:blue", lw=2.5, label="front foot")
        ax.plot(s.foot_back[sl, 0], s.foot_back[sl, 1], "tab:orange", lw=2.5, label="back foot")
        ax.axhline(p.ground_z, color="brown", label="ground (200 mm)")
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xlabel("x [m] (each leg's shoulder at 0)")
        ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / "links_and_trajectory.png", dpi=110)
    plt.close(fig)


def fig_system(p: FootPathParams, out: Path) -> None:
    s = stance_halves(PAPER_FINAL_DESIGN, p)
    tp = TimingParams()
    d = insert_time(s.wire, tp, p.n_samples)
    plan = plan_gait()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    i = np.arange(len(s.wire))
    for j in range(2):
        axes[0].plot(i, s.wire[:, j] / MM, ".-", label=f"left_{j + 1}")
    axes[0].set_xlabel("sample")
    axes[0].set_ylabel("wire displacement l [mm]")
    axes[0].set_title("before time insertion")
    tk = np.concatenate([[0], np.cumsum(d)[:-1]])
    td = np.linspace(0, plan.period, 2000)
    wl = plan.wire_length_at(td)
    for j in range(2):
        axes[1].plot(plan.t, plan.wire_lengths[:, j] / MM, "o", ms=3, label=f"knots {j + 1}")
        axes[1].plot(td, wl[:, j] / MM, "-", lw=1, label=f"spline {j + 1}")
    axes[1].plot(tk, np.full_like(tk, axes[1].get_ylim()[0]), "|k", ms=6)
    axes[1].set_xlabel("t [s]")
    axes[1].set_title(f"after time insertion + periodic spline (T = {plan.period:.2f} s)")
    axes[1].legend(fontsize=7)
    v = plan.wire_velocity_at(td) / tp.drum_radius
    for j, name in enumerate(plan.wire_names):
        axes[2].plot(td, v[:, j], lw=1, label=name)
    axes[2].axhline(tp.drum_speed_limit, color="r", ls="--", label="limit")
    axes[2].axhline(-tp.drum_speed_limit, color="r", ls="--")
    axes[2].set_xlabel("t [s]")
    axes[2].set_ylabel("drum speed [rad/s]")
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "system.png", dpi=110)
    plt.close(fig)


def fig_efficiency(out: Path) -> None:
    theta = np.linspace(0, 4 * np.pi, 200)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.fill_between(theta, RWD_EFFICIENCY_MIN, RWD_EFFICIENCY_MAX, alpha=0.4,
                    label="serial decoupled joints (0.98^14 - 0.99^14)")
    ax.fill_between(theta, np.exp(-TSM_FRICTION_MAX * theta), np.exp(-TSM_FRICTION_MIN * theta),
                    alpha=0.4, label="tendon sheath e^(-mu theta), mu 0.04-0.2")
    ax.set_xlabel("cumulative bending angle theta [rad]")
    ax.set_ylabel("transmission efficiency")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "efficiency_graph.png", dpi=110)
    plt.close(fig)


def summary(p: FootPathParams) -> dict:
    """Numbers for the closing note and ``gait.json``."""
    s = stance_halves(PAPER_FINAL_DESIGN, p)
    plan = plan_gait(foot_path=p)
    opt = optimise_design(p)
    opt40 = optimise_design(p, diag_fixed=40.0)
    Qf, Qb = target_joint_sequences(p)
    paper = PAPER_OPTIMISED_DESIGN
    def g_distance(d):
        """Frobenius distance (mm/rad) of both G to the paper's, up to Eq. 3's symmetry:
        flipping the sign of both G^f and G^b leaves cost and constraints unchanged."""
        return min(float(np.sqrt(np.sum((sg * d.G_front - paper.G_front) ** 2)
                                 + np.sum((sg * d.G_back - paper.G_back) ** 2)) / MM)
                   for sg in (1.0, -1.0))

    dist, dist40 = g_distance(opt.design), g_distance(opt40.design)
    stance_err = max(np.abs(s.foot_front[s.front_in_stance, 1] - p.ground_z).max(),
                     np.abs(s.foot_back[~s.front_in_stance, 1] - p.ground_z).max())
    td = np.linspace(0, plan.period, 20001)
    return {
        "command": "python -m rwd_env.experiments.gait_figures --plot results/gait",
        "machine": platform.platform(),
        "convention": "q1: thigh angle below the forward horizontal (rotation about +y); "
                      "q2: shank relative to thigh (rotation about -y); both legs alike; "
                      "IK elbow branch q2 > 0 on both legs",
        "foot_path": {k: getattr(p, k) for k in p.__dataclass_fields__},
        "final_design": PAPER_FINAL_DESIGN.to_dict(),
        "stance_foot_max_error_m": float(stance_err),
        "min_swing_clearance_m": dict(zip(("front", "back"), swing_clearance(s, p), strict=True)),
        "period_s_at_walking_scale_1": plan.period,
        "max_drum_speed_rad_s": float(np.abs(plan.wire_velocity_at(td)).max()
                                      / TimingParams().drum_radius),
        "wire_range_m": [plan.wire_lengths.min(0).tolist(), plan.wire_lengths.max(0).tolist()],
        "optimiser": {
            "G_front_mm_per_rad": (opt.design.G_front / MM).tolist(),
            "G_back_mm_per_rad": (opt.design.G_back / MM).tolist(),
            "q0_front": opt.design.q0_front.tolist(),
            "q0_back": opt.design.q0_back.tolist(),
            "cost_mm2": opt.cost_mm2,
            "constraints": opt.constraint_values,
            "distance_to_paper_G_mm_per_rad": dist,
        },
        "optimiser_with_diag_fixed_40": {
            "G_front_mm_per_rad": (opt40.design.G_front / MM).tolist(),
            "G_back_mm_per_rad": (opt40.design.G_back / MM).tolist(),
            "cost_mm2": opt40.cost_mm2,
            "distance_to_paper_G_mm_per_rad": dist40,
        },
        "paper_optimum_cost_mm2_own_q0": eq3_cost(paper.G_front / MM, paper.G_back / MM,
                                                  paper.q0_front, paper.q0_back, Qf, Qb),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m rwd_env.experiments.gait_figures", description=__doc__)
    ap.add_argument("--plot", type=Path, default=Path("results/gait"),
                    help="output folder for the figures and gait.json")
    args = ap.parse_args(argv)
    out = args.plot
    out.mkdir(parents=True, exist_ok=True)
    p = FootPathParams()
    info = summary(p)
    fig_convention(out)
    fig_target_joint_seq(p, out)
    fig_traj_optimize(p, optimise_design(p), out)
    fig_links_and_trajectory(p, out)
    fig_system(p, out)
    fig_efficiency(out)
    (out / "gait.json").write_text(json.dumps(info, indent=2))
    print(json.dumps({k: info[k] for k in ("min_swing_clearance_m",
                                           "period_s_at_walking_scale_1",
                                           "stance_foot_max_error_m")}, indent=2))
    print(f"wrote figures and gait.json to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
