"""Walking to a goal: a command-conditioned floor policy steered by a simulated operator.

    python -m rwd_env.experiments.goal_walk --policy policies/floor_command --robots 100 \
        --seed 900000 --out results/goal_walk

Each robot (randomised physics, env seed ``--seed`` + i: test seeds by default) gets one
goal on the floor, drawn (numpy seed ``--goal-seed``) over what the chain lets it reach:
ahead of it between ``GOAL_NEAR`` and ``GOAL_FAR`` of the walking room
(``rwd_env.tether.walking_room`` with ``GOAL_LATERAL`` of side room), and up to
``GOAL_LATERAL`` to either side. An overhead tracker (``rwd_env.operator.Tracker``:
10 Hz, 100 ms late, 5 mm and 0.02 rad of noise) reports the torso pose to a
``GoalOperator``, whose command the policy reads each step (as the hardware runner's
``--commands udp:PORT --goal X Y`` does). The walk runs 30 s, or until the chain is
straight, a fall, or the robot has stood within the operator's stop radius for a second.

Per robot (``"robots"`` in the JSON): the goal and where the walk ended (m, in the start
frame: the start at the origin, +x its start heading), the distance between them
(``error_m``), the heading error there (``heading_error_rad``: the torso's yaw against
the bearing from the start to the goal, the way it was sent, which the operator holds
near the goal), ``fell``, ``time_s`` (when it first came within
``ARRIVED_M`` of the goal; None if never), the speed along the straight path to it and
the walk's peak wire tension (``peak_tension_N``). The open loop walks the same robots
unsteered, for its speed. Writes ``<out>/goal_walk.{md,json}`` and ``goal_walk.png`` (the
paths from above).

``--clock-floor SCALE`` keeps the policy's gait clock at that walking scale or faster
while the operator asks it forward (``rwd_env.envs.action.clock_floor``; the runner's
``--clock-floor``): ``policies/floor_command_goal`` otherwise stops its clock while still
asked to walk (``results/goal_walk/clock_floor/``).

``--steer-open-loop`` instead of ``--policy`` steers the open loop itself, the baseline any
command policy has to beat: ``OpenLoopSteering`` turns the operator's command into the
gait's own inputs (walking scale and turn), by the open loop's measured response
(``results/commands/range.md``), with no residual.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import platform
import time
from pathlib import Path

import numpy as np

from rwd_env.envs.action import clock_floor as governed_clock
from rwd_env.envs.action import clock_floor_action
from rwd_env.evaluation import TEST_SEED, Controller, WireSpeedLimited, mean_ci, rollout
from rwd_env.experiments.report import machine, write_report
from rwd_env.operator import (
    ARRIVED_M,
    GOAL_FAR,
    GOAL_LATERAL,
    GOAL_NEAR,
    GoalOperator,
    PoseTracker,
    Tracker,
    goal_room,
    planar_pose,
    to_world,
    wrap,
)
from rwd_env.params import CONTROL_DT

STEPS = int(round(30.0 / CONTROL_DT))
SETTLE_S = 1.0  # s inside the stop radius that end a walk
STOP_RADIUS = GoalOperator.stop_radius  # m: the operators stop the robot inside it


def room_ahead() -> float:
    """m the chain lets the torso walk ahead within GOAL_LATERAL of its start line."""
    return goal_room()


# The open loop's measured response to its gait inputs (python -m
# rwd_env.experiments.command_range --robots 16 --seconds 30 --out results/commands: the
# means over 16 randomised validation robots; tests/test_experiments.py checks them against
# results/commands/range.json). Forward speed (m/s) at walking scales 0.5, 0.75 and 1 with
# no turn (and none at a standstill, 0); yaw rate (rad/s) at turns -1, -0.5, 0, 0.5, 1
# with walking scale 1. The open loop turns left more weakly than right: its commanded
# range is the weaker side's full turn.
OL_SCALES = (0.0, 0.5, 0.75, 1.0)
OL_SPEEDS = (0.0, 0.0028, 0.0048, 0.0085)
OL_TURNS = (-1.0, -0.5, 0.0, 0.5, 1.0)
OL_YAW_RATES = (-0.0325, -0.0057, -0.0007, 0.0032, 0.0179)
OL_FORWARD_MAX, OL_YAW_RATE_MAX = OL_SPEEDS[-1], OL_YAW_RATES[-1]
# the largest modulation the env takes (< 1: the walking scale stays above 0): walking
# scales 0.01-1.99, turns up to 0.99 either way
OL_MODULATION = 0.99


def command_slot(config) -> slice:
    """Where the observation of ``config`` holds the ``command`` piece."""
    from rwd_env.envs.observation import observation_layout

    piece = {p["name"]: p for p in observation_layout(config)}["command"]
    return slice(piece["start"], piece["stop"])


class OpenLoopSteering(Controller):
    """The open loop steered by a walking command: no residual; the walking scale and the
    turn (the gait's own inputs, through ``gait_modulation`` at ``OL_MODULATION``) set
    from the command in the observation by the open loop's measured response
    (``OL_SPEEDS``, ``OL_YAW_RATES``, interpolated). Its command ranges are what that
    response reaches: forward up to ``OL_FORWARD_MAX``, yaw rate up to
    ``OL_YAW_RATE_MAX`` either way."""

    def __init__(self):
        from rwd_env.envs.config import EnvConfig

        super().__init__(None)
        self.name = "open_loop_steered"
        self.cfg = EnvConfig(task="floor", gait_modulation=True, modulation_scale=OL_MODULATION,
                             commands=True, command_forward_max=OL_FORWARD_MAX,
                             command_yaw_rate_max=OL_YAW_RATE_MAX)

    def env_kwargs(self) -> dict:
        from rwd_env.envs.config import policy_options

        return policy_options(self.cfg)

    def bind(self, core) -> None:
        self.slot = command_slot(core.config)

    def gait_inputs(self, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(walking scale, turn) (n,) each for commands (n, 2)."""
        scale = np.interp(command[:, 0], OL_SPEEDS, OL_SCALES)
        turn = np.interp(command[:, 1], OL_YAW_RATES, OL_TURNS)
        return scale, turn

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        scale, turn = self.gait_inputs(obs[:, self.slot])
        a = np.zeros((len(obs), act_dim), np.float32)
        m = OL_MODULATION  # walking scale = 1 x (1 + m a4), turn = m a5
        a[:, 4] = np.clip((scale - 1.0) / m, -1.0, 1.0)
        a[:, 5] = np.clip(turn / m, -1.0, 1.0)
        return a


def draw_goals(n: int, room: float, seed: int) -> np.ndarray:
    """(n, 2) goals relative to the start (+x ahead), m."""
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(GOAL_NEAR * room, GOAL_FAR * room, n),
                     rng.uniform(-GOAL_LATERAL, GOAL_LATERAL, n)], axis=1)


