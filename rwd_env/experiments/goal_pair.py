"""Two goal walks of the same robots and goals, paired: what one controller changes.

    python -m rwd_env.experiments.goal_pair \
        --pair s11 runs/goal_s11/goal_walk.json results/goal_walk/floor_command/goal_walk.json \
        --out results/goal_walk/pair

Each ``--pair LABEL WALK BASE`` names two ``goal_walk.json`` files (``goal_walk --out``)
walked on the same env seeds to the same goals (checked: a seed or a goal that differs
is refused, naming it). Per pair, walk − base robot by robot, with the 95 % interval of
the mean difference (Student t over the robots): the share that ended within
``ARRIVED_M`` (in points), the share that came within it at some moment, the distance
at the end (cm) and the heading error at the end (rad, every robot). The speed along the
path is given for each walk as ``goal_walk`` gives it (the robots that came within
``ARRIVED_M``, not the same robots in both), not paired. ``--also-within CM`` adds the
share that ended within CM (paired, in points, ``ended_within_<CM>cm`` in the JSON): how
near the robots stop, which the share within ``ARRIVED_M`` does not tell (an operator that
stops them at the edge of that circle raises it and brings them no nearer). Writes
``<out>/goal_pair.{md,json}``.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import numpy as np

from rwd_env.evaluation import mean_ci
from rwd_env.experiments.goal_walk import summarise
from rwd_env.experiments.report import write_report
from rwd_env.operator import ARRIVED_M

GOAL_TOL_M = 1e-9  # goals stored to 0.1 mm; the same draw gives the same numbers


def load_walk(path: Path) -> list[dict]:
    """The robots of a goal walk's JSON; a clear error if it is not one."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such goal walk (expected <out>/goal_walk.json)")
    d = json.loads(path.read_text())
    rows = d.get("robots") if isinstance(d, dict) else None
    if not rows or not all(isinstance(r, dict) and {"seed", "goal", "error_m"} <= set(r)
                           for r in rows):
        raise ValueError(f"{path}: expected a goal walk's JSON with a 'robots' list of "
                         f"rows holding seed, goal and error_m")
    return rows


def check_same(walk: list[dict], base: list[dict]) -> None:
    """ValueError unless both walks hold the same robots (seeds, in order) sent to the
    same goals."""
    if len(walk) != len(base):
        raise ValueError(f"the walks hold {len(walk)} and {len(base)} robots: pair the "
                         f"same robots")
    for w, b in zip(walk, base, strict=True):
        if w["seed"] != b["seed"]:
            raise ValueError(f"robot seeds differ ({w['seed']} against {b['seed']}): pair "
                             f"walks of the same --seed and --robots")
        if np.max(np.abs(np.subtract(w["goal"], b["goal"]))) > GOAL_TOL_M:
            raise ValueError(f"robot {w['seed']}'s goals differ ({w['goal']} against "
                             f"{b['goal']}): pair walks of the same --goal-seed")


def within_key(cm: float) -> str:
    """The JSON key of the share that ended within ``cm`` (``--also-within``)."""
    return f"ended_within_{cm:g}cm"


def indicators(rows: list[dict], also_within: tuple[float, ...] = ()) -> dict[str, np.ndarray]:
    """Per robot: ended within ARRIVED_M (0/1), came within it (0/1), the distance at the
    end (cm), the heading error there (rad) and, per ``also_within`` distance (cm), ended
    within it (0/1)."""
    err = np.array([r["error_m"] for r in rows], dtype=float)
    out = {"ended_within": (err <= ARRIVED_M).astype(float),
           "came_within": np.array([r.get("time_s") is not None for r in rows], float),
           "error_cm": err * 100.0,
           "heading_error_rad": np.array([r["heading_error_rad"] for r in rows], float)}
    for cm in also_within:
        out[within_key(cm)] = (err * 100.0 <= cm).astype(float)
    return out


