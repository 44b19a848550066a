"""The floor bound distilled into a blind actor (issue 27's teacher-student route).

    # round 0: the bound walks 64 robots, the student's observation recorded beside its actions
    python training/distill.py collect --robots 64 --seed 200000 --out runs/distill/d0.npz
    # the actor fitted to the labels (policies/floor_ppo's architecture and observation)
    python training/distill.py fit --data runs/distill/d0.npz --seed 11 --out runs/distill/s0
    # round 1 (DAgger): the student walks, the bound labels its states
    python training/distill.py collect --student runs/distill/s0 --beta 0 --robots 64 \
        --seed 200064 --out runs/distill/d1.npz
    python training/distill.py fit --data runs/distill/d0.npz runs/distill/d1.npz \
        --seed 11 --out runs/distill/s1

``collect --teacher command`` makes the steering bound (``rwd_env.mpc.CommandSampling``)
the teacher instead, walking to the commands the env draws, for a student whose base
reads the command (``training/configs/floor_command_student.yaml``).

``collect`` runs ``rwd_env.distill.Distiller`` over the floor bound's walks
(``rwd_env.experiments.floor_bound.walks``: randomised physics, each walk to the chain's
end, a fall or ``--steps``) and writes the npz (obs, teacher, executed, robot, step,
seeds) and a JSON beside it with each walk's floor figures. ``fit`` runs
``rwd_env.distill.fit_student`` and exports the ONNX actor (``rwd_env.export``), so the
result is a policy directory like a PPO run's. Robots come from ``DISTILL_SEED`` (200000)
on: never validation (500000+) or test (900000+) seeds.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from rwd_env.experiments.report import machine

os.environ.setdefault("MUJOCO_GL", "egl")
REPO = Path(__file__).resolve().parents[1]


def collect(a) -> int:
    import numpy as np

    from rwd_env.distill import Distiller
    from rwd_env.envs.config import EnvConfig
    from rwd_env.evaluation import Controller
    from rwd_env.experiments.floor_bound import walks
    from rwd_env.mpc import CommandCost, CommandSampling, FloorCost, PredictiveSampling

    base = EnvConfig.from_dict(json.loads((a.base / "env_config.json").read_text()))
    plan = dict(residual_scale=base.residual_scale, gait_modulation=base.gait_modulation,
                samples=a.samples, horizon=a.horizon, replan_every=a.replan_every,
                noise=a.noise, seed=a.plan_seed)
    if a.balance_weight is not None and a.teacher != "command":
        raise SystemExit("--balance-weight sets the steering bound's balance weights: it "
                         "needs --teacher command")
    if a.teacher == "command":  # the steering bound, walking to the env's own commands
        if not base.commands:
            raise SystemExit(f"--teacher command walks to commands: {a.base}'s env config "
                             f"has commands=False (train a base with commands: true)")
        w = CommandCost().roll if a.balance_weight is None else a.balance_weight
        if not (w >= 0 and np.isfinite(w)):
            raise SystemExit(f"--balance-weight must be finite and >= 0, got {w!r}")
        teacher = CommandSampling(cost=CommandCost(roll=w, pitch=w, drag=w),
                                  modulation_scale=base.modulation_scale,
                                  command_forward_max=base.command_forward_max,
                                  command_yaw_rate_max=base.command_yaw_rate_max, **plan)
    else:
        teacher = PredictiveSampling(
            cost=FloorCost(lateral=a.lateral_weight, heading=a.heading_weight), **plan)
    student = Controller(a.student) if a.student is not None else None
    d = Distiller(teacher, base, student=student, beta=a.beta, action_noise=a.action_noise,
                  seed=a.seed)
    seeds = list(range(a.seed, a.seed + a.robots))
    t0 = time.time()
    r = walks(d, seeds, steps=a.steps)
    data = d.data()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(a.out, seeds=np.asarray(seeds), **data)
    keys = ("speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction", "fell",
            "peak_tension_N", "steps")
    summary = {
        "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
        "machine": machine(),
        "seconds": time.time() - t0, "labelled_steps": int(len(data["obs"])),
        "teacher": {"kind": a.teacher, "samples": a.samples, "horizon": a.horizon,
                    "replan_every": a.replan_every, "noise": a.noise,
                    "lateral_weight": a.lateral_weight, "heading_weight": a.heading_weight,
                    "plan_seed": a.plan_seed,
                    **({"balance_weight": w} if a.teacher == "command" else {})},
        "student": str(a.student) if a.student else None, "beta": a.beta,
        "action_noise": a.action_noise,
        "walks": [{"seed": e["seed"], **{k: e[k] for k in keys}} for e in r["episodes"]],
    }
    a.out.with_suffix(".json").write_text(json.dumps(summary, indent=2))
    m = {k: float(np.mean([e[k] for e in r["episodes"]])) for k in keys}
    print(f"{a.out}: {len(data['obs'])} labelled steps over {a.robots} walks in "
          f"{summary['seconds'] / 60:.1f} min; means " +
          ", ".join(f"{k} {v:.3g}" for k, v in m.items()))
    return 0


def fit(a) -> int:
    from rwd_env.distill import fit_student, load_data
    from rwd_env.export import export, verify

    data = load_data(a.data)
    t0 = time.time()
    rec = fit_student(a.base, data, a.out, seed=a.seed, epochs=a.epochs,
                      batch_size=a.batch_size, lr=a.lr, weight_decay=a.weight_decay,
                      ignore=tuple(a.ignore),
                      meta={"data": [str(p) for p in a.data],
                            "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]])})
    export(a.out)
    err = verify(a.out, 500)
    print(f"{a.out}: {rec['steps']} steps, {rec['walks']} walks; best epoch "
          f"{rec['best_epoch']}: held-out MSE {rec['held_mse']:.4f} (zero action "
          f"{rec['held_mse_zero_action']:.4f}, mean action {rec['held_mse_mean_action']:.4f})"
          f"; {time.time() - t0:.0f} s; onnx vs sb3 {err:.1e}")
    return 0


def _data_label(path: Path, fit: dict, k: int, data_dir: Path | None = None) -> str:
    """What a collect file holds, from the JSON beside it (or of its name in
    ``data_dir``): who walked, DART noise; the fit's held-out error on its walks
    (``fit``'s file ``k``), where recorded."""
    j = path.with_suffix(".json") if data_dir is None else data_dir / f"{path.stem}.json"
    if not j.is_file():
        return path.stem
    m = json.loads(j.read_text())
    who = "teacher" if m["beta"] == 1.0 else \
        f"{Path(m['student']).name} (beta {m['beta']:g})"
    noise = f", noise {m.get('action_noise', 0.0):g}" if m.get("action_noise") else ""
    if m["teacher"].get("kind") == "command":
        cost = " (the steering bound)"
    else:
        cost = "" if m["teacher"].get("lateral_weight", 0.5) == 0 else " (bound's cost)"
    by = fit.get("held_mse_by_file")
    mse = f", held-out MSE {by[k]:.3f}" if by and by[k] is not None else ""
    return f"{path.stem}: {who}{noise}, {len(m['walks'])} walks{cost}{mse}"


def bound_checks(bound: Path, evals) -> list[str]:
    """Lines: on the bound's robots (``floor_bound.json``), the floor bound's own check
    (``rwd_env.experiments.floor_bound.bound_checks``: how often its cost is below each
    evaluated policy's walk cost on the same seed, through which term where not, and the
    best of its runs) for every policy of the evaluations that walked those robots."""
    from rwd_env.experiments.floor_bound import bound_checks as check

    b = json.loads(Path(bound).read_text())["robots"]
    out = [f"## Is the bound below them (`{bound}`, {len(b)} robots)", ""]
    for ev in evals:
        e = json.loads(Path(ev).read_text())
        by = {key.split("/")[0]: {x["seed"]: x for x in eps}
              for key, eps in e["per_episode"].items()
              if key.endswith("/randomized") and not key.startswith("open_loop/")}
        names = [n for n, eps in by.items() if all(r["seed"] in eps for r in b)]
        if not names:
            continue
        runs = [k for k in b[0] if k.startswith("mpc_")]
        results = {k: {"episodes": [dict(r[k], seed=r["seed"]) for r in b]}
                   for k in ("mpc", "open_loop", *runs)}
        for n in names:
            results[n] = {"episodes": [dict(by[n][r["seed"]], cost=by[n][r["seed"]]["walk_cost"])
                                       for r in b]}
        out += check(results, names, runs=runs)
    return [*out, ""] if len(out) > 2 else []


def report(a) -> int:
    """One row per student of the evaluations: its data, fit and paired ratios."""
    import numpy as np

    from rwd_env.mpc import SAFE_TENSION_N

    students = {Path(d).name: Path(d) for d in a.students}
    rows, cmds, first = [], [], None
    for ev in a.eval:
        e = json.loads(Path(ev).read_text())
        cmds.append(e["command"])
        first = first or (e["split"], e["first_seed"], e["episodes"], e["machine"])
        for key, p in e["paired"].items():
            name, cond = key.split("/")
            if cond != "randomized" or name not in students:
                continue
            fit = json.loads((students[name] / "distill.json").read_text())
            eps = e["per_episode"][key]
            pk = np.array([x["peak_tension_N"] for x in eps])
            r = {m: p[m]["ratio_of_means"] for m in ("free_speed_cm_s", "roll_rms_rad",
                                                      "pitch_rms_rad", "drag_fraction")}
            sm = e["summary"][key]
            data = "; ".join(_data_label(Path(d), fit, k, a.data_dir)
                             for k, d in enumerate(fit["data"]))
            rows.append(
                f"| `{name}` | {data} | "
                f"{', '.join(fit.get('ignore', [])) or 'none'} | {fit['held_mse']:.3f} "
                f"({fit['held_mse_mean_action']:.3f}) | {r['free_speed_cm_s']:.2f}x | "
                f"{r['roll_rms_rad']:.2f}x | {r['pitch_rms_rad']:.2f}x | "
                f"{r['drag_fraction']:.2f}x | {sm['fell']['mean']:.2f} | "
                f"{int((pk >= SAFE_TENSION_N).sum())} | {pk.max():.0f} | "
                f"{sm['abs_lateral_m']['mean']:.3f} | {sm['walk_cost']['mean']:.2f} ± "
                f"{sm['walk_cost']['ci95']:.2f} |")
    if not rows:
        print("error: no student of --students in the evaluations", file=sys.stderr)
        return 2
    checks = bound_checks(a.bound, a.eval) if a.bound else []
    split, seed, n, machine = first
    text = "\n".join([
        "# The floor bound distilled into blind actors",
        "",
        f"Regenerate: `python training/distill.py report --eval {' '.join(map(str, a.eval))} "
        f"--students {' '.join(map(str, a.students))} "
        + (f"--data-dir {a.data_dir} " if a.data_dir else "")
        + (f"--bound {a.bound} " if a.bound else "") + f"--out {a.out}`",
        "",
        f"Machine: {machine}. Each student: `training/distill.py fit` (seed and data in its "
        f"`distill.json`) on the data files named, each from `training/distill.py collect` "
        f"(robots from seed 200000 on); walked on {n} randomised {split} robots (seeds "
        f"{seed}..{seed + n - 1}) paired with the open loop by `training/evaluate.py`: "
        + "; ".join(f"`{c}`" for c in cmds) + ". Ratios of means to the open loop's; "
        "held-out MSE: the fit's squared error on held-out walks of its data, in brackets "
        "that of the data's mean action; teacher: the bound (16 samples, 1 s horizon) "
        "without the start line's lateral and heading terms unless marked.",
        "",
        f"| student | data | actor ignores | held-out MSE (mean action) | speed | roll | "
        f"pitch | drag | falls | robots >= {SAFE_TENSION_N:.0f} N | max peak [N] | "
        f"abs lateral [m] | walk cost |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        *rows, "", *checks])
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(text)
    print(text)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python training/distill.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect", help="the bound's labels on its own or a student's walks")
    c.add_argument("--base", type=Path, default=REPO / "policies" / "floor_ppo",
                   help="the policy directory whose observation the student reads")
    c.add_argument("--student", type=Path, default=None, help="a student policy directory")
    c.add_argument("--beta", type=float, default=1.0,
                   help="probability of running the teacher's action at a step")
    c.add_argument("--action-noise", type=float, default=0.0,
                   help="sd added to the action that runs, not to the label (DART)")
    c.add_argument("--robots", type=int, default=32)
    c.add_argument("--seed", type=int, default=200_000)
    c.add_argument("--steps", type=int, default=600, help="most control steps per walk")
    c.add_argument("--samples", type=int, default=16)
    c.add_argument("--horizon", type=int, default=50)
    c.add_argument("--replan-every", type=int, default=5)
    c.add_argument("--noise", type=float, default=0.3)
    c.add_argument("--plan-seed", type=int, default=0)
    c.add_argument("--teacher", choices=("floor", "command"), default="floor",
                   help="floor: the floor bound (PredictiveSampling, FloorCost); command: "
                        "the steering bound (CommandSampling, CommandCost) walking to the "
                        "commands the env draws (the base's config needs commands: true)")
    c.add_argument("--lateral-weight", type=float, default=0.0,
                   help="the teacher's FloorCost lateral weight (default 0: a blind student "
                        "cannot see where the start line is, so it cannot learn the "
                        "teacher's steering back to it; the bound's own is 0.5)")
    c.add_argument("--heading-weight", type=float, default=0.0,
                   help="the teacher's FloorCost heading weight (default 0, as --lateral-weight)")
    c.add_argument("--balance-weight", type=float, default=None, metavar="W",
                   help="--teacher command: CommandCost's roll, pitch and drag weights all W "
                        "(default: CommandCost's, 0.25; rwd_env.experiments.command_balance "
                        "measures what 16 does)")
    c.add_argument("--out", type=Path, required=True)
    f = sub.add_parser("fit", help="the student's actor fitted to the labels")
    f.add_argument("--base", type=Path, default=REPO / "policies" / "floor_ppo")
    f.add_argument("--data", type=Path, nargs="+", required=True)
    f.add_argument("--seed", type=int, default=11)
    f.add_argument("--epochs", type=int, default=60)
    f.add_argument("--batch-size", type=int, default=512)
    f.add_argument("--lr", type=float, default=1e-3)
    f.add_argument("--weight-decay", type=float, default=0.0)
    f.add_argument("--ignore", nargs="*", default=["previous_action", "action_history"],
                   help="observation pieces the actor does not read (default: its own "
                        "past actions, against copycat imitation)")
    f.add_argument("--out", type=Path, required=True)
    r = sub.add_parser("report", help="the students' evaluations side by side")
    r.add_argument("--eval", type=Path, nargs="+", required=True,
                   help="training/evaluate.py JSON files")
    r.add_argument("--students", type=Path, nargs="+", required=True,
                   help="the students' policy directories (their distill.json)")
    r.add_argument("--data-dir", type=Path, default=None,
                   help="where the data files' JSON summaries are (default: beside each)")
    r.add_argument("--bound", type=Path, default=None,
                   help="floor_bound.json: check the bound's cost below each evaluated "
                        "policy's on the robots both walked")
    r.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.cmd == "report":
        return report(a)
    if a.cmd == "collect":
        from rwd_env.evaluation import TEST_SEED, VALIDATION_SEED

        hi = a.seed + a.robots
        for name, lo in (("validation", VALIDATION_SEED), ("test", TEST_SEED)):
            if a.seed < lo + 100_000 and hi > lo:
                print(f"error: seeds {a.seed}..{hi - 1} overlap the {name} range "
                      f"({lo}..{lo + 99_999})", file=sys.stderr)
                return 2
        return collect(a)
    return fit(a)


if __name__ == "__main__":
    raise SystemExit(main())
