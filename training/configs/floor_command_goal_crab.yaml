# The goal stage (training/configs/floor_command_goal.yaml) paid to walk where it faces:
# RewardWeights.crab 200 x -(the torso's sideways speed over the last gait period, m/s),
# on the command_speed term's scale (a crab of 0.2 rad at 4 cm/s costs 1.6 a step). Why: a
# robot sent straight to a goal arrives facing its crab off the bearing, and
# policies/floor_command_goal walking 2 cm/s crabs 0.2 rad either way from robot to robot
# (0.52 rad left over its first two periods; the open loop 0.29 rad left throughout:
# results/commands/crab/), against the heading target's 0.05 rad (issue 28). Everything
# else as floor_command_goal.yaml, from the same first stage (policies/floor_command):
# python training/train.py --config training/configs/floor_command_goal_crab.yaml --seed S.
# What it gave (results/goal_walk/heading_train/, validation goals with --clock-floor 0.5
# --stop-hold, each seed paired with the recipe trained without the change at that seed on
# the same machine): ended within 3 cm, seeds 11-13, 39 %, 48 %, 52 % against 68 %, 68 %,
# 55 %; the heading error at the end +0.01, +0.09, -0.01 rad; walking 2 cm/s their mean
# |crab| is 0.13-0.29 rad against floor_command_goal's 0.15. Not adopted.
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
  commands: true
  tension_termination: 0.45
  rewards:
    forward: 0.0
    lateral: 0.0
    yaw: 0.0
    command_speed: 200.0
    command_overshoot: 200.0
    command_heading: 4.0
    crab: 200.0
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
