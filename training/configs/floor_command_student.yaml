# The command-conditioned student's observation and action contract (issue 28), the base
# that python training/distill.py collect --teacher command and fit read: the actor's
# observation with the command piece (EnvConfig.commands: forward 0-4 cm/s, yaw rate
# +-0.05 rad/s, a new draw every 10 s, zero one time in five), the steering bound's gait
# modulation (modulation_scale 0.99, rwd_env.mpc.STEER_MODULATION: walking scales
# 0.01-1.99, so that it can slow the trot to a stand at a goal), no residual speed limit
# (the bound plans without one; training/configs/floor_command.yaml fine-tunes with it, as
# the balance recipe does). Its weights are never used: fit draws fresh ones, so a short
# run makes the base: python training/train.py --config
# training/configs/floor_command_student.yaml --total-timesteps 512 --n-envs 4
# --run-name floor_command_student. The rewards are floor_command.yaml's.
env_id: RemoteWireDrive-v0
total_timesteps: 512
n_envs: 4
seed: 11
policy: asymmetric
env:
  privileged: true
  history_steps: 4
  domain_randomization: true
  gait_modulation: true
  modulation_scale: 0.99
  commands: true
  tension_termination: 0.45
  rewards:
    forward: 0.0
    lateral: 0.0
    yaw: 0.0
    command_speed: 200.0
    command_overshoot: 200.0
    command_heading: 4.0
    attitude: 20.0
    drag: 2.0
    alive: 6.0
    fall: 100.0
ppo:
  learning_rate: 3.0e-4
  n_steps: 128
  batch_size: 512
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
