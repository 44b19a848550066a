# The goal stage (floor_command_goal.yaml) trained with the gait clock's floor in force
# (issue 28): EnvConfig.clock_floor 0.5, a POLICY key, so the clock's action is raised to
# walking scale 0.5 wherever the policy asks for less while the command asks forward, in
# training and wherever the policy runs (the env, goal_walk, the runner: the policy's
# env_config.json carries it). Why: policies/floor_command_goal stops its own clock while
# still asked to walk (results/goal_walk/clock_floor/clock_probe/); the same floor applied
# from outside at deployment took it from 56 % to 79 % of the 100 validation goals within
# 3 cm (results/goal_walk/clock_floor/val/). Here the policy learns under the floor, so
# what it does near the goal is learned with the clock it will have. Every seed starts
# from policies/floor_command (the recipe's first stage at seed 11; the first stages of
# seeds 12 and 13 were not kept): python training/train.py --config
# training/configs/floor_command_goal_clock.yaml --seed S. Everything else is
# floor_command_goal.yaml's.
# What it gave (results/goal_walk/clock_floor/train/): on the 100 validation goals,
# ended within 3 cm, seeds 11-13 39 %, 41 %, 51 %, against 79 %, 61 %, 45 % for the goal
# stage trained without it and walked with --clock-floor 0.5. Fine-tuning
# policies/floor_command_goal under it (--init-from policies/floor_command_goal): 46 %,
# 34 %, 54 %. Not adopted: learning under the floor does worse than adding it.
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
  clock_floor: 0.5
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
