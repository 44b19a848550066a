# The floor task at GPU scale on the MuJoCo Warp backend (pip install -e ".[gpu]"):
#   python training/train.py --config training/configs/floor_warp.yaml --device cuda
# floor.yaml's env and reward, 4096 robots as 4096 Warp worlds in one batched core
# (n_envs is the number of worlds), rollouts longer than one gait period (221 steps), and
# PPO batches sized for a GPU. Not yet run on a GPU (none was lent to this project); on
# Warp's CPU device it runs, slowly, with --n-envs 4 (what the benchmark does).
env_id: RemoteWireDrive-v0
total_timesteps: 50000000
n_envs: 4096
seed: 11
env:
  backend: warp
  domain_randomization: true
  gait_modulation: true
  rewards:
    lateral: 20.0
    yaw: 2.0
    attitude: 10.0
ppo:
  learning_rate: 3.0e-4
  n_steps: 256
  batch_size: 65536
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch: [256, 256]
    log_std_init: -1.5
eval:
  freq: 5000000
  episodes: 8
  seed_offset: 10000
checkpoint_freq: 5000000
