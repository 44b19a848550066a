"""The experiments' common output: a markdown table printed and written beside its JSON."""

from __future__ import annotations

import json
from pathlib import Path


def write_report(out: Path, stem: str, table: str, info: dict) -> None:
    """Print ``table``; write ``<out>/<stem>.md`` (the table) and ``<out>/<stem>.json``."""
    print(table)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{stem}.md").write_text(table + "\n")
    (out / f"{stem}.json").write_text(json.dumps(info, indent=2))
