"""The env logic over N robots at once: one gait clock, reward, observation and info path.

``WireDriveCore`` is what both Gymnasium envs run: ``RemoteWireDriveEnv`` is the core with
N = 1, ``RemoteWireDriveVectorEnv`` the core with N robots. Every function here works on
(N, ...) arrays; per-robot Python remains only where each robot has its own random
generator (randomised physics at reset, one draw of observation noise per step) and where
each robot has its own ``MjModel`` (the efficiency friction, in ``rwd_env.sim``).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from rwd_env.corrections import (
    STRETCH_SAMPLES,
    believed_robot,
    offsets_at,
    plan_correction,
)
from rwd_env.design import check as check_design
from rwd_env.design import design_model
from rwd_env.envs import action as act
from rwd_env.envs.config import (
    COMMAND_FILTER_S,
    FLOOR_TERMS,
    GOAL_HEADING_SIGMA,
    MIDAIR_TERMS,
    EnvConfig,
    action_dim,
)
from rwd_env.envs.observation import (
    N_MOTOR_OBS,
    N_PHYSICS_OBS,
    ObservationBuilder,
    gait_phase,
    in_mirrored_half,
    mirror_action,
    mirror_observation,
    physics_features,
    robot_features,
)
from rwd_env.gait import PAPER_FINAL_DESIGN, open_loop_commands, plan_gait
from rwd_env.model import RWD_IS_YAW, home_qpos, load_model, sample_params
from rwd_env.operator import (
    ARRIVED_M,
    GOAL_FAR,
    GOAL_LATERAL,
    GOAL_NEAR,
    GoalOperator,
    Tracker,
    goal_commands,
    goal_room,
    planar_pose,
    to_world,
    wrap,
)
from rwd_env.params import GROUND_DEPTH, SWING_MARGIN, PhysicsParams
from rwd_env.physics import make_backend
from rwd_env.sim import BatchedWireDriveSim
from rwd_env.tether import is_yaw as tether_is_yaw
from rwd_env.tether import randomised_start

# re-exported: the mirror functions and the physics features belong to the observation
# contract (rwd_env.envs.observation) and are imported from here too
__all__ = ["N_MOTOR_OBS", "N_PHYSICS_OBS", "TRUNCATING_INFO", "WireDriveCore", "gait_phase",
           "in_mirrored_half", "mirror_action", "mirror_observation", "physics_features",
           "truncating"]
NOISE_BLOCK = 50  # control steps of observation noise drawn per call of a generator
PLAN_BLOCK = 512  # steps of the plan tabulated at once (without gait modulation)
# the info keys that end a robot's episode as a truncation, not a failure: the chain's end
# (floor: the end of the walk) and, with EnvConfig.command_goal_settle, a goal episode's
# robot that has stood at its goal
TRUNCATING_INFO = ("tether_taut", "goal_settled")


def truncating(info: dict) -> np.ndarray | bool:
    """Where ``info`` (a step's, batched or one robot's) ends the episode by truncation:
    any of ``TRUNCATING_INFO`` set (False where none is there)."""
    out = False
    for k in TRUNCATING_INFO:
        if k in info:
            out = out | np.asarray(info[k], dtype=bool)
    return out


def pose_velocity(first: np.ndarray, last: np.ndarray, span) -> tuple[np.ndarray, np.ndarray]:
    """(forward speed m/s along the heading at ``first``, yaw rate rad/s) between torso
    poses ``first`` and ``last`` (..., 3: x, y, yaw unwrapped) ``span`` s apart: what the
    tracking terms measure over a gait period."""
    along = ((last[..., 0] - first[..., 0]) * np.cos(first[..., 2])
             + (last[..., 1] - first[..., 1]) * np.sin(first[..., 2])) / span
    return along, (last[..., 2] - first[..., 2]) / span


def sideways_velocity(first: np.ndarray, last: np.ndarray, span) -> np.ndarray:
    """m/s, + to the left: the torso's displacement from pose ``first`` to ``last`` (..., 3:
    x, y, yaw unwrapped) ``span`` s apart, across the mean of their two headings. Over a
    gait period (both poses at the same phase of the trot's yaw sway) it is how fast the
    robot walks sideways of where it faces: its crab."""
    mean = 0.5 * (first[..., 2] + last[..., 2])
    return (-(last[..., 0] - first[..., 0]) * np.sin(mean)
            + (last[..., 1] - first[..., 1]) * np.cos(mean)) / span


def planned_swing(feet: np.ndarray, ground_z: float = -GROUND_DEPTH) -> np.ndarray:
    """(..., 4) bool: the plan has each foot in swing, its planned height above the
    ground plane (``ground_z`` m from the shoulder axes, the plan's) by more than the
    swing margin; ``feet`` (..., 4, 2) m, (x, z) from each shoulder
    (``info["planned_feet"]``). The rest is planned stance."""
    return feet[..., 1] > ground_z + SWING_MARGIN


@functools.lru_cache(maxsize=256)
def _plan_correction(robot: PhysicsParams, task: str, control_dt: float,
                     tether_layout: str):
    """``plan_correction``, remembered: an evaluation runs the same believed robots under
    every controller (two simulations of ~0.4 s each per robot otherwise). Its arrays are
    copied out, never written."""
    return plan_correction(robot, task, control_dt, tether_layout=tether_layout)


class WireDriveCore:
    """N robots of one ``EnvConfig``; robot ``i`` draws its randomness from ``rngs[i]``."""

    def __init__(self, config: EnvConfig, num_envs: int, num_threads: int | None = None):
        if not (isinstance(num_envs, int | np.integer) and num_envs >= 1):
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        c = self.config = config
        self.n = n = int(num_envs)
        self.variant = "floor" if c.task == "floor" else "midair"
        if c.design is None:  # the paper's robot, from the scene files
            self.models = [load_model(self.variant, c.physics, tether_layout=c.tether_layout)
                           for _ in range(n)]
            self.plan = plan_gait(PAPER_FINAL_DESIGN, walking_scale=1.0, turn=0.0)
        else:  # checked (ValueError naming the field) before anything is built
            self.plan = check_design(c.design)
            self.models = [design_model(c.design, self.variant, c.physics, c.tether_layout)
                           for _ in range(n)]
        self.wire_low, self.wire_high = self.plan.wire_envelope(c.wire_margin)
        # the robot each controller believes it drives (EnvConfig.robot; drawn each episode
        # with identified_robot; else the nominal robot, uncorrected) and the corrected
        # plan's offsets for it, per robot (rwd_env.corrections)
        self.corrected = c.robot is not None or c.identified_robot
        self.believed = [c.robot or PhysicsParams()] * n
        self._corr_const = np.zeros((n, 4))
        self._corr_stretch = np.zeros((n, STRETCH_SAMPLES, 4))
        self._robot_obs = np.tile(robot_features(self.believed[0]), (n, 1))
        if c.robot is not None:  # one plan correction, cached, for every robot
            for i in range(n):
                self._believe(i, c.robot)
        self.act_dim = action_dim(c)
        self.obs = ObservationBuilder(c, n, self.plan.period)
        self.layout = self.obs.layout
        self.obs_dim = self.obs.dim
        self.obs_low, self.obs_high = self.obs.low, self.obs.high
        self.terms = FLOOR_TERMS if c.task == "floor" else MIDAIR_TERMS
        backend = make_backend(c.backend, self.models, num_threads, c.backend_device)
        self.sim = BatchedWireDriveSim(self.models, [c.physics] * n, c.control_dt,
                                       backend=backend, design=self.plan.design)
        self.home = home_qpos(self.models[0], plan=self.plan)
        # the chain's joints to perturb at a randomised start; the paper chain's seven on
        # the midair model, which has none (unused there, but drawn: the same stream)
        self._tether_yaw = tether_is_yaw(self.models[0])
        if not len(self._tether_yaw):
            self._tether_yaw = RWD_IS_YAW
        self.tau = np.zeros(n)
        self.n_steps = np.zeros(n, dtype=np.int64)
        self.turn_now = np.full(n, c.turn)
        self.start_pos = np.zeros((n, 3))
        self.heading = np.zeros(n)
        self.alive = np.zeros(n, dtype=bool)  # False before reset and after a sim error
        self._every_row = np.arange(n)  # step() of these rows steps the whole batch
        # the turn-free plan's wires and feet by step since reset (see _plan_at)
        self._plan_wire = np.zeros((0, 4))
        self._plan_feet = np.zeros((0, 4, 2))
        self._memo: dict = {}  # per-step values of the robots last stepped or reset
        self._physics = np.zeros((n, N_PHYSICS_OBS))  # randomised physics, for the critic
        self._noise_std = np.repeat([c.obs_noise_drum_pos, c.obs_noise_drum_vel,
                                     c.obs_noise_tension], 4)
        self._has_noise = bool(np.any(self._noise_std))
        # observation noise is drawn from each robot's generator NOISE_BLOCK steps at a time
        # (the same numbers as one draw a step, far fewer calls); a reset starts a new block
        self._noise_buf = np.zeros((n, NOISE_BLOCK, N_MOTOR_OBS))
        self._noise_pos = np.full(n, NOISE_BLOCK, dtype=np.int64)
        self._weights = np.array([getattr(c.rewards, k) for k in self.terms])
        p = c.physics
        self._tmax = np.full(n, p.wire_max_tension)
        self._radius = np.full(n, p.drum_radius)
        self._force_limit = np.full(n, p.drum_force_limit)
        # the walking command of each robot (EnvConfig.commands): forward m/s, yaw rate
        # rad/s; drawn every command_period unless set from outside (set_command)
        self.command = np.zeros((n, 2))
        # asked to move since the reset (stop_hold holds a stop, not a start)
        self.walked = np.zeros(n, dtype=bool)
        # each robot's last wire commands (m): where EnvConfig.wire_speed_limit moves from
        self.last_wire = np.zeros((n, 4))
        self._command_set = np.zeros(n, dtype=bool)
        self._command_every = max(1, int(round(c.command_period / c.control_dt)))
        # the torso's pose (x, y, yaw unwrapped) over the last gait period, for the
        # tracking terms' speeds; oldest first
        self._track_len = max(1, int(round(self.plan.period / c.control_dt)))
        self._track_buf = np.zeros((n, self._track_len + 1, 3))
        self._track_count = np.zeros(n, dtype=np.int64)
        # the heading each robot's yaw-rate command has turned the reference to since the
        # command began (rad; command_heading's), and its speed along its heading
        # low-passed over COMMAND_FILTER_S (m/s; command_forward's)
        self._heading_ref = np.zeros(n)
        self._speed_lp = np.zeros(n)
        # where a walker that followed the command exactly since it began would be (x, y m,
        # world: it starts at the torso and runs on at the commanded speed along the
        # reference heading; command_position's)
        self._pos_ref = np.zeros((n, 2))
        # where each robot's torso was (x, y m, world) when its command last became zero
        # (command_hold's anchor); NaN while it walks to a nonzero command
        self._hold_anchor = np.full((n, 2), np.nan)
        # goal episodes (command_goal_probability): each robot's goal (x, y m, world frame),
        # the heading to arrive with (rad, the bearing from its start) and whether this
        # episode walks to it
        self._goal = np.zeros((n, 2))
        self._goal_heading = np.zeros(n)
        self._goal_on = np.zeros(n, dtype=bool)
        self._goal_room = goal_room() if c.command_goal_probability > 0 else None
        # command_goal_settle: the steps each robot has stood on end within the stop
        # radius of its goal, and the count that settles it
        self._goal_still = np.zeros(n, dtype=np.int64)
        self._settle_steps = int(round(c.command_goal_settle / c.control_dt))
        # command_goal_tracker: the tracker's frame period and latency in control steps,
        # its noise (x, y m, yaw rad), and each robot's true poses of the last lag + 1
        # steps (slot: step count mod lag + 1)
        tr = Tracker()
        self._tracker_every = max(1, int(round(1.0 / (tr.rate_hz * c.control_dt))))
        self._tracker_lag = int(round(tr.latency_s / c.control_dt))
        self._tracker_noise = np.array([tr.position_noise_m, tr.position_noise_m,
                                        tr.yaw_noise_rad])
        self._goal_pose_hist = np.zeros((n, self._tracker_lag + 1 if c.command_goal_tracker
                                         else 1, 3))

    @property
    def params(self) -> list[PhysicsParams]:
        """Each robot's ``PhysicsParams`` this episode (the randomised draw, where drawn)."""
        return list(self.sim.params)

    @property
    def prev_action(self) -> np.ndarray:
        """(N, act_dim) the last action of each robot as applied (the robot's frame)."""
        return self.obs.prev_action

    @property
    def mirrored(self) -> np.ndarray:
        """(N,) bool: each robot's last observation was mirrored."""
        return self.obs.mirrored

    # ---- gait clock -----------------------------------------------------------------
    def open_loop(self, rows: np.ndarray) -> np.ndarray:
        """Open-loop commands (n, 4) m of robots ``rows`` at their gait times and turns
        (the corrected plan, with ``EnvConfig.robot``)."""
        ol = open_loop_commands(self.plan, self.tau[rows], self.turn_now[rows],
                                self.plan_wire(rows))
        if self.corrected:
            ol = ol + self.correction_at(rows, self.tau[rows])
        return ol

    def _believe(self, i: int, robot: PhysicsParams) -> None:
        """Robot ``i``'s controller believes ``robot``: its corrected plan and features."""
        c = self.config
        self.believed[i] = robot
        corr = _plan_correction(robot, c.task, c.control_dt, c.tether_layout)
        self._corr_const[i], self._corr_stretch[i] = corr.constant, corr.stretch
        self._robot_obs[i] = robot_features(robot)

    def set_believed(self, rows: Sequence[int], robots: Sequence[PhysicsParams]) -> None:
        """Robots ``rows``' controllers believe ``robots`` (one each, e.g. each its own
        ``rwd_env.sysid`` result) from now on, kept over resets: the corrected plan for it
        and, with ``robot_features``, its parameters in the observation; ``EnvConfig.robot``
        for each robot its own. Refused with ``identified_robot``."""
        if self.config.identified_robot:
            raise ValueError("identified_robot draws each episode's belief; it cannot be set")
        rows = np.asarray(rows, dtype=np.int64)
        if len(robots) != len(rows):
            raise ValueError(f"need one believed robot per robot, got {len(robots)} for "
                             f"{len(rows)}")
        for i, b in zip(rows, robots, strict=True):
            if not isinstance(b, PhysicsParams):
                raise ValueError(f"believed robot {i} must be PhysicsParams, got "
                                 f"{type(b).__name__}")
            self._believe(int(i), b)
        self.corrected = True

    def set_corrections(self, rows: Sequence[int], corrections: Sequence) -> None:
        """Robots ``rows`` run the open loop with these ``PlanCorrection`` offsets from now
        on (kept over resets; e.g. the trajectory oracle's, ``rwd_env.oracle``), in place
        of ``EnvConfig.robot``'s. Refused with ``identified_robot``, whose resets draw
        their own."""
        if self.config.identified_robot:
            raise ValueError("identified_robot draws each episode's correction; it cannot "
                             "be set")
        rows = np.asarray(rows, dtype=np.int64)
        if len(corrections) != len(rows):
            raise ValueError(f"need one correction per robot, got {len(corrections)} for "
                             f"{len(rows)}")
        for i, corr in zip(rows, corrections, strict=True):
            if corr.stretch.shape != (STRETCH_SAMPLES, 4) or not np.isclose(
                    corr.period, self.plan.period):
                raise ValueError(f"correction for robot {i} must tabulate {STRETCH_SAMPLES} "
                                 f"x 4 offsets over the plan's period {self.plan.period} s")
            self._corr_const[i], self._corr_stretch[i] = corr.constant, corr.stretch
        self.corrected = True

    def correction_at(self, rows: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """(n, 4) m, the corrected plan's offsets of robots ``rows`` at gait times ``tau``
        (each robot's own, for the robot it believes in)."""
        return offsets_at(self._corr_const, self._corr_stretch, self.plan.period, tau, rows)

    def plan_wire(self, rows: np.ndarray) -> np.ndarray:
        """The turn-free plan's wires (n, 4) m at the gait times of ``rows``."""
        return self._plan_at(self.tau[rows], self.n_steps[rows])[0]

    def planned_feet(self, rows: np.ndarray) -> np.ndarray:
        """(n, 4, 2) m planned feet of robots ``rows`` at their gait times (no turn)."""
        return self._plan_at(self.tau[rows], self.n_steps[rows])[1]

    def _plan_at(self, tau: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(wires (n, 4) m, feet (n, 4, 2) m) of the turn-free plan at gait times ``tau``,
        ``steps`` periods after reset."""
        c = self.config
        if c.gait_modulation:  # the clock's rate changes step to step: evaluate at tau
            w = self.plan.wire_length_at(tau)
            return w, self.plan.feet_from_angles(self.plan.joint_angles_from_wire(w))
        # without modulation tau is steps x control_dt x walking_scale (action.gait_clock),
        # the same gait times in every episode: the plan is tabulated by step, PLAN_BLOCK
        # steps at a time, with that formula (the plan is evaluated element-wise, so a
        # table entry has the bits of an evaluation at that one gait time)
        top = int(steps.max())
        while top >= len(self._plan_wire):
            k = np.arange(len(self._plan_wire), len(self._plan_wire) + PLAN_BLOCK)
            w = self.plan.wire_length_at(k * c.control_dt * np.full(PLAN_BLOCK,
                                                                     c.walking_scale))
            f = self.plan.feet_from_angles(self.plan.joint_angles_from_wire(w))
            self._plan_wire = np.concatenate([self._plan_wire, w])
            self._plan_feet = np.concatenate([self._plan_feet, f])
        return self._plan_wire[steps], self._plan_feet[steps]

    # ---- reset ----------------------------------------------------------------------
    def reset(self, rows: Sequence[int], rngs: Sequence[np.random.Generator],
              params: Sequence[PhysicsParams] | None = None):
        """Start episodes for robots ``rows`` at ``home`` (randomised physics if configured),
        ``rngs[k]`` the generator of ``rows[k]``; ``params[k]``, where given, is robot
        ``rows[k]``'s physics this episode instead (no draw, the tether at home). Returns
        (obs (n, dim), info of arrays)."""
        c = self.config
        rows = np.asarray(rows, dtype=np.int64)
        if params is not None and len(params) != len(rows):
            raise ValueError(f"need one PhysicsParams per robot reset, got {len(params)} "
                             f"for {len(rows)}")
        qpos = np.tile(self.home, (len(rows), 1))
        given = params
        for k, i in enumerate(rows):
            if given is not None:  # set_params refuses another timestep or solver
                self.sim.set_params(i, given[k])
            elif c.domain_randomization:
                drawn, rwd_offset = sample_params(rngs[k], c.physics, c.ranges,
                                                  self._tether_yaw)
                self.sim.set_params(i, drawn)
                if self.variant == "floor":  # inside each joint's range (rwd_env.tether)
                    qa = self.sim.rwd_qadr
                    qpos[k, qa] = randomised_start(self.home[qa], rwd_offset, c.ranges,
                                                   drawn.rwd_joint_range)
            elif self.sim.params[i] is not c.physics:
                self.sim.set_params(i, c.physics)
            p = self.sim.params[i]
            self._tmax[i], self._radius[i] = p.wire_max_tension, p.drum_radius
            self._force_limit[i] = p.drum_force_limit
            if c.identified_robot:  # what identifying this robot would have reported
                self._believe(i, believed_robot(p, c.physics, rngs[k],
                                                c.identification_error))
        self.tau[rows] = 0.0
        self.n_steps[rows] = 0
        self.turn_now[rows] = c.turn
        self.walked[rows] = False
        goals = self._draw_goals(rows, rngs) if c.command_goal_probability > 0 else None
        if c.commands:
            self._draw_commands(rows, rngs)
        ol = self.open_loop(rows)
        self.sim.reset(rows, qpos, ol)
        self.last_wire[rows] = ol
        self._memo.clear()
        self.start_pos[rows] = self.sim.torso_pos()[rows]
        self.heading[rows] = self.sim.torso_rpy()[rows, 2]  # commanded heading: where it faces
        self._track_buf[rows] = np.concatenate([self.start_pos[rows, :2],
                                                self.heading[rows, None]], axis=1)[:, None]
        self._track_count[rows] = 0
        self._heading_ref[rows] = self.heading[rows]
        self._pos_ref[rows] = self.start_pos[rows, :2]
        self._speed_lp[rows] = 0.0  # it starts at rest
        self._hold_anchor[rows] = np.nan
        self._goal_still[rows] = 0
        if goals is not None:  # in the start frame until the start is known
            h = self.heading[rows]
            self._goal[rows] = self.start_pos[rows, :2] + to_world(goals, h)
            self._goal_heading[rows] = h + np.arctan2(goals[:, 1], goals[:, 0])
            if c.command_goal_tracker:  # nothing reported yet: stand
                self.command[rows[self._goal_on[rows]]] = 0.0
            self._steer_to_goals(rows, rngs)
        self.alive[rows] = True
        self._noise_pos[rows] = NOISE_BLOCK
        self.obs.reset(rows)
        self._physics[rows] = [physics_features(self.sim.params[i]) for i in rows]
        obs, bad = self._observe(rows, rngs, ol)
        if bad.any():
            raise RuntimeError(f"robots {rows[bad].tolist()} start in a non-finite state")
        info = self._info(rows)
        if c.commands:
            info["command"] = self.command[rows].copy()
        if goals is not None:
            info["goal_distance"] = self._goal_distance(rows, self.sim.torso_pos()[rows])
        return obs, info

    # ---- goal episodes ----------------------------------------------------------------
    def _draw_goals(self, rows: np.ndarray, rngs) -> np.ndarray:
        """Whether each of ``rows`` walks to a goal this episode
        (``command_goal_probability``) and its goal in its start frame (n, 2) m, +x ahead:
        drawn, for every robot, from its own generator."""
        c, room = self.config, self._goal_room
        lateral = GOAL_LATERAL if c.command_goal_lateral is None else c.command_goal_lateral
        local = np.zeros((len(rows), 2))
        for k, i in enumerate(rows):
            g = rngs[k]
            self._goal_on[i] = g.random() < c.command_goal_probability
            local[k] = (g.uniform(GOAL_NEAR * room, GOAL_FAR * room),
                        g.uniform(-lateral, lateral))
        return local

    def _steer_to_goals(self, rows: np.ndarray, rngs) -> None:
        """The commands of the goal-walking robots of ``rows``: the operator's law on
        their true poses now, or with ``command_goal_tracker`` on the tracker's report
        that arrives now (the pose ``lag`` steps ago plus its noise, drawn from each
        robot's generator), held between reports (a failed robot's stays as it was)."""
        c = self.config
        walking = self._goal_on[rows]
        if not walking.any():
            return
        on = rows[walking]
        pose = planar_pose(self.sim)[on]
        if c.command_goal_tracker:
            steps, lag = self.n_steps[on], self._tracker_lag
            slots = lag + 1
            self._goal_pose_hist[on, steps % slots] = pose
            due = (steps >= lag) & ((steps - lag) % self._tracker_every == 0)
            if not due.any():
                return
            at = np.flatnonzero(walking)[due]  # their places in rows (and rngs)
            on = on[due]
            pose = self._goal_pose_hist[on, (steps[due] - lag) % slots]
            pose = pose + np.stack([rngs[k].standard_normal(3) for k in at]) \
                * self._tracker_noise
            pose[:, 2] = wrap(pose[:, 2])
        ok = np.isfinite(pose).all(axis=1)
        on = on[ok]
        self.command[on] = goal_commands(self._goal[on], pose[ok], c.command_forward_max,
                                         c.command_yaw_rate_max, self._goal_heading[on],
                                         ramp_to_stop=c.command_goal_ramp)

    def _goal_distance(self, rows: np.ndarray, pos: np.ndarray) -> np.ndarray:
        """(n,) m from torso positions ``pos`` (n, 3) of ``rows`` to their goals; NaN
        where the episode walks to none."""
        g = self._goal[rows]
        d = np.hypot(g[:, 0] - pos[:, 0], g[:, 1] - pos[:, 1])
        return np.where(self._goal_on[rows], d, np.nan)

    # ---- commands ---------------------------------------------------------------------
    def _draw_commands(self, rows: np.ndarray, rngs, mask: np.ndarray | None = None) -> None:
        """New commands for ``rows`` (where ``mask``) not set from outside: zero with
        ``command_zero_probability``, a turn on the spot with ``command_turn_probability``,
        else uniform over the ranges, from each robot's own generator."""
        c = self.config
        drawn = []
        for k, i in enumerate(rows):
            if self._command_set[i] or self._goal_on[i] or (mask is not None
                                                             and not mask[k]):
                continue
            g = rngs[k]
            u = g.random()
            if u < c.command_zero_probability:
                self.command[i] = 0.0
            elif u < c.command_zero_probability + c.command_turn_probability:
                self.command[i] = (0.0, g.choice((-1.0, 1.0)) * g.uniform(0.5, 1.0)
                                   * c.command_yaw_rate_max)
            else:
                self.command[i] = (g.uniform(c.command_forward_min, c.command_forward_max),
                                   g.uniform(-c.command_yaw_rate_max, c.command_yaw_rate_max))
            drawn.append(i)
        if mask is not None and drawn:  # a new command starts from where the robot is now
            self._restart_command(np.array(drawn, dtype=np.int64))

    def set_command(self, rows: Sequence[int], command: np.ndarray | None) -> None:
        """Robots ``rows`` walk to ``command`` (n, 2: forward m/s in [0, command_forward_max],
        yaw rate rad/s within +-command_yaw_rate_max) from the next step on, and no longer
        draw their own (an operator steers them); None gives them back their draws (from
        the next reset or resampling)."""
        c = self.config
        if not c.commands:
            raise ValueError("this env takes no command: make it with commands=True")
        rows = np.asarray(rows, dtype=np.int64)
        if command is None:
            self._command_set[rows] = False
            return
        cmd = np.asarray(command, dtype=np.float64)
        if cmd.shape != (len(rows), 2) or not np.all(np.isfinite(cmd)):
            raise ValueError(f"command must be finite with shape ({len(rows)}, 2), got "
                             f"{cmd.tolist()}")
        fwd, yaw = cmd[:, 0], cmd[:, 1]
        if np.any(fwd < 0) or np.any(fwd > c.command_forward_max) or \
                np.any(np.abs(yaw) > c.command_yaw_rate_max):
            raise ValueError(f"command must have forward in [0, {c.command_forward_max}] m/s "
                             f"and |yaw rate| <= {c.command_yaw_rate_max} rad/s, got "
                             f"{cmd.tolist()}")
        self._restart_command(rows[np.any(self.command[rows] != cmd, axis=1)])
        self.command[rows] = cmd
        self._command_set[rows] = True
        self._goal_on[rows] = False  # an episode walking to a goal is steered from outside

    def _restart_command(self, rows: np.ndarray) -> None:
        """command_heading's and command_position's references start again for ``rows``:
        a new command."""
        self._heading_ref[rows] = self.sim.torso_rpy()[rows, 2]
        self._pos_ref[rows] = self.sim.torso_pos()[rows, :2]

    # ---- saved states ---------------------------------------------------------------
    # the core's own per-robot state (gait clock, start frame, limits, corrected plan);
    # the observation builder's (memory, previous action) goes with it between cores of
    # the same observation layout
    _STATE = ("tau", "n_steps", "turn_now", "start_pos", "heading", "alive", "_tmax",
              "_radius", "_force_limit", "_corr_const", "_corr_stretch", "_robot_obs",
              "_physics", "command", "_command_set", "_track_buf", "_track_count",
              "_heading_ref", "_pos_ref", "_speed_lp", "_hold_anchor", "_goal", "_goal_heading",
              "_goal_on", "_goal_pose_hist", "_goal_still", "walked", "last_wire")
    _OBS_STATE = ("_lag", "_count", "_motor_hist", "_action_hist", "prev_action", "mirrored")

    def get_state(self, rows: Sequence[int]) -> dict:
        """Copies of everything robots ``rows`` need to continue exactly where they are
        (the simulation's state, ``BatchedWireDriveSim.get_state``, and the core's), for
        ``set_state`` here or in another core of the same task and scene: a planner's copies
        of a robot (``rwd_env.mpc``). MuJoCo C backend only."""
        rows = np.asarray(rows, dtype=np.int64)
        return {"sim": self.sim.get_state(rows),
                "core": {k: getattr(self, k)[rows].copy() for k in self._STATE},
                "obs": {k: getattr(self.obs, k)[rows].copy() for k in self._OBS_STATE},
                "layout": self.layout, "believed": [self.believed[i] for i in rows]}

    def set_state(self, rows: Sequence[int], saved: dict) -> None:
        """Robots ``rows`` continue from ``saved`` (``get_state`` of as many robots): their
        next step is the saved robots' next step, bit for bit, given the same action (its
        physics, info and reward). The observation memory is taken where both cores observe
        alike (the same layout); otherwise it starts afresh, but for the previous action
        (the reward's action_rate term) where both act alike."""
        rows = np.asarray(rows, dtype=np.int64)
        self.sim.set_state(rows, saved["sim"])
        for k in self._STATE:
            getattr(self, k)[rows] = saved["core"][k]
        if saved["layout"] == self.layout:
            for k in self._OBS_STATE:
                getattr(self.obs, k)[rows] = saved["obs"][k]
        else:
            self.obs.reset(rows)
            if saved["obs"]["prev_action"].shape[1] == self.act_dim:  # the action_rate term
                self.obs.prev_action[rows] = saved["obs"]["prev_action"]
        for i, b in zip(rows, saved["believed"], strict=True):
            self.believed[i] = b
        self._memo.clear()

    # ---- step -----------------------------------------------------------------------
    def step(self, actions: np.ndarray, rows: Sequence[int],
             rngs: Sequence[np.random.Generator]):
        """One control period for robots ``rows`` with residual ``actions`` (n, act_dim)
        in [-1, 1] (clipped; ``info["action_clipped"]`` says where).

        Returns obs (n, dim) float32, reward (n,), terminated (n,) bool and info, a dict of
        (n, ...) arrays; floor, ``info["tether_taut"]`` (n,) bool says the chain is straight
        (slack below ``tether_taut_slack``): the envs truncate the episode there. A robot
        whose physics fails terminates with the fall penalty, a zero observation and NaN
        positions, and must be reset before it steps again.
        """
        c = self.config
        rows = np.asarray(rows, dtype=np.int64)
        if not self.alive[rows].all():
            raise RuntimeError(f"robots {rows[~self.alive[rows]].tolist()} need reset() "
                               f"before step()")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (len(rows), self.act_dim):
            want = (self.act_dim,) if self.n == 1 else (len(rows), self.act_dim)
            got = a.shape[1:] if self.n == 1 and a.ndim == 2 else a.shape
            raise ValueError(f"action must have shape {want}, got {got}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a.tolist()}")
        self.n_steps[rows] += 1
        if c.commands:
            self.walked[rows] |= np.any(self.command[rows] != 0.0, axis=1)
        wc = act.command(c, self.plan, a, self.obs.mirrored[rows], self.tau[rows],
                         self.n_steps[rows], self.wire_low, self.wire_high,
                         lambda tau: self._plan_at(tau, self.n_steps[rows])[0],
                         (lambda tau: self.correction_at(rows, tau)) if self.corrected
                         else None, previous=self.obs.prev_action[rows],
                         walk=self.command[rows] if c.commands else None,
                         walked=self.walked[rows] if c.commands else None,
                         last_wire=self.last_wire[rows])
        self.last_wire[rows] = wc.wire
        a = wc.action
        self.tau[rows] = wc.tau
        self.turn_now[rows] = wc.turn
        pos0 = self.sim.torso_pos()[rows]
        # commands: the yaw before the step and the command this step walks to
        yaw0 = self.sim.torso_rpy()[rows, 2] if c.commands else None
        tracked = self.command[rows].copy() if c.commands else None
        step_rows = None if len(rows) == self.n and (rows == self._every_row).all() else rows
        failed = self.sim.step(wc.wire, step_rows)[rows]
        self._memo.clear()
        prev = self.obs.prev_action[rows].copy()
        self.obs.act(rows, a)  # the observation after this step shows this action
        if c.commands:  # resampled on the period; the next observation shows the new one
            self._draw_commands(rows, rngs, self.n_steps[rows] % self._command_every == 0)
            if c.command_goal_probability > 0:  # the operator's, from the pose now
                self._steer_to_goals(rows, rngs)
        with np.errstate(invalid="ignore", over="ignore"):
            obs, bad_obs = self._observe(rows, rngs, wc.open_loop)
            failed |= bad_obs
            terminated, why = self._failure(rows)
            terms = self._reward_terms(rows, a, prev, pos0, terminated | failed, yaw0, tracked)
            info = self._info(rows)
            if c.commands:
                info["command"] = tracked
            if c.command_goal_probability > 0:
                info["goal_distance"] = self._goal_distance(rows, self._step_values(rows)["pos"])
            if self._settle_steps > 0:  # the goal episode's end: stood at its goal
                info["goal_settled"] = terms["goal_settled"] > 0
        if failed.any():  # never hand out a NaN state: zero obs, fall penalty, reset needed
            self.alive[rows[failed]] = False
            obs[failed] = 0.0
            for k in terms:
                terms[k][failed] = 0.0
            if "fall" in terms:
                terms["fall"][failed] = -1.0
            for k in ("x_position", "y_position", "foot_error", "progress", "lateral",
                      "goal_distance"):
                if k in info:
                    info[k][failed] = np.nan
            why[failed] = "simulation_error"
            terminated = terminated | failed
        weighted = {k: w * terms[k] for k, w in zip(self.terms, self._weights, strict=True)}
        reward = np.zeros(len(rows))
        for v in weighted.values():  # in term order, so reward == sum(info terms) exactly
            reward = reward + v
        info.update({f"reward_{k}": v for k, v in weighted.items()})
        info.update(clamped=wc.clamped, action_clipped=wc.action_clipped,
                    wire_command=wc.wire, open_loop_command=wc.open_loop,
                    walking_scale=wc.walking_scale, turn=wc.turn, termination=why,
                    sim_error=failed)
        return obs, reward, terminated, info

    # ---- pieces ---------------------------------------------------------------------
    def _step_values(self, rows) -> dict:
        """What the reward, the failure check and the info of ``rows`` share this step:
        torso position and attitude, start-frame offsets, planned swing feet."""
        m = self._memo
        if m.get("rows") is rows:
            return m
        sim = self.sim
        pos = sim.torso_pos()[rows]
        rpy = sim.torso_rpy()[rows]
        h = self.heading[rows]
        hx, hy = np.cos(h), np.sin(h)
        dx = pos[:, 0] - self.start_pos[rows, 0]
        dy = pos[:, 1] - self.start_pos[rows, 1]
        feet = self.planned_feet(rows)
        m.clear()
        m.update(rows=rows, pos=pos, rpy=rpy, hx=hx, hy=hy, progress=dx * hx + dy * hy,
                 lateral=-dx * hy + dy * hx,
                 heading_error=(rpy[:, 2] - h + np.pi) % (2 * np.pi) - np.pi,
                 feet=feet, swing=planned_swing(feet, self.plan.ground_z))
        return m

    def _reward_terms(self, rows, a, prev, pos0, failed, yaw0, command) -> dict:
        """Unweighted terms, (n,) each; see ``RewardWeights`` for each formula."""
        c, sim = self.config, self.sim
        tmax = self._tmax[rows]
        safe = c.safe_tension_fraction * tmax
        vlim = c.drum_speed_penalty_limit
        vdrum = sim.drum_velocity()[rows] / self._radius[rows, None]
        dim = a.shape[1]
        terms = {
            "tension": -np.maximum(0.0, sim.wire_tension()[rows] - safe[:, None]).sum(axis=1)
            / tmax,
            "residual": -(a * a).sum(axis=1) / dim,
            "action_rate": -((a - prev) ** 2).sum(axis=1) / dim,
            "drum_speed": -np.maximum(0.0, np.abs(vdrum) - vlim).sum(axis=1) / vlim,
        }
        if c.task == "midair":
            terms["tracking"] = -self._foot_error(rows)
            return {k: terms[k] for k in self.terms}
        v = self._step_values(rows)
        pos, rpy, hx, hy = v["pos"], v["rpy"], v["hx"], v["hy"]
        speed = ((pos[:, 0] - pos0[:, 0]) * hx + (pos[:, 1] - pos0[:, 1]) * hy) / c.control_dt
        if c.forward_speed_cap > 0:
            speed = np.minimum(speed, c.forward_speed_cap)
        terms.update(
            forward=speed,
            lateral=-np.abs(v["lateral"]),
            yaw=-np.abs(v["heading_error"]),
            attitude=-(rpy[:, 0] ** 2 + rpy[:, 1] ** 2),
            drag=-(v["swing"] & sim.foot_contacts()[rows]).sum(axis=1) / 4.0,
            airborne=-(~sim.foot_contacts()[rows].any(axis=1)).astype(float),
            alive=np.where(failed, 0.0, 1.0),
            fall=np.where(failed, -1.0, 0.0),
        )
        if c.commands:
            along, yaw_rate, sideways = self._tracked_velocity(rows, pos, rpy[:, 2], yaw0)
            sf = c.command_sigma * c.command_forward_max
            sy = c.command_sigma * 2 * c.command_yaw_rate_max
            terms.update(track_forward=np.exp(-((along - command[:, 0]) / sf) ** 2),
                         track_yaw=np.exp(-((yaw_rate - command[:, 1]) / sy) ** 2),
                         crab=-np.abs(sideways))
            # the speed along the torso's heading, low-passed (the trot's sway moves the
            # torso by about 4 cm/s within a step: measured), against the commanded speed;
            # the heading against a reference turned at the commanded yaw rate since the
            # command began
            yaw = rpy[:, 2]
            v = ((pos[:, 0] - pos0[:, 0]) * np.cos(yaw)
                 + (pos[:, 1] - pos0[:, 1]) * np.sin(yaw)) / c.control_dt
            alpha = min(1.0, c.control_dt / COMMAND_FILTER_S)
            self._speed_lp[rows] += alpha * (v - self._speed_lp[rows])
            self._heading_ref[rows] += command[:, 1] * c.control_dt
            ref = self._heading_ref[rows]
            err = (yaw - ref + np.pi) % (2 * np.pi) - np.pi
            step = command[:, 0] * c.control_dt
            self._pos_ref[rows] += np.stack([step * np.cos(ref), step * np.sin(ref)], axis=1)
            lag = np.hypot(pos[:, 0] - self._pos_ref[rows, 0], pos[:, 1] - self._pos_ref[rows, 1])
            v_ref = ((pos[:, 0] - pos0[:, 0]) * np.cos(ref)
                     + (pos[:, 1] - pos0[:, 1]) * np.sin(ref)) / c.control_dt
            # a zero command holds the torso where the step that began it found it
            still = ~command.any(axis=1)
            anchor = self._hold_anchor[rows]
            new = still & np.isnan(anchor[:, 0])
            anchor[new] = pos0[new, :2]
            anchor[~still] = np.nan
            self._hold_anchor[rows] = anchor
            off = np.hypot(pos[:, 0] - anchor[:, 0], pos[:, 1] - anchor[:, 1])
            terms.update(command_forward=-np.abs(self._speed_lp[rows] - command[:, 0]),
                         command_heading=-np.abs(err),
                         command_speed=np.minimum(v_ref, command[:, 0]),
                         command_overshoot=-np.maximum(0.0, self._speed_lp[rows] - command[:, 0]),
                         command_hold=np.where(still, -off, 0.0),
                         command_position=-lag)
        else:  # no command to track: the terms are 0 (and weigh 0 by default)
            z = np.zeros(len(rows))
            terms.update(track_forward=z, track_yaw=z, crab=z, command_forward=z,
                         command_heading=z,
                         command_speed=z, command_overshoot=z, command_hold=z,
                         command_position=z)
        if c.command_goal_probability > 0:  # NaN (no goal) compares False: 0 there
            d0, d1 = self._goal_distance(rows, pos0), self._goal_distance(rows, pos)
            on = self._goal_on[rows]
            still = np.where(on & (d1 <= GoalOperator.stop_radius), self._goal_still[rows] + 1, 0)
            self._goal_still[rows] = still
            settled = (still == self._settle_steps) if self._settle_steps > 0 else \
                np.zeros(len(rows), dtype=bool)
            inside = on & (d1 <= ARRIVED_M)
            e = (rpy[:, 2] - self._goal_heading[rows] + np.pi) % (2 * np.pi) - np.pi
            terms.update(goal_progress=np.where(on, (d0 - d1) / c.control_dt, 0.0),
                         goal_inside=np.where(inside, 1.0, 0.0),
                         goal_settled=settled.astype(float),
                         goal_heading=np.where(inside, np.exp(-(e / GOAL_HEADING_SIGMA) ** 2),
                                               0.0))
        else:
            z = np.zeros(len(rows))
            terms.update(goal_progress=z, goal_inside=z, goal_settled=z, goal_heading=z)
        return {k: terms[k] for k in self.terms}

    def _tracked_velocity(self, rows, pos, yaw, yaw0) -> tuple[np.ndarray, ...]:
        """(forward speed m/s along the heading at the window's start, yaw rate rad/s,
        sideways speed m/s: ``sideways_velocity``) of ``rows`` over the last gait period
        (since reset, while shorter), after this step moved the torso to ``pos``, ``yaw``
        from ``yaw0``."""
        buf = self._track_buf[rows]
        last = buf[:, -1]
        cum = last[:, 2] + (yaw - yaw0 + np.pi) % (2 * np.pi) - np.pi
        buf[:, :-1] = buf[:, 1:]
        buf[:, -1] = np.stack([pos[:, 0], pos[:, 1], cum], axis=1)
        self._track_buf[rows] = buf
        k = self._track_count[rows] = np.minimum(self._track_count[rows] + 1, self._track_len)
        first = buf[np.arange(len(rows)), self._track_len - k]
        span = k * self.config.control_dt
        return (*pose_velocity(first, buf[:, -1], span),
                sideways_velocity(first, buf[:, -1], span))

    def _leg_error_sq(self, rows) -> np.ndarray:
        """(n, 4) m^2, each foot's squared distance from its planned position (torso
        frame); once a step."""
        v = self._step_values(rows)
        if "leg_error_sq" not in v:
            err = self.sim.feet_in_body()[rows] - v["feet"]
            v["leg_error_sq"] = (err**2).sum(axis=2)
        return v["leg_error_sq"]

    def _foot_error(self, rows) -> np.ndarray:
        """(n,) m, the RMS over the four feet of their distance from the plan."""
        return np.sqrt(self._leg_error_sq(rows).mean(axis=1))

    def _failure(self, rows) -> tuple[np.ndarray, np.ndarray]:
        """(terminated (n,), reason (n,) object: None, wire_limit, tension_limit, flipped,
        torso_on_floor; where several hold, the first of these four named)."""
        sim, c = self.sim, self.config
        tension = sim.wire_tension()[rows]
        wire = (tension >= self._force_limit[rows, None] - 1e-6).any(axis=1)
        over = np.zeros(len(rows), dtype=bool)
        if c.tension_termination > 0:  # as a watchdog would stop the robot
            over = (tension > c.tension_termination * self._tmax[rows, None]).any(axis=1)
        why = np.full(len(rows), None, dtype=object)
        if c.task == "floor":
            rpy = self._step_values(rows)["rpy"]
            mt = c.max_tilt
            down = sim.torso_on_floor()[rows]
            flipped = (np.abs(rpy[:, 0]) > mt) | (np.abs(rpy[:, 1]) > mt)
            terminated = wire | over | down | flipped
            if terminated.any():  # the last named reason wins
                why[down] = "torso_on_floor"
                why[flipped] = "flipped"
                why[over] = "tension_limit"
                why[wire] = "wire_limit"
            return terminated, why
        why[over] = "tension_limit"
        why[wire] = "wire_limit"
        return wire | over, why

    def _observe(self, rows, rngs, ol) -> tuple[np.ndarray, np.ndarray]:
        """(obs (n, dim) float32 clipped to the Box, non-finite (n,) bool) for ``rows``."""
        sim, c = self.sim, self.config
        motor = np.concatenate([sim.drum_position()[rows], sim.drum_velocity()[rows],
                                sim.wire_tension()[rows]], axis=1)
        if self._has_noise:
            motor = motor + self._noise(rows, rngs) * self._noise_std
        privileged = None
        if c.privileged:
            v = self._step_values(rows)
            vel = sim.torso_velocity()[rows]
            privileged = dict(
                torso_height=v["pos"][:, 2:3], torso_rpy=v["rpy"],
                torso_linear_velocity=vel[:, :3], torso_angular_velocity=vel[:, 3:],
                foot_contact=sim.foot_contacts()[rows].astype(float),
                leg_joint_angles=sim.leg_angles()[rows],
                start_frame=np.stack([v["lateral"], v["heading_error"]], axis=1),
                physics_params=self._physics[rows])
        return self.obs.observe(rows, motor, self.tau[rows], ol, privileged,
                                self._robot_obs[rows] if c.robot_features else None,
                                self.command[rows] if c.commands else None)

    def _noise(self, rows, rngs) -> np.ndarray:
        """(n, 12) standard normal draws, this step's, from each robot's own generator."""
        pos = self._noise_pos[rows]
        refill = pos >= NOISE_BLOCK
        for k in (np.flatnonzero(refill) if refill.any() else ()):
            i = rows[k]
            self._noise_buf[i] = rngs[k].standard_normal((NOISE_BLOCK, N_MOTOR_OBS))
            pos[k] = 0
        z = self._noise_buf[rows, pos]
        self._noise_pos[rows] = pos + 1
        return z

    def _info(self, rows) -> dict:
        """Per-step info of ``rows``, (n, ...) arrays; positions in m, angles in rad."""
        sim = self.sim
        v = self._step_values(rows)
        pos, rpy, swing = v["pos"], v["rpy"], v["swing"]
        info = {"x_position": pos[:, 0], "y_position": pos[:, 1],
                "foot_error": self._foot_error(rows),
                "leg_foot_error": np.sqrt(self._leg_error_sq(rows)),
                "feet": sim.feet_in_body()[rows],  # (n, 4, 2) m, (x, z) from each shoulder
                "planned_feet": v["feet"],  # (n, 4, 2) m, the plan's, no turn
                "wire_tension": sim.wire_tension()[rows],
                "gait_time": self.tau[rows].copy(), "progress": v["progress"],
                "lateral": v["lateral"], "heading_error": v["heading_error"],
                "roll": rpy[:, 0], "pitch": rpy[:, 1], "yaw": rpy[:, 2],
                "swing_feet_on_floor": (swing & sim.foot_contacts()[rows]).sum(axis=1),
                "swing_feet_planned": swing.sum(axis=1),
                "foot_contacts": sim.foot_contacts()[rows].copy()}  # (n, 4) bool, names.FEET
        if self.variant == "floor":
            info["tether_angles"] = sim.rwd_angles()[rows]
            info["tether_slack"] = slack = sim.tether_slack()[rows]
            # the walk's end: the env truncates there (EnvConfig.tether_taut_slack)
            info["tether_taut"] = slack < self.config.tether_taut_slack
        return info