class CommandedController(Controller):
    """A command-conditioned policy (a ``Controller``) walking to commands set from
    outside: ``walk_to`` puts them on the core (reward, info) and into the observation's
    ``command`` piece, as the hardware runner builds it, before the policy acts.
    ``clock_floor`` (a walking scale): the gait clock runs at least that fast while the
    command asks to walk forward (``rwd_env.envs.action.clock_floor``, as the runner's
    ``--clock-floor``); None: the policy's own clock. ``stop_hold``: while the command is
    zero the wires are held where they were and the clock at its slowest
    (``EnvConfig.stop_hold``, set on the env it walks, as the runner's ``--stop-hold``).
    ``back_up`` (a turn input): a command to turn on the spot walks the gait backward,
    steered by that turn (``EnvConfig.back_up``, as the runner's ``--back-up``); None: the
    policy's."""

    def __init__(self, policy: Controller, clock_floor: float | None = None,
                 stop_hold: bool = False, back_up: float | None = None):
        self.inner = policy
        self.name, self.run_dir, self.cfg = policy.name, policy.run_dir, policy.cfg
        if self.cfg is None or not self.cfg.commands:
            raise ValueError(f"{policy.name} takes no command: this steers a policy trained "
                             f"with commands (EnvConfig.commands)")
        if clock_floor is not None:  # refused here, before any walk, if it cannot apply
            clock_floor_action(self.cfg, clock_floor)
        if stop_hold and not self.cfg.gait_modulation:
            raise ValueError(f"{policy.name} has no gait modulation: stop_hold holds the "
                             f"wires with the gait clock at its slowest")
        self.clock_floor, self.stop_hold = clock_floor, bool(stop_hold)
        self.back_up = back_up
        if back_up is not None:  # refused here, before any walk, if it cannot apply
            dataclasses.replace(self.cfg, back_up=back_up)

    def env_kwargs(self) -> dict:
        kw = self.inner.env_kwargs()
        kw = {**kw, "stop_hold": True} if self.stop_hold else kw
        return kw if self.back_up is None else {**kw, "back_up": self.back_up}

    def bind(self, core) -> None:
        self.core = core
        self.slot = command_slot(core.config)
        self.inner.bind(core)

    def walk_to(self, obs: np.ndarray, commands: np.ndarray, act_dim: int) -> np.ndarray:
        """The policy's actions for ``obs`` with ``commands`` (n, 2) in force."""
        alive = np.flatnonzero(self.core.alive)
        self.core.set_command(alive, commands[alive])
        obs = obs.copy()
        obs[:, self.slot] = commands
        a = self.inner.act(obs, act_dim)
        if self.clock_floor is None:
            return a
        return governed_clock(self.cfg, a, commands, self.clock_floor)


