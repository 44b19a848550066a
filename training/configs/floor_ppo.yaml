# The PPO-only floor recipe (policies/floor_ppo; policies/floor until issue 27's balance
# recipe, training/configs/floor.yaml, replaced it), issue 18's task: the episode ends where the chain is
# straight (EnvConfig.tether_taut_slack, 3 cm; not bootstrapped) on the s_curve_wide
# layout (0.44 m of room), so the reward pays for walking over a fixed room: the discount
# pays for speed (python -m rwd_env.experiments.floor_room reward), the forward term stops
# paying above 3 cm/s so that a lunge earns nothing a balanced walk does not, and the
# alive term (6 a step) keeps every step's reward positive, so that ending the walk early
# by falling (100) never pays. Asymmetric actor-critic (the critic sees the privileged
# state: attitude, offset from the start line, physics), a 4-step memory, PMTG-style gait
# modulation, randomised physics and tether start. Issue 18 chose the weights on 100
# validation seeds among six recipes (results/floor/seeds.md keeps that history).
#
# Issue 27: the residual scale is the floor task's 10 mm (the bound's choice, the env's
# default: no residual_scale here), and an episode ends, with the fall penalty, where a
# wire passes 0.45 x 200 N (tension_termination): at 10 mm the issue-18 recipe passes the
# 120 N safe tension on half the validation robots. Chosen on 100 validation seeds among
# four candidates (ending at 0.6, 0.5, 0.45 x 200 N, and the reward search's best
# weights): results/floor/candidates/candidates.md.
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
