# Small default: `python training/train.py` finishes in a few minutes on 2 cores and shows
# the pipeline end to end. The committed policies use floor.yaml and midair.yaml.
env_id: RemoteWireDrive-v0
total_timesteps: 40000
n_envs: 16               # robots in one batched core (vec_env: native)
seed: 0
env:
  domain_randomization: true
  gait_modulation: true
ppo:
  learning_rate: 3.0e-4
  n_steps: 256           # per env, more than one gait period (221 steps); 16 x 256 = 4096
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
    log_std_init: -1.5   # std 0.22: residual starts within ~1 mm of the open loop
eval:
  freq: 10000            # env steps (summed over envs) between evaluations
  episodes: 3
  seed_offset: 10000     # evaluation seeds are disjoint from training seeds
checkpoint_freq: 20000
