"""The identification over many robots: truths drawn from the randomisation ranges.

    python -m rwd_env.experiments.sysid_validation --out results/sysid [--truths 20] [--seed 2026]

Each truth is a robot drawn by ``rwd_env.model.sample_params`` from ``RandomizationRanges``
with this experiment's own seed (soft and stiff wires, small and large tying errors,
latency 0-40 ms, and the masses, friction and damping the identification does not fit),
plus the soft-wire robot a user reported (wire stiffness 12 kN/m, latency 20 ms,
efficiency 0.78, tying errors ``np.random.default_rng(77).uniform(-0.06, 0.06, 8)``). For
each: a 12 s open-loop midair log over the emulated bus at the calibration walking scale
(``deploy sim --physics --walking-scale 2``), then
``rwd_env.sysid.identify`` on it. Per parameter: the error against the truth and whether
it is within the tolerance (latency <= 10 ms, series stiffness <= 25 %, efficiency <=
0.05, each tying error |fit - truth| <= 0.5 |truth| or <= 0.01 rad), and whether the fit
calls it determined. Writes ``<out>/validation.{md,json}``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rwd_env.params import SYSID_TYING_BOUND, PhysicsParams
from rwd_env.sysid import CALIBRATION_WALKING_SCALE

TOLERANCE = {"command_latency_s": 0.010, "series_stiffness_rel": 0.25, "efficiency": 0.05}
TYING_REL, TYING_ABS = 0.5, 0.01  # |fit - truth| <= max(0.5 |truth|, 0.01 rad) per joint
DURATION = 12.0  # s of open-loop midair log


def soft_wire_truth() -> PhysicsParams:
    """The soft-wire robot of the issue that the fit once missed."""
    te = np.random.default_rng(77).uniform(-0.06, 0.06, 8)
    return replace(PhysicsParams(), wire_stiffness=1.2e4, command_latency=0.020,
                   efficiency=0.78, tying_error=tuple(float(x) for x in te))


def draw_truths(n: int, seed: int) -> list[tuple[str, PhysicsParams]]:
    """(name, truth): ``n`` draws from the randomisation ranges, then the soft-wire robot."""
    from rwd_env.model import sample_params

    rng = np.random.default_rng(seed)
    out = [(f"draw_{k}", sample_params(rng)[0]) for k in range(n)]
    return out + [("soft_wire_issue", soft_wire_truth())]


def errors(truth: PhysicsParams, fit: PhysicsParams, report: dict) -> dict:
    """Per-parameter errors, tolerances met, and the fit's determined flags."""
    te_t, te_f = np.array(truth.tying_error), np.array(fit.tying_error)
    te_err = np.abs(te_f - te_t)
    te_tol = np.maximum(TYING_REL * np.abs(te_t), TYING_ABS)
    f = report["fitted"]
    return {
        "command_latency_s": {"truth": truth.command_latency, "fit": fit.command_latency,
                              "error": abs(fit.command_latency - truth.command_latency),
                              "determined": f["command_latency"]["determined"]},
        "series_stiffness_rel": {"truth": truth.series_stiffness, "fit": fit.series_stiffness,
                                 "error": abs(fit.series_stiffness / truth.series_stiffness - 1),
                                 "determined": f["wire_stiffness"]["determined"]},
        "efficiency": {"truth": truth.efficiency, "fit": fit.efficiency,
                       "error": abs(fit.efficiency - truth.efficiency),
                       "determined": f["efficiency"]["determined"]},
        "tying_error": {"truth": te_t.tolist(), "fit": te_f.tolist(), "error": te_err.tolist(),
                        "tolerance": te_tol.tolist(), "met_per_joint": (te_err <= te_tol).tolist(),
                        "determined": [f[f"tying_error_{i}"]["determined"] for i in range(8)],
                        "at_bound": [bool(abs(v) >= SYSID_TYING_BOUND - 1e-9) for v in te_f]},
    }


def identify_truth(truth: PhysicsParams, workdir: Path) -> tuple[PhysicsParams, dict]:
    """Log 12 s of the open loop midair on ``truth`` over the emulated bus at the
    calibration walking scale (``rwd_env.sysid.CALIBRATION_WALKING_SCALE``), identify it."""
    from rwd_env import sysid
    from rwd_env.deploy import cli

    path = workdir / "truth.json"
    path.write_text(json.dumps(truth.to_dict()))
    log = workdir / "log.jsonl"
    rc = cli.main(["sim", "--open-loop", "--duration", str(DURATION), "--task", "midair",
                   "--physics", str(path), "--log", str(log), "--walking-scale",
                   str(sysid.CALIBRATION_WALKING_SCALE)])
    if rc:
        raise RuntimeError(f"deploy sim exited {rc}")
    return sysid.identify(sysid.read_log(log), PhysicsParams(), verbose=False)


