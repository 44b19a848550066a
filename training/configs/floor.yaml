# Committed floor-walking policy: randomised stretch, tying errors, friction, masses,
# latency and tether start; PMTG-style gait modulation on top of the wire residual.
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
n_envs: 32               # robots in one batched core (vec_env: native)
seed: 1
env:
  domain_randomization: true
  gait_modulation: true
ppo:
  learning_rate: 3.0e-4
  n_steps: 128           # per env; 32 x 128 = 4096 samples per update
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
  freq: 50000
  episodes: 4
  seed_offset: 10000
checkpoint_freq: 100000
