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
# 8 validation robots, fixed commands of 0-3 cm/s: -13 to +4 cm along x in 12 s). The
# same with chain_end_bootstrap (the chain's end bootstrapped), and with it and tracking
# weights of 10 + 10, seed 11, 1.5 M steps each: the same backward walk (-5 to -10 cm in
# 12 s on 16 validation robots). It is not a reward the policy exploits: commanded
# 3 cm/s, the zero action (the open loop) earns about 10 a step on this reward, the
# trained policy less, its episodes ending at the 90 N tension limit within 4-90 steps on
# half of 8 validation robots. An optimisation failure; the next try: start from
# policies/floor's weights, wider kernels, the start-line terms kept for zero yaw.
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
