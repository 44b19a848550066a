"""Would another tether link count walk better? The paper's robot on chains of N links.

    python -m rwd_env.experiments.chain_links --counts 5 6 8 9 10 11 12 --robots 100 \
        --out results/design/chain

For each link count (``RobotDesign.tether_link_count``; every other field the paper's):
whether ``rwd_env.design.build`` takes it (a refusal is reported with its reason), the
chain's walking room, its mass, and its open loop against the paper's 7-link chain's on
the same randomised test robots, paired (mean difference with its 95 % interval and the
ratio of the means) on every floor figure. Writes ``chain_links.{md,json}``,
``chain_links.png`` (each chain's start lay from above, and the paired ratios) and
``chain_links_walks.png`` (each chain's open loop on the nominal robot at 0, 1.6, 3.2
and 4.8 s, one fixed camera; needs ``MUJOCO_GL=egl`` or ``osmesa``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from rwd_env.design import RobotDesign, build
from rwd_env.evaluation import TEST_SEED, paired
from rwd_env.experiments.design_search import TENSION_LIMIT_N, score
from rwd_env.experiments.report import machine
from rwd_env.tether import is_yaw, link_names

KEYS = ("free_speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction",
        "abs_lateral_m", "heading_error_rad", "fell", "peak_tension_N")


def chain_lay(model) -> np.ndarray:
    """(n + 1, 2) m: each link's start (link 1's at the motor unit's outlet) and the
    torso, from above, at the home pose."""
    import mujoco

    d = mujoco.MjData(model)
    d.qpos[:] = model.key_qpos[0]
    mujoco.mj_kinematics(model, d)
    bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b)
              for b in (*link_names(model), "torso")]
    return d.xpos[bodies, :2].copy()


def run(counts, robots: int, seed0: int, out: Path) -> dict:
    seeds = range(seed0, seed0 + robots)
    t0 = time.perf_counter()
    base = score(RobotDesign(), seeds, num_threads=None)
    rows = []
    for n in [7, *sorted(set(counts) - {7})]:
        design = RobotDesign(tether_link_count=n)
        row = {"links": n}
        try:
            built = build(design)
        except ValueError as e:
            row["refused"] = str(e)
            rows.append(row)
            continue
        m = built.floor
        yaw = is_yaw(m)
        row.update(axes="".join("z" if y else "y" for y in yaw),
                   walking_room_m=built.walking_room,
                   chain_mass_kg=float(sum(m.body_mass[m.body(b).id] for b in link_names(m))),
                   lay=chain_lay(m).tolist())
        r = base if n == 7 else score(design, seeds, num_threads=None)
        row["means"] = {k: float(np.mean([e[k] for e in r["episodes"]])) for k in KEYS}
        row["robots_over_120N"] = int(sum(e["peak_tension_N"] > TENSION_LIMIT_N
                                          for e in r["episodes"]))
        if n != 7:
            row["paired"] = {k: paired(r["episodes"], base["episodes"], k) for k in KEYS}
        rows.append(row)
    cmd = ("MUJOCO_GL=egl python -m rwd_env.experiments.chain_links --counts "
           + " ".join(str(c) for c in counts) + f" --robots {robots} --out {out}")
    res = {"command": cmd, "seeds": f"test {seed0}..{seed0 + robots - 1}",
           "machine": machine(),
           "paper_walking_room_m": rows[0]["walking_room_m"], "counts": rows,
           "wall_s": time.perf_counter() - t0}
    out.mkdir(parents=True, exist_ok=True)
    (out / "chain_links.json").write_text(json.dumps(res, indent=1) + "\n")
    (out / "chain_links.md").write_text(report(res))
    figure(res, out / "chain_links.png")
    walks(res, out / "chain_links_walks.png")
    return res


WALK_FRAMES_S = (0.0, 1.6, 3.2, 4.8)


def walks(res: dict, path: Path) -> None:
    """Each built chain's open loop on the nominal robot, frames at ``WALK_FRAMES_S``
    from one fixed camera, a row per chain; or a printed reason (no OpenGL)."""
    try:
        import gymnasium as gym
        import mujoco
        from PIL import Image, ImageDraw

        import rwd_env  # noqa: F401

        rows = []
        for r in (r for r in res["counts"] if "lay" in r):
            env = gym.make("RemoteWireDrive-v0", design={"tether_link_count": r["links"]})
            env = env.unwrapped
            env.reset(seed=0)
            ren = mujoco.Renderer(env.model, 240, 320)
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = [-0.45, 0.0, 0.1]
            cam.distance, cam.azimuth, cam.elevation = 1.7, 200, -35
            steps = {round(t / env.core.config.control_dt) for t in WALK_FRAMES_S}
            frames, k, done = [], 0, False
            while len(frames) < len(steps):
                if k in steps:
                    ren.update_scene(env.data, cam)
                    frames.append(ren.render())
                if not done:
                    *_, term, trunc, _ = env.step(np.zeros(env.act_dim, np.float32))
                    done = term or trunc  # a fallen robot stays as it fell
                k += 1
            ren.close()
            img = Image.fromarray(np.concatenate(frames, axis=1))
            ImageDraw.Draw(img).text((6, 6), f"{r['links']} links", fill=(0, 0, 0))
            rows.append(np.asarray(img))
        Image.fromarray(np.concatenate(rows, axis=0)).save(path)
    except Exception as e:  # rendering needs EGL/OSMesa
        print(f"walks figure skipped: {e}")


def report(res: dict) -> str:
    lines = ["# The paper's robot on tether chains of other link counts", "",
             f"Regenerate: `{res['command']}` ({res['machine']}; {res['wall_s']:.0f} s). "
             f"Randomised physics on the {res['seeds']} seeds, the same for every chain; the "
             "floor task's episode (30 s or the chain straight); the open loop. Every "
             "field but `tether_link_count` is the paper's. Another count's joint axes are "
             "the paper's z y y z z y z read from the torso end, repeated and cut, and its "
             "start lay is the default S-curve carried over (`rwd_env.tether.tether_axes`, "
             "`layout_for`): our rule, as the paper built one chain only.", "",
             "| links | axes | room [m] | chain [kg] | speed [cm/s] | roll | pitch | drag | "
             "\\|lateral\\| | falls | > 120 N |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in res["counts"]:
        if "refused" in r:
            lines.append(f"| {r['links']} | refused: {r['refused']} |||||||||")
            continue
        m = r["means"]

        def cell(k, fmt, r=r):
            v = fmt.format(r["means"][k])
            if "paired" not in r:
                return v
            p = r["paired"][k]
            return (f"{v} ({p['ratio_of_means']:.2f}x, {p['diff_mean']:+.3g} ± "
                    f"{p['diff_ci95']:.2g})")

        lines.append(f"| {r['links']} | {r['axes']} | {r['walking_room_m']:.3f} | "
                     f"{r['chain_mass_kg']:.2f} | {cell('free_speed_cm_s', '{:.3f}')} | "
                     f"{cell('roll_rms_rad', '{:.4f}')} | {cell('pitch_rms_rad', '{:.4f}')} | "
                     f"{cell('drag_fraction', '{:.3f}')} | {cell('abs_lateral_m', '{:.4f}')} | "
                     f"{m['fell']:.2f} | {r['robots_over_120N']} |")
    lines += ["", "Each figure is the mean over the robots; in brackets, against the "
              "7-link chain on the same robots: the ratio of the means and the paired "
              "difference with its 95 % interval. roll and pitch are RMS in rad, drag the "
              "fraction of swing-foot steps on the floor, lateral in m where the walk ends, "
              "falls the fraction of robots that fell (a flip, the torso down).",
              ""]
    return "\n".join(lines)


def figure(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    built = [r for r in res["counts"] if "lay" in r]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    for r in built:
        p = np.array(r["lay"])
        ax.plot(p[:, 0], p[:, 1], "o-", ms=3, label=f"{r['links']} links")
    ax.plot(0, 0, "ks", ms=8, label="torso")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("start lay from above (outlet at the left end)")
    ax.legend(fontsize=7)
    figs = ("free_speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction")
    others = [r for r in built if "paired" in r]
    w = 0.8 / max(1, len(others))
    for i, r in enumerate(others):
        ratio = [r["paired"][k]["ratio_of_means"] for k in figs]
        bx.bar(np.arange(len(figs)) + i * w, ratio, w, label=f"{r['links']} links")
    bx.axhline(1.0, color="k", lw=0.8)
    bx.set_xticks(np.arange(len(figs)) + 0.4 - w / 2, ["speed", "roll", "pitch", "drag"])
    bx.set_ylabel("ratio to the 7-link chain")
    bx.set_title(f"open loop, {res['seeds']}")
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--counts", type=int, nargs="+", default=[5, 6, 8, 9, 10, 11, 12],
                    help="link counts to set against the paper's 7")
    ap.add_argument("--robots", type=int, default=100, help="randomised test robots")
    ap.add_argument("--seed", type=int, default=TEST_SEED, help="first test seed")
    ap.add_argument("--out", type=Path, default=Path("results/design/chain"))
    a = ap.parse_args(argv)
    if a.robots < 2:
        ap.error(f"--robots must be at least 2 (a paired interval), got {a.robots}")
    res = run(a.counts, a.robots, a.seed, a.out)
    print((a.out / "chain_links.md").read_text())
    return 0 if res else 1


if __name__ == "__main__":
    raise SystemExit(main())
