# Candidate H (issue 27): training/configs/floor.yaml (D) with the wire residuals' speed
# limited to 0.04 m/s (EnvConfig.residual_speed_limit): policies/floor_ppo's tension peaks past
# 120 N last one control period, where its residual jumps; limited after training at
# 0.04 m/s it kept every one of 32 validation robots under 120 N (max 111 N) but walked
# at 2.95x the open loop's speed instead of 7.76x (python training/probes.py
# floor-speed-limit --episodes 32 --out results/probes). Trained with the limit, the
# policy can learn to walk within it.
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
  residual_speed_limit: 0.04
  forward_speed_cap: 0.03
  rewards:
    lateral: 40.0
    yaw: 4.0
    attitude: 20.0
    drag: 2.0
    alive: 6.0
    fall: 100.0
  tension_termination: 0.45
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
