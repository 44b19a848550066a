# The command-conditioned floor recipe (policies/floor_command, issue 28): the balance
# recipe's route (training/configs/floor.yaml) for commanded walking. The steering bound
# (rwd_env.mpc.CommandSampling, walking to the env's own commands) is distilled into a
# blind actor that reads the command, policies/floor_command_distilled: python
# training/train.py --config training/configs/floor_command_student.yaml --run-name
# floor_command_student (its base), python training/distill.py collect --teacher command
# --base <that base> --robots 48 --seed 201000 --plan-seed 10 (the bound's own walks),
# the same with --action-noise 0.3 --seed 201096 --plan-seed 12 (DART), then fit --base
# <that base> --data on the two --seed 11 (results/commands/distill/). This file fine-
# tunes it by PPO with the wire residuals' speed limited to 0.04 m/s. The command
# (EnvConfig.commands: forward 0-4 cm/s, yaw rate +-0.05 rad/s, a new draw every 10 s,
# zero one time in five) is in the actor's observation; the gait modulation is the
# steering bound's (0.99: walking scales 0.01-1.99). The start-line terms (forward along
# the start heading, lateral, yaw) give way to the command's: the step's speed along the
# command's reference heading capped at the commanded speed (the forward term's form,
# 200 x up to 4 cm/s: up to 8 a step), the low-passed speed's excess over it charged at
# the same weight, and the heading against the reference turned at the commanded yaw
# rate (4, the yaw term's weight); the balance terms, alive, fall and the tension
# termination (0.45 x 200 N) are the balance recipe's.
#
# PPO alone, before the distilled start (issue 28, measured; runs on seed 11, 1.5 M
# steps each, judged by python -m rwd_env.experiments.command_tracking on 8-16
# validation robots, 2 x 2 bins). Every variant below walks at the open loop's speed or
# backward whatever the command (forward RMS error 0.5-0.8 of the range in the 3 cm/s
# bins):
# - the tracking kernels (3 + 3); with chain_end_bootstrap; with weights 10 + 10;
# - the kernels widened to the whole range (command_sigma 1.0), with and without the
#   tension termination;
# - per-step terms against the command (command_forward: this step's speed, then the
#   distance walked against the command x time, capped): the per-step speed's 4 cm/s
#   sway made every step's reward negative (episodes ended early), the cap removed the
#   slope past 10 cm;
# - command_forward on the speed low-passed over 1 s (150) with command_heading (4);
# - the same started from policies/floor_ppo's weights (train.py init_from: it starts
#   walking as policies/floor_ppo does, whatever the command): stopped at 0.7 M steps,
#   its 0.5 M checkpoint walks 1.2-2.0 cm/s whatever the command, its episodes ending at
#   the tension limit after about 2 s.
# - this file's terms without the distilled start: command_speed + command_overshoot
#   (200 + 200, the PPO floor recipe's forward term with the command as its cap, and the
#   low-passed speed's excess charged) with command_heading 4; then with yaw commands
#   off and the start-line terms (lateral 40, yaw 4) kept, one command per episode; the
#   same with commands drawn from 2 cm/s only; from policies/floor_ppo's weights at
#   learning rate 1e-4; with the actor reading the critic's true-state slice (policy:
#   mlp), with and without the tension termination. Each walks 0.6-5.9 cm/s by robot,
#   not by command (command_tracking, 16 validation robots, 4 x 4 bins: forward RMS
#   error 0.16-0.74 of the range).
# - the PPO floor recipe itself (floor_ppo.yaml) with the command piece observed and no
#   command terms walks 1.1-6.2 cm/s by robot (policies/floor_ppo 1.2-12.4 on the same 16): the policy's
#   speed is the robot's (python -m rwd_env.experiments.speed_modes, results/commands).
#   On the first, the zero action (the open loop) earned more on the reward than the
#   trained policy (measured): not a reward exploited but an optimisation failure.
#
# This file from policies/floor's weights instead (init_from policies/floor, its 0.5
# modulation, the command piece new): the mean evaluation reward -1844, 429, -1081 at
# 0.1, 0.2, 0.3 M steps (its episodes ending after about 8 s), against 861 and 3371 at
# 0.2 and 0.3 M from the distilled student (seed 11 both); stopped there.
#
# Commands drawn more often so that the policy learns to stop from a walk (command_period
# 4 s, command_zero_probability 0.3, otherwise this file; seeds 11, 12, 13 from the same
# student, 1 M steps): on 100 validation goals (seeds 500000+, goal seed 2828) 14 %, 6 %
# and 9 % end within 3 cm, against 20 % for this file's seed 13 on the same goals; they
# stop no better (results/commands/distill/val_stop/). From a student fitted on DART at
# noise 0.1 instead of 0.3 (results/commands/distill/val100/p01_ft_s*): 24 %, 28 %, 5 %.
# Heavier drag (8) and command_heading (12) weights, otherwise this file (seeds 11 and
# 12 from the same student, 1 M steps; issue 28, runs not committed), on 100 validation
# robots: seed 11 ends 6 % of the goals within 3 cm under the operator of then (0.2
# rad/s per rad, 1 cm stop; this file's seed 11: 32 %), and under the env's random
# commands walks 0.42 cm/s, half the open loop's, for pitch 0.47x and swing-drag 1.41x
# the open loop's (this file's seed 11: 0.90 cm/s, 0.89x, 1.98x); seed 12 ends 2 %
# within 3 cm under the current operator (this file's seed 11: 48 %), 35 cm from its
# goals on average, and walks 1.72 cm/s under random commands, pitch 1.07x, drag
# 0.82x. One seed bought its balance by not walking, the other walks away from the
# command: no recipe; seed 13 not trained.
# The yaw-rate tracking kernel on (track_yaw 4 beside command_heading 4; seed 11 from the
# same student, 1 M steps; results/commands/distill/val_track_yaw/): 25 % of the 100
# validation goals within 3 cm under the current operator, against 48 % for this file's
# seed 11; its mean yaw rate follows the command a little more, but it sways more (RMS yaw
# errors 0.34-0.55 of the range against 0.23-0.51): not adopted.
# A fifth of the commands turns on the spot (command_turn_probability 0.2; seed 11 from
# the same student, 1 M steps; results/commands/distill/val_turn/): 5 % of the same goals
# within 3 cm; it veers right from the start and cannot come back left: not adopted.
# policies/floor_command trained 1 M steps more on this file (init_from it, seed 11;
# results/commands/distill/val_more_steps/): it follows the forward command better (worst
# forward error 0.56 of the range against 0.72) but ends 24 % of the goals within 3 cm
# against its own 48 %: not adopted.
# Mirrored (mirror_half_cycle: true, from policies/floor_command's weights, seed 11, 1 M
# steps; results/commands/distill/val_mirror/): 20 % of the same goals within 3 cm; it
# veers right early, follows the forward command better and turns left more at 2 cm/s but
# no longer right: not adopted.
# The drag weight 6 alone (seed 11 from the same student, 1 M steps;
# results/commands/distill/val_drag/): swing-drag 1.50x the open loop under random
# commands on 100 validation robots (this file's seed 11: 1.98x) at 0.71x its speed
# (1.05x), 19 % of the goals within 3 cm (48 %): not adopted.
# policies/floor_command is this file at its seed 11 (32 % of those goals; seeds 12 and
# 13: 19 %, 20 %; results/commands/distill/val100/).
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: policies/floor_command_distilled
n_envs: 32
seed: 11
policy: asymmetric
env:
  privileged: true
  history_steps: 4
  domain_randomization: true
  gait_modulation: true
  modulation_scale: 0.99
  residual_speed_limit: 0.04
  commands: true
  tension_termination: 0.45
  rewards:
    forward: 0.0
    lateral: 0.0
    yaw: 0.0
    command_speed: 200.0
    command_overshoot: 200.0
    command_heading: 4.0
    attitude: 20.0
    drag: 2.0
    alive: 6.0
    fall: 100.0
ppo:
  learning_rate: 3.0e-4
  n_steps: 128
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    log_std_init: -1.5
eval:
  freq: 100000
  episodes: 8
  seed_offset: 10000
checkpoint_freq: 250000
