"""The probes' balance against how far they walk: per controller (students among them)
of the probes' ``training/evaluate.py`` runs, its swing-drag, pitch and roll −
``policies/floor`` (paired, mean ± 95 % interval) against its speed along the start
heading, the committed ``policies/floor_command_goal`` and every training seed of each
probe shown.

    python results/goal_walk/balance_bound/probes/tradeoff.py

Reads the ``eval.json`` of ``BARE`` (walked as trained) and ``WRAPPED`` (walked with
``--clock-floor 0.5 --stop-hold``, as the committed policy's targets are measured) and
writes ``val/tradeoff.{md,png}``.
"""

import importlib.util
import json
import re
from pathlib import Path

import numpy as np

from rwd_env.evaluation import paired
from rwd_env.mpc import SAFE_TENSION_N

HERE = Path(__file__).resolve().parent
# the recipe's pairing against floor (its seed check, its safe-tension count)
_spec = importlib.util.spec_from_file_location(
    "balance_pairs", HERE.parent / "recipe" / "balance_pairs.py")
balance_pairs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(balance_pairs)
SCRIPT = "results/goal_walk/balance_bound/probes/tradeoff.py"
BARE = ("balance", "balance2", "balance3", "balance4", "balance5", "balance6",
        "balance7", "balance8")
WRAPPED = ("balance_wrapped", "balance_wrapped2", "balance_wrapped3", "balance_wrapped4",
           "balance_wrapped5")
METRICS = (("drag_fraction", "swing-drag − floor"), ("pitch_rms_rad", "pitch RMS − floor [rad]"),
           ("roll_rms_rad", "roll RMS − floor [rad]"))
SPEED = "free_speed_cm_s"


def family(name: str) -> str:
    """The probe a controller belongs to: its run name less the seed and the wrappers."""
    return re.sub(r"_s1\d(_hold_clock0\.5)?$", "", name.replace("_hold_clock0.5", ""))


def rows(folders) -> list[dict]:
    """One row per controller of each folder's eval.json, paired against its floor."""
    out = []
    for f in folders:
        path = HERE / "val" / f / "eval.json"
        pe = json.loads(path.read_text())["per_episode"]
        ref = pe["floor/randomized"]
        for k, eps in balance_pairs.against_floor(pe, where=f"{path}: "):
            r = {"name": k.split("/")[0], "folder": f, "robots": len(eps),
                 "speed": float(np.mean([e[SPEED] for e in eps])),
                 "at_safe": balance_pairs.safety(eps)[0]}
            for m, _ in METRICS:
                d = paired(eps, ref, m)
                r[m] = (d["diff_mean"], d["diff_ci95"])
            out.append(r)
    return out


def table(title: str, rs: list[dict]) -> list[str]:
    lines = [f"**{title}**", "",
             "| controller | speed along the start heading [cm/s] | "
             + " | ".join(lab for _, lab in METRICS)
             + f" | robots at {SAFE_TENSION_N:.0f} N or more | all three ≤ floor, "
               f"none at {SAFE_TENSION_N:.0f} N |",
             "|---|" + "---:|" * (len(METRICS) + 3)]
    for r in rs:
        ok = all(r[m][0] <= 0 for m, _ in METRICS) and r["at_safe"] == 0
        lines.append(f"| `{r['name']}` | {r['speed']:.2f} | "
                     + " | ".join(f"{r[m][0]:+.3f} ± {r[m][1]:.3f}" for m, _ in METRICS)
                     + f" | {r['at_safe']} of {r['robots']} | {'yes' if ok else 'no'} |")
    return lines + [""]


def plot(bare: list[dict], wrapped: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fams = sorted({family(r["name"]) for r in bare + wrapped})
    colours = {f: plt.cm.tab20(i % 20) for i, f in enumerate(fams)}
    markers = {f: "osD^vPX"[i % 7] for i, f in enumerate(fams)}
    fig, axes = plt.subplots(2, len(METRICS), figsize=(15, 8.5), sharex=True)
    for row, (rs, how) in enumerate(((bare, "as trained"),
                                      (wrapped, "with --clock-floor 0.5 --stop-hold"))):
        for col, (m, lab) in enumerate(METRICS):
            ax = axes[row, col]
            for f in fams:
                sel = [r for r in rs if family(r["name"]) == f]
                if not sel:
                    continue
                ax.errorbar([r["speed"] for r in sel], [r[m][0] for r in sel],
                            yerr=[r[m][1] for r in sel], fmt=markers[f], ms=5, capsize=2,
                            color=colours[f], label=f)
            ax.axhline(0, color="k", lw=0.8)
            ax.set_ylabel(lab)
            ax.set_title(f"{lab.split(' −')[0]}, {how}", fontsize=9)
            ax.grid(alpha=0.3)
            if row == 1:
                ax.set_xlabel("speed along the start heading [cm/s]")
    handles, labels = [], []
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="center right", fontsize=8, title="probe (each seed)")
    fig.suptitle("Probes on 100 validation robots (env seeds 500000..), paired against "
                 "policies/floor (the black line); below 0 is better", fontsize=10)
    fig.tight_layout(rect=(0, 0, 0.86, 0.96))
    fig.savefig(out, dpi=110)
    plt.close(fig)


def report(bare: list[dict], wrapped: list[dict]) -> str:
    """``val/tradeoff.md``'s text."""
    lines = [f"Regenerate: `python {SCRIPT}`", "",
             "Each controller's paired difference against `policies/floor` on the same 100 "
             "validation robots (env seeds 500000..), mean ± 95 % interval, from the "
             "`eval.json` of `val/" + "`, `val/".join(BARE + WRAPPED) + "` (each folder's "
             "`balance_pairs.md` names its command; machine and wall time in each "
             "`eval.json`). Speed: the mean over the robots. The figure: "
             "`tradeoff.png`.", ""]
    lines += table("Walked as trained", bare)
    lines += table("Walked with `--clock-floor 0.5 --stop-hold`", wrapped)
    return "\n".join(lines)


def main() -> None:
    bare, wrapped = rows(BARE), rows(WRAPPED)
    text = report(bare, wrapped)
    (HERE / "val" / "tradeoff.md").write_text(text)
    plot(bare, wrapped, HERE / "val" / "tradeoff.png")
    print(text)


if __name__ == "__main__":
    main()
