# The floor recipe (policies/floor), issue 18's task: the episode ends where the chain is
# straight (EnvConfig.tether_taut_slack, 3 cm; not bootstrapped) on the s_curve_wide
# layout (0.44 m of room), so the reward pays for walking over a fixed room: the discount
# pays for speed (python -m rwd_env.experiments.floor_room reward), the forward term stops
# paying above 3 cm/s (3.5x the open loop's) so that a lunge earns nothing a balanced
# walk does not, and the alive term (6 a step) keeps every step's reward positive, so
# that ending the walk early by falling (100) never pays. Asymmetric actor-critic (the
# critic sees the privileged state: attitude, offset from the start line, physics), a
# 4-step memory, PMTG-style gait modulation, randomised physics and tether start.
#
# Chosen on 100 validation seeds among six recipes, seed 11 each, 1.5 M steps (speed
# ratio over the walk, |lateral| where it ends over the open loop's, roll and pitch RMS
# ratios): A, the previous floor.yaml on the new task (8.4x, +0.068 m, 0.84, 0.94: a
# lunge); B, A with attitude 40 and drag 4 (6.3x, +0.26 m); C, capped at 4 cm/s with
# lateral 40, yaw 4, attitude 20, drag 2, alive 2, fall 100 (1 M steps: 4.5x, +0.076 m,
# 0.81, 1.05; every step's reward negative, so ending early paid); D, C with lateral 80
# and yaw 8 (3.9x, +0.039 m, 0.89, 1.05); E, C with alive 6 and the cap at 3 cm/s
# (3.6x, +0.035 m, 0.84, 1.12); and this one, E with the asymmetric critic and memory
# (3.4x, +0.028 m, 0.87, 0.97). Seeds 11, 12 and 13 of it: results/floor/seeds.md.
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
  forward_speed_cap: 0.03
  rewards:
    lateral: 40.0
    yaw: 4.0
    attitude: 20.0
    drag: 2.0
    alive: 6.0
    fall: 100.0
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