class SteeredController(CommandedController):
    """``policy`` walking to a command that a ``GoalOperator`` per robot sets from
    ``Tracker`` reports of the true torso pose. ``seed``: the tracker's noise, one draw
    for all robots; a sequence of seeds gives each robot a tracker of its own (as the
    emulated bus's ``PoseFeed`` of one robot draws it). ``operator``: ``GoalOperator``
    settings that replace its defaults (``yaw_gain``, ``slow_radius``, ``ramp_to_stop``,
    ``forward_max``: m/s, by default the policy's command range). ``clock_floor``,
    ``stop_hold`` and ``back_up``: ``CommandedController``'s."""

    def __init__(self, policy: Controller, goals: np.ndarray, tracker: Tracker, seed,
                 stop_radius: float = STOP_RADIUS, operator: dict | None = None,
                 clock_floor: float | None = None, stop_hold: bool = False,
                 back_up: float | None = None):
        super().__init__(policy, clock_floor, stop_hold, back_up)
        self.goals, self.tracker_cfg, self.seed = goals, tracker, seed
        self.stop_radius = stop_radius
        self.operator = dict(operator or {})
        unknown = set(self.operator) - {"yaw_gain", "slow_radius", "forward_max",
                                        "ramp_to_stop", "stop_behind", "switch_band"}
        if unknown:
            raise ValueError(f"operator settings must be among yaw_gain, slow_radius, "
                             f"forward_max, ramp_to_stop, stop_behind, switch_band, got "
                             f"{sorted(unknown)}")

    def bind(self, core) -> None:
        """Called before the robots are reset: their start is read at the first step."""
        super().bind(core)
        self.start = None
        if np.ndim(self.seed):
            if len(self.seed) != core.n:
                raise ValueError(f"need one tracker seed per robot ({core.n}), got "
                                 f"{len(self.seed)}")
            self.trackers = [PoseTracker(self.tracker_cfg, 1, np.random.default_rng(int(s)))
                             for s in self.seed]
        else:
            self.trackers = [PoseTracker(self.tracker_cfg, core.n,
                                         np.random.default_rng(self.seed))]
        self.t = 0
        self.commands = np.zeros((core.n, 2))

    def _start(self) -> None:
        """Each robot's start pose (x, y, heading) and its operator, after the reset: the
        goals are in each robot's start frame (+x its start heading), the operators' in the
        world's."""
        core, c = self.core, self.cfg
        self.start = np.concatenate([core.start_pos[:, :2], core.heading[:, None]], axis=1)
        self.world_goals = self.start[:, :2] + to_world(self.goals, self.start[:, 2])
        # each operator arrives facing the way it sent the robot: the bearing from the
        # start to the goal, the heading the figure heading_error_rad is measured against
        settings = {"forward_max": c.command_forward_max, **self.operator}
        self.ops = [GoalOperator(tuple(self.world_goals[i]), yaw_rate_max=c.command_yaw_rate_max,
                                 stop_radius=self.stop_radius, heading=float(self.start[i, 2]
                                               + np.arctan2(self.goals[i, 1], self.goals[i, 0])),
                                 **settings)
                    for i in range(core.n)]

    def steer(self, seen: np.ndarray, new: bool, obs: np.ndarray) -> np.ndarray:
        """(n, 2) commands from the trackers' newest reports ``seen`` (n, 3) at control
        step ``self.t``; ``new``: a report arrived this step; ``obs``: the policy's
        observation. Each robot's ``GoalOperator``; an operator of another law overrides
        this (``stop_drift``'s and ``approach``'s probes)."""
        return np.concatenate([op.command(seen[i]) for i, op in enumerate(self.ops)])

    def act(self, obs: np.ndarray, act_dim: int) -> np.ndarray:
        if self.start is None:
            self._start()
        poses, t = planar_pose(self.core.sim), self.t * CONTROL_DT
        if len(self.trackers) == 1:
            seen, new = self.trackers[0].observe(t, poses)
        else:
            each = [tr.observe(t, poses[i:i + 1]) for i, tr in enumerate(self.trackers)]
            seen = None if each[0][0] is None else np.concatenate([s for s, _ in each])
            new = any(n for _, n in each)
        if seen is not None:  # before the first report the command stays zero
            self.commands = self.steer(seen, new, obs)
        self.t += 1
        return self.walk_to(obs, self.commands, act_dim)


def settle(near: np.ndarray, t: int, done: np.ndarray, inside: np.ndarray,
           settled: np.ndarray, linger: float) -> None:
    """One control step ``t`` of the walks' end rule, in place: ``inside`` (n,) counts each
    robot's steps in a row within its stop radius (``near`` (n,) bool now), ``settled``
    (n,) s is when it first stood ``SETTLE_S`` there (NaN: not yet), and ``done`` (n,) is
    set once it has been settled ``linger`` s."""
    inside[:] = np.where(near, inside + 1, 0)
    now = (t + 1) * CONTROL_DT
    new = np.isnan(settled) & (inside * CONTROL_DT >= SETTLE_S) & ~done
    settled[new] = now  # arrived and stood there
    done |= ~np.isnan(settled) & (now - settled >= linger - 1e-9)  # the walk ends


