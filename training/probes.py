"""Probes of what limits the learned residual (issue 10's evidence), each a command.

    python training/probes.py mirror --out results/probes
    python training/probes.py midair-oracle --episodes 100 --out results/probes
    python training/probes.py tether-reach --out results/probes
    python training/probes.py midair-stretch --episodes 100 --out results/probes
    python training/probes.py floor-speed-limit --episodes 32 --out results/probes

``midair-stretch``: issue 19's stretch-only case, the midair policy against the open loop
with the tying errors held at zero and the rest randomised (test seeds).

``tether-reach``: how far the floor robot can get from its start at all: the Remote Wire
Drive is a fixed 7-link chain from the motor unit, laid in an S-curve at the start; once
it is straight the robot can go no farther.

``mirror``: is the floor walk left/right symmetric? The gait is (the right wires run the
left wires' trajectory half a period later, exactly), so a mirror-symmetric policy (the
same network for both halves of the cycle, left and right swapped) would be a natural
prior, if the robot and its tether were symmetric too. The probe replays the open loop
on nominal physics and compares the walk at gait time t with the walk at t + T/2 mirrored
(wires swapped, roll negated) against the walk at t + T (one cycle later, unmirrored):
if the first mismatch is near the second, the walk is mirror-symmetric. (It is in shape,
roll at t + T/2 being nearly -roll at t, but with a constant roll and unequal left and
right tensions: the tether leaves the motor unit to one side.)

``floor-speed-limit``: where ``policies/floor_ppo``'s tension peaks come from (issue 27).
That policy (``policies/floor`` until the balance recipe replaced it), trained without a
limit, walks the validation robots with its wire residuals' speed limited
(``EnvConfig.residual_speed_limit``) at each of a few limits, untrained for it: if the
peaks past the 120 N safe tension are single periods where the residual jumps, a limit
cuts them (and slows the walk the policy learned), where a tension-driven peak (a wire
loaded by the body) would stay.

``midair-oracle``: the best a constant wire correction can do against the tying errors in
the midair task, knowing them exactly. Each drive wire moves a front and a back leg whose
knots have independent tying errors, so one correction per wire cannot cancel both: the
probe runs the open loop with the correction that cancels the front legs' errors, the
one that cancels the back legs', and the least-squares one over both legs' joint errors,
on the validation seeds (randomised physics), paired with the open loop.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from rwd_env.evaluation import VALIDATION_SEED, Controller, mean_ci, run_episodes
from rwd_env.experiments.report import machine

REPO = Path(__file__).resolve().parents[1]


def mirror(out: Path, duration: float = 30.0, skip: float = 10.0) -> dict:
    """Mismatch of the nominal open-loop walk under the half-period mirror vs one cycle."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    env = gym.make("RemoteWireDrive-v0", obs_noise_drum_pos=0.0, obs_noise_drum_vel=0.0,
                   obs_noise_tension=0.0)
    u = env.unwrapped
    period = u.core.plan.period
    env.reset(seed=0)
    rows = []
    for _ in range(int(round(duration / u.config.control_dt))):
        info = env.step(np.zeros(4, np.float32))[4]
        rows.append(np.concatenate([[info["gait_time"], info["roll"], info["pitch"]],
                                    info["wire_tension"]]))
    rec = np.array(rows)
    tau = rec[:, 0]
    k = (tau >= skip) & (tau <= tau[-1] - period)

    def at(t):  # the record interpolated at gait times t
        return np.stack([np.interp(t, tau, rec[:, j]) for j in range(rec.shape[1])], axis=1)

    now, half, full = rec[k], at(tau[k] + period / 2), at(tau[k] + period)
    swap = [2, 3, 0, 1]
    res = {
        "roll_mean_rad": float(now[:, 1].mean()), "roll_rms_rad": float(
            np.sqrt((now[:, 1] ** 2).mean())),
        "pitch_mean_rad": float(now[:, 2].mean()),
        "tension_mean_N": now[:, 3:].mean(axis=0).tolist(),
        "roll_mirror_mismatch_rad": float(np.abs(now[:, 1] + half[:, 1]).mean()),
        "roll_cycle_mismatch_rad": float(np.abs(now[:, 1] - full[:, 1]).mean()),
        "pitch_mirror_mismatch_rad": float(np.abs(now[:, 2] - half[:, 2]).mean()),
        "pitch_cycle_mismatch_rad": float(np.abs(now[:, 2] - full[:, 2]).mean()),
        "tension_mirror_mismatch_N": float(np.abs(now[:, 3:] - half[:, 3:][:, swap]).mean()),
        "tension_cycle_mismatch_N": float(np.abs(now[:, 3:] - full[:, 3:]).mean()),
        "roll_half_period_correlation": float(np.corrcoef(now[:, 1], half[:, 1])[0, 1]),
        "gait_period_s": period, "window_s": [skip, float(tau[-1] - period)],
    }
    lines = ["# Is the floor walk mirror-symmetric?", "",
             "Regenerate: `python training/probes.py mirror --out results/probes`. Open loop, "
             f"nominal physics, no observation noise, {duration:.0f} s; gait times "
             f"{skip:.0f}-{tau[-1] - period:.1f} s. Machine: {platform.platform()}.", "",
             "| quantity | mean abs mismatch, t vs t + T/2 mirrored | t vs t + T |",
             "|---|---:|---:|"]
    for q, unit in (("roll", "rad"), ("pitch", "rad"), ("tension", "N")):
        lines.append(f"| {q} [{unit}] | {res[f'{q}_mirror_mismatch_{unit}']:.3g} | "
                     f"{res[f'{q}_cycle_mismatch_{unit}']:.3g} |")
    lines += ["", f"Roll: mean {res['roll_mean_rad']:+.3f} rad, RMS {res['roll_rms_rad']:.3f} "
              f"rad (a mirror-symmetric walk has mean 0); roll at t + T/2 against roll at t: "
              f"correlation {res['roll_half_period_correlation']:+.3f} (a mirror-symmetric "
              f"walk: -1). Mean tension per wire "
              f"(left_1, left_2, right_1, right_2): "
              + ", ".join(f"{t:.1f}" for t in res["tension_mean_N"]) + " N."]
    _write(out, "mirror", res, lines)
    return res


