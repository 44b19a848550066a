"""The env's configuration: ``EnvConfig``, ``RewardWeights`` and the reward term lists.

One frozen dataclass defines an env instance (saved next to every policy, enough to rebuild
the env exactly); the env core, the vector env, the export and the hardware runner all read
it from here.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass, field, fields

from rwd_env.design import RobotDesign, load_design, merged_physics
from rwd_env.gait import PIVOT_TURN, TURN_MAX
from rwd_env.params import (
    CONTROL_DT,
    MOTOR_NO_LOAD_SPEED,
    IdentificationError,
    Interval,
    PhysicsParams,
    RandomizationRanges,
    check_keys,
    load_physics,
)
from rwd_env.seam import BACKENDS
from rwd_env.tether import DEFAULT_LAYOUT, TAUT_SLACK, check_range, get_layout  # noqa: F401

# m of wire per unit action, by task (EnvConfig.residual_scale's default). The floor's is
# chosen by the floor bound (python -m rwd_env.experiments.floor_bound authority, 10
# randomised validation robots, results/bound/authority.md): sampling MPC on the true
# simulator, gait modulation on, cost 1.11 / 0.43 / 0.36 at 5 / 10 / 15 mm (the open
# loop's 3.19), roll 0.46x / 0.41x / 0.38x, pitch 0.77x / 0.65x / 0.53x, swing-drag
# 0.86x / 0.74x / 0.65x the open loop's, each within the 120 N safe tension (modulation
# off: roll 0.58x / 0.43x / 0.42x, pitch 0.87x / 0.72x / 0.58x, drag 0.86x / 0.74x /
# 0.68x; its cost, 1.57 / -0.14 / 0.19, is not monotonic in the scale through the
# |lateral| and heading where the short walks end: the bound is not converged in those
# two). 10 mm buys 91 % of the cost that 15 mm buys over 5 mm; at 15 mm the wire
# envelope (the planned range +- wire_margin, 15 mm) starts to clamp commands and the
# bound walks 7.7x the open loop's speed (4.5x at 10 mm): a walk over the chain's
# 0.44 m room of a few seconds. A unit of action is a larger step on the real wires at a
# larger scale, so the smallest scale that keeps most of what the bound can do: 10 mm,
# with the clamp left at 15 mm (it cuts no step of the bound at 10 mm). Midair keeps
# 5 mm: the midair policies were trained with it and the trajectory oracle's corrections
# are within it.
FLOOR_RESIDUAL_SCALE = 0.010
MIDAIR_RESIDUAL_SCALE = 0.005

# Commands (EnvConfig.commands): a forward speed along the torso's heading in
# [0, command_forward_max] m/s and a yaw rate in [-command_yaw_rate_max, +max] rad/s,
# ROS cmd_vel's pair. Against what the gait reaches (python -m
# rwd_env.experiments.command_range, results/commands/range.md): the open loop's inputs
# walk it at most 0.85 cm/s and yaw it at most 0.034 rad/s (a full turn input; half of
# it barely turns it), the residual floor policies walk 3.5-11 cm/s; so forward up to
# 4 cm/s, and the yaw rate up to 1.5x the open loop's full turn
COMMAND_FORWARD_MAX = 0.04  # m/s
COMMAND_YAW_RATE_MAX = 0.05  # rad/s
COMMAND_SIGMA = 0.25  # the tracking kernels' width, a fraction of each command's range
# s: command_forward low-passes the torso's per-step speed with this time constant: the
# trot's sway moves it by about 4 cm/s within a 20 ms step, by about 0.5 cm/s over 1 s,
# and 1 s is half the discount's horizon (gamma 0.99 at 50 Hz), so the term still
# answers the last second's actions
COMMAND_FILTER_S = 1.0
# rad: the width of RewardWeights.goal_heading's kernel. Four times the goal walk's heading
# target (0.05 rad, issue 28), so that the heading errors the committed goal policy
# arrives with (0.3 rad on average, results/goal_walk/stop_hold/) still earn a gradient
# (exp(-(0.3 / 0.2)^2) = 0.11) and one within the target earns 0.94
GOAL_HEADING_SIGMA = 0.2

N_RESIDUALS = 4  # action entries that are wire residuals: left_1, left_2, right_1, right_2
N_MODULATION = 2  # with gait_modulation: walking scale and turn


@dataclass(frozen=True)
class RewardWeights:
    """Weight of each unweighted reward term (reward = sum of weight x term)."""

    forward: float = 200.0  # x torso speed along the heading, m/s (0.005 m/s -> +1/step),
    # at most EnvConfig.forward_speed_cap where that is set
    lateral: float = 2.0  # x -|lateral offset from the start heading line|, m
    alive: float = 1.0  # x 1 on every step that does not end in a failure
    fall: float = 50.0  # x -1 on the step that ends in a failure (flip, torso down, wire)
    yaw: float = 0.5  # x -|heading error|, rad
    attitude: float = 1.0  # x -(roll^2 + pitch^2), rad^2: balance in two-leg support
    drag: float = 0.5  # x -(swing feet touching the floor) / 4
    tension: float = 2.0  # x -sum(max(0, T - safe)) / T_max over the 4 wires
    residual: float = 0.05  # x -|a|^2 / dim
    action_rate: float = 0.1  # x -|a - a_prev|^2 / dim
    drum_speed: float = 1.0  # x -sum(max(0, |v_drum| - limit)) / limit, drum rad/s, with
    # limit = EnvConfig.drum_speed_penalty_limit
    tracking: float = 100.0  # midair only: x -foot_error, m
    # floor, with commands: exp(-(e / (COMMAND_SIGMA x range))^2) of the forward-speed
    # error (along the torso's heading) and of the yaw-rate error, each in (0, 1], both
    # over the last gait period (the trot's sway averages out over it)
    track_forward: float = 0.0
    track_yaw: float = 0.0
    # floor, with commands: x -|s|, m/s, the torso's sideways speed over the last gait
    # period, across the mean of its headings at the period's two ends (+ left:
    # rwd_env.envs.core.sideways_velocity; the ends share the sway's phase). The
    # open loop walks 0.29 rad left of where it faces (its crab), policies/floor_command_goal
    # 0.03 on average but 0.2 either way from robot to robot (results/commands/crab/), and a
    # robot sent straight to a goal arrives facing its crab off its bearing
    crab: float = 0.0
    # floor, with commands, each step: x -|v - c|, m/s, of the torso's speed v along its
    # heading low-passed over COMMAND_FILTER_S against the commanded c; and x
    # -|heading - reference|, rad, the reference turned at the commanded yaw rate since
    # the command began
    command_forward: float = 0.0
    command_heading: float = 0.0
    # floor, with commands, each step: x min(v, c), m/s, this step's speed v along the
    # command's reference heading (command_heading's) capped at the commanded c: the
    # floor recipe's forward term (forward_speed_cap) with the command as its cap; and x
    # -max(0, v_lp - c), m/s, the low-passed speed's overshoot past the command, which
    # the cap alone does not stop (the trot's sway keeps a capped step speed paying for a
    # walk faster than the cap)
    command_speed: float = 0.0
    command_overshoot: float = 0.0
    # floor, with commands, each step with a zero command (forward and yaw rate 0): x
    # -(m) the torso's distance from where it was when the zero command began (the step
    # before its first), so a robot told to stop (by an operator at its goal, or by a
    # zero draw) is paid to stand where it was told, not to step about there; 0 on
    # other steps
    command_hold: float = 0.0
    # floor, with commands, each step: x -(m) the torso's distance from where a walker
    # that followed the command exactly since it began would be: a reference that starts
    # at the torso with each new command and runs on at the commanded speed along
    # command_heading's reference heading (the steering bound's pose error,
    # rwd_env.mpc.CommandCost, as a reward). A robot that stands or dawdles under a
    # forward command falls behind it by the command's distance, which the speed terms
    # only stop paying for; at a zero command it is command_hold's distance
    command_position: float = 0.0
    # floor: x -1 on a step with all four feet off the floor (a flight: the landing after
    # it loads the wires by 40-75 N within one step, the tension peaks of issue 27)
    airborne: float = 0.0
    # floor, goal episodes (EnvConfig.command_goal_probability), each step: x the step's
    # approach to the goal, m/s (the torso's distance to it before the step minus after,
    # over control_dt); and x 1 where the step ends within ARRIVED_M (3 cm) of it. 0 in
    # other episodes
    goal_progress: float = 0.0
    goal_inside: float = 0.0
    # floor, goal episodes with EnvConfig.command_goal_settle: x 1 on the step a robot has
    # stood that long within the stop radius of its goal (the step that ends the episode)
    goal_settled: float = 0.0
    # floor, goal episodes, each step that ends within ARRIVED_M (3 cm) of the goal: x
    # exp(-(e / GOAL_HEADING_SIGMA)^2), e the torso's yaw against the heading the
    # operator sends it to arrive with (the bearing from the start to the goal, what
    # goal_walk's heading_error_rad is measured against); 0 elsewhere. In (0, 1], so a
    # step inside never pays less than one outside
    goal_heading: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"reward weight {f.name} must be a finite number, got {v!r}")


FLOOR_TERMS = ("forward", "lateral", "yaw", "attitude", "drag", "tension", "residual",
               "action_rate", "drum_speed", "alive", "fall", "track_forward", "track_yaw",
               "command_forward", "command_heading", "command_speed", "command_overshoot",
               "command_hold", "command_position", "airborne", "goal_progress", "goal_inside",
               "goal_settled", "goal_heading", "crab")
MIDAIR_TERMS = ("tracking", "tension", "residual", "action_rate", "drum_speed")


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an env instance; saved next to every policy."""

    task: str = "floor"  # "floor" or "midair"
    control_dt: float = CONTROL_DT  # s; 50 Hz, see rwd_env.params.CONTROL_DT
    # m of wire per unit action; None: the task's (FLOOR_RESIDUAL_SCALE, 10 mm, chosen by
    # the floor bound; MIDAIR_RESIDUAL_SCALE, 5 mm)
    residual_scale: float | None = None
    gait_modulation: bool = False  # add 2 action dims: walking scale and turn (PMTG)
    modulation_scale: float = 0.5  # walking scale = base (1 + 0.5 a4), turn = 0.5 a5
    walking_scale: float = 1.0  # base walking-scale command
    # base turn command in [-2, 2] (rwd_env.gait.turn_scales): to +-1 the inner side's
    # amplitude shrinks to 0; past it the inner side runs its cycle backward, +-2 turning
    # on the spot. A modulated gait (gait_modulation) takes a base turn in [-1, 1]
    turn: float = 0.0
    privileged: bool = False  # append simulation-only state (documented slice)
    domain_randomization: bool = False  # draw PhysicsParams from `ranges` at reset
    wire_margin: float = 0.015  # m: commands clamped to the planned envelope +- this
    # m/s: the wire residuals change by at most this much per second (each control period
    # moves them at most residual_speed_limit x control_dt from the last applied ones);
    # None: no limit. The floor policy's tension peaks over the safe limit are single
    # control periods where its residual jumps (policies/floor_ppo on 32 validation robots:
    # 5 over 120 N unlimited, none at 0.04 m/s, about the plan's own 1 rad/s x 30 mm
    # drum-speed threshold; issue 27, results/probes/floor_speed_limit.md)
    residual_speed_limit: float | None = None
    # the gait clock's least walking scale while the walking command asks forward (> 0):
    # the policy's clock action (entry 4) is raised to it wherever it asks for less
    # (rwd_env.envs.action.clock_floor), in training and wherever the policy runs; a zero
    # forward command leaves the clock to the policy. None: the clock is the policy's.
    # policies/floor_command_goal, trained without it, stops its clock while still asked
    # to walk (issue 28, results/goal_walk/clock_floor/)
    clock_floor: float | None = None
    # while the walking command is zero (forward and yaw rate both), the action applied is
    # the last period's applied action with the gait clock at its slowest (entry 4 at -1:
    # the modulation's lowest walking scale): the wires stay, near enough, where they were
    # and the policy's own action is not used; a command that asks to move hands the robot
    # back to the policy. Only a stop is held: a robot not yet asked to move since its
    # reset is the policy's (held at home before its first command, the goal policy
    # started later and walked 8 % slower). Frozen with its turn and residual,
    # policies/floor_command's robots stay within 3 cm of their stop 86 % of the time,
    # stepping in place under the zero command 52 % (issue 28, results/goal_walk/stop/,
    # results/goal_walk/stop_hold/). False: the zero command goes to the policy.
    stop_hold: bool = False
    # in [0, modulation_scale]: while the walking command is a turn on the spot (forward 0,
    # a yaw rate), the gait clock runs backward at the walking scale, so the robot backs
    # up, steered by the gait's turn input set to back_up x the yaw rate's sign; the
    # policy's wire residual is kept (rwd_env.envs.action.back_up). Needs commands and
    # gait_modulation. None: the turn on the spot goes to the policy. Why: asked to turn on
    # the spot, the goal policy turns 0.005-0.011 rad/s of the 0.05 asked and keeps
    # stepping on (results/goal_walk/approach/), so a robot that has passed its goal
    # cannot come back to it within the walk; its gait run backward walks it back
    # (results/goal_walk/back_up/)
    back_up: float | None = None
    # >= 0: the walking command's yaw rate fed forward into the gait's turn input: the
    # turn action (entry 5) gets turn_feedforward x yaw rate / command_yaw_rate_max added
    # (then clipped), in training and wherever the policy runs, so the policy learns on a
    # gait that already turns as asked. Needs commands and gait_modulation. 0: the turn is
    # the policy's. Why: the goal policies barely answer a yaw command (asked +-0.033
    # rad/s they turn -0.014 and -0.023: results/goal_walk/heading_train/), while the
    # feedforward added at deployment alone took a left command to +0.031 rad/s (a probe
    # in issue 28's notes). What training on it gave: results/goal_walk/heading_train/
    turn_feedforward: float = 0.0
    # m/s: each wire command moves at most this far per second from the last period's
    # (rwd_env.envs.action.wire_speed), plan and residual together, after the envelope's
    # clamp, in training and wherever the policy runs. None: no limit (the drums still slew
    # at the motors' no-load speed, 24 cm/s). Why: the wires pass the 120 N safe tension one
    # control period at a time, with the fastest drum at 3-4x its walk's median speed
    # (issue 28, results/goal_walk/balance_bound/probes/val/governors/)
    wire_speed_limit: float | None = None
    safe_tension_fraction: float = 0.6  # of 200 N; tension above is penalised
    # rad/s at the drum; above it the drum_speed term penalises. Half the XM430's no-load
    # speed: on its linear speed-torque line half the stall torque is left there, the
    # least that still holds the wire's working tension. (The gait's own 1 rad/s time-
    # insertion threshold is a planning margin, not a motor limit.)
    drum_speed_penalty_limit: float = 0.5 * MOTOR_NO_LOAD_SPEED
    obs_noise_drum_pos: float = 5e-5  # m, std (encoder: 0.088 deg x 30 mm = 4.6e-5 m)
    obs_noise_drum_vel: float = 1e-3  # m/s, std
    obs_noise_tension: float = 1.0  # N, std (current-based estimate)
    obs_latency_steps: int = 0  # control steps between measurement and observation
    # the actor's memory: this many past observed motor measurements (12 each) and actions
    # join the observation, so that stretch and tying errors can be inferred over time
    history_steps: int = 0
    # a left/right-equivariant policy: in the second half of each gait cycle the policy
    # sees the observation mirrored (left and right wires swapped, gait phase moved on by
    # half a period, turn negated) and its action is mirrored back, so that one network
    # acts in both halves. The gait is exactly symmetric so (the right wires run the left
    # wires' trajectory half a period later); the robot with its tether is only nearly
    # so (training/probes.py mirror). A privileged slice is not mirrored (the critic's).
    mirror_half_cycle: bool = False
    max_tilt: float = 1.0  # rad; |roll| or |pitch| beyond it terminates (flipped)
    # > 0: a wire above this fraction of its tension limit terminates the episode with the
    # fall penalty (termination "tension_limit"), as a watchdog stops the robot; 0: off. A
    # training option (0.45, 90 N, in the floor recipe: results/floor/candidates); an
    # evaluation measures the peak instead
    tension_termination: float = 0.0
    # floor: the chain's start lay (rwd_env.tether.TETHER_LAYOUTS), and the slack, m, below
    # which the chain counts as straight: the walk's end, a truncation with
    # info["tether_taut"] (0 turns it off: the episode runs on, leaning on the chain)
    tether_layout: str = DEFAULT_LAYOUT
    tether_taut_slack: float = TAUT_SLACK
    # the robot (rwd_env.design.RobotDesign, a dict of its fields or a JSON path): its
    # geometry, masses, drum, tether and gait design; None is the paper's robot from the
    # scene files. It owns the physics fields of the same meaning (masses, floor
    # friction, drum radius, tether joint range: rwd_env.design.OWNED_PHYSICS)
    design: RobotDesign | None = None
    # training (rwd_env.sb3): the chain's end as a truncation the learner bootstraps, like
    # a time limit, instead of the walk's end with nothing beyond it. Tried against the
    # hovering of the 10 mm floor policies (they reach the chain's room in seconds, then
    # hover short of the straight chain and slide 0.1-0.5 m along its arc:
    # results/floor/candidates/seeds_D_paths.png), on the guess that the unbootstrapped
    # end lets the alive term pay for it: candidate E trained with it hovers as well
    # (seeds_E_paths.png), so the recipe leaves it off
    chain_end_bootstrap: bool = False
    # m/s; floor: the forward term pays for speed up to this (0: no cap). Over a fixed
    # room the discount pays for speed (python -m rwd_env.experiments.floor_room reward),
    # and without a cap it pays more for a lunge than any balance term can take back
    forward_speed_cap: float = 0.0
    # physics backend (rwd_env.physics): "mujoco" (MuJoCo C on CPU threads) or "warp"
    # (MuJoCo Warp, the optional extra .[gpu]); backend_device is Warp's device ("cuda",
    # "cuda:1", "cpu"; None: Warp's default). Neither changes what a policy sees.
    backend: str = "mujoco"
    backend_device: str | None = None
    # the robot the controller believes it drives (a rwd_env.sysid result: PhysicsParams,
    # its dict or a JSON path): the open loop becomes the corrected plan for it (its tying
    # errors' drum correction and its wires' stretch, rwd_env.corrections), under any
    # residual. None: the paper's plan. Not the simulated physics (that is `physics`).
    robot: PhysicsParams | None = None
    # the actor also reads the believed robot's identified parameters (wire stiffness,
    # efficiency, latency, the 8 tying errors; observation piece "robot_params"): those of
    # `robot`, of the episode's belief with identified_robot, else the nominal robot's
    robot_features: bool = False
    # commanded walking (issue 28): each robot walks to a command (forward m/s, yaw rate
    # rad/s; ranges below) that the observation shows as the deployable piece "command"
    # and the track_forward / track_yaw terms reward; drawn at reset and every
    # command_period s (zero with command_zero_probability), or set from outside
    # (WireDriveCore.set_command: an operator, the hardware runner's command source)
    commands: bool = False
    command_forward_max: float = COMMAND_FORWARD_MAX
    command_yaw_rate_max: float = COMMAND_YAW_RATE_MAX
    command_period: float = 10.0
    command_zero_probability: float = 0.2
    # a turn on the spot drawn with this probability (forward 0, a yaw rate of 0.5-1 x
    # command_yaw_rate_max either way): a training draw that asks for turning where the
    # gait can (the open loop and the steering bound turn only when slow:
    # results/commands/range.md, results/goal_walk/bound/command_tracking.md)
    command_turn_probability: float = 0.0
    # a training draw: with this probability an episode's commands come from an operator
    # walking the robot to a goal instead (rwd_env.operator.goal_commands on the true torso
    # pose each step: GoalOperator's law and defaults, arriving facing the bearing from the
    # start; the goal drawn from the robot's generator where the goal walk draws its
    # goals: GOAL_NEAR-GOAL_FAR of the room ahead, within GOAL_LATERAL to either side).
    # The commands a deployed policy gets from an operator are then ones it trained on,
    # stopping at the goal included; the goal terms (RewardWeights.goal_progress,
    # goal_inside) pay for reaching it. Floor only, with commands
    command_goal_probability: float = 0.0
    # goal episodes see the torso as the goal walk's overhead tracker reports it
    # (rwd_env.operator.Tracker's defaults: a frame each 0.1 s, 0.1 s late, 5 mm and
    # 0.02 rad of Gaussian noise), the command held between reports and zero before the
    # first, instead of the true pose each step
    command_goal_tracker: bool = False
    # s, > 0: a goal episode ends once the torso has stood this long within the goal
    # operator's stop radius of its goal (the true pose; GoalOperator.stop_radius, 2 cm),
    # as the goal walk ends a walk (rwd_env.experiments.goal_walk.SETTLE_S, 1 s):
    # info["goal_settled"], a truncation the learner bootstraps, paid
    # RewardWeights.goal_settled on that step. 0: goal episodes run to the time limit
    command_goal_settle: float = 0.0
    # goal episodes steer with GoalOperator's ramp_to_stop law (the forward command falls
    # to zero at the stop radius, not at the goal), as goal_walk --ramp-to-stop steers
    command_goal_ramp: bool = False
    # m: goal episodes draw their goals within this much to either side of the start line;
    # None: the goal walk's (rwd_env.operator.GOAL_LATERAL, 5 cm). Wider, they ask for
    # larger turns both ways
    command_goal_lateral: float | None = None
    # m/s, the least forward speed drawn (a training curriculum's narrower draw; the
    # policy still takes any command in [0, command_forward_max])
    command_forward_min: float = 0.0
    # the tracking kernels' width, a fraction of each command's range (COMMAND_SIGMA): a
    # wider kernel still pays, and still has a slope, for a walk far from the command
    command_sigma: float = COMMAND_SIGMA
    # training and evaluation without a log: each episode the controller believes the
    # episode's physics as rwd_env.sysid would identify it, drawn with the identification's
    # measured error (identification_error, rwd_env.corrections.believed_robot), and runs
    # the corrected plan for that belief. Needs robot None.
    identified_robot: bool = False
    identification_error: IdentificationError = field(default_factory=IdentificationError)
    rewards: RewardWeights = field(default_factory=RewardWeights)
    physics: PhysicsParams = field(default_factory=PhysicsParams)
    ranges: RandomizationRanges = field(default_factory=RandomizationRanges)

    def __post_init__(self) -> None:
        if self.task not in ("floor", "midair"):
            raise ValueError(f"task must be 'floor' or 'midair', got {self.task!r}")
        if self.residual_scale is None:
            object.__setattr__(self, "residual_scale", FLOOR_RESIDUAL_SCALE if
                               self.task == "floor" else MIDAIR_RESIDUAL_SCALE)
        for name in ("control_dt", "residual_scale", "walking_scale", "max_tilt",
                     "drum_speed_penalty_limit", "command_forward_max", "command_yaw_rate_max",
                     "command_period", "command_sigma"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("wire_margin", "forward_speed_cap", "obs_noise_drum_pos", "obs_noise_drum_vel",
                     "obs_noise_tension", "modulation_scale"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        v = self.residual_speed_limit
        if v is not None and not (isinstance(v, (int, float)) and not isinstance(v, bool)
                                  and math.isfinite(v) and v > 0):
            raise ValueError(f"residual_speed_limit must be None or a finite number > 0 (m/s), "
                             f"got {v!r}")
        ff = self.turn_feedforward
        if isinstance(ff, bool) or not (isinstance(ff, int | float) and math.isfinite(ff)
                                        and 0 <= ff <= 2):
            raise ValueError(f"turn_feedforward must be a gain in [0, 2], got {ff!r}")
        if ff > 0 and not (self.commands and self.gait_modulation):
            raise ValueError("turn_feedforward feeds the yaw-rate command into the gait's "
                             "turn: it needs commands=True and gait_modulation=True")
        v = self.wire_speed_limit
        if v is not None and not (isinstance(v, int | float) and not isinstance(v, bool)
                                  and math.isfinite(v) and v > 0):
            raise ValueError(f"wire_speed_limit must be None or a finite speed > 0 (m/s), "
                             f"got {v!r}")
        if self.clock_floor is not None:  # refused by name unless a command policy's clock
            clock_floor_action(self, self.clock_floor)
        if not isinstance(self.stop_hold, bool):
            raise ValueError(f"stop_hold must be True or False, got {self.stop_hold!r}")
        if self.stop_hold and not (self.commands and self.gait_modulation):
            raise ValueError("stop_hold holds a command policy's wires and gait clock at a "
                             "zero command: it needs commands=True and gait_modulation=True")
        v = self.back_up
        if v is not None and not (isinstance(v, int | float) and not isinstance(v, bool)
                                  and 0 <= v <= self.modulation_scale):
            raise ValueError(f"back_up must be None or the backing turn input in [0, "
                             f"modulation_scale = {self.modulation_scale:g}], got {v!r}")
        if v is not None and not (self.commands and self.gait_modulation):
            raise ValueError("back_up walks a command policy's gait backward at a turn on "
                             "the spot: it needs commands=True and gait_modulation=True")
        if self.commands and self.task != "floor":
            raise ValueError(f"commands are a floor option (a walking command), got task "
                             f"{self.task!r}")
        if not (isinstance(self.command_forward_min, int | float)
                and not isinstance(self.command_forward_min, bool)
                and 0 <= self.command_forward_min <= self.command_forward_max):
            raise ValueError(f"command_forward_min must be in [0, command_forward_max = "
                             f"{self.command_forward_max}] m/s, got "
                             f"{self.command_forward_min!r}")
        if not 0 <= self.command_zero_probability <= 1:
            raise ValueError(f"command_zero_probability must be in [0, 1], got "
                             f"{self.command_zero_probability}")
        if not (0 <= self.command_turn_probability
                <= 1 - self.command_zero_probability):
            raise ValueError(f"command_turn_probability must be in [0, 1 - "
                             f"command_zero_probability = "
                             f"{1 - self.command_zero_probability:g}], got "
                             f"{self.command_turn_probability}")
        v = self.command_goal_probability
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v <= 1:
            raise ValueError(f"command_goal_probability must be a number in [0, 1], got "
                             f"{v!r}")
        lat = self.command_goal_lateral
        if lat is not None and (isinstance(lat, bool) or not isinstance(lat, int | float)
                                or not 0 <= lat <= 0.2):
            raise ValueError(f"command_goal_lateral must be None or a number in [0, 0.2] m, "
                             f"got {lat!r}")
        if v > 0 and not (self.commands and self.task == "floor"):
            raise ValueError(f"command_goal_probability {v} needs commands=True on the floor "
                             f"task (got commands={self.commands}, task={self.task!r})")
        if not isinstance(self.command_goal_tracker, bool):
            raise ValueError(f"command_goal_tracker must be True or False, got "
                             f"{self.command_goal_tracker!r}")
        if self.command_goal_tracker and not v > 0:
            raise ValueError("command_goal_tracker needs goal episodes "
                             "(command_goal_probability > 0)")
        w = self.command_goal_settle
        if isinstance(w, bool) or not isinstance(w, int | float) or not (math.isfinite(w)
                                                                         and w >= 0):
            raise ValueError(f"command_goal_settle must be a finite number of seconds >= 0, "
                             f"got {w!r}")
        if w > 0 and not v > 0:
            raise ValueError(f"command_goal_settle {w} needs goal episodes "
                             f"(command_goal_probability > 0)")
        if not isinstance(self.command_goal_ramp, bool):
            raise ValueError(f"command_goal_ramp must be True or False, got "
                             f"{self.command_goal_ramp!r}")
        if self.command_goal_ramp and not v > 0:
            raise ValueError("command_goal_ramp needs goal episodes "
                             "(command_goal_probability > 0)")
        if not (isinstance(self.tension_termination, int | float) and not
                isinstance(self.tension_termination, bool) and 0 <= self.tension_termination <= 1):
            raise ValueError(f"tension_termination must be a fraction of the wire's tension "
                             f"limit in [0, 1] (0: off), got {self.tension_termination!r}")
        if not 0 < self.safe_tension_fraction <= 1:
            raise ValueError(f"safe_tension_fraction must be in (0, 1], got "
                             f"{self.safe_tension_fraction}")
        if not (isinstance(self.obs_latency_steps, int) and self.obs_latency_steps >= 0):
            raise ValueError(f"obs_latency_steps must be an int >= 0, got "
                             f"{self.obs_latency_steps!r}")
        if not (isinstance(self.history_steps, int) and not isinstance(self.history_steps, bool)
                and 0 <= self.history_steps <= 50):
            raise ValueError(f"history_steps must be an int in [0, 50], got "
                             f"{self.history_steps!r}")
        if not -TURN_MAX <= self.turn <= TURN_MAX:
            raise ValueError(f"turn must be in [-{TURN_MAX:g}, {TURN_MAX:g}], got {self.turn}")
        if self.gait_modulation and abs(self.turn) > PIVOT_TURN:
            raise ValueError(f"gait_modulation's turn stays in [-{PIVOT_TURN:g}, "
                             f"{PIVOT_TURN:g}] (a policy's turn is clipped there): a base "
                             f"turn past it runs the open loop backward on one side, got "
                             f"turn={self.turn}")
        if self.modulation_scale >= 1:
            raise ValueError(f"modulation_scale must be < 1, got {self.modulation_scale}")
        if self.design is not None:
            object.__setattr__(self, "design", load_design(self.design))
            object.__setattr__(self, "physics", merged_physics(self.design, self.physics))
            if self.robot is not None or self.identified_robot:
                raise ValueError("the corrected plan (robot, identified_robot) is the paper "
                                 "design's; it cannot be combined with a design")
        check_range(get_layout(self.tether_layout), self.physics.rwd_joint_range)
        if not (isinstance(self.tether_taut_slack, int | float) and not
                isinstance(self.tether_taut_slack, bool) and
                0 <= self.tether_taut_slack < 1.0):
            raise ValueError(f"tether_taut_slack must be a number in [0, 1) m, got "
                             f"{self.tether_taut_slack!r}")
        if self.robot is not None and not isinstance(self.robot, PhysicsParams):
            if isinstance(self.robot, dict):
                robot = PhysicsParams.from_dict(self.robot)
            elif isinstance(self.robot, str | os.PathLike):
                robot = load_physics(self.robot)
            else:
                raise ValueError(f"robot must be PhysicsParams, a dict of its fields or a "
                                 f"JSON path, or None, got {type(self.robot).__name__}")
            object.__setattr__(self, "robot", robot)
        if self.identified_robot and self.robot is not None:
            raise ValueError("identified_robot draws the believed robot each episode; it "
                             "cannot be combined with a given robot (robot must be None)")
        if not isinstance(self.identification_error, IdentificationError):
            raise ValueError(f"identification_error must be an IdentificationError, got "
                             f"{self.identification_error!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {self.backend!r}")
        if self.backend_device is not None and not (isinstance(self.backend_device, str)
                                                    and self.backend_device):
            raise ValueError(f"backend_device must be a device name such as 'cuda' or "
                             f"'cpu', or None, got {self.backend_device!r}")

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> EnvConfig:
        """Inverse of ``to_dict``; unknown keys raise ValueError by name."""
        d = check_keys(cls, d)
        if isinstance(d.get("rewards"), dict):
            d["rewards"] = RewardWeights(**check_keys(RewardWeights, d["rewards"]))
        for k in ("physics", "robot"):
            if isinstance(d.get(k), dict):
                d[k] = PhysicsParams.from_dict(d[k])
        if isinstance(d.get("design"), dict):
            d["design"] = RobotDesign.from_dict(d["design"])
        if isinstance(d.get("identification_error"), dict):
            d["identification_error"] = IdentificationError(
                **check_keys(IdentificationError, d["identification_error"]))
        if isinstance(d.get("ranges"), dict):
            d["ranges"] = RandomizationRanges(**{k: Interval(**v) if isinstance(v, dict)
                                                 else Interval(*v) for k, v in
                                                 d["ranges"].items()})
        return cls(**d)


def action_dim(config: EnvConfig) -> int:
    """Entries of the action: the wire residuals, and the modulation with gait_modulation."""
    return N_RESIDUALS + (N_MODULATION if config.gait_modulation else 0)


# The EnvConfig fields a trained policy brings with it to an evaluation or a deployment:
# what it observes and how its action acts (the contract). Every other field (task,
# physics, randomisation, rewards, terminations, backend) is the evaluation's, the same
# for every controller it compares. tests/test_env.py checks each field is in one list.
POLICY_KEYS = ("control_dt", "residual_scale", "residual_speed_limit", "gait_modulation",
               "modulation_scale", "clock_floor", "stop_hold", "back_up", "turn_feedforward",
               "wire_speed_limit", "walking_scale", "turn", "privileged", "wire_margin",
               "obs_noise_drum_pos",
               "obs_noise_drum_vel", "obs_noise_tension", "obs_latency_steps",
               "history_steps", "mirror_half_cycle", "robot", "robot_features", "commands",
               "command_forward_max", "command_yaw_rate_max", "design")
EVALUATION_KEYS = ("task", "domain_randomization", "safe_tension_fraction",
                   "tension_termination", "chain_end_bootstrap", "command_period",
                   "command_zero_probability", "command_turn_probability",
                   "command_goal_probability", "command_goal_tracker", "command_goal_settle",
                   "command_goal_ramp", "command_goal_lateral",
                   "command_forward_min", "command_sigma",
                   "drum_speed_penalty_limit", "max_tilt", "tether_layout",
                   "tether_taut_slack", "forward_speed_cap", "backend", "backend_device",
                   "identified_robot", "identification_error", "rewards", "physics",
                   "ranges")


def clock_floor_action(config: EnvConfig, floor: float) -> float:
    """The gait-clock action (entry 4) whose walking scale is ``floor`` under ``config``;
    a clear error unless ``config`` is a command policy's with gait modulation and
    ``floor`` a walking scale the modulation reaches."""
    c = config
    if not (c.commands and c.gait_modulation):
        raise ValueError("clock_floor governs a command policy's gait clock: it needs "
                         "commands=True and gait_modulation=True")
    low = c.walking_scale * (1.0 - c.modulation_scale)
    high = c.walking_scale * (1.0 + c.modulation_scale)
    if isinstance(floor, bool) or not (isinstance(floor, int | float) and math.isfinite(floor)
                                       and low <= floor <= high):
        raise ValueError(f"clock_floor must be a walking scale in [{low:g}, {high:g}] (the "
                         f"modulation's range), got {floor!r}")
    return (floor / c.walking_scale - 1.0) / c.modulation_scale


def policy_options(config: EnvConfig) -> dict:
    """The ``POLICY_KEYS`` of ``config`` as env keywords."""
    return {k: getattr(config, k) for k in POLICY_KEYS}


def config_from(config: EnvConfig | None, overrides: dict) -> EnvConfig:
    """``config`` (default: the defaults of the task the overrides name) with keyword
    overrides of its fields; unknown keywords raise ValueError by name. Without a config,
    the defaults that depend on the task (``residual_scale``) are the overridden task's:
    ``gym.make("RemoteWireDriveMidair-v0")`` is the midair task's 5 mm, not the floor's."""
    if overrides:
        known = {f.name for f in fields(EnvConfig)}
        bad = sorted(set(overrides) - known)
        if bad:
            raise ValueError(f"unknown env option(s) {bad}; known: {sorted(known)}")
    if config is None:
        config = EnvConfig(task=overrides.get("task", "floor"))
    if overrides:
        # through from_dict, so nested dicts (rewards, physics, ranges from a YAML
        # config) become their dataclasses
        config = EnvConfig.from_dict({**config.to_dict(), **overrides})
    return config
