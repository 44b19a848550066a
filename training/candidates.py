"""Compare candidate floor recipes from their validation evaluations.

    python training/candidates.py --eval results/floor/candidates/eval_AB.json \
        results/floor/candidates/eval_ACD.json --configs results/floor/candidates \
        --out results/floor/candidates/candidates.md

Reads ``training/evaluate.py`` JSON files (randomised physics) and, for each policy
``cand_X`` in them, its config ``X.yaml`` in ``--configs``; writes one row per candidate:
what its config changes against the first candidate's, its ratios to the open loop on
the same robots, falls, how many robots passed the 120 N safe tension and the highest
peak, |lateral| where the walk ended and the mean walk cost (``rwd_env.mpc.walk_cost``)
with its 95 % interval. The candidate of lowest walk cost is marked.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import yaml


def flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def main(argv=None) -> int:
    from rwd_env.mpc import SAFE_TENSION_N

    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eval", type=Path, nargs="+", required=True)
    ap.add_argument("--configs", type=Path, required=True, help="folder of X.yaml")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    per, pairs, machine = {}, {}, None
    for f in a.eval:
        d = json.loads(f.read_text())
        machine = d["machine"]
        for k, v in d["per_episode"].items():
            name, cond = k.split("/")
            if cond == "randomized" and name != "open_loop":
                per[name] = v
                pairs[name] = d["paired"][k]
    names = sorted(per)
    cfgs = {n: flat(yaml.safe_load((a.configs / f"{n.removeprefix('cand_')}.yaml").read_text()))
            for n in names}
    base = cfgs[names[0]]
    rows = []
    for n in names:
        diff = [f"{k.removeprefix('env.')} {v:g}" if isinstance(v, float) else
                f"{k.removeprefix('env.')} {v}" for k, v in cfgs[n].items()
                if base.get(k) != v and k != "seed"]
        e, p = per[n], pairs[n]
        pk = np.array([x["peak_tension_N"] for x in e])
        cost = np.array([x["walk_cost"] for x in e])
        rows.append((n, diff, p, e, pk, cost))
    best = min(rows, key=lambda r: r[5].mean())[0]
    lines = [f"Regenerate: `python training/candidates.py --eval "
             f"{' '.join(str(f) for f in a.eval)} --configs {a.configs} --out {a.out}`",
             f"Machine: {machine}. Each candidate trained at seed 11 for 1.5 M steps from "
             f"its config in `{a.configs}` (`python training/train.py --config "
             f"{a.configs}/X.yaml --run-name cand_X --seed 11`), walked on 100 randomised "
             f"validation robots (seeds 500000..500099) paired with the open loop by "
             f"`training/evaluate.py` (the JSON files above). Ratios of means to the open "
             f"loop's; walk cost `rwd_env.mpc.walk_cost`, mean ± 95 % interval.", "",
             "| candidate | config against the first | speed | roll | pitch | drag | falls | "
             f"robots >= {SAFE_TENSION_N:.0f} N | max peak [N] | abs lateral [m] | walk cost |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for n, diff, p, e, pk, cost in rows:
        r = {m: p[m]["ratio_of_means"] for m in ("free_speed_cm_s", "roll_rms_rad",
                                                 "pitch_rms_rad", "drag_fraction")}
        ci = 1.96 * cost.std(ddof=1) / np.sqrt(len(cost))
        mark = " (chosen: lowest cost)" if n == best else ""
        lines.append(
            f"| {n}{mark} | {'; '.join(diff) or '-'} | {r['free_speed_cm_s']:.2f}x | "
            f"{r['roll_rms_rad']:.2f}x | {r['pitch_rms_rad']:.2f}x | {r['drag_fraction']:.2f}x "
            f"| {np.mean([x['fell'] for x in e]):.2f} | {(pk >= SAFE_TENSION_N).sum()} of "
            f"{len(pk)} | {pk.max():.0f} | {np.mean([x['abs_lateral_m'] for x in e]):.3f} | "
            f"{cost.mean():.1f} ± {ci:.1f} |")
    a.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
