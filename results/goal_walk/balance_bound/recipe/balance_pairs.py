"""Each controller of a ``training/evaluate.py`` run paired against ``floor`` (not the open
loop, as evaluate.py pairs): roll, pitch, swing-drag and speed, robot by robot, how many
robots each pulled a wire to the safe tension or past it, and how many fell.

    python results/goal_walk/balance_bound/recipe/balance_pairs.py \
        results/goal_walk/balance_bound/recipe/val/balance/eval.json \
        results/goal_walk/balance_bound/recipe/val/students/eval.json

Writes ``balance_pairs.md`` beside each ``eval.json``.
"""

import json
import sys
from pathlib import Path

import numpy as np

from rwd_env.evaluation import paired
from rwd_env.mpc import SAFE_TENSION_N

SCRIPT = "results/goal_walk/balance_bound/recipe/balance_pairs.py"
FIGURES = (("roll_rms_rad", "roll RMS [rad]"), ("pitch_rms_rad", "pitch RMS [rad]"),
           ("drag_fraction", "swing-drag [-]"),
           ("free_speed_cm_s", "speed along the start heading [cm/s]"))


def safety(eps: list) -> tuple[int, int]:
    """(robots that pulled a wire to the safe tension or past it, falls)."""
    return (sum(e["peak_tension_N"] >= SAFE_TENSION_N for e in eps),
            sum(bool(e["fell"]) for e in eps))


def against_floor(pe: dict, where: str = ""):
    """(key, episodes) of each controller of an ``eval.json``'s ``per_episode`` but
    ``floor`` and the open loop, each checked to be on ``floor``'s seeds (``where``
    prefixes the error)."""
    ref = pe["floor/randomized"]
    for k, eps in pe.items():
        if k in ("floor/randomized", "open_loop/randomized"):
            continue
        if [e["seed"] for e in eps] != [e["seed"] for e in ref]:
            raise ValueError(f"{where}{k} and floor are not on the same seeds")
        yield k, eps


def pairs(path: Path) -> str:
    ev = json.loads(path.read_text())
    pe = ev["per_episode"]
    ref = pe["floor/randomized"]
    lines = [f"Regenerate: `python {SCRIPT} {path.as_posix()}`",
             f"Reads `{path.as_posix()}` (its command: `{ev['command']}`). Each controller "
             f"− `floor` on the same {len(ref)} robots (seeds {ref[0]['seed']}..), mean ± 95 "
             f"% interval; in brackets the controller's mean.", "",
             "| controller | " + " | ".join(lab for _, lab in FIGURES)
             + f" | robots at {SAFE_TENSION_N:.0f} N or more | falls |",
             "|---|" + "---:|" * (len(FIGURES) + 2)]
    for k, eps in against_floor(pe):
        cells = []
        for m, _ in FIGURES:
            d = paired(eps, ref, m)
            cells.append(f"{d['diff_mean']:+.3f} ± {d['diff_ci95']:.3f} "
                         f"({np.mean([a[m] for a in eps]):.3f})")
        cells += [f"{n} of {len(eps)}" for n in safety(eps)]
        lines.append(f"| `{k.split('/')[0]}` | " + " | ".join(cells) + " |")
    over, fell = safety(ref)
    lines += ["", f"`floor` itself: {over} of {len(ref)} robots at {SAFE_TENSION_N:.0f} N "
              f"or more, {fell} falls."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    for p in sys.argv[1:]:
        out = Path(p).with_name("balance_pairs.md")
        out.write_text(pairs(Path(p)))
        print(out.read_text())
