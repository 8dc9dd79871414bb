# Robust PPO with an observation history: configs/full_robust_ppo.yaml with the last four
# observations stacked (observation_history: 4; docs/robustness.md). Ninth session, 24M steps
# (NUMBA_NUM_THREADS=1, two seeds side by side, 3900 s each): on the wide validation
# (benchmarks/robust_validation.py, 100 mixed upsets per fit) seed 0 67 % (final) / 68 %
# (best_model) on cunis2018 and 95 % on cunis2019, seed 1 58 % / 55 % and 95 %; the
# one-frame policy (full_robust_ppo.yaml, shipped) 65 % / 96 %, its seed 1 60 % / 94-96 %.
# Four frames did not move the 2018 fit's figure beyond the seed-to-seed spread: not shipped.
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
  # the last 4 observations (0.2 s, newest first): the policy can tell the fits apart by
  # how the aircraft responds, which one observation does not show
  observation_history: 4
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
