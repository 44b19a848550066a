# Probe (issue 28), the control: policies/floor_command_goal trained 1M steps more on its
# own goal stage (training/configs/floor_command_goal.yaml, unchanged but for init_from).
# Why: floor_command_goal_bal2.yaml beside it changes the balance weights and trains 1M
# steps more; without this control, what the weights do and what more steps do cannot be
# told apart. Walked under the stack's wire speed limit (--wire-speed-limit 0.05), which
# training does not apply (trained under it, the goal stage lost 14-42 points of goals:
# results/goal_walk/wire_limit/README.md). What it gave (validation, under the limit): 45 %
# and 55 % of the goals within 3 cm against the committed policy's 86 % and 73 % (-41 +- 11,
# -18 +- 12 points), wandering about the goals; pitch +0.025 and swing-drag +0.204 against
# policies/floor (the committed policy +0.075, +0.212).
# python training/train.py --config results/goal_walk/balance_ft/configs/floor_command_goal_more.yaml
# --run-name more_s11 --seed 11 --policies-dir runs/bft/policies --results-dir
# runs/bft/results --no-progress (results/goal_walk/balance_ft/README.md).
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: policies/floor_command_goal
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
