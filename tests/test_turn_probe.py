"""The turn probe (issue 28): the open loop's turns past the pivot and the chain's room."""

import json

import numpy as np
import pytest

from rwd_env.experiments import turn_probe


def test_cycle_swing_of_a_pure_cycle_is_its_rms():
    """A sine of one gait period about a constant trend: its running mean over the period
    is the trend, so the swing is the amplitude / sqrt 2."""
    period = 50
    t = np.arange(400)
    y = 0.3 + 0.1 * np.sin(2 * np.pi * t / period)
    assert turn_probe.cycle_swing(y, period) == pytest.approx(0.1 / np.sqrt(2), rel=1e-9)


def test_cycle_swing_of_a_steady_turn_is_zero():
    y = 0.01 * np.arange(300)
    assert turn_probe.cycle_swing(y, 40) == pytest.approx(0.0, abs=1e-12)


def test_cycle_swing_without_two_whole_cycles_is_nan():
    assert np.isnan(turn_probe.cycle_swing(np.zeros(20), 10))


def test_outside_is_zero_inside_the_room_and_the_distance_to_its_nearer_end_outside():
    room = np.array([[-0.5, 0.2], [-0.5, 0.2], [-0.5, 0.2], [np.nan, 0.2]])
    b = np.array([0.1, 0.35, -0.7, 0.0])
    out = turn_probe.outside(b, room)
    np.testing.assert_allclose(out[:3], [0.0, 0.15, 0.2], atol=1e-15)
    assert np.isnan(out[3])


def test_spin_walks_each_turn_on_every_robot(tmp_path):
    """Two robots, 6 s, the pivot and the spin: a row per turn with every robot, its traces
    every 0.1 s, shares in [0, 1], and the spin turning the way it is asked at first."""
    rows = turn_probe.spin(2, 6.0, turns=(1.0, 2.0))
    assert [r["turn"] for r in rows] == [1.0, 2.0]
    for r in rows:
        assert len(r["robots"]) == 2 and [p["seed"] for p in r["robots"]] == [500000, 500001]
        assert 0.0 <= r["at_limit"] <= 1.0
        assert np.shape(r["trace"]["yaw_rad"]) == (2, 60) == np.shape(r["trace"]["roll_rad"])
        assert r["trace"]["yaw_rad"][0][0] == 0.0
    assert rows[1]["early_yaw_rate_rad_s"] > 0
    table = turn_probe.spin_report(rows, 2, 6.0, 1.0, "cmd")
    assert table.startswith("Regenerate: `cmd`") and "| +2 |" in table


def test_spin_to_stops_at_the_heading_and_holds_the_wires():
    """A spin to +0.2 rad stops turning once within the tolerance (so before the time
    limit), then holds: every robot in the row, its time under the limit."""
    (row,) = turn_probe.spin_to(2, targets=(0.2,), max_s=8.0, hold_s=0.5)
    assert row["target_rad"] == 0.2 and [p["seed"] for p in row["robots"]] == [500000, 500001]
    for p in row["robots"]:
        assert p["reached"] and p["ended"] is None and p["time_s"] < 8.0
    assert row["reached"] == 2 and 0 <= row["within_after_hold"] <= 2


def test_room_report_counts_the_goals_the_chain_rules_out(tmp_path):
    """A made-up room: one goal inside, one 0.1 rad outside; the report counts each."""
    res = {"walking_room_m": 0.4, "goal_near": 0.3, "goal_far": 0.8, "goal_lateral_m": 0.05,
           "joint_range_rad": 1.2,
           "grid": [[0.0, 0.0], [0.1, 0.0]], "grid_room_rad": [[-1.0, 0.1], [-0.9, 0.2]],
           "home_lay_room_rad": [-1.0, 0.05],
           "goals": [{"bound_rad": 0.0, "error_m": 0.01, "fell": False,
                      "heading_error_rad": 0.2, "bearing_rad": -0.05},
                     {"bound_rad": 0.1, "error_m": 0.02, "fell": False,
                      "heading_error_rad": 0.4, "bearing_rad": 0.3}]}
    table = turn_probe.room_report(res, ["w.json"], 1.0, "cmd")
    assert "| goals whose bearing lies in the room (bound 0) | 2 | 1 |" in table
    assert "| goals whose bound exceeds the target's 0.05 rad | 2 | 1 |" in table
    assert "| the bound's mean, robots ending within 3 cm | 2 | 0.050 rad |" in table
    assert "| the stack's heading error there | 2 | 0.300 rad |" in table
    assert ("| the stack's heading error there, goals 0-0.1 rad off the start heading | 1 "
            "| 0.200 rad |") in table
    assert "goals 0.1-0.2 rad off the start heading | 0 | |" in table
    assert "goals 0.2 rad or more off the start heading | 1 | 0.400 rad |" in table


def test_committed_room_bounds_each_committed_goal():
    """The committed room.json holds one row per robot of the committed walks it names,
    with the bound recomputed from its room and bearing."""
    from pathlib import Path

    d = json.loads(Path("results/goal_walk/turn/room.json").read_text())
    n = sum(len(json.loads(Path(w).read_text())["robots"]) for w in turn_probe.WALKS)
    assert len(d["goals"]) == n
    for g in d["goals"]:
        assert g["bearing_rad"] == pytest.approx(np.arctan2(g["goal"][1], g["goal"][0]))
        assert g["bound_rad"] == pytest.approx(float(turn_probe.outside(
            np.array([g["bearing_rad"]]), np.array([g["room_rad"]]))[0]))


def test_the_probe_refuses_a_walk_shorter_than_the_early_span(capsys):
    with pytest.raises(SystemExit):
        turn_probe.main(["spin", "--robots", "2", "--seconds", "4"])
    assert "--seconds > 5" in capsys.readouterr().err


def test_video_shows_each_turn_side_by_side(tmp_path):
    """One 200 x 200 view per turn side by side, a frame every 10th step and the last;
    skipped where offscreen rendering is not available."""
    path = turn_probe.video(tmp_path / "spin.gif", turns=(0.0, 2.0), seconds=0.5)
    if path is None:
        pytest.skip("offscreen rendering (EGL/OSMesa) is not available")
    from PIL import Image

    im = Image.open(path)
    assert im.size == (400, 200)
    assert im.n_frames == 4  # steps 0, 10 and 20 of 25, and the last (24)