def run(out: Path, n: int, seed: int) -> dict:
    t0 = time.time()
    rows = []
    for name, truth in draw_truths(n, seed):
        with tempfile.TemporaryDirectory() as tmp:
            t1 = time.time()
            fit, report = identify_truth(truth, Path(tmp))
        e = errors(truth, fit, report)
        met = {k: e[k]["error"] <= tol for k, tol in TOLERANCE.items()}
        met["tying_error"] = all(e["tying_error"]["met_per_joint"])
        rows.append({"name": name, "wire_stiffness": truth.wire_stiffness, "errors": e,
                     "met": met, "wall_s": time.time() - t1})
        print(f"{name}: k_wire {truth.wire_stiffness:.0f} N/m, " + ", ".join(
            f"{k} {'ok' if v else 'MISSED'}" for k, v in met.items()), flush=True)
    keys = [*TOLERANCE, "tying_error"]
    rate = {k: float(np.mean([r["met"][k] for r in rows])) for k in keys}
    joints = np.array([r["errors"]["tying_error"]["met_per_joint"] for r in rows])
    summary = {"success_rate": rate, "tying_error_joint_success_rate": float(joints.mean()),
               "all_met_rate": float(np.mean([all(r["met"].values()) for r in rows]))}
    cmd = f"python -m rwd_env.experiments.sysid_validation --out {out} --truths {n} --seed {seed}"
    info = {"command": cmd, "machine": platform.platform(), "cpu_count": os.cpu_count(),
            "seed": seed, "truths": len(rows), "duration_s": DURATION, "tolerance":
            {**TOLERANCE, "tying_error": f"<= max({TYING_REL} |truth|, {TYING_ABS} rad)"},
            "summary": summary, "rows": rows, "wall_time_s": time.time() - t0}
    lines = [f"Regenerate: `{cmd}` on {info['machine']}, {info['cpu_count']} cores; "
             f"{len(rows)} truths ({n} drawn from `RandomizationRanges` with seed {seed}, and "
             f"the soft-wire robot of issue 19), each a {DURATION:.0f} s open-loop midair log "
             f"over the emulated bus at walking scale {CALIBRATION_WALKING_SCALE:g} "
             f"(`rwd_env.sysid.CALIBRATION_WALKING_SCALE`); "
             f"{info['wall_time_s'] / 60:.0f} min.", "",
             "| tolerance | success rate |", "|---|---:|"]
    labels = {"command_latency_s": "latency <= 10 ms", "series_stiffness_rel":
              "series stiffness <= 25 %", "efficiency": "efficiency <= 0.05",
              "tying_error": "every tying error <= max(0.5 |truth|, 0.01 rad)"}
    for k in keys:
        lines.append(f"| {labels[k]} | {rate[k]:.0%} |")
    joint_rate = summary["tying_error_joint_success_rate"]
    lines += [f"| single tying errors within tolerance | {joint_rate:.0%} |",
              f"| all four | {summary['all_met_rate']:.0%} |", "",
              "| truth | k_wire N/m | latency truth/fit ms | series k error | efficiency "
              "truth/fit | tying error: worst joint error / tolerance (rad) | joints met | "
              "fit at ±0.25 bound | not determined |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        e = r["errors"]
        t = e["tying_error"]
        worst = int(np.argmax(np.array(t["error"]) / np.array(t["tolerance"])))
        undetermined = [k for k in ("command_latency_s", "series_stiffness_rel", "efficiency")
                        if not e[k]["determined"]]
        undetermined += [f"te{i}" for i, d in enumerate(t["determined"]) if not d]
        lines.append(
            f"| {r['name']} | {r['wire_stiffness']:.0f} | "
            f"{e['command_latency_s']['truth'] * 1e3:.0f}/{e['command_latency_s']['fit'] * 1e3:.1f}"
            f" | {e['series_stiffness_rel']['error']:.1%} | "
            f"{e['efficiency']['truth']:.3f}/{e['efficiency']['fit']:.3f} | "
            f"{t['error'][worst]:.3f} / {t['tolerance'][worst]:.3f} (j{worst}) | "
            f"{sum(t['met_per_joint'])}/8 | {sum(t['at_bound'])} | "
            f"{', '.join(undetermined) or '-'} |")
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.json").write_text(json.dumps(info, indent=2))
    (out / "validation.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m rwd_env.experiments.sysid_validation", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("results/sysid"))
    ap.add_argument("--truths", type=int, default=20, help="robots drawn from the ranges")
    ap.add_argument("--seed", type=int, default=2026, help="this experiment's own seed")
    a = ap.parse_args(argv)
    if a.truths < 0:
        ap.error(f"--truths must be >= 0, got {a.truths}")
    run(a.out, a.truths, a.seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
