"""Which part of the command policy's action its balance gap comes from, at the floor
policy's own walk (issue 28; a probe, it chooses nothing).

    python results/goal_walk/balance_bins/turn_input.py --robots 100 --seed 500000 \
        --out results/goal_walk/balance_bins

Robot i (randomised physics, env seed --seed + i) walks 30 s (or to the chain's end or a
fall): policies/floor its own walk; policies/floor_command_goal the command of top speed,
straight ahead, as the deployable stack walks it (--clock-floor 0.5, --stop-hold,
--wire-speed-limit 0.05), and again with one part of its action replaced after the policy
acts and before the stack's governors: its gait modulation's turn entry set to 0 (the
gait's turn input then the base turn, 0), its walking-scale entry set to 0 (the clock at
the base scale, the clock floor still under it), or its four wire residuals set to 0.
Per walk: roll RMS, pitch RMS, swing-drag, free speed and the change of heading, each
paired against policies/floor; and the turn input the policy's walk holds (the turn
entry x EnvConfig.modulation_scale), over every robot and step.
"""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.envs.config import N_RESIDUALS, EnvConfig
from rwd_env.evaluation import Controller, WireSpeedLimited, mean_ci, rollout
from rwd_env.experiments.command_tracking import STEPS, FixedCommand
from rwd_env.experiments.report import machine, write_report

sys.path.insert(0, str(Path(__file__).resolve().parent))
from balance_bins import CLOCK_FLOOR, FLOOR, REPO, WIRE_LIMIT, probe_args  # noqa: E402

POLICY = "policies/floor_command_goal"
SCALE, TURN = N_RESIDUALS, N_RESIDUALS + 1  # the gait modulation's entries of the action
TURN_CLIP = 0.3  # the turn entry's bound of the clipped variant
VARIANTS = (("as the stack walks it", None), ("turn entry 0", TURN),
            (f"turn entry clipped to ±{TURN_CLIP:g}", "clip"),
            ("walking-scale entry 0", SCALE), ("wire residuals 0", slice(0, N_RESIDUALS)))
METRICS = (("roll_rms_rad", "roll RMS [rad]"), ("pitch_rms_rad", "pitch RMS [rad]"),
           ("drag_fraction", "swing-drag"), ("free_speed_cm_s", "free speed [cm/s]"),
           ("heading_change_rad", "heading change [rad]"))


class Zeroed(FixedCommand):
    """``FixedCommand`` with the action entries ``zero`` (an index or slice; None: none;
    "clip": the turn entry clipped to +-TURN_CLIP) set to 0 after the policy and the clock
    floor act (the wire speed limit acts on the wires after); keeps every action they
    gave."""

    def __init__(self, policy, commands, clock_floor, zero):
        super().__init__(policy, commands, clock_floor)
        self.zero, self.actions = zero, []

    def act(self, obs, act_dim):
        a = np.array(super().act(obs, act_dim), dtype=np.float32)  # policy, clock floor
        self.actions.append(a.copy())
        if isinstance(self.zero, str):
            a[:, TURN] = np.clip(a[:, TURN], -TURN_CLIP, TURN_CLIP)
        elif self.zero is not None:
            a[:, self.zero] = 0.0
        return a


class Recorded(Controller):
    """``inner`` (a ``Controller``), keeping every action it gives."""

    def __init__(self, inner: Controller):
        self.inner, self.name, self.run_dir, self.cfg = inner, inner.name, inner.run_dir, \
            inner.cfg
        self.actions = []

    def env_kwargs(self) -> dict:
        return self.inner.env_kwargs()

    def bind(self, core) -> None:
        self.inner.bind(core)

    def act(self, obs, act_dim):
        a = np.asarray(self.inner.act(obs, act_dim))
        self.actions.append(a.copy())
        return a


def held_turn(actions: list[np.ndarray], scale: float) -> dict:
    """The gait's turn input a walk held (its turn entry x ``scale``), every robot and
    step: mean, sd and the share below -0.5."""
    t = np.concatenate(actions)[:, TURN] * scale
    return {"mean": float(t.mean()), "sd": float(t.std()),
            "share_below_minus_half": float(np.mean(t < -0.5))}


