"""How fast a floor policy walks, robot by robot, and which randomised parameter decides it.

    python -m rwd_env.experiments.speed_modes --eval results/eval_floor/eval.json \
        --controller floor --out results/commands

Reads one ``training/evaluate.py`` output (its per-episode figures on randomised robots),
draws each episode's physics again as the env's reset does for its seed, and sets the
controller's speed over the walk (along the start heading) against every randomised
parameter: the Spearman rank correlation, and the parameters' means in the fast and the
slow robots (split at ``--split-cm-s``). A commanded walk needs a speed the policy sets;
this shows whether its speed is its own or the robot's. Writes ``speed_modes.{md,json}``
and ``speed_modes.png`` (the speeds' histogram, and speed against the most correlated
parameter).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from rwd_env.experiments.report import machine

PARAMS = ("wire_stiffness", "floor_friction", "efficiency", "body_mass", "servo_stiffness",
          "command_latency", "rwd_joint_damping", "rwd_link_mass", "thigh_mass")


def robot_params(env_id: str, seeds) -> list[dict]:
    """Each seed's randomised physics as the env's reset draws it, with the mean
    |tying error| (rad)."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    env = gym.make(env_id, domain_randomization=True).unwrapped
    out = []
    for s in seeds:
        env.reset(seed=int(s))
        p = env.core.sim.params[0]
        row = {k: float(getattr(p, k)) for k in PARAMS}
        row["abs_tying_error"] = float(np.mean(np.abs(p.tying_error)))
        out.append(row)
    env.close()
    return out


def spearman(x, y) -> float:
    """The rank correlation of ``x`` and ``y`` (ties averaged)."""
    from scipy.stats import spearmanr

    return float(spearmanr(x, y).statistic)


def auc(fast_values, slow_values) -> float:
    """P(a fast robot's value > a slow robot's), ties half: the Mann-Whitney AUC (0.5: the
    parameter does not tell the two apart)."""
    from scipy.stats import mannwhitneyu

    a, b = np.asarray(fast_values), np.asarray(slow_values)
    if not a.size or not b.size:
        return float("nan")
    return float(mannwhitneyu(a, b).statistic / (a.size * b.size))


def run(eval_path: Path, controller: str, split: float, out: Path) -> dict:
    ev = json.loads(eval_path.read_text())
    key = f"{controller}/randomized"
    if key not in ev["per_episode"]:
        raise SystemExit(f"error: {eval_path} has no {key!r} episodes; it has "
                         f"{sorted(ev['per_episode'])}")
    eps = ev["per_episode"][key]
    speed = np.array([e["free_speed_cm_s"] for e in eps])
    params = robot_params(ev["env_id"], [e["seed"] for e in eps])
    fast = speed >= split
    rows = []
    for k in params[0]:
        v = np.array([p[k] for p in params])
        rows.append({"param": k, "spearman": spearman(v, speed), "auc": auc(v[fast], v[~fast]),
                     "mean_fast": float(v[fast].mean()) if fast.any() else float("nan"),
                     "mean_slow": float(v[~fast].mean()) if (~fast).any() else float("nan")})
    rows.sort(key=lambda r: -abs(r["auc"] - 0.5))
    ol = ev["per_episode"].get("open_loop/randomized")
    res = {"command": (f"python -m rwd_env.experiments.speed_modes --eval {eval_path} "
                       f"--controller {controller} --split-cm-s {split:g} --out {out}"),
           "machine": machine(),
           "eval": str(eval_path), "eval_command": ev.get("command"),
           "split": ev.get("split"), "first_seed": ev.get("first_seed"),
           "robots": len(eps), "split_cm_s": split, "fast_robots": int(fast.sum()),
           "speed_cm_s": speed.tolist(),
           "reached_chain": [bool(e.get("reached_chain")) for e in eps],
           "open_loop_speed_cm_s": [e["free_speed_cm_s"] for e in ol] if ol else None,
           "params": params, "correlations": rows}
    out.mkdir(parents=True, exist_ok=True)
    (out / "speed_modes.json").write_text(json.dumps(res, indent=1) + "\n")
    (out / "speed_modes.md").write_text(report(res, controller))
    figure(res, controller, out / "speed_modes.png")
    return res


