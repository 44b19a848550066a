# Committed floor-walking policy (policies/floor): MLP actor-critic on the deployable
# observation, randomised stretch, tying errors, friction, masses, latency and tether start,
# PMTG-style gait modulation on top of the wire residual; balance and heading weighted like
# speed (lateral 20, yaw 2, attitude 10). Trained in this session as run "floor_balance"
# (its metadata.json keeps that name and the command) and chosen on 100 validation seeds
# over: the same weights with 256-step rollouts (1.2 M steps; 1.35x progress but 0.10 m
# more drift, turning right), the same with a 4-step memory (1.20x, 0.14 m more drift), and
# the asymmetric critic with memory and heavier weights (lateral 30, yaw 3, attitude 15,
# drag 3; 0.30 m more drift after 2 M steps). Later runs of this recipe with one change
# each, 1.5 M steps, validation seeds (progress ratio, |lateral| over the open loop's):
# residual_scale 0.01 (1.31x, +0.11 m, 54 falls in 100), lateral 40 / yaw 10 (1.12x,
# +0.27 m), attitude 20 / drag 8 (1.20x, +0.16 m), the asymmetric critic (1.20x, +0.28 m),
# no gait modulation (1.21x, +0.19 m), discount 0.998 (1.41x, +0.23 m; with seed 12 0.99x,
# +0.27 m), and this config unchanged with seed 12 (0.73x, +0.38 m) and seed 13 (1.25x,
# +0.15 m, 7 falls in 100): every one drifted more
# than the committed run, all to the right on average. Run again with seed 11 to 3 M steps it
# was another policy (1.20x, +0.20 m at 1.5 M; 1.23x, +0.19 m at 3 M). Its 30 s progress is
# capped by the tether (the torso can get about 0.4 m from its start, training/probes.py
# tether-reach): on the test seeds 67 of 100 episodes end with the chain straight, reached
# at 3.3x the open loop's speed. See the closing notes of issue 10.
env_id: RemoteWireDrive-v0
total_timesteps: 1500000
n_envs: 32
seed: 11
env:
  domain_randomization: true
  gait_modulation: true
  rewards:
    lateral: 20.0
    yaw: 2.0
    attitude: 10.0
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