class Oracle(Controller):
    """A constant residual from the true tying errors of each robot (midair env)."""

    def __init__(self, kind: str):
        super().__init__(None)  # the open loop's env options
        self.name = f"oracle_{kind}"
        self.kind = kind
        self.core = None
        self._action = None

    def bind(self, core) -> None:
        self.core, self._action = core, None

    def correction(self, tying_error) -> np.ndarray:
        """(4,) m wire correction for one robot's 8 tying errors (rad).

        Leg joint angles follow the wire: q = q0 + e + G^-1 (l + delta) for each leg of a
        side, so the joint error from the tying error e is e + G^-1 delta: "front" and
        "back" cancel one leg's, "least_squares" is ``rwd_env.corrections``'."""
        from rwd_env.corrections import drum_correction
        from rwd_env.gait import PAPER_FINAL_DESIGN

        if self.kind == "least_squares":
            return drum_correction(tying_error)
        e = np.asarray(tying_error, dtype=float).reshape(4, 2)  # names.LEGS order
        out = np.zeros(4)
        for side, (front, back) in enumerate(((0, 1), (2, 3))):
            gf, gb = PAPER_FINAL_DESIGN.G_front, PAPER_FINAL_DESIGN.G_back
            delta = -gf @ e[front] if self.kind == "front" else -gb @ e[back]
            out[2 * side:2 * side + 2] = delta
        return out

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        if self._action is None:  # the episodes all start together and last the same
            scale = self.core.config.residual_scale
            a = np.array([self.correction(p.tying_error) for p in self.core.params])
            self.clipped = float(np.mean(np.abs(a / scale) > 1.0))
            self._action = np.clip(a / scale, -1.0, 1.0).astype(np.float32)
        return self._action


