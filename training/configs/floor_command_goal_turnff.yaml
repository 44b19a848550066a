# The goal stage (training/configs/floor_command_goal.yaml) on a gait that already turns
# as asked: EnvConfig.turn_feedforward 1, the walking command's yaw rate over its range
# added to the gait's turn input, in training and wherever the policy runs (a policy key).
# Why: the goal policies barely answer a yaw command (asked +-0.033 rad/s they turn -0.014
# and -0.023), and the same feedforward added at deployment to policies/floor_command_goal
# took a left command to +0.031 rad/s but lost the goal walk (65 % against 86 % of the
# validation goals within 3 cm; a probe in issue 28's notes): it was not what the policy
# had learned on. Everything
# else as floor_command_goal.yaml, from the same first stage (policies/floor_command):
# python training/train.py --config training/configs/floor_command_goal_turnff.yaml
# --seed S.
# What it gave (results/goal_walk/heading_train/, validation goals with --clock-floor 0.5
# --stop-hold, each seed paired with the recipe trained without the change at that seed on
# the same machine): ended within 3 cm, seeds 11-13, 25 %, 25 %, 64 % against 68 %, 68 %,
# 55 %; the gait answers the command (left and right differ by 0.023-0.038 rad/s against
# 0.008-0.009; worst command bin 0.60-0.71 against 0.66-0.71), but seeds 11 and 12 wander
# about the start. Not adopted.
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
  turn_feedforward: 1.0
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
