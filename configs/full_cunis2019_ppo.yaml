# PPO on the 6-DoF environment flying the corrected 2019 fit (aero: cunis2019, with its NASA
# design parameters and 100 Hz physics): the recipe of full_ppo.yaml with the altitude-loss term
# weighted 3x (weight 1: 100 % validation but twice the baseline's altitude loss in a deep stall;
# weight 10: 75 % validation at 7M steps). The first 4.75M steps of
# agents/pretrained/full_cunis2019 (NUMBA_NUM_THREADS=1), which was then resumed to 10M with an
# altitude-first reward (altitude_loss 10, load_factor 0.5, alpha_excess 0.25, flight_path 0.5,
# control_effort 0.5; best validation at 9.75M), from there to 15M with success 2 and
# failure 40 (best validation at 14.5M), then (eleventh session) to 20M with gamma 0.995 and
# attitude 3, to 25M with attitude 6, and to 30M with control_effort 0.05, whose final model
# is shipped (chosen on configs/selection/full_cunis2019.yaml; the commands:
# agents/pretrained/README.md).
env_id: GTMStallRecovery-v0
env_kwargs:
  aero: cunis2019
  scenario: mixed
  # the default dense reward with a heavier failure penalty (default 10)
  reward_weights: {failure: 20.0, altitude_loss: 3.0}
algo: ppo
n_envs: 64
n_timesteps: 10000000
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
