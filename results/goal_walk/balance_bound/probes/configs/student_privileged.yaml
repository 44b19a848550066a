# Probe (issue 28, not a recipe): training/configs/floor_command_student.yaml with
# policy: mlp, so that the actor reads the whole observation, the critic's privileged
# slice (the true state and physics) included: a student that is not deployable, to ask
# whether the blind student loses the balance bound's balance for want of the state.
# The base: python training/train.py --config
# results/goal_walk/balance_bound/probes/configs/student_privileged.yaml
# --total-timesteps 512 --n-envs 4 --run-name student_priv --policies-dir
# runs/ps2/policies --results-dir runs/ps2/results (results/goal_walk/balance_bound/probes/README.md).
env_id: RemoteWireDrive-v0
total_timesteps: 512
n_envs: 4
seed: 11
policy: mlp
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
