# Probe (issue 28): the balance probe's policy walked to goals. heavy_no_termination.yaml's
# environment and rewards (attitude 80, drag 8, no tension termination, the tension charged
# from 80 N at 50), trained 1M steps more from the committed rebuilt heavyn3m_s11 (that
# file trained to 4M steps) with floor_command_goal.yaml's goal episodes (half of them an
# operator on the true pose walking to a goal, goal_progress 200, goal_inside 2) and each
# wire command moved at most 0.05 m/s from the last (EnvConfig.wire_speed_limit). Why:
# heavyn3m_s11 pitches and drags nearer policies/floor than policies/floor_command_goal
# does, and the limit removes what that cost in tension; it was never trained to stop at a
# goal. What it gave (validation): swing-drag +0.097 +- 0.012 against policies/floor
# (policies/floor_command_goal under the limit: +0.212), pitch +0.084, no wire at 120 N,
# but 42 % and 29 % of the goals within 3 cm (86 %, 73 %); not adopted.
# python training/train.py --config results/goal_walk/wire_limit/configs/heavy_goal_wire.yaml
# --run-name heavygw_s11 --seed 11 --policies-dir runs/wl/policies --results-dir
# runs/wl/results --no-progress (results/goal_walk/wire_limit/README.md).
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: results/goal_walk/balance_bound/probes/policies/heavyn3m_s11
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
  tension_termination: 0.0
  safe_tension_fraction: 0.4
  wire_speed_limit: 0.05
  rewards:
    forward: 0.0
    lateral: 0.0
    yaw: 0.0
    command_speed: 200.0
    command_overshoot: 200.0
    command_heading: 4.0
    attitude: 80.0
    drag: 8.0
    alive: 6.0
    fall: 100.0
    tension: 50.0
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
