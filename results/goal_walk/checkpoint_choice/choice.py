"""Choose the goal stage's checkpoint on validation goals (issue 28; validation only).

    python results/goal_walk/checkpoint_choice/choice.py walk \
        --run runs/ck/policies/ck_s11 --seed 500000 --out results/goal_walk/checkpoint_choice/val
    python results/goal_walk/checkpoint_choice/choice.py report \
        --val results/goal_walk/checkpoint_choice/val --out results/goal_walk/checkpoint_choice

The goal stage's recipe (``training/configs/floor_command_goal.yaml``, 1 M steps from
``policies/floor_command``) takes the run's end. Its seeds end 55-68 % of the first
validation goals within 3 cm where the committed policy (seed 11) ends 86 %
(``../heading_train/``), and 1 M more steps moved the committed policy to 45 %
(``../balance_ft/``). A single seed's figure moves by tens of points over training, so
one checkpoint is one draw. This probe asks whether choosing the checkpoint on
validation goals makes the recipe hold at every seed.

``walk`` walks each checkpoint of a run (``<run>/checkpoints/ppo_<steps>_steps.zip``;
``--steps`` picks some) to the goal walk's goals as the deployable stack walks:
``goal_walk --robots 100 --goal-seed 2828 --clock-floor 0.5 --stop-hold
--wire-speed-limit 0.05``, the default tracker and operator. Each walk goes to
``<out>/<seed>/<run>_<k>k/goal_walk.{md,json}``. A checkpoint walked already is kept
unless ``--redo``, so an interrupted ``walk`` goes on where it stopped. Each walk also
draws ``goal_walk.png``; ``walk`` deletes it, because this probe's own figure shows the
walks. Test seeds (900000 and up) are refused.

``report`` reads those walks. For each run it chooses the checkpoint that ends the most
goals of the first set (``CHOOSE_SEED``) within 3 cm, with ties going to the smaller mean
distance at the end, then to the earlier checkpoint. It chooses twice: among the
recipe's own checkpoints and its end (up to ``RECIPE_STEPS``), and among all the walked
ones where the run was trained on past the recipe (``train.py --resume``). It then
judges each choice on the second set (``JUDGE_SEED``). There each choice is paired with
the recipe's end (the run's ``model.zip`` after its last update, walked as
``<run>_1004k``: the recipe without a choice) and with the committed
``policies/floor_command_goal`` walked alike (``COMMITTED``). A pair is the mean of the
robot-by-robot difference in points, with its 95 % interval
(``rwd_env.experiments.goal_pair.pair``). The report writes
``<out>/checkpoint_choice.{md,json,png}``.
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.operator import ARRIVED_M

REPO = Path(__file__).resolve().parents[3]
CHOOSE_SEED = 500000  # the first 100 validation robots: the checkpoint is chosen here
JUDGE_SEED = 500100  # the next 100: the choice is judged here
GOAL_SEED = 2828
ROBOTS = 100
STACK = ["--goal-seed", str(GOAL_SEED), "--clock-floor", "0.5", "--stop-hold",
         "--wire-speed-limit", "0.05"]
COMMITTED = {CHOOSE_SEED: REPO / "results/goal_walk/wire_limit/val/fcg_wire0.05_500000",
             JUDGE_SEED: REPO / "results/goal_walk/wire_limit/val/fcg_wire0.05_500100"}
CKPT_RE = re.compile(r"^ppo_(\d+)_steps\.zip$")
WALK_RE = re.compile(r"^(?P<run>.+)_(?P<k>\d+)k$")
RECIPE_END = 1_003_520  # steps: the recipe's end, its 245th update of 32 x 128 steps (the
# last checkpoint before it is at 1 000 000, after 244), taken without a choice
RECIPE_STEPS = round(RECIPE_END / 1000) * 1000  # the end as load() keys it (1004k)


def checkpoints(run: Path) -> dict[int, Path]:
    """Steps -> checkpoint zip of a training run directory; a clear error if none."""
    d = Path(run) / "checkpoints"
    found = {int(m[1]): d / f.name for f in (sorted(d.iterdir()) if d.is_dir() else [])
             if (m := CKPT_RE.match(f.name))}
    if not found:
        raise ValueError(f"{run}: no checkpoints/ppo_<steps>_steps.zip (expected a "
                         f"training run directory from train.py)")
    return dict(sorted(found.items()))


def walk_name(run: str, steps: int) -> str:
    """The folder of a checkpoint's walk: ``<run>_<k>k``, k the steps in thousands,
    rounded (a resumed run's checkpoints fall between thousands: 1 103 520 steps is
    ``1104k``; the walk's JSON names the checkpoint itself)."""
    if steps < 500:
        raise ValueError(f"checkpoint at {steps} steps: expected 500 or more")
    return f"{run}_{round(steps / 1000)}k"


def walk(run: Path, seed: int, out: Path, steps: list[int] | None,
         redo: bool = False) -> list[Path]:
    from rwd_env.experiments import goal_walk

    cks = checkpoints(run)
    if steps:
        missing = sorted(set(steps) - set(cks))
        if missing:
            raise ValueError(f"{run}: no checkpoint at {missing} steps (it has "
                             f"{sorted(cks)})")
        cks = {s: cks[s] for s in steps}
    done = []
    for s, ck in cks.items():
        dest = out / str(seed) / walk_name(Path(run).name, s)
        if (dest / "goal_walk.json").is_file() and not redo:
            print(f"{dest}: walked already, kept (--redo walks it again)")
            continue
        goal_walk.main(["--policy", str(ck), "--robots", str(ROBOTS), "--seed", str(seed),
                        *STACK, "--out", str(dest)])
        (dest / "goal_walk.png").unlink(missing_ok=True)
        done.append(dest)
    return done


def load(val: Path) -> dict[int, dict[str, dict[int, dict]]]:
    """seed -> run -> steps -> {"robots": the walk's robots} (read and checked by
    ``goal_pair.load_walk``), for every walk under ``val``."""
    from rwd_env.experiments.goal_pair import load_walk

    walks: dict[int, dict[str, dict[int, dict]]] = {}
    for f in sorted(Path(val).glob("*/*/goal_walk.json")):
        m = WALK_RE.match(f.parent.name)
        if m is None or not f.parent.parent.name.isdigit():
            continue
        seed = int(f.parent.parent.name)
        walks.setdefault(seed, {}).setdefault(m["run"], {})[int(m["k"]) * 1000] = \
            {"robots": load_walk(f)}
    return walks


def score(d: dict) -> tuple[float, float]:
    """(share within 3 cm, mean distance at the end [m]) of a goal walk's JSON."""
    err = np.array([r["error_m"] for r in d["robots"]], dtype=float)
    return float(np.mean(err <= ARRIVED_M)), float(err.mean())


def choose(runs: dict[int, dict]) -> int:
    """The steps of the walk (steps -> JSON) that ends the most within 3 cm, ties to the
    smaller mean distance, then to the earlier checkpoint."""
    if not runs:
        raise ValueError("no walks to choose from")
    return min(runs, key=lambda s: (-score(runs[s])[0], score(runs[s])[1], s))


def committed(seed: int) -> dict:
    """{"robots": the committed policy's stack walk on the set ``seed``}."""
    from rwd_env.experiments.goal_pair import load_walk

    return {"robots": load_walk(COMMITTED[seed] / "goal_walk.json")}


def report(val: Path, out: Path) -> str:
    from rwd_env.experiments.goal_pair import pair

    walks = load(val)
    if CHOOSE_SEED not in walks:
        raise ValueError(f"{val}: no walks on the {CHOOSE_SEED} set to choose on")
    base_a, base_b = committed(CHOOSE_SEED), committed(JUDGE_SEED)
    ca, cb = score(base_a)[0], score(base_b)[0]
    judge = walks.get(JUDGE_SEED, {})
    rows, runs_json = [], {}
    for run, by in sorted(walks[CHOOSE_SEED].items()):
        jb = judge.get(run, {})
        rec = {"curve": {str(s): dict(zip(("within_3cm", "error_m"), score(d), strict=True))
                         for s, d in sorted(by.items())}}
        if RECIPE_STEPS in jb:
            rec["recipe_end_judged_within_3cm"] = score(jb[RECIPE_STEPS])[0]
        rec["choices"] = {}
        for label, pool in (("recipe", {s: d for s, d in by.items() if s <= RECIPE_STEPS}),
                            ("all", by)):
            if not pool or (label == "all" and max(by) <= RECIPE_STEPS):
                continue
            pick = choose(pool)
            c = {"steps": pick, "within_3cm": score(by[pick])[0]}
            if pick in jb:
                c["judged_within_3cm"] = score(jb[pick])[0]
                c["judged_minus_committed"] = pair(jb[pick]["robots"],
                                                   base_b["robots"])["ended_within"]
                if RECIPE_STEPS in jb and pick != RECIPE_STEPS:
                    c["judged_minus_recipe_end"] = pair(jb[pick]["robots"],
                                                        jb[RECIPE_STEPS]["robots"])["ended_within"]
            rec["choices"][label] = c
        runs_json[run] = rec
        rows.append((run, rec))

    def pts(p):
        if p is None:
            return ""
        if p["diff_mean"] == 0 and p["diff_ci95"] == 0:
            return "0 (the same ends)"
        return f"{100 * p['diff_mean']:+.0f} ± {100 * p['diff_ci95']:.0f}"

    def pct(x):
        return "" if x is None else f"{100 * x:.0f} %"

    steps = sorted({s for _, r in rows for s in map(int, r["curve"])})
    lines = [
        "Regenerate: `python results/goal_walk/checkpoint_choice/choice.py report --val "
        f"{_rel(val)} --out {_rel(out)}` (reads the walks; each walk's JSON names its command)",
        f"Machine (this report): {platform.platform()}. Validation robots only: the choice "
        f"on env seeds {CHOOSE_SEED}..{CHOOSE_SEED + ROBOTS - 1}, the judgement on "
        f"{JUDGE_SEED}..{JUDGE_SEED + ROBOTS - 1} (goal seed {GOAL_SEED}); every walk as the "
        "deployable stack walks (`--clock-floor 0.5 --stop-hold --wire-speed-limit 0.05`, the "
        "default tracker and operator). The committed `policies/floor_command_goal` walked "
        f"alike ends {ca:.0%} and {cb:.0%} within 3 cm (`results/goal_walk/wire_limit/val/`).",
        "",
        f"Within 3 cm of the {CHOOSE_SEED} goals [%], by checkpoint:",
        "",
        "| steps [k] | " + " | ".join(run for run, _ in rows) + " |",
        "|---:|" + "---:|" * len(rows),
    ]
    for s in steps:
        cells = []
        for _, r in rows:
            c = r["curve"].get(str(s))
            v = "" if c is None else f"{100 * c['within_3cm']:.0f}"
            if v and s == r["choices"].get("all", {}).get("steps"):
                v = f"*{v}*"
            cells.append(f"**{v}**" if v and s == r["choices"]["recipe"]["steps"] else v)
        end = " (the recipe's end)" if s == RECIPE_STEPS else ""
        lines.append(f"| {s // 1000}{end} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Bold: the checkpoint chosen among the recipe's (up to its end, "
        f"{RECIPE_STEPS // 1000}k: the run's model.zip; the most within 3 cm, ties "
        f"to the nearer mean end); italic: among all the walked steps where the run went on. "
        f"Each choice judged on the {JUDGE_SEED} goals, paired robot by robot (points, 95 % "
        "interval):",
        "",
        f"| run | chosen among | chosen | {CHOOSE_SEED} | {JUDGE_SEED} | the recipe's end "
        f"({RECIPE_STEPS // 1000}k) there | chosen − the recipe's end | chosen − committed |",
        "|---|---|---:|---:|---:|---:|---:|---:|",
    ]
    for run, r in rows:
        for label, c in r["choices"].items():
            lines.append(
                f"| {run} | {'the recipe' if label == 'recipe' else 'all'} | "
                f"{c['steps'] // 1000}k | {pct(c['within_3cm'])} | "
                f"{pct(c.get('judged_within_3cm'))} | "
                f"{pct(r.get('recipe_end_judged_within_3cm'))} | "
                f"{pts(c.get('judged_minus_recipe_end'))} | "
                f"{pts(c.get('judged_minus_committed'))} |")
    last = max(s for s in steps if s < RECIPE_STEPS) if any(s < RECIPE_STEPS for s in steps) \
        else None
    upd = []
    for run, _ in rows:
        cells = []
        for seed in (CHOOSE_SEED, JUDGE_SEED):
            by = walks.get(seed, {}).get(run, {})
            if last in by and RECIPE_STEPS in by:
                p = pair(by[last]["robots"], by[RECIPE_STEPS]["robots"])["ended_within"]
                cells += [pct(p["walk"]), pct(p["base"]), pts(p)]
                runs_json[run].setdefault("last_checkpoint_minus_end", {})[str(seed)] = p
            else:
                cells += ["", "", ""]
        upd.append(f"| {run} | " + " | ".join(cells) + " |")
    if last is not None:
        lines += [
            "",
            f"The last checkpoint ({last // 1000}k) against the recipe's end "
            f"({RECIPE_STEPS // 1000}k, {RECIPE_END:,} steps), the recipe's last PPO update "
            "apart, on both sets (paired, points):",
            "",
            f"| run | {CHOOSE_SEED}: {last // 1000}k | {RECIPE_STEPS // 1000}k | − the end | "
            f"{JUDGE_SEED}: {last // 1000}k | {RECIPE_STEPS // 1000}k | − the end |",
            "|---|---:|---:|---:|---:|---:|---:|",
            *upd,
        ]
    md = "\n".join(lines) + "\n"
    out.mkdir(parents=True, exist_ok=True)
    (out / "checkpoint_choice.md").write_text(md)
    (out / "checkpoint_choice.json").write_text(json.dumps({
        "command": f"python results/goal_walk/checkpoint_choice/choice.py report --val "
                   f"{_rel(val)} --out {_rel(out)}",
        "machine": platform.platform(), "choose_seed": CHOOSE_SEED, "judge_seed": JUDGE_SEED,
        "goal_seed": GOAL_SEED, "robots": ROBOTS, "stack": " ".join(STACK),
        "committed_within_3cm": {str(CHOOSE_SEED): ca, str(JUDGE_SEED): cb},
        "runs": runs_json}, indent=1) + "\n")
    figure(rows, ca, cb, judge, out / "checkpoint_choice.png")
    return md


def figure(rows, ca: float, cb: float, judge: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    for i, (run, r) in enumerate(rows):
        col = f"C{i}"
        s = sorted(map(int, r["curve"]))
        ax.plot([x / 1e3 for x in s], [100 * r["curve"][str(x)]["within_3cm"] for x in s],
                "o-", color=col, ms=4, label=f"{run} ({CHOOSE_SEED} goals)")
        for x, d in sorted(judge.get(run, {}).items()):
            ax.plot(x / 1e3, 100 * score(d)[0], "s", mfc="none", color=col, ms=8)
    ax.axhline(100 * ca, color="k", lw=1, label=f"committed policy, {CHOOSE_SEED} goals")
    ax.axhline(100 * cb, color="k", lw=1, ls="--", label=f"committed policy, {JUDGE_SEED}")
    ax.axhline(90, color="r", lw=0.8, ls=":", label="issue 28 target (90 %)")
    ax.axvline(RECIPE_END / 1e3, color="grey", lw=0.8, ls="-.",
               label="the recipe's end (resumed after)")
    ax.plot([], [], "s", mfc="none", color="grey", label=f"judged on the {JUDGE_SEED} goals")
    ax.set_xlabel("goal stage steps [k]")
    ax.set_ylabel("goals ended within 3 cm [%]")
    ax.set_ylim(0, 100)
    ax.set_title("The goal stage's checkpoints, validation goals (100 robots each)")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _rel(p: Path) -> str:
    p = Path(p).resolve()
    return str(p.relative_to(REPO)) if p.is_relative_to(REPO) else str(p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("walk", help="walk a run's checkpoints to the validation goals")
    w.add_argument("--run", type=Path, required=True, help="a train.py run directory")
    w.add_argument("--seed", type=int, default=CHOOSE_SEED, help="first env seed")
    w.add_argument("--steps", type=int, action="append", help="walk only these (repeat)")
    w.add_argument("--redo", action="store_true", help="walk the walked again")
    w.add_argument("--out", type=Path, required=True)
    r = sub.add_parser("report", help="choose on the first set, judge on the second")
    r.add_argument("--val", type=Path, required=True)
    r.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.cmd == "walk":
        if a.seed >= 900000:
            ap.error(f"--seed {a.seed} is a test seed: this probe chooses, so it walks "
                     f"validation robots only")
        t0 = time.time()
        for d in walk(a.run, a.seed, a.out, a.steps, a.redo):
            print(d)
        print(f"{time.time() - t0:.0f} s")
    else:
        print(report(a.val, a.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
