# Robust PPO on the 6-DoF environment: strong parameter randomisation, moderate Dryden
# turbulence, moderate sensor noise and both aero fits drawn per episode
# (docs/robustness.md). Trained agents/pretrained/full_robust (NUMBA_NUM_THREADS=1; 24M steps,
# eighth session: validation 77 % at best (16.25M), 70 % at 24M; the shipped model is the
# final one, chosen on a wider validation: agents/pretrained/README.md).
env_id: GTMStallRecovery-v0
env_kwargs:
  scenario: mixed
  # the default dense reward with a heavier failure penalty (default 10) and the altitude-loss
  # term weighted 3 (default 1), as in the cunis2019 recipes
  reward_weights: {failure: 20.0, altitude_loss: 3.0}
  randomize: strong
  turbulence: moderate
  sensor_noise: moderate
  aero: [cunis2018, cunis2019]
algo: ppo
n_envs: 64
n_timesteps: 24000000
seed: 0
normalize: true
progress_bar: false
eval:
  freq: 250000
  n_episodes: 10
  scenarios: [deep_stall, stall, nose_high, nose_low, high_bank, spiral]
  seed: 10000
hyperparams:
  policy: MlpPolicy
  n_steps: 64            # x 64 envs = 4096 per update
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    activation_fn: tanh
    log_std_init: -0.5
