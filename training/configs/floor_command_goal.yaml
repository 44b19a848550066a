# Commanded walking with an operator in the loop (issue 28): policies/floor_command
# (training/configs/floor_command.yaml, its recipe's first stage) trained 1 M steps more
# with half its episodes walking to a goal: an operator on the true torso pose
# (EnvConfig.command_goal_probability 0.5: rwd_env.operator.goal_commands, GoalOperator's
# law and defaults, every control step) sends the commands, toward a goal drawn where the
# goal walk draws them (0.3-0.8 of the room ahead, within 5 cm to either side), stopping
# the robot inside 2 cm. The other half draw their commands as floor_command.yaml does.
# Beside that file's terms, the goal episodes pay 200 x the step's approach to the goal
# (m/s: up to 8 a step at 4 cm/s, the command_speed term's scale) and 2 a step ended
# within 3 cm of it (goal_progress, goal_inside). Why: the tries on floor_command.yaml's
# reward (the yaw-rate kernel, turns on the spot, more steps, mirroring, heavier drag:
# results/commands/distill/) each improved some command bin and lost half the goal walk;
# the reward was not what the goal walk asks, and the commands an operator sends (a
# saturated turn, then slowing and stopping at the goal) were not what the policy
# trained on. Seeds 12 and 13 start from their own first stages (--init-from
# runs/cmd/policies/cmd_ft_s12, cmd_ft_s13: floor_command.yaml at those seeds).
# What it gave (results/commands/distill/val_goal/, results/goal_walk/floor_command_goal/):
# on 100 validation goals, ended within 3 cm, seed 11 56 %, 12 28 %, 13 24 % (their first
# stages 48 %, 35 %, 23 %); every seed comes within 3 cm more often and walks there faster,
# but holds the goal no better. Seed 11 is policies/floor_command_goal: 52 % of the test
# goals against floor_command's 37 % (+15 +- 13 points, paired); seeds 12 and 13 -5 and +9
# points against their first stages on test. goal_inside 10 instead of 2: 36 %, 40 %, 36 %
# on validation; every episode a goal episode (command_goal_probability 1): 41 %, 38 %,
# 35 %; steered on the tracker's reports (command_goal_tracker: true): 44 %, 37 %, 32 %;
# none adopted.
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
