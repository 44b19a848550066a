# Candidate J (issue 27): candidate H (the floor recipe with the wire residuals' speed
# limited to 0.04 m/s) started from the floor bound distilled into a blind actor
# (runs/distill/s2i: training/distill.py, the bound's actions on its own walks and on
# DART-perturbed ones, fitted without the actor's own past actions; on 100 validation
# robots 2.0x the open loop's speed, roll 0.78x, pitch 0.79x, drag 1.04x, 3 falls, every
# robot under 120 N). PPO fine-tuning (Lee et al. 2020, RMA) from there: does it keep
# the student's pitch and find the speed?
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: runs/distill/s2i
n_envs: 32
seed: 11
policy: asymmetric
env:
  privileged: true
  history_steps: 4
  domain_randomization: true
  gait_modulation: true
  residual_speed_limit: 0.04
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