def report(res: dict, controller: str) -> str:
    s = np.array(res["speed_cm_s"])
    fast = s >= res["split_cm_s"]
    reach = np.array(res["reached_chain"])
    lines = [f"# `{controller}`'s walking speed, robot by robot", "",
             f"Regenerate: `{res['command']}` ({res['machine']}). From `{res['eval']}` "
             f"(`{res['eval_command']}`): {res['robots']} randomised {res['split']} robots "
             f"from seed {res['first_seed']}, each robot's physics drawn again as the env's "
             "reset draws it.", "",
             f"- Speed along the start heading over the walk: median {np.median(s):.2f} "
             f"cm/s, 10-90 % {np.percentile(s, 10):.2f}-{np.percentile(s, 90):.2f} cm/s.",
             f"- {int(fast.sum())} robots walk at or above {res['split_cm_s']:g} cm/s (mean "
             f"{s[fast].mean() if fast.any() else float('nan'):.2f} cm/s; "
             f"{int(reach[fast].sum())} of them reach the chain's end), "
             f"{int((~fast).sum())} below (mean "
             f"{s[~fast].mean() if (~fast).any() else float('nan'):.2f} cm/s).",
             ]
    if res["open_loop_speed_cm_s"]:
        o = np.array(res["open_loop_speed_cm_s"])
        lines.append(f"- The open loop on the same robots: {o.mean():.2f} cm/s (sd "
                     f"{o.std(ddof=1):.2f}).")
    lines += ["", "| parameter | fast-vs-slow AUC | Spearman with speed | mean, fast robots | "
              "mean, slow robots |", "|---|---:|---:|---:|---:|"]
    for r in res["correlations"]:
        lines.append(f"| {r['param']} | {r['auc']:.2f} | {r['spearman']:+.2f} | "
                     f"{r['mean_fast']:.4g} | {r['mean_slow']:.4g} |")
    lines += ["", "AUC: the chance that a fast robot's value exceeds a slow robot's (0.5: the "
              "parameter does not tell them apart; the rows are sorted by its distance from "
              "0.5). Spearman: the rank correlation with the speed over every robot.", ""]
    return "\n".join(lines)


def figure(res: dict, controller: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = np.array(res["speed_cm_s"])
    top = res["correlations"][0]["param"]
    v = np.array([p[top] for p in res["params"]])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8))
    ax.hist(s, bins=np.arange(0, max(15.0, s.max() + 1), 0.5), color="C0")
    if res["open_loop_speed_cm_s"]:
        ax.hist(res["open_loop_speed_cm_s"], bins=np.arange(0, 2, 0.1), color="C7",
                label="open loop")
        ax.legend()
    ax.set_xlabel("speed along the start heading [cm/s]")
    ax.set_ylabel("robots")
    ax.set_title(f"{controller}, {res['robots']} randomised robots")
    reach = np.array(res["reached_chain"])
    bx.scatter(v[reach], s[reach], s=12, label="reached the chain's end")
    bx.scatter(v[~reach], s[~reach], s=12, label="walked 30 s")
    bx.set_xlabel(top)
    bx.set_ylabel("speed [cm/s]")
    bx.set_title(f"speed against {top} (AUC {res['correlations'][0]['auc']:.2f})")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--eval", type=Path, required=True, help="a training/evaluate.py eval.json")
    ap.add_argument("--controller", default="floor", help="its policy's name in the JSON")
    ap.add_argument("--split-cm-s", type=float, default=3.0,
                    help="fast robots walk at or above this speed")
    ap.add_argument("--out", type=Path, default=Path("results/commands"))
    a = ap.parse_args(argv)
    if not a.eval.is_file():
        ap.error(f"--eval {a.eval}: no such file (a training/evaluate.py eval.json)")
    run(a.eval, a.controller, a.split_cm_s, a.out)
    print((a.out / "speed_modes.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
