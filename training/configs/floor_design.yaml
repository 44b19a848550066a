# The PPO floor recipe (training/configs/floor_ppo.yaml, unchanged) on the design the
# design search found best by the walk cost (issue 29): results/design/design_82.json,
# trial 82 of results/design/design_search.md, written by `python -m
# rwd_env.experiments.design_search --test best --out results/design` (its open loop on
# 100 test robots: results/design/test_82.md). Its policy is policies/floor_design; its
# three seeds and the comparison with the same recipe on the paper's design
# (policies/floor_ppo) on 100 test robots: results/design/policy.md.
env_id: RemoteWireDrive-v0
total_timesteps: 1500000
n_envs: 32
seed: 11
policy: asymmetric
env:
  design: results/design/design_82.json
  privileged: true
  history_steps: 4
  domain_randomization: true
  gait_modulation: true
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
