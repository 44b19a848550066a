"""Where goal walks fail: each walk's robots split by how far ahead their goal lies.

    python -m rwd_env.experiments.goal_breakdown \
        --walk floor_command_goal results/goal_walk/floor_command_goal/goal_walk.json \
        --walk bound results/goal_walk/bound/goal_walk.json --out results/goal_walk/breakdown

Each ``--walk LABEL WALK`` names a ``goal_walk.json`` (``goal_walk --out``). Its robots
are split into ``--bands`` bands of equal width over the distance ahead that goals are
drawn at (``GOAL_NEAR``-``GOAL_FAR`` of ``rwd_env.operator.goal_room``, the same edges
for every walk). Per band: the robots, the share that came within ``ARRIVED_M`` of the
goal at some moment (``time_s`` not None), the share that ended within it, and the
share of those that came within it that also ended there. Of the robots that never came
within it, the median shortfall (cm along the bearing from the start to the goal;
positive: the walk ended short of the goal) and the median distance to either side of
that bearing. The two ways a walk fails, never arriving and not staying, are then told
apart by where the goal was. Writes ``<out>/goal_breakdown.{md,json}``.
"""

from __future__ import annotations

import argparse
import platform
from pathlib import Path

import numpy as np

from rwd_env.experiments.goal_pair import load_walk
from rwd_env.experiments.report import write_report
from rwd_env.operator import ARRIVED_M, GOAL_FAR, GOAL_NEAR


def band_edges(room: float, bands: int) -> np.ndarray:
    """(bands + 1,) m: equal bands over GOAL_NEAR-GOAL_FAR of ``room`` ahead."""
    if not (isinstance(bands, int) and bands >= 1):
        raise ValueError(f"bands must be an integer >= 1, got {bands!r}")
    if not (np.isfinite(room) and room > 0):
        raise ValueError(f"room must be a positive length in m, got {room!r}")
    return np.linspace(GOAL_NEAR * room, GOAL_FAR * room, bands + 1)


def shortfall(goal, end) -> tuple[float, float]:
    """(m short of the goal along the bearing from the start to it, m to the left of that
    bearing) of an end point; both in the start frame."""
    g, e = np.asarray(goal, dtype=float), np.asarray(end, dtype=float)
    u = g / np.hypot(*g)
    d = e - g
    return float(-(d @ u)), float(u[0] * d[1] - u[1] * d[0])


def _median(x) -> float | None:
    return float(np.median(x)) if len(x) else None


def breakdown(rows: list[dict], edges: np.ndarray) -> list[dict]:
    """Per band (and a last row over every robot, ``band`` None): the figures of the
    module's docstring. A goal beyond the edges goes to the nearest end band."""
    ahead = np.array([r["goal"][0] for r in rows], dtype=float)
    which = np.clip(np.searchsorted(edges, ahead, side="right") - 1, 0, len(edges) - 2)
    out = []
    for b in [*range(len(edges) - 1), None]:
        sel = [r for r, w in zip(rows, which, strict=True) if b is None or w == b]
        came = np.array([r.get("time_s") is not None for r in sel], dtype=bool)
        ended = np.array([r["error_m"] <= ARRIVED_M for r in sel], dtype=bool)
        missed = [shortfall(r["goal"], r["end"]) for r, c in zip(sel, came, strict=True)
                  if not c]
        out.append({
            "band": None if b is None else [float(edges[b]), float(edges[b + 1])],
            "robots": len(sel),
            "came_within": float(came.mean()) if sel else None,
            "ended_within": float(ended.mean()) if sel else None,
            "ended_of_came": float((ended & came).sum() / came.sum()) if came.any() else None,
            "never_came": int((~came).sum()),
            "never_came_short_m": _median([m[0] for m in missed]),
            "never_came_aside_m": _median([abs(m[1]) for m in missed])})
    return out


def _pct(v) -> str:
    return "-" if v is None else f"{v:.0%}"


def _cm(v) -> str:
    return "-" if v is None else f"{v * 100:+.1f}"


def table(label: str, rows: list[dict]) -> list[str]:
    lines = [f"**{label}**", "",
             "| goal ahead [cm] | robots | came within 3 cm | ended within 3 cm | ended, of "
             "those that came | never came | their shortfall [cm] | their distance aside "
             "[cm] |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        band = "all" if r["band"] is None else \
            f"{r['band'][0] * 100:.1f}-{r['band'][1] * 100:.1f}"
        aside = "-" if r["never_came_aside_m"] is None else \
            f"{r['never_came_aside_m'] * 100:.1f}"
        lines.append(f"| {band} | {r['robots']} | {_pct(r['came_within'])} | "
                     f"{_pct(r['ended_within'])} | {_pct(r['ended_of_came'])} | "
                     f"{r['never_came']} | {_cm(r['never_came_short_m'])} | {aside} |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.goal_breakdown",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--walk", nargs=2, action="append", metavar=("LABEL", "WALK"),
                    required=True, help="a label and a goal_walk.json")
    ap.add_argument("--bands", type=int, default=3, help="bands of goal distance ahead")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/breakdown"))
    a = ap.parse_args(argv)
    from rwd_env.operator import goal_room

    try:
        edges = band_edges(goal_room(), a.bands)
        walks = {label: breakdown(load_walk(Path(p)), edges) for label, p in a.walk}
    except ValueError as e:
        ap.error(str(e))
    cmd = ("python -m rwd_env.experiments.goal_breakdown "
           + " ".join(f"--walk {label} {p}" for label, p in a.walk)
           + ("" if a.bands == 3 else f" --bands {a.bands}") + f" --out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {platform.platform()} (reads the walks' JSON; each walk's robots, "
             f"seeds and operator are in its own file). Goals split by how far ahead of "
             f"the start they lie, {a.bands} equal bands over where goals are drawn; "
             f"shortfall and distance aside: medians over the robots that never came "
             f"within 3 cm, along and across the bearing from the start to the goal "
             f"(shortfall > 0: the walk ended short of it).", ""]
    for label, rows in walks.items():
        lines += table(label, rows) + [""]
    write_report(a.out, "goal_breakdown", "\n".join(lines).rstrip() + "\n",
                 {"command": cmd, "machine": platform.platform(),
                  "edges_m": edges.tolist(), "walks": walks,
                  "sources": {label: p for label, p in a.walk}})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
