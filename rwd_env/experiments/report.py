"""The experiments' common output: a markdown table printed and written beside its JSON."""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path


def cpu_model(cpuinfo: Path = Path("/proc/cpuinfo")) -> str | None:
    """The CPU's model name (Linux ``/proc/cpuinfo``), else ``platform.processor()``, else
    None. Training and walks repeat bit for bit only on like CPUs: two hosts with one
    ``platform.platform()`` string have trained the same seed to different policies
    (``results/goal_walk/checkpoint_choice/``)."""
    try:
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and value.strip():
                return value.strip()
    except OSError:
        pass
    return platform.processor() or None


def machine() -> str:
    """What a results file's ``Machine:`` line names: the platform, the CPU model and the
    core count."""
    return f"{platform.platform()}, {cpu_model() or 'CPU unknown'}, {os.cpu_count()} cores"


def write_report(out: Path, stem: str, table: str, info: dict) -> None:
    """Print ``table``; write ``<out>/<stem>.md`` (the table) and ``<out>/<stem>.json``."""
    print(table)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.md").write_text(table + "\n")
    (out / f"{stem}.json").write_text(json.dumps(info, indent=2))


class WalkCache:
    """Walks by key in one JSON file (an experiment's ``<out>/<name>_cache.json``), each
    key naming all a walk depends on (controller, its settings, seeds, steps): a rerun of
    the same command with one more controller walks only what is new; ``fresh`` ignores
    what is there. Written after each new walk, atomically. Not committed."""

    def __init__(self, path: Path, fresh: bool):
        self.path = path
        self.data = {} if fresh or not path.is_file() else json.loads(path.read_text())

    def get(self, key: str, fn):
        """The walks under ``key``, from ``fn()`` (then stored) where there are none."""
        if key not in self.data:
            self.data[key] = fn()
            tmp = self.path.with_suffix(".tmp")
            tmp.write_text(json.dumps(self.data))
            tmp.replace(self.path)
        return self.data[key]


def policy_key(p: Path) -> str:
    """A policy by its directory and the hash of its weights (a cache key's part)."""
    import hashlib

    f = p / "model.zip"
    return f"{p}:{hashlib.sha256(f.read_bytes()).hexdigest()[:16] if f.is_file() else '-'}"


def tick_label(key: str, width: int = 14) -> str:
    """A bar's label for ``key`` (``controller/condition``): one line each, a name longer
    than ``width`` characters broken after its underscores, so that long controller names
    (``floor_command_goal_hold_clock0.5_wire0.05``) do not run into their neighbours'."""
    lines = []
    for part in key.split("/"):
        line = ""
        for piece in part.split("_"):
            word = piece if line == "" else "_" + piece
            if line and len(line) + len(word) > width:
                lines.append(line + "_")
                line = piece
            else:
                line += word
        lines.append(line)
    return "\n".join(lines)
