# PPO on the longitudinal environment, sized for a 2-core CPU (9 500 steps/s beside another
# training run, 2026-12-14; NUMBA_NUM_THREADS=1). The first 3M steps of
# agents/pretrained/longitudinal (same seed: reproduced exactly 2026-12-14), which was then
# resumed to 15M with nose_low weighted twice and altitude_loss 2-3, cloned from the oracle and
# resumed in later sessions to 21.25M (agents/pretrained/README.md).
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs:
  scenario: mixed
  # the default dense reward with heavier success/failure events (default 10 each); with
  # gamma 0.998 (a 25 s horizon at 20 Hz) the success bonus after the 3 s hold reaches the
  # start of the recovery (gamma 0.99: loops over the top, overspeed)
  reward_weights: {failure: 20.0, success: 20.0}
algo: ppo
n_envs: 64
n_timesteps: !!float 3e6
seed: 0
normalize: true
progress_bar: false
eval:
  freq: 250000
  n_episodes: 20
  scenarios: [deep_stall, stall, nose_high, nose_low]
  seed: 10000
hyperparams:
  policy: MlpPolicy
  n_steps: 64            # x 64 envs = 4096 per update
  batch_size: 1024
  n_epochs: 5
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch: {pi: [128, 128], vf: [128, 128]}
    activation_fn: tanh
    log_std_init: -0.5
