# Probe (issue 28, not adopted): heavy_no_termination.yaml with the commanded speed paid
# and its overshoot charged at 400 instead of 200: heavy_no_termination.yaml's policies
# and the probes beside it walk about half as far along their start heading as the
# balance bound under the same commands, and a robot that walks less drags less. Seeds
# 11, 12, 13: python training/train.py --config
# results/goal_walk/balance_bound/probes/configs/heavy_speed.yaml --run-name heavys_sS
# --seed S --policies-dir runs/ps3/policies --results-dir runs/ps3/results
# (results/goal_walk/balance_bound/probes/README.md).
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: runs/bal/students/b02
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
  tension_termination: 0.0
  safe_tension_fraction: 0.4
  rewards:
    forward: 0.0
    lateral: 0.0
    yaw: 0.0
    command_speed: 400.0
    command_overshoot: 400.0
    command_heading: 4.0
    attitude: 80.0
    drag: 8.0
    alive: 6.0
    fall: 100.0
    tension: 50.0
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
