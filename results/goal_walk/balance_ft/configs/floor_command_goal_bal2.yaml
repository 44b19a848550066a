# Probe (issue 28): policies/floor_command_goal trained 1M steps more on its own goal
# stage with the balance weights doubled (attitude 20 -> 40, drag 2 -> 4), everything else
# as training/configs/floor_command_goal.yaml. Why: the balance target's gap is pitch and
# swing-drag; four times the weights, from the student, bought balance at some seeds by
# pulling the wires to 120 N, which the stack's wire speed limit (--wire-speed-limit 0.05,
# not applied in training) now removes at the walk; twice the weights from the committed
# policy, which already walks to goals, was not tried. Paired with
# floor_command_goal_more.yaml (the same 1M steps at the recipe's weights). What it gave
# (validation, under the limit): swing-drag +0.203 to +0.233 against policies/floor at
# seeds 11-13 (the control +0.204, the committed policy +0.212), pitch +0.028 to +0.062
# (control +0.025); 40-62 % and 33-58 % of the goals within 3 cm (the committed policy 86 %,
# 73 %); not adopted.
# python training/train.py --config results/goal_walk/balance_ft/configs/floor_command_goal_bal2.yaml
# --run-name bal2_s11 --seed 11 --policies-dir runs/bft/policies --results-dir
# runs/bft/results --no-progress (and seeds 12, 13; results/goal_walk/balance_ft/README.md).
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
    attitude: 40.0
    drag: 4.0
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
