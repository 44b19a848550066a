# The floor recipe (policies/floor), issue 27's balance recipe (candidate J,
# results/floor/candidates/J.yaml, with the committed student): PPO fine-tuning, with the
# wire residuals' speed limited to 0.04 m/s, of the floor bound distilled into a blind
# actor. It met every target of issue 27 on 100 validation seeds, where seed 11 was chosen,
# and on 100 test seeds (results/floor/distill/eval_J_test). policies/floor_distilled is
# the student (docs/training.md, "Distilling the bound"): python training/distill.py
# collect --robots 48 --seed 200000 --plan-seed 0 --lateral-weight 0.5 --heading-weight 0.5
# (and --seed 200048 --plan-seed 1), collect --action-noise 0.3 --robots 48 --seed 200192
# --plan-seed 4 (and --seed 200240 --plan-seed 5), then fit --data on the four files
# --seed 11. policies/floor is this file at seed 11 (python training/train.py --config
# training/configs/floor.yaml --run-name floor --seed 11). The PPO-only recipe it
# replaced is training/configs/floor_ppo.yaml (policies/floor_ppo).
env_id: RemoteWireDrive-v0
total_timesteps: 1000000
init_from: policies/floor_distilled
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
