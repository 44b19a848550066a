# The command-conditioned floor recipe (policies/floor_command, issue 28): the balance
# recipe of training/configs/floor.yaml (10 mm residuals, PMTG modulation, 4-step memory,
# asymmetric critic, episodes ended at 0.45 x 200 N of wire tension) with the walking
# command in the actor's observation (EnvConfig.commands: forward 0-4 cm/s, yaw rate
# +-0.05 rad/s, a new draw every 10 s, zero one time in five). The start-line terms
# (forward along the start heading, lateral, yaw) give way to the tracking terms, which
# pay over the last gait period for the torso's speed along its heading and its yaw rate
# against the command's; their weights (3 + 3) keep the 6 a step that the forward term
# paid at its cap, so that the balance terms weigh as they did.
#
# NOT YET A WORKING RECIPE (issue 28, measured): three seeds stopped at 1.0-1.4 M steps
# walk backward and to the side whatever the command (a seed-12 checkpoint at 1 M steps,
# 8 validation robots, fixed commands of 0-3 cm/s: -1 to -13 cm along x in 12 s). Walking
# away from the chain never reaches its end, and the unbootstrapped end makes the alive
# term (6 a step, ~9000 over 30 s) worth more than the narrow tracking kernels (1 cm/s
# and 0.025 rad/s wide) pay; the next try: chain_end_bootstrap, wider kernels or
# tracking weights above the alive term, chosen on validation goal walks.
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
  commands: true
  tension_termination: 0.45
  rewards:
    forward: 0.0
    lateral: 0.0
    yaw: 0.0
    track_forward: 3.0
    track_yaw: 3.0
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
