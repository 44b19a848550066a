checkpoint_freq: 100000
env:
  domain_randomization: true
  identified_robot: true
env_id: RemoteWireDriveMidair-v0
eval:
  episodes: 4
  freq: 40000
  seed_offset: 10000
n_envs: 2
ppo:
  batch_size: 500
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.98
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_epochs: 10
  n_steps: 1000
  policy_kwargs:
    log_std_init: -1.5
    net_arch:
    - 128
    - 128
  vf_coef: 0.5
seed: 3
total_timesteps: 400000
