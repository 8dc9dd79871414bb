# A few hundred steps end to end (tests): gtm-train --config configs/smoke.yaml --set algo=sac
env_id: GTMStallRecoveryLongitudinal-v0
env_kwargs:
  scenario: mixed
algo: ppo
n_envs: 4
n_timesteps: 256
seed: 0
normalize: true
progress_bar: false
eval:
  freq: 128
  n_episodes: 2
  scenarios: [deep_stall]
  seed: 10000
hyperparams:
  policy: MlpPolicy
  policy_kwargs:
    net_arch: [16, 16]
