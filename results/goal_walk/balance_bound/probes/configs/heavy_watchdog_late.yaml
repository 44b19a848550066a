# Probe (issue 28, not adopted): heavy_watchdog.yaml (the tension termination at 120 N
# beside the charge from 80 N) as a further 1M steps on each heavyn3m run
# (heavy_no_termination.yaml trained to 4M steps), whose seeds 11 and 13 roll, pitch and
# drag no more than policies/floor on validation but pull a wire to 120 N on 19 and 3 of
# 100 robots. Seeds 11, 12, 13, each from its own seed: python training/train.py --config
# results/goal_walk/balance_bound/probes/configs/heavy_watchdog_late.yaml --init-from
# runs/ps3/policies/heavyn3m_sS --run-name heavynw_sS --seed S --policies-dir
# runs/ps3/policies --results-dir runs/ps3/results
# (results/goal_walk/balance_bound/probes/README.md).
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: runs/ps3/policies/heavyn3m_s11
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
  tension_termination: 0.6
  safe_tension_fraction: 0.4
  rewards:
    forward: 0.0
    lateral: 0.0
    yaw: 0.0
    command_speed: 200.0
    command_overshoot: 200.0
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
