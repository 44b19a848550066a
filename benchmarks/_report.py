"""Shared writer of benchmark outputs: a markdown table and a JSON beside it."""

from __future__ import annotations

import json
from pathlib import Path


def write_report(out: Path, stem: str, table: str, info: dict) -> None:
    """Print ``table`` and write ``<out>/<stem>.md`` and ``<out>/<stem>.json``."""
    print(table)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.json").write_text(json.dumps(info, indent=2))
    (out / f"{stem}.md").write_text(table + "\n")
