"""How far the misses end, with and without ``--back-up``, ``--stop-behind`` and
``--switch-band`` (issue 28; reads the committed test walks, walks nothing).

    python results/goal_walk/back_up/misses.py --out results/goal_walk/back_up/test

Reads the stack's 300 test goal walks (``../wire_limit/test/hold/`` and
``../wire_limit/test/more/hold/``) and the same walks with ``--back-up 0.5`` (``test/`` and
``test/more/`` here) and with ``--stop-behind 0.03`` as well (``../stop_behind/test/`` and
``../stop_behind/test/more/``) and with ``--switch-band 0.35`` on top
(``../switch_band/test/`` and ``../switch_band/test/more/``) and counts, in each, the
robots that end within 3 cm, 3-6 cm, 6-10 cm and beyond 10 cm of their goal, with the
misses' mean distance and the farthest end. Writes ``<out>/misses.{md,json}``.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import numpy as np

from rwd_env.experiments.report import write_report

WALKS = {
    "the stack": ("results/goal_walk/wire_limit/test/hold/goal_walk.json",
                  "results/goal_walk/wire_limit/test/more/hold/goal_walk.json"),
    "with --back-up 0.5": ("results/goal_walk/back_up/test/goal_walk.json",
                           "results/goal_walk/back_up/test/more/goal_walk.json"),
    "with --back-up 0.5 --stop-behind 0.03": (
        "results/goal_walk/stop_behind/test/goal_walk.json",
        "results/goal_walk/stop_behind/test/more/goal_walk.json"),
    "with --back-up 0.5 --stop-behind 0.03 --switch-band 0.35": (
        "results/goal_walk/switch_band/test/goal_walk.json",
        "results/goal_walk/switch_band/test/more/goal_walk.json"),
}
BANDS_M = (0.0, 0.03, 0.06, 0.10, np.inf)


def misses(paths) -> dict:
    """The band counts (robots per ``BANDS_M`` band), the misses' mean and the largest end
    distance (m) over the walks ``paths``."""
    err = np.concatenate([[r["error_m"] for r in json.loads(Path(p).read_text())["robots"]]
                          for p in paths])
    # each band (lo, hi], the first [0, 3 cm]: within 3 cm as goal_walk counts it (<=)
    counts = [int(np.sum((err > lo) & (err <= hi)) if k else np.sum(err <= hi))
              for k, (lo, hi) in enumerate(zip(BANDS_M[:-1], BANDS_M[1:], strict=True))]
    far = err[err > BANDS_M[1]]
    return {"robots": len(err), "bands": counts,
            "miss_mean_m": float(far.mean()) if len(far) else None,
            "largest_m": float(err.max())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/back_up/test"))
    a = ap.parse_args(argv)
    res = {name: misses(paths) for name, paths in WALKS.items()}
    cmd = f"python results/goal_walk/back_up/misses.py --out {a.out}"
    src = "; ".join(f"{k}: " + ", ".join(f"`{p}`" for p in v) for k, v in WALKS.items())
    lines = [f"Regenerate: `{cmd}` (reads the committed walks; walks nothing)",
             f"Machine: {platform.platform()} (for reading; each walk names its own). "
             f"Robots by where they end against their goal; walks: {src}.", "",
             "| walks | robots | within 3 cm | 3-6 cm | 6-10 cm | beyond 10 cm | misses' mean "
             "[cm] | farthest [cm] |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name, r in res.items():
        b = r["bands"]
        mean = "" if r["miss_mean_m"] is None else f"{100 * r['miss_mean_m']:.1f}"
        lines.append(f"| {name} | {r['robots']} | {b[0]} | {b[1]} | {b[2]} | {b[3]} | {mean} | "
                     f"{100 * r['largest_m']:.1f} |")
    write_report(a.out, "misses", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "walks": WALKS,
                  "bands_m": [b if np.isfinite(b) else None for b in BANDS_M], "results": res})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
