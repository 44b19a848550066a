"""How near the rebuilt collections and student come to the committed ones (issue 28).

    python results/goal_walk/balance_bound/probes/rebuild/compare.py

Reads ``b0.json``, ``b2.json`` and ``b02_distill.json`` here (the rebuild of 2026-12-24)
and the committed ``../../recipe/data/`` files of the same names; prints, per collection,
the largest absolute difference of any per-walk figure, and the two fits' held-out MSE,
and writes the same to ``compare.md`` here.
"""

import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
RECIPE = HERE.parents[1] / "recipe" / "data"
SCRIPT = "results/goal_walk/balance_bound/probes/rebuild/compare.py"


def walk_difference(a: dict, b: dict) -> float:
    """The largest |a - b| over every numeric figure of every walk, the walks matched by
    seed (refused if the two collections' seeds differ)."""
    sa, sb = [w["seed"] for w in a["walks"]], [w["seed"] for w in b["walks"]]
    if sa != sb:
        raise ValueError(f"the collections walk different seeds: {sa[:3]}... against "
                         f"{sb[:3]}...")
    pairs = zip(a["walks"], b["walks"], strict=True)
    return max(abs(float(x[k]) - float(y[k])) for x, y in pairs for k in x if k != "seed")


def main() -> int:
    lines = [f"Regenerate: `python {SCRIPT}`", "",
             "| file | rebuilt on | committed on | largest per-walk difference | "
             "labelled steps, rebuilt / committed |", "|---|---|---|---:|---:|"]
    for name in ("b0", "b2"):
        a = json.loads((HERE / f"{name}.json").read_text())
        b = json.loads((RECIPE / f"{name}.json").read_text())
        lines.append(f"| `{name}.json` | {a['machine']} | {b['machine']} | "
                     f"{walk_difference(a, b):.1e} | {a['labelled_steps']} / "
                     f"{b['labelled_steps']} |")
    a = json.loads((HERE / "b02_distill.json").read_text())
    b = json.loads((RECIPE / "b02_distill.json").read_text())
    lines += ["", f"`b02_distill.json`: held-out MSE {a['held_mse']!r} rebuilt, "
              f"{b['held_mse']!r} committed; best epoch {a['best_epoch']} / "
              f"{b['best_epoch']}."]
    (HERE / "compare.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
