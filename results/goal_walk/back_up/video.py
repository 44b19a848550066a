"""One validation robot backing up to its goal, on video (issue 28; validation only).

    MUJOCO_GL=egl python results/goal_walk/back_up/video.py --seed 500113 \
        --out results/goal_walk/back_up/video

Robot ``--seed`` (randomised, env seed) walked alone to the goal it was drawn in the
validation goal walk of its set (``goal_walk``'s draw for 100 robots from the set's first
seed, goal seed 2828) by the deployable stack with ``--back-up 0.5``
(``policies/floor_command_goal``, ``--clock-floor 0.5 --stop-hold --wire-speed-limit
0.05``, the default tracker and operator), as ``goal_walk --video`` films it: its tracker
noise is drawn for it alone (seed ``--seed``), so the walk is not the table's walk of that
robot. The overlay says "backing up" while the operator asks for a turn on the spot.
Writes ``<out>/goal_walk.mp4``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from rwd_env.evaluation import Controller, WireSpeedLimited
from rwd_env.experiments import goal_walk as gw
from rwd_env.operator import Tracker

POLICY = Path("policies/floor_command_goal")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=500113)
    ap.add_argument("--back-up", type=float, default=0.5)
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk/back_up/video"))
    a = ap.parse_args(argv)
    first = a.seed - a.seed % 100  # the validation set it belongs to: 500000+ or 500100+
    goal = gw.draw_goals(100, gw.room_ahead(), 2828)[a.seed - first]
    a.out.mkdir(parents=True, exist_ok=True)
    ctrl = WireSpeedLimited(Controller(POLICY), 0.05)
    path = gw.video(ctrl, a.seed, goal, Tracker(), a.out, clock_floor=0.5, stop_hold=True,
                    back_up=a.back_up)
    print(path)
    return 0 if path is not None else 1


if __name__ == "__main__":
    raise SystemExit(main())
