"""Collect the measured costs into results/COSTS.md.

    python training/costs.py

Reads the metadata of every run under policies/ (and of a default run, if one was made on
this machine) and the benchmark JSONs under results/benchmarks/, and writes one table with
the command, machine and seeds each number came from.
"""

from __future__ import annotations

import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def main() -> int:
    lines = ["# Measured costs", "", "Regenerate: `python training/costs.py` (after the runs and "
             "benchmarks it reads).", "", "## Training runs", "",
             "| run | env | env steps (this run) | wall time | env steps/s | seed | workers |"
             " machine |",
             "|---|---|---:|---:|---:|---:|---:|---|"]
    for meta_path in sorted(REPO.glob("policies/*/metadata.json")):
        m = json.loads(meta_path.read_text())
        if "wall_time_s" not in m:
            continue
        steps = m.get("steps_this_run", m["total_timesteps"])
        name = meta_path.parent.name
        if m["run_name"] != name:
            name = f"{name} (trained as {m['run_name']})"
        lines.append(f"| {name} | {m['env_id']} | {steps} | "
                     f"{m['wall_time_s'] / 60:.1f} min | {m['env_steps_per_s']:.0f} | "
                     f"{m['seed']} | {m['n_envs']} | {m['machine']}, {m['cpu_count']} cores |")
    lines += ["", "Each run: `python training/train.py --config training/configs/<run config>"
              " --run-name <run>` (the command is in its metadata.json).", ""]
    for name, title in (("model", "Physics"), ("fidelity", "Physics settings by fidelity"),
                        ("transfer", "Policies across physics settings"),
                        ("env", "Env throughput"),
                        ("env_warp", "Env throughput on the MuJoCo Warp backend"),
                        ("deploy", "Hardware runner")):
        md = REPO / "results/benchmarks" / f"{name}.md"
        if md.is_file():
            lines += [f"## {title}", "", md.read_text().strip(), ""]
    (REPO / "results/COSTS.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
