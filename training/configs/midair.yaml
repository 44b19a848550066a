# Committed midair tracking policy (policies/midair): plain MLP actor-critic on the
# deployable observation, randomised stretch, tying errors and latency; residual only.
# Chosen on the validation seeds (python training/evaluate.py --split validation,
# 100 episodes) over two runs of the asymmetric actor-critic with a 4-step memory
# (32 envs x 256 steps, 1 M steps, batch 2048 / 512): those reached 0.43x / 0.46x the open
# loop's foot RMS on nominal physics and 0.87x / 0.88x on randomised physics; this recipe
# (the earlier midair_v1's: 2 envs, whole 1000-step episodes per rollout) 0.36x and 0.87x
# (midair_v1 itself, trained by it in an earlier session: 0.29x and 0.85x).
env_id: RemoteWireDriveMidair-v0
total_timesteps: 400000
n_envs: 2
seed: 2
env:
  domain_randomization: true
ppo:
  learning_rate: 3.0e-4
  n_steps: 1000
  batch_size: 500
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
