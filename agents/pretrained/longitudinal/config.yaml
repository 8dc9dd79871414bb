name: final_long18
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs:
  scenario: configs/scenarios/longitudinal_corners.yaml
  reward_weights:
    failure: 20.0
    success: 20.0
    altitude_loss: 20.0
    load_factor: 0.0
    alpha_excess: 2.0
  failure:
    nz_max: 2.4
    overspeed_mps: 73.0
algo: ppo
n_envs: 64
n_timesteps: 21250000
seed: 0
normalize: true
progress_bar: false
device: cpu
eval:
  freq: 250000
  n_episodes: 20
  scenarios:
  - deep_stall
  - stall
  - nose_high
  - nose_low
  seed: 10000
hyperparams:
  policy: MlpPolicy
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: lin_5e-5
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
      pi:
      - 128
      - 128
      vf:
      - 128
      - 128
    activation_fn: tanh
    log_std_init: -0.5
