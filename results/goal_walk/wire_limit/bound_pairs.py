"""One controller of a ``command_balance`` run paired against one of another run on the
same robots: the balance, the tracking, the speed, the chain's end and the tension, robot
by robot (walk − base, mean ± 95 % interval).

    python results/goal_walk/wire_limit/bound_pairs.py \
        results/goal_walk/wire_limit/test/balance_bound/command_balance.json \
        mpc_command_balance16_wire0.05 \
        results/goal_walk/balance_bound/command_balance.json mpc_command_balance16 \
        --out results/goal_walk/wire_limit/test/balance_bound

Writes ``<out>/bound_pairs.md``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np

from rwd_env.evaluation import mean_ci
from rwd_env.params import CONTROL_DT

SCRIPT = "results/goal_walk/wire_limit/bound_pairs.py"
FIGURES = (("roll_rms_rad", "roll RMS [rad]", 1.0),
           ("pitch_rms_rad", "pitch RMS [rad]", 1.0),
           ("drag_fraction", "swing-drag [fraction of the swing]", 1.0),
           ("forward_error", "forward-speed RMS error [of the range]", 1.0),
           ("yaw_error", "yaw-rate RMS error [of the range]", 1.0),
           ("free_speed_cm_s", "speed along the start heading [cm/s]", 1.0),
           ("tether_end", "reached the chain's end [share]", 1.0),
           ("steps", "walk [s]", CONTROL_DT),
           ("peak_tension_N", "highest wire tension [N]", 1.0))


def episodes(path: Path, name: str) -> list[dict]:
    """``name``'s episodes in the ``command_balance.json`` at ``path``."""
    pe = json.loads(path.read_text())["per_episode"]
    if name not in pe:
        raise ValueError(f"{path} has no controller {name!r} (it has {sorted(pe)})")
    return pe[name]


def pairs(walk: list[dict], base: list[dict]) -> list[tuple[str, float, float, tuple]]:
    """(label, walk's mean, base's mean, (paired mean, 95 % half-width)) per figure; the
    two must be on the same seeds, in the same order."""
    ws, bs = [e["seed"] for e in walk], [e["seed"] for e in base]
    if ws != bs:
        raise ValueError(f"the two walks are on different robots (seeds {ws[:3]}... and "
                         f"{bs[:3]}...): a pair needs the same ones")
    out = []
    for key, label, scale in FIGURES:
        w = scale * np.array([e[key] for e in walk], dtype=float)
        b = scale * np.array([e[key] for e in base], dtype=float)
        out.append((label, float(w.mean()), float(b.mean()), mean_ci(w - b)))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("walk", type=Path, help="a command_balance.json")
    ap.add_argument("walk_name", help="its controller")
    ap.add_argument("base", type=Path, help="the command_balance.json to pair against")
    ap.add_argument("base_name", help="its controller")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    try:
        walk = episodes(a.walk, a.walk_name)
        rows = pairs(walk, episodes(a.base, a.base_name))
    except (ValueError, OSError) as e:
        ap.error(str(e))
    seeds = [e["seed"] for e in walk]
    cmd = (f"python {SCRIPT} {a.walk} {a.walk_name} {a.base} {a.base_name} --out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {platform.platform()} (reads the two runs' JSON; each names its own "
             f"command and machine). {len(seeds)} robots (env seeds {seeds[0]}..{seeds[-1]}) "
             f"in both; walk − base on each robot, mean ± 95 % interval.", "",
             f"| figure | `{a.walk_name}` | `{a.base_name}` | walk − base (paired) |",
             "|---|---:|---:|---:|"]
    for label, w, b, (m, h) in rows:
        lines.append(f"| {label} | {w:.3f} | {b:.3f} | {m:+.3f} ± {h:.3f} |")
    table = "\n".join(lines)
    print(table)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "bound_pairs.md").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