def run(policy: Controller, robots: int, seed: int, goal_seed: int, tracker: Tracker,
        steps: int = STEPS, stop_radius: float = STOP_RADIUS, params=None,
        goals: np.ndarray | None = None, tracker_seed=None, operator: dict | None = None,
        open_loop: bool = True, clock_floor: float | None = None, stop_hold: bool = False,
        linger: float = 0.0, steered=None, back_up: float | None = None) -> dict:
    """``policy`` (a command-conditioned ``Controller``) steered to one goal per robot.

    By default robot i is the randomised robot of env seed ``seed`` + i, the goals are
    ``draw_goals(robots, room, goal_seed)`` and the tracker's noise is drawn from
    ``goal_seed``. ``params`` (one ``PhysicsParams`` per robot) walks those robots
    instead, from the home pose and without randomisation (what the emulated bus
    simulates); ``goals`` (robots, 2) m in the start frame replaces the draw;
    ``tracker_seed`` the tracker's noise seed (one per robot: a tracker each);
    ``operator`` the ``GoalOperator`` settings (``SteeredController``'s); ``clock_floor``
    the policy's gait clock governed and ``stop_hold`` its wires held at a zero command
    (``CommandedController``'s), ``back_up`` a turn on the spot walked backward
    (``CommandedController``'s). A walk ends when its robot has stood ``SETTLE_S`` inside
    the stop radius (settled: ``settled_s`` in its row) and ``linger`` s more under the
    operator (0: at once), or after ``steps``; its end is measured then. Without
    ``open_loop`` the unsteered open loop is not walked and its rows' figures are None.
    ``steered``: what builds the steering controller from ``SteeredController``'s
    arguments (default that class; ``stop_oracle.StopOracle`` is one); the one it built is
    the result's ``"steered"``, for what it kept over the walk."""
    if not (math.isfinite(linger) and linger >= 0):
        raise ValueError(f"linger must be a finite number of seconds >= 0, got {linger!r}")
    from rwd_env.envs.config import EnvConfig

    seeds = [seed + i for i in range(robots)]
    if params is not None and len(params) != robots:
        raise ValueError(f"need one PhysicsParams per robot ({robots}), got {len(params)}")
    room = room_ahead()
    goals = draw_goals(robots, room, goal_seed) if goals is None else \
        np.asarray(goals, dtype=float)
    if goals.shape != (robots, 2) or not np.all(np.isfinite(goals)):
        raise ValueError(f"goals must be finite, shape ({robots}, 2), got {goals.tolist()}")
    ctrl = (steered or SteeredController)(
        policy, goals, tracker, goal_seed if tracker_seed is None else tracker_seed,
        stop_radius, operator, clock_floor, stop_hold,
        **({} if back_up is None else {"back_up": back_up}))
    randomized = params is None
    cfg = EnvConfig(task="floor", domain_randomization=randomized, **ctrl.env_kwargs())
    robot = {"seeds": seeds} if randomized else {"params": list(params)}
    n = robots
    inside = np.zeros(n)
    first = np.full(n, np.nan)
    settled = np.full(n, np.nan)
    track = []
    yaw = np.zeros(n)

    def on_step(t, info, done):
        if t == 0:
            track.append(ctrl.start[:, :2].copy())
        # a robot's info stays at its last step once its walk has ended
        pos = np.stack([info["x_position"], info["y_position"]], axis=1)
        track.append(pos.copy())
        yaw[:] = info["yaw"]
        d = np.hypot(*(ctrl.world_goals - pos).T)
        new = np.isnan(first) & (d <= ARRIVED_M) & ~done
        first[new] = (t + 1) * CONTROL_DT
        stop = np.array([op.stop_radius for op in ctrl.ops])
        settle(d <= stop, t, done, inside, settled, linger)

    t0 = time.time()
    r = rollout(cfg, steps, controller=ctrl, on_step=on_step, **robot)
    # (n, T, 2) in each robot's start frame; held at each walk's end
    world = np.stack(track, axis=1)
    paths = np.stack([to_world(world[i] - ctrl.start[i, :2], -ctrl.start[i, 2])
                      for i in range(n)])
    ol = rollout(EnvConfig(task="floor", domain_randomization=randomized), steps, **robot) \
        if open_loop else None
    rows = []
    for i, e in enumerate(r["episodes"]):
        steps = e["steps"]
        end = paths[i, -1]
        g = goals[i]
        rows.append({
            "seed": seeds[i], "goal": g.round(4).tolist(), "end": end.round(4).tolist(),
            "error_m": float(np.hypot(*(end - g))),
            "heading_error_rad": float(abs(wrap(yaw[i] - ctrl.start[i, 2]
                                                - np.arctan2(g[1], g[0])))),
            "fell": bool(e["fell"]), "time_s": None if np.isnan(first[i]) else float(first[i]),
            "settled_s": None if np.isnan(settled[i]) else float(settled[i]),
            "walk_s": steps * CONTROL_DT,
            "path_speed_cm_s": None if np.isnan(first[i]) else
            float(100 * np.hypot(*g) / first[i]),
            "peak_tension_N": float(e["peak_tension_N"]),
            "open_loop_speed_cm_s": None if ol is None else
            float(ol["episodes"][i]["free_speed_cm_s"]),
            "open_loop_fell": None if ol is None else bool(ol["episodes"][i]["fell"])})
    return {"robots": rows, "room_m": room, "paths": paths, "seconds": time.time() - t0,
            "world_goals": ctrl.world_goals, "start": ctrl.start, "steered": ctrl}


def video(policy: Controller, seed: int, goal, tracker: Tracker, out: Path,
          steps: int = STEPS, stop_radius: float = STOP_RADIUS,
          operator: dict | None = None, clock_floor: float | None = None,
          stop_hold: bool = False, linger: float = 0.0,
          back_up: float | None = None) -> Path | None:
    """MP4 of one robot (env seed ``seed``, randomised) walking alone to ``goal`` (m, start
    frame) steered by the simulated operator, every 5th step, 640 x 480: the torso tracked
    from behind-left beside the scene from above, the goal a red pole on a disc of the 3 cm
    target radius, the command the policy reads printed on each frame (forward cm/s, yaw
    rate rad/s) with the distance to the goal. Its tracker noise is drawn for it alone
    (seed ``seed``), so its walk is not the table's walk of that robot; ``clock_floor``,
    ``stop_hold``, ``linger`` and ``back_up`` as ``run``'s. Returns the path,
    or None with a message where rendering is not available (EGL/OSMesa, imageio-ffmpeg)."""
    from rwd_env.envs.config import EnvConfig
    from rwd_env.model import torso_camera

    try:
        import imageio.v2 as imageio
        import mujoco
        from PIL import Image, ImageDraw
    except ImportError as e:
        print(f"video skipped: {e}")
        return None
    ctrl = SteeredController(policy, np.asarray([goal], dtype=float), tracker, seed,
                             stop_radius, operator, clock_floor, stop_hold, back_up)
    cfg = EnvConfig(task="floor", domain_randomization=True, **ctrl.env_kwargs())
    frames: list = []
    holder: dict = {}

    def grab(t, info, done):
        if t % 5 and not done[0]:  # every 5th step and the last
            return
        core = ctrl.core
        if "r" not in holder:
            holder["r"] = mujoco.Renderer(core.models[0], 480, 320)
            holder["follow"] = torso_camera(core.models[0], 1.2, 150, -30)
            top = holder["top"] = mujoco.MjvCamera()
            mid = (ctrl.start[0, :2] + ctrl.world_goals[0]) / 2
            top.lookat[:] = [mid[0], mid[1], 0.0]
            top.distance, top.azimuth, top.elevation = 1.0, 90, -89
        holder["d"] = core.sim.data(0, holder.get("d"))
        views = []
        for name in ("follow", "top"):
            r = holder["r"]
            r.update_scene(holder["d"], holder[name])
            scn = r.scene
            g = ctrl.world_goals[0]
            # the goal: a red disc of the 3 cm target radius on the floor and a pole
            for size, z in (((ARRIVED_M, 0.001, 0.0), 0.001), ((0.003, 0.15, 0.0), 0.15)):
                if scn.ngeom < scn.maxgeom:
                    mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_CYLINDER,
                                        np.array(size), np.array([g[0], g[1], z]),
                                        np.eye(3).ravel(),
                                        np.array([0.9, 0.1, 0.1, 0.6], dtype=np.float32))
                    scn.ngeom += 1
            views.append(r.render())
        img = Image.fromarray(np.concatenate(views, axis=1))
        d = ImageDraw.Draw(img)
        d.rectangle((0, 0, 640, 40), fill=(0, 0, 0))
        pos = np.array([info["x_position"][0], info["y_position"][0]])
        dist = float(np.hypot(*(ctrl.world_goals[0] - pos)))
        fwd, yaw = ctrl.commands[0]
        d.text((6, 4), f"{ctrl.name}  seed {seed}  t {(t + 1) * CONTROL_DT:4.1f} s  "
               f"goal ({goal[0] * 100:.0f}, {goal[1] * 100:+.0f}) cm, "
               f"{dist * 100:.1f} cm away", fill="white")
        d.text((6, 22), f"command: forward {fwd * 100:.2f} cm/s, yaw rate {yaw:+.3f} rad/s"
               + ("  (stop)" if fwd == 0 and yaw == 0 else
                  "  (backing up)" if back_up is not None and fwd == 0 else ""), fill="white")
        frames.append(np.asarray(img))

    inside, settled = np.zeros(1), np.full(1, np.nan)

    def on_step(t, info, done):
        pos = np.array([info["x_position"][0], info["y_position"][0]])
        near = np.hypot(*(ctrl.world_goals[0] - pos)) <= stop_radius
        settle(np.array([near]), t, done, inside, settled, linger)  # as run's walks end
        grab(t, info, done)

    try:
        rollout(cfg, steps, seeds=[seed], controller=ctrl, on_step=on_step)
        if "r" in holder:
            holder["r"].close()
        path = out / "goal_walk.mp4"
        imageio.mimsave(path, frames, fps=10)
        return path
    except Exception as e:  # rendering needs EGL/OSMesa, MP4 needs imageio-ffmpeg
        print(f"video skipped: {e}")
        return None


