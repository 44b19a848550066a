"""Can a governor outside the policy keep a probe's wires under the 120 N safe tension? Each
command policy walks the env's random commands as the committed policy's targets are
measured (the gait clock's floor at 0.5 and the held stop), bare and under each governor:

- ``tension L``: an integral law on each wire's tension, read from the simulator (the true
  tension, so a bound on what the motor-current estimate could do): the wire's relief
  grows by ``RELIEF_GAIN`` x its excess over L N each control period and shrinks by the
  same x its margin below, within [0, ``RELIEF_MAX``], and is paid out through the
  policy's wire residual (relief / residual_scale added to it; the residual's speed limit
  and clip then apply as to the policy's own);
- ``ceiling S``: the gait clock's walking scale capped at S (the clock action clipped);
- ``wire V``: each wire command moved at most V m/s from the last, plan and residual
  together (``EnvConfig.wire_speed_limit``, as the runner's ``--wire-speed-limit``).

Per controller and governor: the robots whose walk pulled a wire to 120 N, the control
periods above 120 N and how long each excursion lasted, the walking scale, the drum speed
and the feet on the floor at those periods against all periods, and the balance figures
(``training/evaluate.py``'s).

    python results/goal_walk/balance_bound/probes/governors.py --robots 100 \\
        --seed 500000 --policy runs/ps3/policies/heavyn3m_s11 \\
        --policy policies/floor_command_goal --tension 100 --ceiling 1.0 --wire 0.05 \\
        --out results/goal_walk/balance_bound/probes/val/governors

Writes ``governors.{md,json,png}`` under ``--out``.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.envs.config import EnvConfig
from rwd_env.evaluation import (
    ClockGoverned,
    Controller,
    StopHeld,
    WireSpeedLimited,
    episode_steps,
    rollout,
)
from rwd_env.experiments.report import machine
from rwd_env.params import WIRE_STIFFNESS

SCRIPT = "results/goal_walk/balance_bound/probes/governors.py"
SAFE_N = 120.0  # N: the safe tension the probes are counted against (0.6 x 200 N)
RELIEF_GAIN = 0.5 / WIRE_STIFFNESS  # m per N per period: half the excess of a rigid wire
RELIEF_MAX = 0.015  # m: the command clamp's margin (EnvConfig.wire_margin)
MOVED_FROM_S = 5.0  # s: the ground covered is counted from here to the walk's end (ground.py)
WINDOW_S = 4.0  # s: the figure's window around the bare walk's highest tension


def relief_step(relief: np.ndarray, tension: np.ndarray, limit: float) -> np.ndarray:
    """(n, 4) m: the next relief from the last (n, 4) m and the tension (n, 4) N."""
    return np.clip(relief + RELIEF_GAIN * (tension - limit), 0.0, RELIEF_MAX)


def clock_cap(actions: np.ndarray, cfg: EnvConfig, ceiling: float) -> np.ndarray:
    """Actions (n, act_dim) with the clock action (entry 4) clipped so that the walking
    scale, walking_scale x (1 + modulation_scale x a4), is at most ``ceiling``."""
    a = np.array(actions, dtype=np.float64)
    top = (ceiling / cfg.walking_scale - 1.0) / cfg.modulation_scale
    a[:, 4] = np.minimum(a[:, 4], top)
    return a


def excursions(over: np.ndarray) -> list[int]:
    """Lengths (control periods) of the runs of True down each column of ``over`` (T, n)."""
    out = []
    for col in np.asarray(over, dtype=int).T:
        d = np.diff(np.r_[0, col, 0])
        out += (np.flatnonzero(d == -1) - np.flatnonzero(d == 1)).tolist()
    return out


class Governed(Controller):
    """``inner`` (a Controller) with one governor: ``kind`` None, "tension", "ceiling"
    or "wire" at ``value`` (N, a walking scale or m/s)."""

    def __init__(self, inner: Controller, kind: str | None, value: float | None):
        if kind not in (None, "tension", "ceiling", "wire"):
            raise ValueError(f"kind must be None, 'tension', 'ceiling' or 'wire', got "
                             f"{kind!r}")
        if kind == "wire":  # the evaluation's own wrapper, as evaluate.py walks it
            inner = WireSpeedLimited(inner, value)
        self.inner, self.kind, self.value = inner, kind, value
        self.name, self.run_dir, self.cfg = inner.name, inner.run_dir, inner.cfg

    def env_kwargs(self) -> dict:
        return self.inner.env_kwargs()

    def bind(self, core) -> None:
        self.core = core
        self.inner.bind(core)
        self.relief = np.zeros((core.n, 4))

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        a = np.array(self.inner.act(obs, act_dim), dtype=np.float64)
        if self.kind == "tension":
            self.relief = relief_step(self.relief, self.core.sim.wire_tension(), self.value)
            a[:, :4] += self.relief / self.cfg.residual_scale
        elif self.kind == "ceiling":
            a = clock_cap(a, self.cfg, self.value)
        return a


def walk(policy: Path, kind: str | None, value: float | None, seeds: list[int]) -> dict:
    c = Controller(policy)
    if c.cfg is None or not c.cfg.commands or not c.cfg.gait_modulation:
        raise ValueError(f"{policy}: expected a command policy with gait modulation")
    g = Governed(StopHeld(ClockGoverned(c, 0.5)), kind, value)
    cfg = EnvConfig(task="floor", domain_randomization=True, **g.env_kwargs())
    tension, speed, feet, live, tau, xy = [], [], [], [], [], []

    def on_step(t, info, ended):
        sim = g.core.sim
        tension.append(sim.wire_tension().max(axis=1))
        speed.append(np.abs(sim.drum_velocity()).max(axis=1))
        feet.append(sim.foot_contacts().sum(axis=1))
        tau.append(g.core.tau.copy())
        live.append(~ended)
        xy.append(np.stack([info["x_position"], info["y_position"]], axis=1).copy())

    r = rollout(cfg, episode_steps("RemoteWireDrive-v0"), seeds=seeds, controller=g,
                on_step=on_step)
    tension, speed, feet, live = (np.array(x) for x in (tension, speed, feet, live))
    tau = np.array(tau)
    scale = np.diff(tau, axis=0, prepend=np.zeros((1, len(seeds)))) / cfg.control_dt
    over = (tension > SAFE_N) & live
    runs = excursions(over)
    walking = live & (scale > 0.05)
    e = r["episodes"]
    xy = np.array(xy)  # a walk's info stays at its last step once it has ended
    k0 = int(round(MOVED_FROM_S / cfg.control_dt))
    moved = np.hypot(*(xy[-1] - xy[k0]).T)

    def mean(k):
        return float(np.mean([x[k] for x in e]))

    return {"policy": policy.as_posix(), "name": c.name,
            "governor": "none" if kind is None else f"{kind} {value:g}",
            "robots_at_safe": int(sum(x["peak_tension_N"] >= SAFE_N for x in e)),
            "periods_over": int(over.sum()), "excursions": len(runs),
            "one_period": int(sum(n == 1 for n in runs)),
            "scale_over": float(np.median(scale[over])) if over.any() else None,
            "scale_walking": float(np.median(scale[walking])),
            "drum_speed_over": float(np.median(speed[over])) if over.any() else None,
            "drum_speed_all": float(np.median(speed[live])),
            "one_foot_over": float(np.mean(feet[over] == 1)) if over.any() else None,
            "one_foot_all": float(np.mean(feet[live] == 1)),
            "peak_N": float(max(x["peak_tension_N"] for x in e)),
            "roll_rad": mean("roll_rms_rad"), "pitch_rad": mean("pitch_rms_rad"),
            "drag": mean("drag_fraction"), "fell": mean("fell"),
            "moved_m": float(np.median(moved)),
            # per control period and robot (not written): the figure's traces
            "trace": {"tension_N": tension, "drum_speed": speed, "live": live}}


def figure(walks: list[dict], seeds: list[int], path: Path, dt: float) -> int:
    """The largest wire tension and the fastest drum's speed, period by period, over
    ``WINDOW_S`` around the highest live period of one robot's bare walk, the first
    policy's under each governor: the robot whose bare walk spent the most periods over
    ``SAFE_N`` (the first on a tie). A walk's line stops where it ended. Returns that
    robot's seed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    first = [w for w in walks if w["policy"] == walks[0]["policy"]]
    tr = first[0]["trace"]
    i = int(np.argmax(((tr["tension_N"] > SAFE_N) & tr["live"]).sum(axis=0)))
    k = int(np.argmax(np.where(tr["live"][:, i], tr["tension_N"][:, i], -np.inf)))
    half = int(round(WINDOW_S / 2 / dt))
    lo, hi = max(k - half, 0), min(k + half + 1, len(tr["tension_N"]))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for j, w in enumerate(first):
        t = np.arange(lo + 1, hi + 1) * dt
        live = w["trace"]["live"][lo:hi, i]
        style = dict(color="k", lw=1.6, zorder=1) if j == 0 else dict(lw=0.9, zorder=2)
        for ax, key, f in ((a1, "tension_N", 1.0), (a2, "drum_speed", 100.0)):
            y = np.where(live, f * w["trace"][key][lo:hi, i], np.nan)
            ax.plot(t, y, marker=".", ms=2.5, label=w["governor"], **style)
    a1.axhline(SAFE_N, color="k", ls="--", lw=0.8)
    a1.set_ylabel("largest wire tension [N]")
    a2.set_ylabel("fastest drum [cm/s]")
    a2.set_xlabel("time [s] (one dot a control period)")
    a1.legend(fontsize=8, ncol=len(first))
    a1.set_title(f"{first[0]['name']}, robot {seeds[i]}: {WINDOW_S:g} s around its bare "
                 f"walk's highest tension, under each governor (dashed: {SAFE_N:g} N)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return seeds[i]


def row(r: dict) -> str:
    so = "-" if r["scale_over"] is None else f"{r['scale_over']:.2f}"
    ds = "-" if r["drum_speed_over"] is None else f"{100 * r['drum_speed_over']:.1f}"
    of = "-" if r["one_foot_over"] is None else f"{100 * r['one_foot_over']:.0f}"
    return (f"| `{r['name']}` | {r['governor']} | {r['robots_at_safe']} | "
            f"{r['periods_over']} | {r['one_period']} of {r['excursions']} | {so} / "
            f"{r['scale_walking']:.2f} | {ds} / {100 * r['drum_speed_all']:.1f} | {of} / "
            f"{100 * r['one_foot_all']:.0f} % | {r['peak_N']:.0f} | {r['roll_rad']:.3f} | "
            f"{r['pitch_rad']:.3f} | {r['drag']:.3f} | {r['fell']:.2f} | "
            f"{100 * r['moved_m']:.1f} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", type=Path, action="append", required=True)
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=500000)
    ap.add_argument("--tension", type=float, action="append", default=[], metavar="N",
                    help="a tension governor's limit (N); repeat for more")
    ap.add_argument("--ceiling", type=float, action="append", default=[], metavar="S",
                    help="a walking-scale ceiling; repeat for more")
    ap.add_argument("--wire", type=float, action="append", default=[], metavar="V",
                    help="a wire command speed limit (m/s); repeat for more")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    if a.robots < 1:
        ap.error(f"--robots must be >= 1, got {a.robots}")
    for v in a.tension:
        if not 0 < v < 200:
            ap.error(f"--tension must be in (0, 200) N, got {v}")
    for v in a.ceiling:
        if not 0 < v <= 2:
            ap.error(f"--ceiling must be a walking scale in (0, 2], got {v}")
    for v in a.wire:
        if not v > 0:
            ap.error(f"--wire must be a speed > 0 m/s, got {v}")
    seeds = list(range(a.seed, a.seed + a.robots))
    govs = [(None, None)] + [("tension", v) for v in a.tension] \
        + [("ceiling", v) for v in a.ceiling] + [("wire", v) for v in a.wire]
    t0 = time.time()
    walks = [walk(p, k, v, seeds) for p in a.policy for k, v in govs]
    cmd = "python " + " ".join([SCRIPT] + [x.as_posix() if isinstance(x, Path) else x
                                            for x in (argv if argv is not None else
                                                      sys.argv[1:])])
    host = machine()
    lines = [f"Regenerate: `{cmd}`", "",
             f"Machine: {host}; {(time.time() - t0) / 60:.1f} min. {a.robots} randomised "
             f"validation robots (env seeds {seeds[0]}..{seeds[-1]}), the same for every "
             f"row, each one walk of 30 s to the env's own random commands with the gait "
             f"clock's floor at 0.5 and the held stop. `tension L`: each wire paid out "
             f"through the residual while its true tension is above L N (an integral law, "
             f"{RELIEF_GAIN * 1e6:.0f} um per N a period, at most {RELIEF_MAX * 100:g} cm); "
             f"`ceiling S`: the walking scale capped at S; `wire V`: each wire command "
             f"moved at most V m/s from the last (`EnvConfig.wire_speed_limit`). Over "
             f"{SAFE_N:g} N: control "
             f"periods whose largest wire tension passed it; excursion: a run of such "
             f"periods in one walk. Walking scale: the gait clock's rate, the median over "
             f"the periods over {SAFE_N:g} N against the median over all periods with the "
             f"clock running (> 0.05). Drum speed: the fastest drum's, the median over the "
             f"periods over {SAFE_N:g} N against the median over all; one foot: the share "
             f"of those periods, and of all, with one foot alone on the floor. Moved: the "
             f"torso's straight distance from where it stood at {MOVED_FROM_S:g} s to where "
             f"the walk ended.", "",
             f"| policy | governor | robots at {SAFE_N:g} N | periods over {SAFE_N:g} N | "
             "excursions one period long | walking scale, over / walking | drum speed, "
             "over / all [cm/s] | one foot down, over / all | peak [N] | "
             "roll RMS [rad] | pitch RMS [rad] | swing-drag | falls | moved after "
             f"{MOVED_FROM_S:g} s, median [cm] |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    lines += [row(r) for r in walks]
    a.out.mkdir(parents=True, exist_ok=True)
    seed = figure(walks, seeds, a.out / "governors.png", EnvConfig().control_dt)
    lines += ["", f"`governors.png`: robot {seed}, the first policy's walk under each "
              f"governor, {WINDOW_S:g} s around the bare walk's highest tension: the robot "
              f"whose bare walk spent the most periods over {SAFE_N:g} N."]
    for w in walks:
        w.pop("trace")
    (a.out / "governors.md").write_text("\n".join(lines) + "\n")
    (a.out / "governors.json").write_text(json.dumps(
        {"command": cmd, "machine": host, "seeds": seeds, "walks": walks}, indent=1))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
