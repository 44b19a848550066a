"""Open-loop reproductions of the paper's experiments in the model.

    python -m rwd_env.experiments.reproduce midair --out results/model
    python -m rwd_env.experiments.reproduce floor --out results/model

Each writes a figure and a JSON of its numbers (with machine, seed and configuration).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
from dataclasses import asdict, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rwd_env import names  # noqa: E402
from rwd_env.envs.config import EnvConfig  # noqa: E402
from rwd_env.envs.wire_drive_env import RemoteWireDriveEnv  # noqa: E402
from rwd_env.evaluation import rollout  # noqa: E402
from rwd_env.gait import plan_gait  # noqa: E402
from rwd_env.params import (  # noqa: E402
    CONTROL_DT,
    GROUND_DEPTH,
    PhysicsParams,
    RandomizationRanges,
)

STIFF = {"wire_stiffness": 4.0e5, "servo_stiffness": 4.0e5}  # 20x nominal series stiffness


def tying_error_sample(seed: int) -> tuple[float, ...]:
    """A reproducible tying error (8 joints, rad) from the randomisation range."""
    iv = RandomizationRanges().tying_error
    return tuple(float(x) for x in np.random.default_rng(seed).uniform(iv.low, iv.high, 8))


def run_open_loop(variant: str, params: PhysicsParams, duration: float) -> dict:
    """The open loop (the env with a zero residual, ``rwd_env.evaluation.rollout``) of one
    robot on ``params``; time series (control-rate samples) from the env's info."""
    keys = ("feet", "planned_feet", "x_position", "y_position", "roll", "pitch", "yaw",
            "wire_tension", "swing_feet_on_floor", "swing_feet_planned")
    if variant == "floor":
        keys += ("tether_angles",)
    out = {k: [] for k in keys}

    def record(t, info, ended):
        for k in keys:
            out[k].append(np.array(info[k][0], copy=True))

    steps = int(round(duration / CONTROL_DT))
    r = rollout(EnvConfig(task=variant, physics=params), steps, params=[params],
                on_step=record)
    out = {k: np.asarray(v) for k, v in out.items()}
    out["t"] = CONTROL_DT * np.arange(1, len(out["roll"]) + 1)
    out["pos"] = np.stack([out["x_position"], out["y_position"]], axis=1)
    out["rpy"] = np.stack([out["roll"], out["pitch"], out["yaw"]], axis=1)
    if variant == "floor":
        out["rwd_start"] = np.asarray(r["reset_info"]["tether_angles"][0])
        out["rwd_end"] = out["tether_angles"][-1]
    return out