def summarise(rows: list[dict]) -> dict:
    """The figures of a goal walk's rows (``run``'s ``"robots"``): the share that ended
    within ``ARRIVED_M`` of the goal and the share that came within it at some moment, the
    mean distance at the end and the heading error of the robots that ended within it,
    each with its 95 % interval (None without arrivals), the mean speed along the straight
    path of the robots that came within it, and the share that fell; with rows that hold
    it (walks written since it was recorded), the peak wire tension's mean and largest
    over the robots and the share at or above ``rwd_env.mpc.SAFE_TENSION_N``."""
    from rwd_env.mpc import SAFE_TENSION_N

    err = np.array([r["error_m"] for r in rows], dtype=float)
    ended = err <= ARRIVED_M
    hd = np.array([r["heading_error_rad"] for r in rows], dtype=float)[ended]
    sp = [r["path_speed_cm_s"] for r in rows if r["path_speed_cm_s"] is not None]
    e_m, e_ci = mean_ci(err)
    h_m, h_ci = mean_ci(hd) if len(hd) else (None, None)
    h_ci = h_ci if h_ci is not None and math.isfinite(h_ci) else None  # one arrival: none
    fig = {"ended_within": float(ended.mean()),
           "came_within": float(np.mean([r["time_s"] is not None for r in rows])),
           "error_m": e_m, "error_ci_m": e_ci,
           "heading_error_rad": h_m, "heading_error_ci_rad": h_ci,
           "path_speed_cm_s": float(np.mean(sp)) if sp else None,
           "fell": float(np.mean([r["fell"] for r in rows]))}
    if all("peak_tension_N" in r for r in rows):
        pk = np.array([r["peak_tension_N"] for r in rows], dtype=float)
        fig.update(peak_tension_mean_N=float(pk.mean()), peak_tension_max_N=float(pk.max()),
                   at_or_above_safe_tension=float(np.mean(pk >= SAFE_TENSION_N)))
    return fig


def tracker_flags(tracker: Tracker) -> str:
    """goal_walk's flags for ``tracker``'s settings that differ from ``Tracker()``'s ("" for
    the default tracker), each with a leading space."""
    default = Tracker()
    out = ""
    for flag, name in (("--tracker-hz", "rate_hz"), ("--tracker-latency", "latency_s"),
                       ("--tracker-noise", "position_noise_m"),
                       ("--tracker-yaw-noise", "yaw_noise_rad")):
        v = getattr(tracker, name)
        if v != getattr(default, name):
            out += f" {flag} {v:g}"
    return out


def operator_flags(yaw_gain: float, slow_radius: float, stop_radius: float,
                   ramp_to_stop: bool = False,
                   stop_behind: float = GoalOperator.stop_behind,
                   switch_band: float = GoalOperator.switch_band) -> str:
    """The command line's operator flags for these settings: each one that is not
    ``GoalOperator``'s default, in the order --yaw-gain, --slow-radius, --stop-radius,
    --ramp-to-stop, --stop-behind, --switch-band."""
    def valued(*settings) -> str:
        return "".join(f" --{flag} {v:g}" for flag, v, default in settings if v != default)

    return valued(("yaw-gain", yaw_gain, GoalOperator.yaw_gain),
                  ("slow-radius", slow_radius, GoalOperator.slow_radius),
                  ("stop-radius", stop_radius, GoalOperator.stop_radius)) \
        + (" --ramp-to-stop" if ramp_to_stop else "") \
        + valued(("stop-behind", stop_behind, GoalOperator.stop_behind),
                 ("switch-band", switch_band, GoalOperator.switch_band))


def operator_settings_error(**settings) -> str | None:
    """``GoalOperator``'s own refusal of these settings (``stop_behind``, ``switch_band``,
    ...), or None where it takes them: what a command line reports before any walk."""
    try:
        GoalOperator((0.0, 0.0), 1.0, 1.0, **settings)
    except ValueError as e:
        return str(e)
    return None


