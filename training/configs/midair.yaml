# Committed midair tracking policy: randomised stretch and tying errors; residual only.
env_id: RemoteWireDriveMidair-v0
total_timesteps: 400000
n_envs: 32               # robots in one batched core (vec_env: native)
seed: 2
env:
  domain_randomization: true
ppo:
  learning_rate: 3.0e-4
  n_steps: 64           # per env; 32 x 64 = 2048 samples per update
  batch_size: 512
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    log_std_init: -1.5
eval:
  freq: 40000
  episodes: 4
  seed_offset: 10000
checkpoint_freq: 100000
