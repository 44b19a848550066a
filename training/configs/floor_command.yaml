# The command-conditioned floor recipe (policies/floor_command, issue 28): the balance
# recipe of training/configs/floor.yaml (10 mm residuals, PMTG modulation, 4-step memory,
# asymmetric critic, episodes ended at 0.45 x 200 N of wire tension) with the walking
# command in the actor's observation (EnvConfig.commands: forward 0-4 cm/s, yaw rate
# +-0.05 rad/s, a new draw every 10 s, zero one time in five). The start-line terms
# (forward along the start heading, lateral, yaw) give way to the command's: the step's
# speed along the command's reference heading capped at the commanded speed (the forward
# term's form, 200 x up to 4 cm/s: up to 8 a step), the low-passed speed's excess over
# it charged at the same weight, and the heading against the reference turned at the
# commanded yaw rate (4, the yaw term's weight).
#
# NOT YET A WORKING RECIPE (issue 28, measured; runs on seed 11, 1.5 M steps each, judged
# by python -m rwd_env.experiments.command_tracking on 8-16 validation robots, 2 x 2
# bins). Every variant below walks at the open loop's speed or backward whatever the
# command (forward RMS error 0.5-0.8 of the range in the 3 cm/s bins):
# - this file's tracking kernels (3 + 3); with chain_end_bootstrap; with weights 10 + 10;
# - the kernels widened to the whole range (command_sigma 1.0), with and without the
#   tension termination;
# - per-step terms against the command (command_forward: this step's speed, then the
#   distance walked against the command x time, capped): the per-step speed's 4 cm/s
#   sway made every step's reward negative (episodes ended early), the cap removed the
#   slope past 10 cm;
# - command_forward on the speed low-passed over 1 s (150) with command_heading (4);
# - the same started from policies/floor's weights (train.py init_from: it starts walking
#   as policies/floor does, whatever the command): stopped at 0.7 M steps, its 0.5 M
#   checkpoint walks 1.2-2.0 cm/s whatever the command, its episodes ending at the
#   tension limit after about 2 s.
# - this file as it stands: command_speed + command_overshoot (200 + 200, the balance
#   recipe's forward term with the command as its cap, and the low-passed speed's excess
#   charged) with command_heading 4; then with yaw commands off and the start-line terms
#   (lateral 40, yaw 4) kept, one command per episode; the same with commands drawn from
#   2 cm/s only; from policies/floor's weights at learning rate 1e-4; with the actor
#   reading the critic's true-state slice (policy: mlp), with and without the tension
#   termination. Each walks 0.6-5.9 cm/s by robot, not by command (command_tracking, 16
#   validation robots, 4 x 4 bins: forward RMS error 0.16-0.74 of the range).
# - the balance recipe itself with the command piece observed and no command terms walks
#   1.1-6.2 cm/s by robot (policies/floor 1.2-12.4 on the same 16): the policy's speed
#   is the robot's (python -m rwd_env.experiments.speed_modes, results/commands).
# On the first, the zero action (the open loop) earned more on the reward than the trained
# policy (measured): not a reward exploited but an optimisation failure.
env_id: RemoteWireDrive-v0
total_timesteps: 1500000
n_envs: 32
seed: 11
policy: asymmetric
env:
  privileged: true
  history_steps: 4
  domain_randomization: true
  gait_modulation: true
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