def switch_band_note(switch_band: float) -> str:
    """The reports' sentence for ``GoalOperator.switch_band`` (empty where it is off)."""
    return ("" if switch_band == GoalOperator.switch_band else
            f"; its switch between walking forward and a turn on the spot has "
            f"{switch_band:g} rad of hysteresis either side of 90 degrees (`--switch-band`)")


def stop_behind_note(stop_behind: float) -> str:
    """The reports' sentence for ``GoalOperator.stop_behind`` (empty where it is off)."""
    return ("" if stop_behind == GoalOperator.stop_behind else
            f", and within {stop_behind * 100:g} cm of a goal more than 90 degrees off its "
            f"heading (`--stop-behind`: it has passed it)")


def clock_floor_flag(floor: float | None) -> str:
    """The command line's ``--clock-floor`` flag for ``floor`` ("" for none)."""
    return "" if floor is None else f" --clock-floor {floor:g}"


def back_up_flag(turn: float | None) -> str:
    """The command line's ``--back-up`` flag for ``turn`` ("" for none)."""
    return "" if turn is None else f" --back-up {turn:g}"


def back_up_note(turn: float | None) -> str:
    """The reports' clause on backing up ("" for none), to end their setting's sentence
    with."""
    return "" if turn is None else (f"; a command to turn on the spot walks the gait "
                                    f"backward, steered by a turn input of {turn:g} "
                                    f"(`--back-up`)")


def stop_hold_note(hold: bool, linger: float = 0.0) -> str:
    """The reports' clauses on a held stop and a lingering end ("" for neither), to end
    their setting's sentence with."""
    return ("; while the operator's command is zero the wires are held where they were, "
            "the gait clock at its slowest (`--stop-hold`)" if hold else "") \
        + (f"; a walk that settled goes on {linger:g} s under the operator before its end "
           f"is measured (`--linger`)" if linger else "")


def clock_floor_note(floor: float | None) -> str:
    """The reports' clause on a governed clock ("" for none), to end their setting's
    sentence with."""
    return "" if floor is None else (f"; the policy's gait clock runs at walking scale "
                                     f"{floor:g} or faster while the command asks it "
                                     f"forward (`--clock-floor`)")


def wire_limit(ctrl: Controller) -> float | None:
    """m/s: the wire speed limit ``ctrl`` walks under (None: none, or not a policy)."""
    cfg = getattr(ctrl, "cfg", None)
    return None if cfg is None else cfg.wire_speed_limit


def wire_speed_flag(limit: float | None) -> str:
    """The command line's ``--wire-speed-limit`` flag for ``limit`` m/s ("" for none)."""
    return "" if limit is None else f" --wire-speed-limit {limit:g}"


def wire_speed_note(limit: float | None) -> str:
    """The reports' clause on the wire speed limit (m/s) a walk ran under ("" for none), to
    end their setting's sentence with."""
    return "" if limit is None else (f"; each wire command moves at most {limit * 100:g} "
                                     f"cm/s from the last (`wire_speed_limit`)")


