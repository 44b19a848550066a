# The goal stage (training/configs/floor_command_goal.yaml) trained with the operator's stop
# held (EnvConfig.stop_hold, issue 28): while the command is zero, the action applied is
# the last one with the gait clock at its slowest, so a goal episode's robot stopped inside
# 2 cm stands with its wires held, and the policy is not in control until the operator
# asks it to move again. Why: held at deployment (goal_walk --stop-hold) the committed
# goal policy stays nearer its goals once stopped (results/goal_walk/stop_hold/); trained
# with the hold, a policy might learn an approach whose held stop lands nearer. Everything
# else as floor_command_goal.yaml, from the same first stage (policies/floor_command).
# What it gave (results/goal_walk/stop_hold/train/, README there): walked with
# --clock-floor 0.5 --stop-hold on 100 validation goals, ended within 3 cm, seeds 11, 12,
# 13: 66 %, 52 %, 67 % against the same seeds trained without the hold and walked alike:
# 86 %, 68 %, 55 % (-20 +- 11, -16 +- 13, +12 +- 13 points, paired). Not adopted.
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
  stop_hold: true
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
