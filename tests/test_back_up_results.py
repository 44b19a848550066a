"""results/goal_walk/back_up/: the scripts beside the committed figures."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
HERE = REPO / "results" / "goal_walk" / "back_up"


def _module(name: str):
    spec = importlib.util.spec_from_file_location(f"back_up_{name}", HERE / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_misses_counts_each_band_and_the_farthest(tmp_path):
    """Ends at 1, 3, 5, 7 and 12 cm: 2 within 3 cm (3 cm is within), one each in 3-6,
    6-10 and beyond 10 cm; the misses' mean 8 cm, the farthest 12."""
    m = _module("misses")
    p = tmp_path / "w.json"
    p.write_text(json.dumps({"robots": [{"error_m": e} for e in (0.01, 0.03, 0.05, 0.07,
                                                                  0.12)]}))
    r = m.misses([p])
    assert r["bands"] == [2, 1, 1, 1] and r["robots"] == 5
    assert r["miss_mean_m"] == pytest.approx(0.08) and r["largest_m"] == 0.12


def test_committed_misses_are_what_the_committed_walks_give(monkeypatch):
    m = _module("misses")
    monkeypatch.chdir(REPO)
    got = {name: m.misses(paths) for name, paths in m.WALKS.items()}
    assert got == json.loads((HERE / "test" / "misses.json").read_text())["results"]


def test_backward_walks_the_open_loop_back_and_forward(tmp_path):
    """A validation robot for 6 s (a gait cycle and a half): forward ends ahead of the
    start, backed up behind it; the report has the forward row and one per backing turn and
    yaw sign."""
    b = _module("backward")
    forward = b.walk(500000, (b.FORWARD, 0.0), 0.0, 6.0)
    back = b.walk(500000, (0.0, b.YAW_RATE), 0.5, 6.0)
    assert forward["ahead_m"] > 0.01 and back["ahead_m"] < -0.01
    assert back["seconds"] == pytest.approx(6.0) and back["ended"] is None
    b.main(["--robots", "1", "--seconds", "0.2", "--out", str(tmp_path)])
    rows = json.loads((tmp_path / "backward.json").read_text())["rows"]
    assert [r["case"] for r in rows][0] == "forward" and len(rows) == 1 + 2 * len(b.TURNS)