def pair(walk: list[dict], base: list[dict], also_within: tuple[float, ...] = ()) -> dict:
    """Walk − base on the same robots and goals: per figure the two means and the mean
    difference with its 95 % interval."""
    check_same(walk, base)
    for cm in also_within:
        if isinstance(cm, bool) or not (isinstance(cm, int | float) and np.isfinite(cm)
                                        and cm > 0):
            raise ValueError(f"--also-within must be a distance > 0 in cm, got {cm!r}")
    a, b = indicators(walk, also_within), indicators(base, also_within)
    out = {}
    for k in a:
        d, ci = mean_ci(a[k] - b[k])
        out[k] = {"walk": float(a[k].mean()), "base": float(b[k].mean()),
                  "diff_mean": d, "diff_ci95": ci}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.goal_pair",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pair", nargs=3, action="append", required=True,
                    metavar=("LABEL", "WALK", "BASE"),
                    help="a label and two goal_walk.json of the same robots and goals")
    ap.add_argument("--also-within", type=float, action="append", default=[], metavar="CM",
                    help="add the share that ended within CM cm (repeatable)")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    also = tuple(a.also_within)
    rows, lines = [], []
    try:
        for label, walk_path, base_path in a.pair:
            walk, base = load_walk(Path(walk_path)), load_walk(Path(base_path))
            p = pair(walk, base, also)
            sw, sb = summarise(walk), summarise(base)
            rows.append({"label": label, "walk": walk_path, "base": base_path,
                         "robots": len(walk), "seeds": [walk[0]["seed"], walk[-1]["seed"]],
                         "paired": p, "path_speed_cm_s": [sw["path_speed_cm_s"],
                                                          sb["path_speed_cm_s"]]})
    except ValueError as e:
        ap.error(str(e))
    cmd = ("python -m rwd_env.experiments.goal_pair "
           + " ".join(f"--pair {lab} {w} {b}" for lab, w, b in a.pair)
           + "".join(f" --also-within {cm:g}" for cm in also) + f" --out {a.out}")

    def cell(f: dict, scale: float = 1.0, fmt: str = ".1f") -> str:
        return (f"{f['walk'] * scale:{fmt}} / {f['base'] * scale:{fmt}}: "
                f"{f['diff_mean'] * scale:+{fmt}} ± {f['diff_ci95'] * scale:{fmt}}")

    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {platform.platform()} (reads the walks' JSON; each walk names its own "
             f"command and machine). Walk / base: walk − base on the same robots and goals, "
             f"mean ± 95 % interval over the robots.", "",
             f"| pair | robots (seeds) | ended within {ARRIVED_M * 100:.0f} cm [points] | "
             f"came within [points] | distance at the end [cm] | heading error at the end "
             f"[rad] | path speed, walk / base [cm/s] |"
             + "".join(f" ended within {cm:g} cm [points] |" for cm in also),
             "|---|---|---:|---:|---:|---:|---:|" + "---:|" * len(also)]
    for r in rows:
        p, (sw, sb) = r["paired"], r["path_speed_cm_s"]
        speed = " / ".join("-" if s is None else f"{s:.2f}" for s in (sw, sb))
        lines.append(f"| {r['label']} | {r['robots']} ({r['seeds'][0]}..{r['seeds'][1]}) | "
                     f"{cell(p['ended_within'], 100, '.0f')} | "
                     f"{cell(p['came_within'], 100, '.0f')} | {cell(p['error_cm'])} | "
                     f"{cell(p['heading_error_rad'], 1, '.3f')} | {speed} |"
                     + "".join(f" {cell(p[within_key(cm)], 100, '.0f')} |" for cm in also))
    lines += ["", "Walks (WALK, BASE): " + "; ".join(
        f"{r['label']}: `{r['walk']}`, `{r['base']}`" for r in rows) + "."]
    write_report(a.out, "goal_pair", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "pairs": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
