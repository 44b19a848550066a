# The plain-policy control of midair_robot.yaml (issue 19, item 2c): trained on the plan
# corrected for each episode's believed robot (EnvConfig.identified_robot: the randomised
# truth plus a draw of the identification's measured error) but without reading the
# robot's parameters. Otherwise the recipe of midair.yaml, unchanged.
env_id: RemoteWireDriveMidair-v0
total_timesteps: 400000
n_envs: 2
seed: 2
env:
  domain_randomization: true
  identified_robot: true
  # the identification's error as first measured (12 s log at walking scale 1), which the
  # committed policies were trained with; rwd_env.params.IdentificationError is now smaller
  identification_error: {command_latency: 0.0043, wire_stiffness: 0.052, efficiency: 0.0045,
                         tying_error: 0.035}
ppo:
  learning_rate: 3.0e-4
  n_steps: 1000
  batch_size: 500
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [128, 128]
    log_std_init: -1.5
eval:
  freq: 40000
  episodes: 4
  seed_offset: 10000
checkpoint_freq: 100000
