# The goal stage (training/configs/floor_command_goal.yaml) paid for arriving facing the
# way the operator sent the robot (issue 28's heading target, 0.05 rad at the goal):
# RewardWeights.goal_heading, 4 x exp(-(e / 0.2 rad)^2) on each goal-episode step that
# ends within 3 cm of the goal, e the torso's yaw against the bearing from the start to
# the goal. Why: policies/floor_command_goal arrives 0.3 rad off that heading, facing
# right on average (its own turn input averages -0.78 at the goal), and nothing in its
# reward asks for the heading once it is there. Everything else as floor_command_goal.yaml,
# from the same first stage (policies/floor_command): python training/train.py --config
# training/configs/floor_command_goal_heading.yaml --seed S.
# What it gave (results/goal_walk/heading_train/, validation goals with --clock-floor 0.5
# --stop-hold, each seed paired with the recipe trained without the change at that seed on
# the same machine): ended within 3 cm, seeds 11-13, 55 %, 24 %, 51 % against 68 %, 68 %,
# 55 %; the heading error at the end +0.11, -0.04, -0.04 rad (+-0.05-0.06). Weight 1
# instead of 4 (seeds 11-13, a probe in issue 28's notes): 50 %, 53 %, 52 %. Not adopted.
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: policies/floor_command
n_envs: 32
seed: 11
policy: asymmetric
env:
  privileged: true
  history_steps: 4
  domain_randomization: true
  gait_modulation: true
  modulation_scale: 0.99
  residual_speed_limit: 0.04
  command_goal_probability: 0.5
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
    goal_inside: 2.0
    goal_progress: 200.0
    goal_heading: 4.0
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
