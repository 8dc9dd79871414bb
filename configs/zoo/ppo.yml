# RL Baselines3 Zoo hyperparameters (the Zoo's own format: keyed by env id, policy_kwargs and
# normalize as Python strings, which the Zoo evaluates), equal to configs/longitudinal_ppo.yaml
# and configs/full_ppo.yaml for gtm-train:
#   python -m rl_zoo3.train --algo ppo --env GTMStallRecoveryLongitudinal-v0 \
#       -conf configs/zoo/ppo.yml --gym-packages gtm_gym
# The Zoo builds its envs from the single registered env (make_vec_env), not the native
# vector env: the same MDP, at the single env's speed.
GTMStallRecoveryLongitudinal-v0:
  env_wrapper: null
  env_kwargs:
    scenario: mixed
    reward_weights: {failure: 20.0, success: 20.0}
  n_envs: 64
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh, log_std_init=-0.5)"

GTMStallRecovery-v0:
  env_wrapper: null
  env_kwargs:
    scenario: mixed
    reward_weights: {failure: 20.0}
  n_envs: 64
  n_timesteps: !!float 1e7
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(net_arch=dict(pi=[128, 128], vf=[128, 128]), activation_fn=nn.Tanh, log_std_init=-0.5)"