def _meta(params: PhysicsParams, seed: int | None, command: str) -> dict:
    return {"command": command, "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "seed": seed, "params": asdict(params)}


def midair(out: Path, seed: int = 0, cycles: int = 6) -> dict:
    """Midair replay: RMS foot error per leg, stiff/ideal vs nominal stretch + tying error."""
    plan = plan_gait()
    duration = cycles * plan.period
    cases = {
        "stiff_no_tying_error": replace(PhysicsParams(), **STIFF),
        "nominal_stretch_and_tying_error": replace(PhysicsParams(),
                                                   tying_error=tying_error_sample(seed)),
        "nominal_stretch_only": PhysicsParams(),
    }
    res, series = {}, {}
    for name, p in cases.items():
        r = run_open_loop("midair", p, duration)
        keep = r["t"] >= plan.period  # skip the first cycle's transient
        err = np.linalg.norm(r["feet"][keep] - r["planned_feet"][keep], axis=-1)  # (T, 4)
        res[name] = {
            "rms_foot_error_mm": dict(zip(names.LEGS, (np.sqrt((err**2).mean(0)) * 1e3)
                                          .round(2).tolist(), strict=True)),
            "max_wire_tension_N": float(r["wire_tension"].max()),
            "min_wire_tension_N": float(r["wire_tension"].min()),
            "tying_error_rad": list(p.tying_error),
        }
        series[name] = r
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for ax, (i, leg) in zip(axes.ravel(), enumerate(names.LEGS), strict=True):
        r0 = series["stiff_no_tying_error"]
        keep = r0["t"] >= plan.period
        ax.plot(r0["planned_feet"][keep, i, 0], r0["planned_feet"][keep, i, 1], "k--", lw=2,
                label="planned")
        for name, style in (("stiff_no_tying_error", "tab:green"),
                            ("nominal_stretch_and_tying_error", "tab:red")):
            r = series[name]
            ax.plot(r["feet"][keep, i, 0], r["feet"][keep, i, 1], color=style, lw=0.8,
                    label=f"{name} ({res[name]['rms_foot_error_mm'][leg]:.1f} mm RMS)")
        ax.axhline(-GROUND_DEPTH, color="brown", lw=0.8)
        ax.set_title(leg)
        ax.set_aspect("equal")
        ax.legend(fontsize=6)
    fig.suptitle("Midair: planned vs simulated foot paths (shoulder frame)")
    fig.tight_layout()
    fig.savefig(out / "midair.png", dpi=110)
    plt.close(fig)
    info = {**_meta(PhysicsParams(), seed, "python -m rwd_env.experiments.reproduce midair --out "
                    f"{out}"), "cycles": cycles, "period_s": plan.period, "cases": res}
    info.pop("params")
    (out / "midair.json").write_text(json.dumps(info, indent=2))
    return info


def _render_strip(params: PhysicsParams, out: Path, duration: float) -> str | None:
    """Ten frames of the open-loop floor walk (the env with a zero residual)."""
    try:
        import mujoco

        from rwd_env.model import torso_camera

        env = RemoteWireDriveEnv(EnvConfig(task="floor", physics=params))
        env.reset(seed=0)
        renderer = mujoco.Renderer(env.model, 240, 320)
        cam = torso_camera(env.model, 1.1, 120, -20)
        frames = []
        n = int(round(duration / CONTROL_DT))
        every = n // 10
        for k in range(n):
            env.step(np.zeros(env.act_dim))
            if k % every == every - 1:
                renderer.update_scene(env.data, cam)
                frames.append(renderer.render())
        renderer.close()
        import imageio.v3 as iio

        strip = np.concatenate([np.concatenate(frames[:5], 1), np.concatenate(frames[5:10], 1)])
        iio.imwrite(out / "floor_strip.png", strip)
        return "floor_strip.png"
    except Exception as e:  # rendering needs an OpenGL backend (MUJOCO_GL=egl/osmesa)
        print(f"rendering skipped: {e}")
        return None


def floor(out: Path, duration: float = 30.0, params: PhysicsParams | None = None,
          render: bool = True) -> dict:
    """30 s of open-loop walking from home: distance, drift, attitude, drag, tether."""
    p = params or PhysicsParams()
    r = run_open_loop("floor", p, duration)
    pos, rpy = r["pos"], r["rpy"]
    drag = r["swing_feet_on_floor"].sum() / max(r["swing_feet_planned"].sum(), 1)
    info = {
        **_meta(p, None, f"python -m rwd_env.experiments.reproduce floor --out {out}"),
        "duration_s": duration,
        "forward_distance_m": float(pos[-1, 0] - pos[0, 0]),
        "forward_speed_cm_s": float((pos[-1, 0] - pos[0, 0]) / duration * 100),
        "lateral_drift_m": float(pos[-1, 1] - pos[0, 1]),
        "final_yaw_rad": float(rpy[-1, 2]),
        "roll_rms_rad": float(np.sqrt((rpy[:, 0] ** 2).mean())),
        "pitch_rms_rad": float(np.sqrt((rpy[:, 1] ** 2).mean())),
        "swing_drag_fraction": float(drag),
        "max_wire_tension_N": float(r["wire_tension"].max()),
        "rwd_joint_angles_start_rad": r["rwd_start"].tolist(),
        "rwd_joint_angles_end_rad": r["rwd_end"].tolist(),
        "rwd_joints_changed_over_0.1_rad": int((np.abs(r["rwd_end"] - r["rwd_start"]) > 0.1)
                                               .sum()),
        "paper": {"forward_distance_m": 0.30, "duration_s": 30, "swing_feet": "dragging"},
    }
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    axes[0].plot(pos[:, 0], pos[:, 1])
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    axes[0].set_title("torso path (world)")
    axes[0].axis("equal")
    axes[1].plot(r["t"], rpy[:, 0], label="roll")
    axes[1].plot(r["t"], rpy[:, 1], label="pitch")
    axes[1].plot(r["t"], pos[:, 0], label="x [m]")
    axes[1].set_xlabel("t [s]")
    axes[1].legend()
    idx = np.arange(7)
    axes[2].bar(idx - 0.2, r["rwd_start"], 0.4, label="start")
    axes[2].bar(idx + 0.2, r["rwd_end"], 0.4, label="end")
    axes[2].set_xticks(idx, [f"j{i + 1}" for i in idx])
    axes[2].set_ylabel("rad")
    axes[2].set_title("RWD joint angles (Fig. rwd_config_change)")
    axes[2].legend()
    fig.tight_layout()
    fig.savefig(out / "floor.png", dpi=110)
    plt.close(fig)
    if render:
        info["image_strip"] = _render_strip(p, out, duration)
    (out / "floor.json").write_text(json.dumps(info, indent=2))
    return info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m rwd_env.experiments.reproduce", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment", choices=("midair", "floor"))
    ap.add_argument("--out", type=Path, default=Path("results/model"))
    ap.add_argument("--seed", type=int, default=0, help="tying-error draw for midair")
    ap.add_argument("--no-render", action="store_true", help="skip the floor image strip")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    if a.experiment == "midair":
        info = midair(a.out, a.seed)
        print(json.dumps(info["cases"], indent=1))
    else:
        info = floor(a.out, render=not a.no_render)
        print(json.dumps({k: v for k, v in info.items() if k != "params"}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
