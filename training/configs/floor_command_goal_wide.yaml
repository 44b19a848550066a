# The goal stage (training/configs/floor_command_goal.yaml) with its training goals drawn
# up to 15 cm to either side of the start line (EnvConfig.command_goal_lateral 0.15)
# instead of the goal walk's 5 cm, so that reaching them asks for turns of up to 0.85 rad
# both ways. Why: policies/floor_command_goal barely turns left (asked +0.033 rad/s it
# turns -0.02: results/goal_walk/clock_floor/floor_command_goal/command_tracking.md; its
# own turn input averages -0.78), and the goals a 5 cm draw asks for are met with small
# corrections. Everything else as floor_command_goal.yaml, from the same first stage
# (policies/floor_command): python training/train.py --config
# training/configs/floor_command_goal_wide.yaml --seed S.
# What it gave (results/goal_walk/heading_train/, validation goals with --clock-floor 0.5
# --stop-hold, each seed paired with the recipe trained without the change at that seed on
# the same machine): ended within 3 cm, seeds 11-13, 56 %, 58 %, 31 % against 68 %, 68 %,
# 55 %; the right-turn bias gone (asked for no turn, -0.003 to +0.012 rad/s against
# -0.013 to -0.017) but left and right commands still differ by under 0.005 rad/s; the
# worst command bin 0.69-0.77 of its range. Not adopted.
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: policies/floor_command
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
  command_goal_probability: 0.5
  command_goal_lateral: 0.15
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
    goal_inside: 2.0
    goal_progress: 200.0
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
