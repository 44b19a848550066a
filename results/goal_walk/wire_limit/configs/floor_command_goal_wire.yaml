# Probe (issue 28): the goal stage (training/configs/floor_command_goal.yaml) trained with
# each wire command moved at most 0.05 m/s from the last (EnvConfig.wire_speed_limit), the
# limit that holds policies/floor_command_goal's wires under 120 N when it only walks under
# it (results/goal_walk/balance_bound/probes/val/governors/). Everything else is that
# file's. Seeds 11 and 12 (13 was stopped at 250k steps for a same-machine control), each
# from policies/floor_command (the recipe's seeds 12 and 13 started from their own first
# stages, runs/cmd/policies/cmd_ft_s12 and _s13, which are no longer on disk). The
# policies are committed (results/goal_walk/wire_limit/policies/): python training/train.py --config
# results/goal_walk/wire_limit/configs/floor_command_goal_wire.yaml --run-name goalw_sS
# --seed S --policies-dir runs/wl/policies --results-dir runs/wl/results --no-progress
# (results/goal_walk/wire_limit/README.md). What it gave (validation, 100 + 100 goals within
# 3 cm): seed 11 44 % and 48 %, seed 12 72 % and 52 %, against policies/floor_command_goal
# walked under the limit 86 % and 73 % (its seed 11 trained again without the limit on the
# same machine kind came out bit for bit that policy); slower, wandering about the goal;
# not adopted.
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
  wire_speed_limit: 0.05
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