def midair_oracle(out: Path, episodes: int) -> dict:

    seeds = VALIDATION_SEED + np.arange(episodes)
    t0 = time.time()
    runs = {"open_loop": run_episodes("RemoteWireDriveMidair-v0", Controller(None), seeds,
                                      True)["episodes"]}
    clipped = {}
    for kind in ("front", "back", "least_squares"):
        o = Oracle(kind)
        runs[o.name] = run_episodes("RemoteWireDriveMidair-v0", o, seeds, True)["episodes"]
        clipped[o.name] = o.clipped
    base = np.array([e["foot_rms_mm"] for e in runs["open_loop"]])
    import gymnasium as gym

    from rwd_env.params import CONTROL_DT

    seconds = gym.spec("RemoteWireDriveMidair-v0").max_episode_steps * CONTROL_DT
    res = {"episodes": episodes, "first_seed": int(seeds[0]), "wall_s": time.time() - t0,
           "controllers": {}}
    for name, eps in runs.items():
        x = np.array([e["foot_rms_mm"] for e in eps])
        legs = {leg: float(np.mean([e[f"foot_rms_{leg}_mm"] for e in eps]))
                for leg in ("front_left", "back_left", "front_right", "back_right")}
        m, ci = mean_ci(x)
        dm, dci = mean_ci(x - base)
        res["controllers"][name] = {"foot_rms_mm": m, "ci95": ci, "diff_mm": dm,
                                    "diff_ci95": dci, "ratio": m / float(base.mean()),
                                    "per_leg_mm": legs,
                                    "actions_clipped": clipped.get(name, 0.0)}
    lines = ["# Midair: a constant wire correction from the true tying errors", "",
             f"Regenerate: `python training/probes.py midair-oracle --episodes {episodes} "
             f"--out results/probes`. RemoteWireDriveMidair-v0, randomised physics, "
             f"validation seeds {seeds[0]}..{seeds[-1]} (the same for every controller), "
             f"foot RMS after the first fifth of each {seconds:g} s episode as in "
             f"`training/evaluate.py`; {res['wall_s']:.0f} s on {platform.platform()}, "
             f"{os.cpu_count()} cores.", "",
             "| controller | foot RMS mm | − open loop (paired) | ratio | front_left | "
             "back_left | front_right | back_right |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name, r in res["controllers"].items():
        pl = r["per_leg_mm"]
        lines.append(f"| {name} | {r['foot_rms_mm']:.2f} ± {r['ci95']:.2f} | "
                     f"{r['diff_mm']:+.2f} ± {r['diff_ci95']:.2f} | {r['ratio']:.2f} | "
                     + " | ".join(f"{pl[k]:.2f}" for k in ("front_left", "back_left",
                                                           "front_right", "back_right"))
                     + " |")
    _write(out, "midair_oracle", res, lines)
    return res


def midair_stretch(out: Path, episodes: int = 100, policy: Path = REPO / "policies/midair"
                   ) -> dict:
    """Issue 19's stretch-only case: midair, randomised physics with the tying errors
    held at zero (``RandomizationRanges.tying_error`` = [0, 0]), the committed midair
    policy against the open loop on the test seeds, paired."""
    from rwd_env.evaluation import TEST_SEED
    from rwd_env.params import Interval, RandomizationRanges

    ranges = RandomizationRanges(tying_error=Interval(0.0, 0.0))
    seeds = TEST_SEED + np.arange(episodes)
    t0 = time.time()
    runs = {c.name: run_episodes("RemoteWireDriveMidair-v0", c, seeds, True,
                                 ranges=ranges)["episodes"]
            for c in (Controller(None), Controller(policy))}
    base = np.array([e["foot_rms_mm"] for e in runs["open_loop"]])
    pol = np.array([e["foot_rms_mm"] for e in runs[Path(policy).name]])
    d, dci = mean_ci(pol - base)
    # the bound: the trajectory oracle on each episode's physics (the same draw)
    from gymnasium.utils import seeding

    from rwd_env.envs.config import EnvConfig
    from rwd_env.envs.core import WireDriveCore
    from rwd_env.evaluation import episode_steps, rollout
    from rwd_env.oracle import trajectory_oracle

    core = WireDriveCore(EnvConfig(task="midair", domain_randomization=True, ranges=ranges),
                         episodes)
    core.reset(np.arange(episodes), [seeding.np_random(int(x))[0] for x in seeds])
    truths = core.params
    t1 = time.time()
    corr = trajectory_oracle(truths)["corrections"]
    orc = np.array([e["foot_rms_mm"] for e in rollout(
        EnvConfig(task="midair"), episode_steps("RemoteWireDriveMidair-v0"), params=truths,
        corrections=corr)["episodes"]])
    res = {"episodes": episodes, "first_seed": int(seeds[0]), "wall_s": time.time() - t0,
           "oracle_s": time.time() - t1,
           "open_loop_mm": mean_ci(base), "policy_mm": mean_ci(pol), "diff_mm": [d, dci],
           "ratio": float(pol.mean() / base.mean()), "policy": str(policy),
           "oracle_mm": mean_ci(orc), "oracle_ratio": float(orc.mean() / base.mean()),
           "policy_to_oracle": float(pol.mean() / orc.mean())}
    lines = ["# Midair, stretch only: the policy with the tying errors held at zero", "",
             f"Regenerate: `python training/probes.py midair-stretch --episodes {episodes} "
             f"--out results/probes`. RemoteWireDriveMidair-v0, randomised physics with "
             f"`tying_error` drawn from [0, 0], test seeds {seeds[0]}..{seeds[-1]}, paired; "
             f"{res['wall_s']:.0f} s on {machine()}.", "",
             "| controller | foot RMS mm | − open loop (paired) | ratio |", "|---|---:|---:|---:|",
             f"| open loop | {base.mean():.2f} ± {res['open_loop_mm'][1]:.2f} | | 1.00 |",
             f"| `{Path(policy).name}` | {pol.mean():.2f} ± {res['policy_mm'][1]:.2f} | "
             f"{d:+.2f} ± {dci:.2f} | {res['ratio']:.2f} |",
             f"| trajectory oracle (`rwd_env.oracle`: true physics, true foot error) | "
             f"{orc.mean():.2f} ± {res['oracle_mm'][1]:.2f} | {mean_ci(orc - base)[0]:+.2f} ± "
             f"{mean_ci(orc - base)[1]:.2f} | {res['oracle_ratio']:.2f} |", "",
             f"Issue 19's target, policy <= 0.5x the open loop: "
             f"{'met' if res['ratio'] <= 0.5 else 'not met'} ({res['ratio']:.2f}x; the "
             f"policy leaves {res['policy_to_oracle']:.2f}x the oracle's foot RMS; the "
             f"oracle, {res['oracle_s']:.0f} s, runs each episode's physics from the home "
             f"pose as the episodes do)."]
    _write(out, "midair_stretch", res, lines)
    return res


def tether_reach(out: Path, episodes: int = 100) -> dict:
    """How far the robot can get from its start before the Remote Wire Drive is straight:
    the chain's length from joint 1 to the torso frame against the distance there at the
    start (``info["tether_slack"]`` at reset), nominal and over randomised tether starts."""
    import gymnasium as gym

    import rwd_env  # noqa: F401

    nominal = gym.make("RemoteWireDrive-v0").unwrapped
    slack = float(nominal.reset(seed=0)[1]["tether_slack"])
    chain = nominal.core.sim.tether_length
    span = chain - slack
    env = gym.make("RemoteWireDrive-v0", domain_randomization=True).unwrapped
    reach = np.array([float(env.reset(seed=int(seed))[1]["tether_slack"])
                      for seed in VALIDATION_SEED + np.arange(episodes)])
    res = {"chain_length_m": chain, "home_span_m": span, "reach_m": slack,
           "randomized_reach_m": {"mean": float(reach.mean()), "min": float(reach.min()),
                                  "max": float(reach.max()), "episodes": episodes,
                                  "first_seed": int(VALIDATION_SEED)}}
    lines = ["# How far the tether lets the floor robot go", "",
             "Regenerate: `python training/probes.py tether-reach --out results/probes`. "
             f"Layout `{nominal.config.tether_layout}` (the default), nominal model, home "
             "pose (`rwd_env.model.home_qpos`); "
             f"machine {platform.platform()}.", "",
             f"Joint 1 to torso frame along the chain: {chain:.3f} m; straight-line distance "
             f"in the home pose: {span:.3f} m; so the torso can get at most "
             f"**{chain - span:.3f} m** farther from the motor unit's outlet than at the start, "
             f"however it walks (the 7-link chain is then straight).", "",
             f"Randomised tether starts (`RandomizationRanges`, validation seeds "
             f"{VALIDATION_SEED}..{VALIDATION_SEED + episodes - 1}): reach "
             f"{reach.mean():.3f} m on average, {reach.min():.3f}-{reach.max():.3f} m."]
    _write(out, "tether_reach", res, lines)
    return res


SPEED_LIMITS = (None, 0.075, 0.04, 0.03)  # m/s of wire residual; None: unlimited


def floor_speed_limit(out: Path, episodes: int = 32,
                      policy: Path = REPO / "policies/floor_ppo") -> dict:
    """``policy`` on ``episodes`` randomised validation robots at each ``SPEED_LIMITS``."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.evaluation import episode_steps, rollout
    from rwd_env.mpc import SAFE_TENSION_N

    t0 = time.time()
    seeds = [VALIDATION_SEED + i for i in range(episodes)]
    ctrl = Controller(policy)
    ol = rollout(EnvConfig(domain_randomization=True), episode_steps("RemoteWireDrive-v0"),
                 seeds=seeds)["episodes"]
    ol_speed = float(np.mean([e["free_speed_cm_s"] for e in ol]))
    rows = []
    for lim in SPEED_LIMITS:
        cfg = EnvConfig(domain_randomization=True,
                        **{**ctrl.env_kwargs(), "residual_speed_limit": lim})
        over = np.zeros(len(seeds), dtype=np.int64)  # periods in a row over the limit now
        longest = np.zeros(len(seeds), dtype=np.int64)

        def count(t, info, done, over=over, longest=longest):
            hot = (info["wire_tension"].max(axis=1) > SAFE_TENSION_N) & ~done
            over[:] = np.where(hot, over + 1, 0)
            np.maximum(longest, over, out=longest)

        eps = rollout(cfg, episode_steps("RemoteWireDrive-v0"), seeds=seeds,
                      controller=ctrl, on_step=count)["episodes"]
        peak = np.array([e["peak_tension_N"] for e in eps])
        row = {"limit_m_s": lim, "over_safe": int((peak > SAFE_TENSION_N).sum()),
               "longest_over_safe_periods": int(longest.max()),
               "peak_max_N": float(peak.max()), "peak_mean_N": float(peak.mean()),
               "falls": float(np.mean([e["fell"] for e in eps]))}
        for k in ("free_speed_cm_s", "roll_rms_rad", "pitch_rms_rad", "drag_fraction"):
            row[k] = mean_ci([e[k] for e in eps])
        rows.append(row)
    ref = {k: float(np.mean([e[k] for e in ol])) for k in
           ("roll_rms_rad", "pitch_rms_rad", "drag_fraction")}
    res = {"policy": str(policy.relative_to(REPO) if policy.is_relative_to(REPO) else policy),
           "seeds": seeds, "open_loop_speed_cm_s": ol_speed, "open_loop": ref, "rows": rows}
    lines = ["# Where the floor policy's tension peaks come from", "",
             f"Regenerate: `python training/probes.py floor-speed-limit --episodes {episodes} "
             f"--out results/probes`. `{res['policy']}` (trained without a limit) on "
             f"{episodes} randomised validation robots (seeds {seeds[0]}..{seeds[-1]}), each "
             f"walk to the chain's end, a fall or 30 s, with its wire residuals' speed "
             f"limited (`EnvConfig.residual_speed_limit`) after training; ratios to the open "
             f"loop on the same robots (speed {ol_speed:.2f} cm/s); machine "
             f"{platform.platform()}, {time.time() - t0:.0f} s.", "",
             f"| limit [m/s] | speed | roll | pitch | drag | falls | peak tension, mean / "
             f"max [N] | robots over {SAFE_TENSION_N:.0f} N | longest time over it [control "
             f"periods] |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lim = "none" if r["limit_m_s"] is None else f"{r['limit_m_s']:g}"
        lines.append(
            f"| {lim} | {r['free_speed_cm_s'][0] / ol_speed:.2f}x | "
            f"{r['roll_rms_rad'][0] / ref['roll_rms_rad']:.2f}x | "
            f"{r['pitch_rms_rad'][0] / ref['pitch_rms_rad']:.2f}x | "
            f"{r['drag_fraction'][0] / ref['drag_fraction']:.2f}x | {r['falls']:.2f} | "
            f"{r['peak_mean_N']:.0f} / {r['peak_max_N']:.0f} | {r['over_safe']} | "
            f"{r['longest_over_safe_periods']} |")
    _write(out, "floor_speed_limit", res, lines)
    return res


def _write(out: Path, name: str, res: dict, lines: list[str]) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(res, indent=2))
    (out / f"{name}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("probe", choices=["mirror", "midair-oracle", "tether-reach",
                                      "midair-stretch", "floor-speed-limit"])
    ap.add_argument("--episodes", type=int, default=100,
                    help="midair-oracle, tether-reach, floor-speed-limit: episodes "
                         "(validation seeds); midair-stretch: episodes (test seeds)")
    ap.add_argument("--out", type=Path, default=REPO / "results/probes")
    a = ap.parse_args(argv)
    if a.episodes < 1:
        print(f"error: --episodes must be >= 1, got {a.episodes}", file=sys.stderr)
        return 2
    if a.probe == "mirror":
        mirror(a.out)
    elif a.probe == "tether-reach":
        tether_reach(a.out, a.episodes)
    elif a.probe == "midair-stretch":
        midair_stretch(a.out, a.episodes)
    elif a.probe == "floor-speed-limit":
        floor_speed_limit(a.out, a.episodes)
    else:
        midair_oracle(a.out, a.episodes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