def main(argv=None) -> int:
    a = probe_args(__doc__, argv)
    t0 = time.time()
    seeds = [a.seed + i for i in range(a.robots)]
    floor = Recorded(Controller(REPO / FLOOR))
    fl = rollout(EnvConfig(task="floor", domain_randomization=True, **floor.env_kwargs()),
                 STEPS, seeds=seeds, controller=floor)["episodes"]
    base = {k: np.array([e[k] for e in fl]) for k, _ in METRICS}
    floor_turn = held_turn(floor.actions, floor.cfg.modulation_scale)
    pol = WireSpeedLimited(Controller(REPO / POLICY), WIRE_LIMIT)
    cmds = np.tile([pol.cfg.command_forward_max, 0.0], (a.robots, 1))
    rows, turn_held = [], None
    for name, zero in VARIANTS:
        ctrl = Zeroed(pol, cmds, CLOCK_FLOOR, zero)
        cfg = EnvConfig(task="floor", domain_randomization=True,
                        **{**ctrl.env_kwargs(), "stop_hold": True})
        eps = rollout(cfg, STEPS, seeds=seeds, controller=ctrl)["episodes"]
        if zero is None:  # the turn input the stack's walk holds, every robot and step
            turn_held = held_turn(ctrl.actions, pol.cfg.modulation_scale)
        r = {"variant": name}
        for k, _ in METRICS:
            x = np.array([e[k] for e in eps])
            d, ci = mean_ci(x - base[k])
            r[k] = {"mean": float(x.mean()), "diff": float(d), "ci95": float(ci)}
        r["falls"] = int(sum(e["fell"] for e in eps))
        rows.append(r)
    cmd = (f"python results/goal_walk/balance_bins/turn_input.py --robots {a.robots} "
           f"--seed {a.seed} --out {a.out}")
    lines = [f"Regenerate: `{cmd}`",
             f"Machine: {machine()}; {time.time() - t0:.0f} s. {a.robots} randomised robots "
             f"(env seeds {a.seed}..{a.seed + a.robots - 1}), 30 s walks. `{POLICY}` walks "
             f"the top speed straight ahead as the stack walks it (`--clock-floor "
             f"{CLOCK_FLOOR:g} --stop-hold --wire-speed-limit {WIRE_LIMIT:g}`), with the "
             f"action entries named set to 0 after the policy and the clock floor act; "
             f"`{FLOOR}` walks its own walk on the same robots. Each cell: the mean, then "
             f"the paired difference from `{FLOOR}` ± its 95 % interval.", "",
             f"`{FLOOR}`: " + ", ".join(f"{h} {base[k].mean():.3f}" for k, h in METRICS)
             + ".", "",
             f"The turn input `{POLICY}` holds over the walk (its turn entry x "
             f"modulation_scale {pol.cfg.modulation_scale:g}): {turn_held['mean']:+.2f} "
             f"(sd {turn_held['sd']:.2f}), below -0.5 in {turn_held['share_below_minus_half']:.0%}"
             f" of the robots' steps (-1 is the right pivot: the right side's stride "
             f"shrunk to nothing); `{FLOOR}` holds {floor_turn['mean']:+.2f} (sd "
             f"{floor_turn['sd']:.2f}; modulation_scale {floor.cfg.modulation_scale:g}).", "",
             "| action | " + " | ".join(h for _, h in METRICS) + " | falls |",
             "|---|" + "---:|" * (len(METRICS) + 1)]
    for r in rows:
        lines.append(f"| {r['variant']} | " + " | ".join(
            f"{r[k]['mean']:.3f} ({r[k]['diff']:+.3f} ± {r[k]['ci95']:.3f})" for k, _ in METRICS)
            + f" | {r['falls']} |")
    write_report(a.out, "turn_input", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "seeds": seeds,
                  "clock_floor": CLOCK_FLOOR, "wire_speed_limit": WIRE_LIMIT,
                  "stop_hold": True, "turn_held": turn_held, "floor_turn_held": floor_turn,
                  "turn_clip": TURN_CLIP,
                  "floor": {k: float(v.mean()) for k, v in base.items()}, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