def _plot(res: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, row in enumerate(res["robots"]):
        p = res["paths"][i]
        ok = row["error_m"] <= ARRIVED_M
        ax.plot(p[:, 0], p[:, 1], lw=0.7, color="C0" if ok else "C3", alpha=0.7)
        ax.plot(*row["goal"], "k+", ms=5)
    ax.axvline(res["room_m"], color="0.5", ls="--", lw=0.8, label="room ahead")
    ax.set_xlabel("x [m] (start heading)")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal")
    ax.set_title(f"goal walks from above: blue ended within {ARRIVED_M * 100:.0f} cm, "
                 f"red did not; + goals", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "goal_walk.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rwd_env.experiments.goal_walk",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    who = ap.add_mutually_exclusive_group(required=True)
    who.add_argument("--policy", type=Path,
                     help="a floor policy trained with commands (policies/floor_command)")
    who.add_argument("--steer-open-loop", action="store_true",
                     help="steer the open loop by its gait inputs (OpenLoopSteering): the "
                          "baseline")
    who.add_argument("--mpc", action="store_true",
                     help="steer the steering bound (rwd_env.mpc.CommandSampling: predictive "
                          "sampling on the true simulator walking to the operator's command)")
    ap.add_argument("--samples", type=int, default=16, help="--mpc: candidates a re-plan")
    ap.add_argument("--horizon", type=int, default=50, help="--mpc: control steps planned")
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--seed", type=int, default=TEST_SEED, help="first env seed")
    ap.add_argument("--goal-seed", type=int, default=2828, help="the goals' draw")
    ap.add_argument("--stop-radius", type=float, default=STOP_RADIUS,
                    help="m: the operator stops the robot inside it")
    ap.add_argument("--yaw-gain", type=float, default=GoalOperator.yaw_gain,
                    help="rad/s per rad of bearing error: the operator's turn")
    ap.add_argument("--slow-radius", type=float, default=GoalOperator.slow_radius,
                    help="m: the operator slows the robot inside it")
    ap.add_argument("--ramp-to-stop", action="store_true",
                    help="the operator's forward command falls to zero at the stop radius "
                         "(GoalOperator.ramp_to_stop), not at the goal")
    ap.add_argument("--stop-behind", type=float, default=GoalOperator.stop_behind,
                    metavar="M", help="m: the operator also stops the robot this near a goal "
                    "more than 90 degrees off its heading: it has passed it "
                    "(GoalOperator.stop_behind; 0: off)")
    ap.add_argument("--switch-band", type=float, default=GoalOperator.switch_band,
                    metavar="RAD", help="rad: hysteresis of the operator's switch between "
                    "walking forward and a turn on the spot (a back-up), either side of 90 "
                    "degrees off the goal (GoalOperator.switch_band; 0: off)")
    ap.add_argument("--clock-floor", type=float, default=None, metavar="SCALE",
                    help="the policy's gait clock runs at this walking scale or faster while "
                         "the operator asks it forward (rwd_env.envs.action.clock_floor)")
    ap.add_argument("--stop-hold", action="store_true",
                    help="while the operator's command is zero, hold the wires where they were "
                         "and the gait clock at its slowest (EnvConfig.stop_hold), instead of "
                         "the policy stepping in place")
    ap.add_argument("--back-up", type=float, default=None, metavar="TURN",
                    help="where the operator asks for a turn on the spot (the goal more than "
                         "90 degrees off), walk the gait backward with this turn input "
                         "toward the goal's side (EnvConfig.back_up), instead of the policy "
                         "stepping on")
    ap.add_argument("--wire-speed-limit", type=float, default=None, metavar="M_S",
                    help="--policy or --mpc: each wire command moves at most this far a "
                         "second from the last (EnvConfig.wire_speed_limit, the runner's flag "
                         "of that name): replacing a policy's own; the bound and its "
                         "planner's copies under it")
    ap.add_argument("--linger", type=float, default=0.0, metavar="S",
                    help="s: a walk that settled (stood 1 s inside the stop radius) goes on "
                         "this long under the operator before its end is measured")
    ap.add_argument("--seconds", type=float, default=STEPS * CONTROL_DT,
                    help="s: the longest walk")
    ap.add_argument("--tracker-hz", type=float, default=Tracker.rate_hz, metavar="HZ",
                    help="the overhead tracker's reports a second (rwd_env.operator.Tracker)")
    ap.add_argument("--tracker-latency", type=float, default=Tracker.latency_s, metavar="S",
                    help="s: how old each report is when it arrives")
    ap.add_argument("--tracker-noise", type=float, default=Tracker.position_noise_m,
                    metavar="M", help="m: the reports' Gaussian noise on x and y")
    ap.add_argument("--tracker-yaw-noise", type=float, default=Tracker.yaw_noise_rad,
                    metavar="RAD", help="rad: the reports' Gaussian noise on the yaw")
    ap.add_argument("--out", type=Path, default=Path("results/goal_walk"))
    ap.add_argument("--video", action="store_true",
                    help="also <out>/goal_walk.mp4: the first robot walked alone to its goal "
                         "with the command shown (needs MUJOCO_GL=egl or osmesa)")
    a = ap.parse_args(argv)
    if a.robots < 2:
        ap.error(f"need --robots >= 2, got {a.robots}")
    if not (math.isfinite(a.yaw_gain) and a.yaw_gain > 0):
        ap.error(f"need --yaw-gain > 0 rad/s per rad, got {a.yaw_gain}")
    if not 0 < a.slow_radius <= 1.0:
        ap.error(f"need --slow-radius in (0, 1] m, got {a.slow_radius}")
    if not 0 <= a.stop_radius < a.slow_radius:
        ap.error(f"need --stop-radius in [0, {a.slow_radius:g}) m (inside the operator's "
                 f"slow radius), got {a.stop_radius}")
    bad = operator_settings_error(stop_behind=a.stop_behind, switch_band=a.switch_band)
    if bad:
        ap.error(f"--stop-behind/--switch-band: {bad}")
    if not (math.isfinite(a.linger) and a.linger >= 0):
        ap.error(f"need --linger >= 0 s, got {a.linger}")
    if not (math.isfinite(a.seconds) and a.seconds >= CONTROL_DT):
        ap.error(f"need --seconds >= {CONTROL_DT:g} (one control step), got {a.seconds}")
    if a.wire_speed_limit is not None and a.steer_open_loop:
        ap.error("--wire-speed-limit limits a policy's or the bound's wire commands, not the "
                 "open loop's (the baseline every walk is paired with): it needs --policy "
                 "or --mpc")
    steps = int(round(a.seconds / CONTROL_DT))
    operator = {"yaw_gain": a.yaw_gain, "slow_radius": a.slow_radius,
                "ramp_to_stop": a.ramp_to_stop, "stop_behind": a.stop_behind,
                "switch_band": a.switch_band}
    try:
        tracker = Tracker(a.tracker_hz, a.tracker_latency, a.tracker_noise,
                          a.tracker_yaw_noise)
    except ValueError as e:
        ap.error(f"tracker: {e}")
    try:
        if a.mpc:
            from rwd_env.mpc import CommandSampling

            ctrl = CommandSampling(samples=a.samples, horizon=a.horizon,
                                   wire_speed_limit=a.wire_speed_limit)
        else:
            ctrl = OpenLoopSteering() if a.steer_open_loop else Controller(a.policy)
            if a.wire_speed_limit is not None:
                ctrl = WireSpeedLimited(ctrl, a.wire_speed_limit)
        res = run(ctrl, a.robots, a.seed, a.goal_seed, tracker, steps,
                  stop_radius=a.stop_radius, operator=operator, clock_floor=a.clock_floor,
                  stop_hold=a.stop_hold, linger=a.linger, back_up=a.back_up)
    except ValueError as e:
        ap.error(str(e))
    rows = res["robots"]
    fig = summarise(rows)
    ol_fell = float(np.mean([r["open_loop_fell"] for r in rows]))
    ol = float(np.mean([r["open_loop_speed_cm_s"] for r in rows]))
    who = ("--steer-open-loop" if a.steer_open_loop else
           f"--mpc --samples {a.samples} --horizon {a.horizon}" if a.mpc else
           f"--policy {a.policy}")
    flags = operator_flags(a.yaw_gain, a.slow_radius, a.stop_radius, a.ramp_to_stop,
                           a.stop_behind, a.switch_band) \
        + clock_floor_flag(a.clock_floor) + (" --stop-hold" if a.stop_hold else "") \
        + back_up_flag(a.back_up) + wire_speed_flag(a.wire_speed_limit) \
        + (f" --linger {a.linger:g}" if a.linger else "") + tracker_flags(tracker)
    cmd = (f"{'MUJOCO_GL=egl ' if a.video else ''}python -m rwd_env.experiments.goal_walk "
           f"{who} --robots {a.robots} --seed {a.seed} --goal-seed {a.goal_seed}{flags}"
           f"{'' if steps == STEPS else f' --seconds {a.seconds:g}'} "
           f"--out {a.out}{' --video' if a.video else ''}")
    nan = float("nan")
    within, h_m = fig["ended_within"], fig["heading_error_rad"]
    h_ci = nan if fig["heading_error_ci_rad"] is None else fig["heading_error_ci_rad"]
    h_m = nan if h_m is None else h_m
    sp = nan if fig["path_speed_cm_s"] is None else fig["path_speed_cm_s"]
    ratio = sp / ol
    lines = [
        f"Regenerate: `{cmd}`",
        f"Controller: `{ctrl.name}`"
        + (" (the open loop steered by its walking scale and turn: the baseline)"
           if a.steer_open_loop else
           f" (the steering bound: predictive sampling on the true simulator and state, "
           f"{a.samples} samples, a {a.horizon}-step horizon, re-planned every "
           f"{ctrl.replan_every} steps, cost `rwd_env.mpc.CommandCost()`; not deployable)"
           if a.mpc else "") + ".",
        f"Machine: {machine()}; {res['seconds']:.0f} s. "
        f"{a.robots} randomised robots (env seeds {a.seed}..{a.seed + a.robots - 1}), one "
        f"goal each (numpy seed {a.goal_seed}) {GOAL_NEAR}-{GOAL_FAR} of the "
        f"{res['room_m']:.3f} m room ahead and within {GOAL_LATERAL} m to either side; "
        f"tracker {tracker.rate_hz:g} Hz, {tracker.latency_s * 1e3:g} ms, "
        f"{tracker.position_noise_m * 1e3:g} mm, {tracker.yaw_noise_rad} rad; the operator "
        f"turns at {a.yaw_gain:g} rad/s per rad of bearing error, slows the robot inside "
        f"{a.slow_radius * 100:g} cm"
        f"{' (to zero forward at the stop radius)' if a.ramp_to_stop else ''} and stops it "
        f"within {a.stop_radius * 100:g} cm of its goal{stop_behind_note(a.stop_behind)}"
        f"{switch_band_note(a.switch_band)}"
        f"{clock_floor_note(a.clock_floor)}"
        f"{stop_hold_note(a.stop_hold, a.linger)}{back_up_note(a.back_up)}"
        f"{wire_speed_note(wire_limit(ctrl))}.",
        "",
        "| figure | value |", "|---|---:|",
        f"| ended within {ARRIVED_M * 100:.0f} cm of the goal | {within:.0%} |",
        f"| distance to the goal at the end [m] | {fig['error_m']:.3f} ± "
        f"{fig['error_ci_m']:.3f} |",
        f"| heading error there, robots that arrived [rad] | {h_m:.3f} ± {h_ci:.3f} |",
        f"| speed along the straight path, robots that arrived [cm/s] | {sp:.2f} |",
        f"| open loop's speed on the same robots, unsteered [cm/s] | {ol:.2f} |",
        f"| falls (policy, open loop) | {fig['fell']:.2f}, {ol_fell:.2f} |", "",
        "Targets (issue 28): "
        f">= 90 % within 3 cm: {'met' if within >= 0.9 else '**not met**'} "
        f"({within:.0%}); heading error at the goal <= 0.05 rad: "
        f"{'met' if h_m <= 0.05 else '**not met**'} ({h_m:.3f}); >= 3x the open loop's "
        f"speed: {'met' if ratio >= 3 else '**not met**'} ({ratio:.2f}x); falls <= the "
        f"open loop's: {'met' if fig['fell'] <= ol_fell else '**not met**'}.",
    ]
    write_report(a.out, "goal_walk", "\n".join(lines),
                 {"command": cmd, "machine": platform.platform(), "robots": rows,
                  "room_m": res["room_m"], "goal_seed": a.goal_seed,
                  "tracker": dataclasses.asdict(tracker), "summary": fig,
                  # stop_behind and switch_band present only where they are on, so earlier
                  # reports stay current
                  "operator": {**{k: v for k, v in operator.items()
                                  if k not in ("stop_behind", "switch_band")
                                  or v != getattr(GoalOperator, k)},
                               "stop_radius": a.stop_radius},
                  "clock_floor": a.clock_floor, "stop_hold": a.stop_hold,
                  "linger_s": a.linger,
                  # present only for a walk that backs up, so earlier reports stay current
                  **({} if a.back_up is None else {"back_up": a.back_up}),
                  # present only for a walk under a limit, so earlier reports stay current
                  **({} if wire_limit(ctrl) is None else
                     {"wire_speed_limit": wire_limit(ctrl)})})
    _plot(res, a.out)
    if a.video:
        goal = draw_goals(a.robots, res["room_m"], a.goal_seed)[0]
        path = video(ctrl, a.seed, goal, tracker, a.out, steps, stop_radius=a.stop_radius,
                     operator=operator, clock_floor=a.clock_floor, stop_hold=a.stop_hold,
                     linger=a.linger, back_up=a.back_up)
        if path is not None:
            with open(a.out / "goal_walk.md", "a") as f:
                f.write(f"\nVideo: `{path.name}`, robot {a.seed} walked alone to its goal "
                        f"({goal[0] * 100:.1f}, {goal[1] * 100:+.1f}) cm (its tracker noise "
                        f"drawn for it alone, so not the table's walk of it), the command "
                        f"shown on each frame.\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
