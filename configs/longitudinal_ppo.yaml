# PPO on the longitudinal environment, sized for a 2-core CPU (about 1.5-2k steps/s with torch on one thread).
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs:
  scenario: mixed
algo: ppo
n_envs: 32
n_timesteps: !!float 1e6
seed: 0
normalize: true
eval:
  freq: 50000
  n_episodes: 10
  scenarios: [deep_stall, stall, nose_high, nose_low]
  seed: 10000
hyperparams:
  policy: MlpPolicy
  n_steps: 128           # x 32 envs = 4096 per update
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: {pi: [64, 64], vf: [64, 64]}
    activation_fn: tanh
    log_std_init: -0.5
