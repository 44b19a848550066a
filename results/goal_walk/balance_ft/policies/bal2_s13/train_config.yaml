checkpoint_freq: 250000
env:
  command_goal_probability: 0.5
  commands: true
  domain_randomization: true
  gait_modulation: true
  history_steps: 4
  modulation_scale: 0.99
  privileged: true
  residual_speed_limit: 0.04
  rewards:
    alive: 6.0
    attitude: 40.0
    command_heading: 4.0
    command_overshoot: 200.0
    command_speed: 200.0
    drag: 4.0
    fall: 100.0
    forward: 0.0
    goal_inside: 2.0
    goal_progress: 200.0
    lateral: 0.0
    yaw: 0.0
  tension_termination: 0.45
env_id: RemoteWireDrive-v0
eval:
  episodes: 8
  freq: 100000
  seed_offset: 10000
init_from: policies/floor_command_goal
n_envs: 32
policy: asymmetric
ppo:
  batch_size: 1024
  clip_range: 0.2
  ent_coef: 0.0
  gae_lambda: 0.95
  gamma: 0.99
  learning_rate: 0.0003
  max_grad_norm: 0.5
  n_epochs: 10
  n_steps: 128
  policy_kwargs:
    log_std_init: -1.5
    net_arch:
    - 128
    - 128
  vf_coef: 0.5
seed: 13
total_timesteps: 1000000
