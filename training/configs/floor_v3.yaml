# Continuation of floor_v1 (resume from policies/floor_v1) with the same rewards for 0.5 M
# more steps: its evaluation return was still noisy at 1 M steps.
env_id: RemoteWireDrive-v0
total_timesteps: 500000
n_envs: 2
seed: 4
env:
  domain_randomization: true
  gait_modulation: true
ppo:
  learning_rate: 3.0e-4
  n_steps: 2000
  batch_size: 1000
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
  freq: 50000
  episodes: 4
  seed_offset: 10000
checkpoint_freq: 100000
